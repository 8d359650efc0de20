// SampleChecker on samples of arbitrary field values, as a DDS reader would hand them over: every scalar from
// the input, each sequence of an arbitrary length (0..64, its buffer that long), each bounded string
// terminated, bools 0 or 1 and enums within their IDL range (what Cyclone's deserializer guarantees), and an
// arbitrary writer. A stream of such samples of every type against the thesis' 5.2.2 and the dynamic 5.1.1:
// each is accepted or dropped with a reason; nothing crashes, reads out of bounds or overflows.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include "coop/dds/messages.hpp"

using namespace coop;

namespace {

struct Filler {
  FuzzedDataProvider& in;
  std::deque<std::vector<double>> doubles;  // the sequences' buffers, alive while the sample is checked
  std::deque<std::vector<coop_BodyPose>> bodies;

  template <class T>
  T raw() {
    T t;
    auto b = in.ConsumeBytes<std::uint8_t>(sizeof(T));
    b.resize(sizeof(T));
    std::memcpy(&t, b.data(), sizeof(T));
    return t;
  }
  void seq(dds_sequence_double& s) {
    auto& v = doubles.emplace_back(in.ConsumeIntegralInRange<std::uint32_t>(0, 64));
    for (auto& x : v) x = raw<double>();
    s._buffer = v.empty() ? nullptr : v.data();
    s._length = s._maximum = static_cast<std::uint32_t>(v.size());
    s._release = false;
  }
  template <std::size_t N>
  void text(char (&c)[N]) {
    c[N - 1] = 0;
  }
  void flag(bool& b) {
    std::uint8_t v;
    std::memcpy(&v, &b, 1);
    b = (v & 1) != 0;
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const scenario::Scenario kinematic =
      scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml");
  static const scenario::Scenario dynamic = scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.1.1-dynamic-cnmpc.yaml");
  FuzzedDataProvider in(data, size);
  dds::SampleChecker checker(in.ConsumeBool() ? dynamic : kinematic);
  Filler f{in, {}, {}};
  for (int n = 0; n < 64 && in.remaining_bytes() > 0; ++n) {
    const dds::WriterId writer = in.ConsumeIntegralInRange<dds::WriterId>(0, 3);
    switch (in.ConsumeIntegralInRange<int>(0, 9)) {
      case 0: {
        auto s = f.raw<coop_AgentState>();
        s.agent_id %= 4;  // mostly the scenario's ids, sometimes not
        f.seq(s.q);
        f.seq(s.qdot);
        checker.state(s, writer);
        break;
      }
      case 1: {
        auto s = f.raw<coop_AgentCommand>();
        s.agent_id %= 4;
        s.mode = static_cast<coop_CommandMode>(in.ConsumeIntegralInRange<int>(coop_COMMAND_VELOCITY, coop_COMMAND_ACCELERATION));
        f.seq(s.values);
        f.text(s.sender);
        checker.command(s, writer);
        break;
      }
      case 2: {
        auto s = f.raw<coop_ObjectPlan>();
        s.agent_id %= 4;
        s.steps %= 16;
        f.seq(s.object_poses);
        f.seq(s.object_velocities);
        f.seq(s.base_poses);
        f.text(s.status);
        f.text(s.source);
        f.text(s.solver);
        checker.plan(s, writer);
        break;
      }
      case 3: {
        auto s = f.raw<coop_PlantSample>();
        f.seq(s.joint_velocities);
        f.seq(s.applied);
        f.seq(s.torques);
        checker.plant(s, writer);
        break;
      }
      case 4: {
        auto s = f.raw<coop_Stop>();
        f.text(s.source);
        f.text(s.reason);
        checker.stop(s, writer);
        break;
      }
      case 5: {
        auto s = f.raw<coop_ParticipantStatus>();
        s.state = static_cast<coop_Lifecycle>(in.ConsumeIntegralInRange<int>(coop_LIFECYCLE_STARTING, coop_LIFECYCLE_FAILED));
        f.text(s.name);
        f.text(s.detail);
        checker.status(s, writer);
        break;
      }
      case 6: {
        auto s = f.raw<coop_MocapFrame>();
        auto& b = f.bodies.emplace_back(in.ConsumeIntegralInRange<std::uint32_t>(0, 8));
        for (auto& body : b) {
          body = f.raw<coop_BodyPose>();
          f.text(body.name);
          f.flag(body.tracked);
        }
        s.bodies._buffer = b.empty() ? nullptr : b.data();
        s.bodies._length = s.bodies._maximum = static_cast<std::uint32_t>(b.size());
        s.bodies._release = false;
        checker.mocap(s, writer);
        break;
      }
      case 7: {
        auto s = f.raw<coop_ActuatorStatus>();
        s.agent_id %= 4;
        f.flag(s.applied);
        f.seq(s.applied_rates);
        f.text(s.safety);
        f.text(s.detail);
        checker.actuator_status(s);
        break;
      }
      case 8: {
        auto s = f.raw<coop_Rearm>();
        f.text(s.operator_name);
        checker.rearm(s);
        break;
      }
      default: {  // names the checker knows, to reach the bindings
        coop_Stop s{};
        std::snprintf(s.source, sizeof s.source, "%s", in.PickValueInArray({"sim", "coop", "cnmpc", "agent-1", "agent-2", "mocap"}));
        std::snprintf(s.reason, sizeof s.reason, "finished");
        checker.stop(s, writer);
      }
    }
  }
  return 0;
}
