// A hostile participant for the tests: publishes malformed samples on every coop topic of a domain for a
// while (unknown ids, wrong lengths, NaN and inf, a wrong mode, a wrong horizon, cycles that go backwards,
// Stops and statuses from strangers). Usage: coop_garbage_publisher DOMAIN SECONDS AGENT_ID DOF
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <thread>

#include "coop/dds/messages.hpp"

using namespace coop::dds;

int main(int argc, char** argv) {
  if (argc != 5) return 2;
  const auto domain = static_cast<std::uint32_t>(std::stoul(argv[1]));
  const double seconds = std::stod(argv[2]);
  const auto agent = static_cast<std::uint32_t>(std::stoul(argv[3]));
  const int dof = std::stoi(argv[4]);
  Participant p(domain);
  Topics t(p);
  auto state = make_writer(p, t.state(), qos::state);
  auto true_state = make_writer(p, t.true_state(), qos::state);
  auto command = make_writer(p, t.command(), qos::command);
  auto plan = make_writer(p, t.plan(), qos::plan);
  auto stop = make_writer(p, t.stop(), qos::stop);
  auto status = make_writer(p, t.status(), qos::status);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const Eigen::VectorXd good = Eigen::VectorXd::Constant(dof, 0.1);
  Eigen::VectorXd with_nan = good, with_inf = good;
  with_nan(1) = nan;
  with_inf(2) = -inf;
  const Eigen::VectorXd too_short = Eigen::VectorXd::Constant(dof - 1, 0.1);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  auto true_reader = make_reader(p, t.true_state(), qos::state);
  std::uint32_t round = 0, real_cycle = 0;
  while (std::chrono::steady_clock::now() < end) {
    true_reader.take_each([&](const coop_AgentState& s) {
      if (s.agent_id == agent && s.q._length == static_cast<std::uint32_t>(dof) && s.cycle < 100000)
        real_cycle = std::max(real_cycle, s.cycle);  // the sim's, not our own garbage
    });
    for (auto* w : {&state, &true_state}) {
      write_state(*w, 999, round, good);          // unknown agent
      write_state(*w, agent, round, too_short);   // wrong length
      write_state(*w, agent, 1000000 + round, with_nan);
      write_state(*w, agent, 1000000 + round, with_inf);
      // a cycle going backwards, once the real stream is under way (earlier it would be a well-formed first
      // sample, which no content check can tell from the sim's: see docs/dds.md)
      if (real_cycle > 20) write_state(*w, agent, real_cycle - 10, good);
    }
    write_command(command, 999, round, good, "garbage", 1.0);
    write_command(command, agent, round, too_short, "garbage", 1.0);
    write_command(command, agent, 1000000, with_nan, "garbage", 1.0);
    // (an out-of-range command mode cannot be sent: Cyclone refuses it at the writer)
    coop::policy::ObjectPlan op;
    for (int k = 0; k < 2; ++k) {  // a wrong horizon
      op.object_poses.push_back(coop::model::Pose5::Constant(0.1));
      op.base_poses.push_back(Eigen::Vector3d::Zero());
    }
    write_plan(plan, agent, 1000000, 1, 0.1, op, {}, 0);
    op.object_poses.push_back(coop::model::Pose5::Constant(nan));
    op.base_poses.push_back(Eigen::Vector3d::Zero());
    op.object_poses.push_back(coop::model::Pose5::Zero());
    op.base_poses.push_back(Eigen::Vector3d::Zero());
    write_plan(plan, agent, 1000000, 1, 0.1, op, {}, 0);  // NaN
    write_plan(plan, 12345, round, 1, 0.1, op, {}, 0);    // unknown agent
    write_stop(stop, "intruder", round, "halt everything");
    write_stop(stop, "sim", round, "");
    write_status(status, "intruder", coop_LIFECYCLE_FAILED, round, 0.0, 0, 0, "");
    ++round;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return 0;
}
