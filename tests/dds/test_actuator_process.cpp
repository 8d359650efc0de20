// coop-actuator as a process against one simulated robot (its ArbotiX and base board on ptys, in this
// process), this process being its motion capture and its controller over DDS (domain 150, loopback): it
// drives on fresh commands, stops within 2 periods when they go stale, latches on a Stop (commands then
// rejected, the robot at rest), and moves again only after an operator's `coop rearm` and a fresh command.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <chrono>
#include <filesystem>
#include <future>
#include <fstream>
#include <sstream>
#include <thread>

#include "../cli/run_coop.hpp"
#include "processes.hpp"
#include "coop/dds/messages.hpp"
#include "coop/drivers/simulated_robot.hpp"
#include "coop/model/rotation.hpp"

namespace {

using namespace coop::dds;
using coop_test::read_file;
constexpr std::uint32_t kDomain = 150;

double speed(coop::drivers::SimulatedRobot& robot) {
  const auto r = robot.rates();
  double m = std::hypot(r[0], r[1]);
  for (std::size_t j = 2; j < r.size(); ++j) m = std::max(m, std::abs(r[j]));
  return m;
}

}  // namespace

TEST(ActuatorProcess, DrivesOnFreshCommandsLatchesOnAStopAndMovesAgainOnlyAfterARearm) {
  const std::string out = coop_test::temp_dir("actuator", "rearm");
  coop_test::write_scenario_variant(std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-6.3.1-experiment-cnmpc.yaml", "  clock: lockstep",
                                    "  clock: realtime", out + "/rt.yaml");
  // the lab's robot 1, its devices here
  std::string robot = read_file(std::string(COOP_SOURCE_DIR) + "/config/robots/lab-robot-1.yaml");
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"/dev/serial/by-id/usb-FTDI_FT232R_USB_UART_ARBOTIX1-if00-port0", out + "/arm"},
                                 {"/dev/serial/by-id/usb-Arduino_Nexus_BASE1-if00", out + "/base"}}) {
    const auto at = robot.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    robot.replace(at, from.size(), to);
  }
  std::ofstream(out + "/robot.yaml") << robot;
  const auto sc = coop::scenario::load_scenario(out + "/rt.yaml");
  const auto config = coop::drivers::load_robot_config(out + "/robot.yaml");
  const Eigen::VectorXd q0 = sc.agents[0].initial;
  coop::drivers::SimulatedRobot world(config, std::vector<double>(q0.data(), q0.data() + q0.size()), true);

  setenv("CYCLONEDDS_URI", coop_test::loopback_uri().c_str(), 1);
  Participant p(kDomain);
  Topics t(p);
  auto mocap = make_writer(p, t.mocap(), qos::state);
  Writer<coop_AgentCommand> command(p, t.command(), qos::command_for(sc));
  auto stop = make_writer(p, t.stop(), qos::stop);
  auto states = make_reader(p, t.state(), qos::state);
  auto statuses = make_reader(p, t.actuator_status(), qos::state);
  const pid_t actuator = coop_test::spawn_participant("coop-actuator", {"--scenario", out + "/rt.yaml", "--domain", std::to_string(kDomain), "--robot", out + "/robot.yaml"},
                               out + "/actuator.log");
  SampleChecker checker(sc);
  ActuatorStatusSample last;
  std::uint32_t cycle = 0, states_seen = 0;
  // one motion-capture cycle: the world's base pose out, the actuator's state and status in; `rates` a command
  auto period = [&](const Eigen::VectorXd* rates) {
    const auto q = world.state();
    MocapSample m;
    m.cycle = cycle;
    m.frame_number = cycle;
    m.first_frame = 0;
    m.frames_per_cycle = 1;
    m.stamp_s = monotonic_s();
    BodySample b;
    b.name = "base-1";
    b.tracked = true;
    b.position_m << q[0], q[1], 0.0;
    b.rotation = coop::model::rot_z(q[2]);
    m.bodies = {b};
    write_mocap(mocap, m);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    states.take_each([&](const coop_AgentState& s) {
      if (s.agent_id == 1) ++states_seen;
    });
    if (rates) write_command(command, 1, cycle, *rates, "cnmpc", 0.15);
    std::this_thread::sleep_for(std::chrono::milliseconds(80));
    statuses.take_each([&](const coop_ActuatorStatus& raw) {
      if (const auto a = checker.actuator_status(raw)) last = *a;
    });
    ++cycle;
  };
  // wait until it is up (its READY needs the capture, a controller and a state reader: all here)
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (states_seen == 0 && std::chrono::steady_clock::now() < give_up) period(nullptr);
  ASSERT_GT(states_seen, 0u) << read_file(out + "/actuator.log");
  EXPECT_EQ(last.safety, "waiting");
  EXPECT_LT(speed(world), 1e-3) << "nothing moves without a command";

  Eigen::VectorXd forward = Eigen::VectorXd::Zero(6);
  forward << 0.05, 0.0, 0.0, 0.1, 0.0, 0.0;
  const double x0 = world.state()[0];
  for (int k = 0; k < 10; ++k) period(&forward);
  EXPECT_EQ(last.safety, "driving");
  EXPECT_NEAR(world.state()[0] - x0, 0.05 * 1.0, 0.015) << "1 s at 0.05 m/s";

  // stale: no more commands; within 2 periods of the expiry the robot is at rest
  period(nullptr);
  period(nullptr);
  period(nullptr);
  EXPECT_EQ(last.safety, "stale");
  EXPECT_LT(speed(world), 2e-3);

  // a fresh command drives again; then a Stop latches
  for (int k = 0; k < 3; ++k) period(&forward);
  EXPECT_EQ(last.safety, "driving");
  write_stop(stop, "coop", cycle, "operator stop");
  for (int k = 0; k < 3; ++k) period(&forward);  // commands after the Stop: rejected
  EXPECT_EQ(last.safety, "estop");
  EXPECT_EQ(last.detail, "operator stop");
  EXPECT_GE(last.commands_rejected, 2u);
  EXPECT_LT(speed(world), 2e-3) << "latched: at rest";
  const double x_latched = world.state()[0];

  // an operator re-arms: still at rest until a fresh command, then it drives
  // (the capture goes on meanwhile: a pose older than mocap.timeout would be a fault of its own)
  auto rearming = std::async(std::launch::async, [] {
    return coop_test::run_coop("rearm --domain " + std::to_string(kDomain) + " --robot 1 --operator tester");
  });
  while (rearming.wait_for(std::chrono::milliseconds(0)) != std::future_status::ready) period(nullptr);
  const auto rearm = rearming.get();
  EXPECT_EQ(rearm.exit_code, 0) << rearm.output;
  period(nullptr);
  EXPECT_EQ(last.safety, "waiting") << read_file(out + "/actuator.log");
  EXPECT_LT(std::abs(world.state()[0] - x_latched), 1e-3);
  for (int k = 0; k < 5; ++k) period(&forward);
  EXPECT_EQ(last.safety, "driving");
  EXPECT_GT(world.state()[0] - x_latched, 0.01);
  EXPECT_NE(read_file(out + "/actuator.log").find("re-armed by tester"), std::string::npos);

  kill(actuator, SIGTERM);
  int status = 0;
  waitpid(actuator, &status, 0);
  std::filesystem::remove_all(out);
}
