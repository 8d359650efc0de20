#pragma once
// A tap on a coop domain: readers of the mission's topics that miss nothing they matched (keep-all), each sample
// checked as the participants check it (given the mission's scenario; a SampleChecker of its own per topic, as
// each participant has its own), handed to a sink. It writes nothing on the domain: `coop echo` prints what it
// hears, coop-ros2-mirror republishes it for ROS 2.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coop/dds/messages.hpp"

namespace coop::dds {

/// What an Observer hands on: each sample with its topic and, when checked, why the participants would drop it
/// (empty: they take it, or it was not checked). A sink overrides the types it wants.
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void take(const std::string&, const coop_AgentState&, const std::string&) {}  // coop_AgentState, coop_TrueState
  virtual void take(const std::string&, const coop_AgentCommand&, const std::string&) {}
  virtual void take(const std::string&, const coop_ObjectPlan&, const std::string&) {}
  virtual void take(const std::string&, const coop_PlantSample&, const std::string&) {}
  virtual void take(const std::string&, const coop_Mission&, const std::string&) {}
  virtual void take(const std::string&, const coop_ParticipantStatus&, const std::string&) {}
  virtual void take(const std::string&, const coop_Stop&, const std::string&) {}
  virtual void take(const std::string&, const coop_MocapFrame&, const std::string&) {}
  virtual void take(const std::string&, const coop_ActuatorStatus&, const std::string&) {}
  virtual void take(const std::string&, const coop_Rearm&, const std::string&) {}
};

class Observer {
 public:
  /// The topics' names, in docs/dds.md's order.
  static const std::vector<std::string>& topic_names();
  /// What is wrong with a list of topic names: "unknown topic 'X' (known: ...)", or empty when each is known.
  static std::string unknown_topic(const std::vector<std::string>& topics);
  /// Readers of `topics` (names from topic_names(); empty: every one). With a mission (its scenario and the
  /// FNV-1a hash of its file), each sample is checked. Throws Error naming an unknown topic.
  Observer(const Participant& p, const Topics& t, const std::vector<std::string>& topics,
           const scenario::Scenario* mission = nullptr, std::uint64_t mission_file_hash = 0);
  ~Observer();
  Observer(const Observer&) = delete;
  Observer& operator=(const Observer&) = delete;
  /// Hands every sample that came to `sink`; how many.
  long take(SampleSink& sink);

  class Tap;

 private:
  std::vector<std::unique_ptr<SampleChecker>> checkers_;
  std::vector<std::unique_ptr<Tap>> taps_;
};

}  // namespace coop::dds
