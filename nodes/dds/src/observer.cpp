#include "coop/dds/observer.hpp"

#include <algorithm>
#include <functional>

namespace coop::dds {

class Observer::Tap {
 public:
  virtual ~Tap() = default;
  virtual long take(SampleSink& sink) = 0;
};

namespace {

template <class T>
class TopicTap : public Observer::Tap {
 public:
  /// Why the participants would drop a sample (empty: they take it), given its writer and the writer's participant.
  using Check = std::function<std::string(const T&, WriterId writer, WriterId participant)>;
  TopicTap(const Participant& p, const Topic<T>& topic, void (*qos)(const Qos&), std::string name, Check check)
      : reader_(p, topic, qos::record(qos)), name_(std::move(name)), check_(std::move(check)) {}
  long take(SampleSink& sink) override {
    return reader_.take_each_with_info([&](const T& s, const dds_sample_info_t& info) {
      sink.take(name_, s, check_ ? check_(s, info.publication_handle, participant_of(reader_.handle(), info.publication_handle)) : std::string());
    });
  }

 private:
  Reader<T> reader_;
  std::string name_;
  Check check_;
};

}  // namespace

const std::vector<std::string>& Observer::topic_names() {
  static const std::vector<std::string> names = {
      "coop_AgentState", "coop_TrueState", "coop_AgentCommand",   "coop_ObjectPlan",     "coop_PlantSample", "coop_Mission",
      "coop_ParticipantStatus", "coop_Stop", "coop_MocapFrame", "coop_ActuatorStatus", "coop_Rearm"};
  return names;
}

std::string Observer::unknown_topic(const std::vector<std::string>& topics) {
  for (const auto& name : topics)
    if (std::find(topic_names().begin(), topic_names().end(), name) == topic_names().end()) {
      std::string known;
      for (const auto& n : topic_names()) known += (known.empty() ? "" : ", ") + n;
      return "unknown topic '" + name + "' (known: " + known + ")";
    }
  return "";
}

Observer::~Observer() = default;

Observer::Observer(const Participant& p, const Topics& t, const std::vector<std::string>& topics, const scenario::Scenario* mission,
                   std::uint64_t mission_file_hash) {
  if (const std::string wrong = unknown_topic(topics); !wrong.empty()) throw Error(wrong);
  // `topic()`: the topic (made only when wanted: under access control only a granted one can be);
  // `taken(checker, sample, writer, participant)`: whether the participants take it (the checker says why not)
  auto add = [&](const std::string& name, auto topic, void (*qos)(const Qos&), auto taken) {
    if (!topics.empty() && std::find(topics.begin(), topics.end(), name) == topics.end()) return;
    using T = typename std::decay_t<decltype(topic())>::Sample;
    typename TopicTap<T>::Check check;
    if (mission) {
      checkers_.push_back(std::make_unique<SampleChecker>(*mission));
      SampleChecker* c = checkers_.back().get();
      check = [c, taken](const T& s, WriterId w, WriterId participant) {
        return taken(*c, s, w, participant) ? std::string() : c->last_reason();
      };
    }
    taps_.push_back(std::make_unique<TopicTap<T>>(p, topic(), qos, name, check));
  };
  add("coop_AgentState", [&t]() -> const auto& { return t.state(); }, qos::state,
      [](SampleChecker& c, const coop_AgentState& s, WriterId w, WriterId) { return c.state(s, w).has_value(); });
  add("coop_TrueState", [&t]() -> const auto& { return t.true_state(); }, qos::state,
      [](SampleChecker& c, const coop_AgentState& s, WriterId w, WriterId) { return c.state(s, w).has_value(); });
  add("coop_AgentCommand", [&t]() -> const auto& { return t.command(); }, qos::command,
      [](SampleChecker& c, const coop_AgentCommand& s, WriterId w, WriterId) { return c.command(s, w).has_value(); });
  add("coop_ObjectPlan", [&t]() -> const auto& { return t.plan(); }, qos::plan,
      [](SampleChecker& c, const coop_ObjectPlan& s, WriterId w, WriterId) { return c.plan(s, w).has_value(); });
  add("coop_PlantSample", [&t]() -> const auto& { return t.plant(); }, qos::state,
      [](SampleChecker& c, const coop_PlantSample& s, WriterId w, WriterId) { return c.plant(s, w).has_value(); });
  add("coop_Mission", [&t]() -> const auto& { return t.mission(); }, qos::latched,
      [mission_file_hash](SampleChecker& c, const coop_Mission& s, WriterId, WriterId) { return c.mission(s, mission_file_hash); });
  add("coop_ParticipantStatus", [&t]() -> const auto& { return t.status(); }, qos::status,
      [](SampleChecker& c, const coop_ParticipantStatus& s, WriterId, WriterId participant) { return c.status(s, participant); });
  add("coop_Stop", [&t]() -> const auto& { return t.stop(); }, qos::stop,
      [](SampleChecker& c, const coop_Stop& s, WriterId, WriterId participant) { return c.stop(s, participant).has_value(); });
  add("coop_MocapFrame", [&t]() -> const auto& { return t.mocap(); }, qos::state,
      [](SampleChecker& c, const coop_MocapFrame& s, WriterId w, WriterId) { return c.mocap(s, w).has_value(); });
  add("coop_ActuatorStatus", [&t]() -> const auto& { return t.actuator_status(); }, qos::state,
      [](SampleChecker& c, const coop_ActuatorStatus& s, WriterId, WriterId) { return c.actuator_status(s).has_value(); });
  add("coop_Rearm", [&t]() -> const auto& { return t.rearm(); }, qos::rearm, [](SampleChecker& c, const coop_Rearm& s, WriterId, WriterId) { return c.rearm(s); });
}

long Observer::take(SampleSink& sink) {
  long n = 0;
  for (auto& tap : taps_) n += tap->take(sink);
  return n;
}

}  // namespace coop::dds
