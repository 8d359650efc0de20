// A peer nobody here wrote the middleware of: eProsima Fast DDS 2.x with types fastddsgen generated from
// idl/coop.idl, for the interop tests (tests/interop/interop_test.sh, docs/interop.md). It prints what it
// reads as `coop echo` does (the same JSON: the IDL's field names, enums as numbers), plus each sample's
// instance handle, and writes what an operator's program would: an e-stop, or commands given as JSON lines.
//   coop_fastdds_peer DOMAIN echo SECONDS
//   coop_fastdds_peer DOMAIN stop OPERATOR REASON AFTER_CYCLE   (once a true state of AFTER_CYCLE is seen)
//   coop_fastdds_peer DOMAIN commands FILE                      (each line {"sample": {AgentCommand fields}})
//   coop_fastdds_peer DOMAIN ros2-echo SECONDS                  (coop-ros2-mirror's rt/coop/* topics, read as ROS 2
//                                                                reads them: types fastddsgen -typeros2 made from
//                                                                deploy/ros2/coop_msgs/msg)
// It refuses to start without FASTRTPS_DEFAULT_PROFILES_FILE (the loopback profile: without one Fast DDS
// multicasts on every interface) unless --unpinned comes first (the tests' control case, in a namespace).
// Exit 0 done, 2 bad arguments or input, 3 nobody matched.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "coop.h"
#include "coopPubSubTypes.h"
#include "coop_msgs.h"
#include "coop_msgsPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using nlohmann::json;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

template <std::size_t N>
std::string text(const eprosima::fastrtps::fixed_string<N>& s) {
  return s.to_string();
}
template <std::size_t N>
json values(const std::array<double, N>& a) {
  return json(std::vector<double>(a.begin(), a.end()));
}

// The same fields as coop echo prints (nodes/coop/echo.cpp), by the IDL's names.
template <class S>  // coop::AgentState and the ROS 2 mirror's coop_msgs::msg::AgentState: the same fields
json state_fields(const S& s) {
  return {{"agent_id", s.agent_id()}, {"cycle", s.cycle()}, {"stamp_s", s.stamp_s()},
          {"q", s.q()},               {"qdot", s.qdot()},   {"flags", s.flags()}};
}
template <class S>  // coop::AgentCommand and the ROS 2 mirror's coop_msgs::msg::AgentCommand: the same fields
json command_fields(const S& s) {
  return {{"agent_id", s.agent_id()}, {"cycle", s.cycle()},       {"stamp_s", s.stamp_s()}, {"mode", static_cast<int>(s.mode())},
          {"values", s.values()},     {"expiry_s", s.expiry_s()}, {"sender", text(s.sender())}};
}
template <class S>  // coop::ObjectPlan and the ROS 2 mirror's coop_msgs::msg::ObjectPlan: the same fields
json plan_fields(const S& s) {
  return {{"agent_id", s.agent_id()},
          {"cycle", s.cycle()},
          {"priority_rank", s.priority_rank()},
          {"sampling_time_s", s.sampling_time_s()},
          {"steps", s.steps()},
          {"object_poses", s.object_poses()},
          {"object_velocities", s.object_velocities()},
          {"base_poses", s.base_poses()},
          {"status", text(s.status())},
          {"source", text(s.source())},
          {"solver", text(s.solver())},
          {"iterations", s.iterations()},
          {"solve_time_ms", s.solve_time_ms()},
          {"shifts", s.shifts()}};
}
json fields(const coop::PlantSample& s) {
  return {{"cycle", s.cycle()},
          {"stamp_s", s.stamp_s()},
          {"object_pose", values(s.object_pose())},
          {"object_velocity", values(s.object_velocity())},
          {"joint_velocities", s.joint_velocities()},
          {"applied", s.applied()},
          {"torques", s.torques()},
          {"saturated_agents", s.saturated_agents()},
          {"max_internal_force", s.max_internal_force()},
          {"energy_j", s.energy_j()},
          {"work_j", s.work_j()},
          {"position_residual", s.position_residual()},
          {"velocity_residual", s.velocity_residual()}};
}
json fields(const coop::Mission& s) {
  return {{"scenario_name", text(s.scenario_name())}, {"scenario_hash", s.scenario_hash()}, {"agents", s.agents()}, {"steps", s.steps()}};
}
template <class S>  // coop::ParticipantStatus and the ROS 2 mirror's coop_msgs::msg::ParticipantStatus: the same fields
json status_fields(const S& s) {
  return {{"name", text(s.name())},           {"state", static_cast<int>(s.state())},
          {"last_cycle", s.last_cycle()},     {"last_solve_ms", s.last_solve_ms()},
          {"fallbacks", s.fallbacks()},       {"dropped_samples", s.dropped_samples()},
          {"deadline_misses", s.deadline_misses()}, {"detail", text(s.detail())}};
}
json fields(const coop::MocapFrame& s) {
  json bodies = json::array();
  for (const auto& b : s.bodies())
    bodies.push_back({{"name", text(b.name())}, {"tracked", b.tracked()}, {"position", values(b.position())}, {"rotation", values(b.rotation())}});
  return {{"cycle", s.cycle()},
          {"frame_number", s.frame_number()},
          {"first_frame", s.first_frame()},
          {"frames_per_cycle", s.frames_per_cycle()},
          {"stamp_s", s.stamp_s()},
          {"bodies", bodies}};
}
template <class S>  // coop::ActuatorStatus and the ROS 2 mirror's coop_msgs::msg::ActuatorStatus: the same fields
json actuator_fields(const S& s) {
  return {{"agent_id", s.agent_id()},
          {"state_cycle", s.state_cycle()},
          {"command_cycle", s.command_cycle()},
          {"applied", s.applied()},
          {"rates_cycle", s.rates_cycle()},
          {"applied_rates", s.applied_rates()},
          {"stamp_s", s.stamp_s()},
          {"safety", text(s.safety())},
          {"frame_to_state_ms", s.frame_to_state_ms()},
          {"command_to_wire_ms", s.command_to_wire_ms()},
          {"arm_transactions", s.arm_transactions()},
          {"arm_timeouts", s.arm_timeouts()},
          {"arm_failed_reads", s.arm_failed_reads()},
          {"arm_bad_checksums", s.arm_bad_checksums()},
          {"arm_resync_bytes", s.arm_resync_bytes()},
          {"base_transactions", s.base_transactions()},
          {"base_missed_replies", s.base_missed_replies()},
          {"commands_taken", s.commands_taken()},
          {"commands_rejected", s.commands_rejected()},
          {"detail", text(s.detail())}};
}
json fields(const coop::Rearm& s) { return {{"agent_id", s.agent_id()}, {"operator_name", text(s.operator_name())}}; }
template <class S>  // coop::Stop and the ROS 2 mirror's coop_msgs::msg::Stop: the same fields
json stop_fields(const S& s) {
  return {{"source", text(s.source())}, {"cycle", s.cycle()}, {"reason", text(s.reason())}};
}

namespace ros = coop_msgs::msg;  // the ROS 2 mirror's types (coop_msgs::msg::dds_::<Name>_)
json fields(const coop::AgentState& s) { return state_fields(s); }
json fields(const ros::AgentState& s) { return state_fields(s); }
json fields(const coop::AgentCommand& s) { return command_fields(s); }
json fields(const ros::AgentCommand& s) { return command_fields(s); }
json fields(const coop::ObjectPlan& s) { return plan_fields(s); }
json fields(const ros::ObjectPlan& s) { return plan_fields(s); }
json fields(const coop::ParticipantStatus& s) { return status_fields(s); }
json fields(const ros::ParticipantStatus& s) { return status_fields(s); }
json fields(const coop::Stop& s) { return stop_fields(s); }
json fields(const ros::Stop& s) { return stop_fields(s); }
json fields(const coop::ActuatorStatus& s) { return actuator_fields(s); }
json fields(const ros::ActuatorStatus& s) { return actuator_fields(s); }

std::string hex(const fdds::InstanceHandle_t& h) {
  std::string out;
  char b[3];
  for (std::size_t i = 0; i < 16; ++i) {
    std::snprintf(b, sizeof b, "%02x", static_cast<unsigned>(h.value[i]));
    out += b;
  }
  return out;
}

/// The QoS coop gives each topic (docs/dds.md): reliable everywhere; transient-local where coop's writers
/// offer it (a reader may ask for it only there).
bool latched(const std::string& topic) {
  return topic == "coop_ObjectPlan" || topic == "coop_Mission" || topic == "coop_ParticipantStatus" || topic == "coop_Stop";
}

class Peer {
 public:
  explicit Peer(int domain) {
    participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(domain, fdds::PARTICIPANT_QOS_DEFAULT);
    if (!participant_) throw std::runtime_error("no Fast DDS participant on domain " + std::to_string(domain));
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  }
  ~Peer() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  template <class PubSubType>
  fdds::Topic* topic(const std::string& name) {
    fdds::TypeSupport type(new PubSubType());
    if (!participant_->find_type(type.get_type_name())) type.register_type(participant_);
    fdds::Topic* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error("cannot create topic " + name);
    return t;
  }
  fdds::DataReader* reader(fdds::Topic* t) {
    fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;  // Fast DDS readers default to best effort
    q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    q.durability().kind = latched(t->get_name()) ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    q.data_sharing().off();
    return subscriber_->create_datareader(t, q);
  }
  fdds::DataWriter* writer(fdds::Topic* t, int depth) {
    fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth;
    q.durability().kind = latched(t->get_name()) ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    q.data_sharing().off();
    return publisher_->create_datawriter(t, q);
  }

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
};

/// Takes every sample a reader has and calls f(sample, info) for each with data.
template <class T, class F>
int take_each(fdds::DataReader* r, F&& f) {
  int n = 0;
  T sample;
  fdds::SampleInfo info;
  while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK)
    if (info.valid_data) {
      f(sample, info);
      ++n;
    }
  return n;
}

/// Waits (bounded) until `w` matched a reader.
bool matched(fdds::DataWriter* w, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  fdds::PublicationMatchedStatus st;
  do {
    w->get_publication_matched_status(st);
    if (st.current_count > 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  } while (std::chrono::steady_clock::now() < end && !g_stop);
  return false;
}

/// Reads topics (added with add<T, PubSubType>(name)) and prints each sample as a JSON line.
class Echo {
 public:
  explicit Echo(Peer& peer) : peer_(peer) {}
  template <class T, class PubSubType>
  void add(const std::string& name) {
    fdds::DataReader* r = peer_.reader(peer_.topic<PubSubType>(name));
    if (!r) throw std::runtime_error("cannot create a reader of " + name);
    takes_.push_back([r, name] {
      return take_each<T>(r, [&](const T& s, const fdds::SampleInfo& info) {
        std::cout << json{{"topic", name}, {"sample", fields(s)}, {"instance", hex(info.instance_handle)}}.dump() << '\n' << std::flush;
      });
    });
  }
  int run(double seconds) {
    std::fprintf(stderr, "coop_fastdds_peer: reading %zu topics for %.1f s\n", takes_.size(), seconds);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (!g_stop && std::chrono::steady_clock::now() < end) {
      int n = 0;
      for (auto& take : takes_) n += take();
      if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return 0;
  }

 private:
  Peer& peer_;
  std::vector<std::function<int()>> takes_;
};

int echo(Peer& peer, double seconds) {
  Echo e(peer);
  e.add<coop::AgentState, coop::AgentStatePubSubType>("coop_AgentState");
  e.add<coop::AgentState, coop::AgentStatePubSubType>("coop_TrueState");
  e.add<coop::AgentCommand, coop::AgentCommandPubSubType>("coop_AgentCommand");
  e.add<coop::ObjectPlan, coop::ObjectPlanPubSubType>("coop_ObjectPlan");
  e.add<coop::PlantSample, coop::PlantSamplePubSubType>("coop_PlantSample");
  e.add<coop::Mission, coop::MissionPubSubType>("coop_Mission");
  e.add<coop::ParticipantStatus, coop::ParticipantStatusPubSubType>("coop_ParticipantStatus");
  e.add<coop::Stop, coop::StopPubSubType>("coop_Stop");
  e.add<coop::MocapFrame, coop::MocapFramePubSubType>("coop_MocapFrame");
  e.add<coop::ActuatorStatus, coop::ActuatorStatusPubSubType>("coop_ActuatorStatus");
  e.add<coop::Rearm, coop::RearmPubSubType>("coop_Rearm");
  return e.run(seconds);
}

int ros2_echo(Peer& peer, double seconds) {
  Echo e(peer);
  e.add<ros::AgentState, ros::AgentStatePubSubType>("rt/coop/agent_state");
  e.add<ros::AgentState, ros::AgentStatePubSubType>("rt/coop/true_state");
  e.add<ros::AgentCommand, ros::AgentCommandPubSubType>("rt/coop/agent_command");
  e.add<ros::ObjectPlan, ros::ObjectPlanPubSubType>("rt/coop/object_plan");
  e.add<ros::ParticipantStatus, ros::ParticipantStatusPubSubType>("rt/coop/participant_status");
  e.add<ros::Stop, ros::StopPubSubType>("rt/coop/stop");
  e.add<ros::ActuatorStatus, ros::ActuatorStatusPubSubType>("rt/coop/actuator_status");
  return e.run(seconds);
}

int stop(Peer& peer, const std::string& operator_name, const std::string& reason, std::uint32_t after_cycle) {
  fdds::DataReader* states = peer.reader(peer.topic<coop::AgentStatePubSubType>("coop_TrueState"));
  fdds::DataWriter* w = peer.writer(peer.topic<coop::StopPubSubType>("coop_Stop"), 64);
  if (!states || !w) throw std::runtime_error("cannot create the true states' reader or the Stop's writer");
  std::uint32_t newest = 0;
  bool seen = false;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!g_stop && !(seen && newest >= after_cycle) && std::chrono::steady_clock::now() < end) {
    if (take_each<coop::AgentState>(states, [&](const coop::AgentState& s, const fdds::SampleInfo&) {
          newest = std::max(newest, s.cycle());
          seen = true;
        }) == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (!(seen && newest >= after_cycle)) {
    std::fprintf(stderr, "coop_fastdds_peer: no true state of cycle %u came\n", after_cycle);
    return 3;
  }
  coop::Stop s;
  s.source("operator:" + operator_name);
  s.cycle(newest);
  s.reason(reason);
  w->write(&s);
  std::cout << json{{"stop_sent_at_cycle", newest}}.dump() << '\n' << std::flush;
  w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  return 0;
}

int commands(Peer& peer, const std::string& file) {
  std::ifstream in(file);
  if (!in) {
    std::fprintf(stderr, "coop_fastdds_peer: cannot read %s\n", file.c_str());
    return 2;
  }
  std::vector<coop::AgentCommand> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    try {
      const json j = json::parse(line).at("sample");
      coop::AgentCommand c;
      c.agent_id(j.at("agent_id").get<std::uint32_t>());
      c.cycle(j.at("cycle").get<std::uint32_t>());
      c.stamp_s(j.at("stamp_s").get<double>());
      c.mode(static_cast<coop::CommandMode>(j.at("mode").get<int>()));
      c.values(j.at("values").get<std::vector<double>>());
      c.expiry_s(j.at("expiry_s").get<double>());
      c.sender(j.at("sender").get<std::string>());
      out.push_back(c);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "coop_fastdds_peer: %s line %d: %s\n", file.c_str(), n, e.what());
      return 2;
    }
  }
  fdds::DataWriter* w = peer.writer(peer.topic<coop::AgentCommandPubSubType>("coop_AgentCommand"), 32);
  if (!w) throw std::runtime_error("cannot create the command writer");
  if (!matched(w, 10.0)) {
    std::fprintf(stderr, "coop_fastdds_peer: no reader of coop_AgentCommand matched within 10 s\n");
    return 3;
  }
  // the writer's match is its side of discovery: the reader's (its endpoint discovery of this writer) may come
  // later, and a volatile reader takes nothing written before it matched (seen: coop echo got 0 of 3 under a
  // loaded CI). A second lets both sides finish; the test's echo waits 30 s for the commands.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  for (auto& c : out) w->write(&c);
  w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
  std::fprintf(stderr, "coop_fastdds_peer: wrote %zu commands\n", out.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  const bool unpinned = !args.empty() && args[0] == "--unpinned";
  if (unpinned) args.erase(args.begin());
  const char* profile = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  if (!unpinned && (!profile || !*profile)) {
    std::fprintf(stderr, "coop_fastdds_peer: FASTRTPS_DEFAULT_PROFILES_FILE is not set (deploy/fastdds/loopback.xml); "
                         "without it Fast DDS multicasts on every interface\n");
    return 2;
  }
  const auto usage = [] {
    std::fprintf(stderr, "usage: coop_fastdds_peer [--unpinned] DOMAIN echo SECONDS | ros2-echo SECONDS | stop OPERATOR REASON AFTER_CYCLE | "
                         "commands FILE\n");
    return 2;
  };
  if (args.size() < 2) return usage();
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    Peer peer(std::stoi(args[0]));
    const std::string& mode = args[1];
    if (mode == "echo" && args.size() == 3) return echo(peer, std::stod(args[2]));
    if (mode == "ros2-echo" && args.size() == 3) return ros2_echo(peer, std::stod(args[2]));
    if (mode == "stop" && args.size() == 5) return stop(peer, args[2], args[3], static_cast<std::uint32_t>(std::stoul(args[4])));
    if (mode == "commands" && args.size() == 3) return commands(peer, args[2]);
    return usage();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coop_fastdds_peer: %s\n", e.what());
    return 2;
  }
}
