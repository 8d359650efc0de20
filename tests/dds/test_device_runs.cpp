// The thesis' experiment the way the lab runs it, with only the physics simulated (`coop run --devices
// simulated`): controllers -> DDS -> coop-actuator -> serial bytes over ptys -> the simulated ArbotiX and base
// board, and the world -> a QTM server on 127.0.0.1 -> coop-mocap -> DDS -> the controllers. Each test its own
// domain id, pinned to loopback, bounded in time.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../cli/run_coop.hpp"
#include "processes.hpp"
#include "coop/report/report.hpp"

namespace {

using coop_test::summary_of;
std::string temp_dir(const std::string& name) { return coop_test::temp_dir("devices", name); }

const std::string kScenarios = std::string(COOP_SOURCE_DIR) + "/scenarios/";

// A converged run through the devices, its drivers clean: every command taken, no reply lost or corrupt.
void expect_converged_through_the_devices(const coop_test::CommandResult& r, const std::string& out, int agents) {
  ASSERT_EQ(r.exit_code, 0) << r.output << coop_test::warnings_in_logs(out);
  const auto s = summary_of(out);
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_EQ(s["transport"], "dds+devices");
  EXPECT_LE(s["max_bound_violation"].get<double>(), 1e-9);
  EXPECT_GT(s["min_obstacle_clearance"].get<double>(), 0.0);
  const auto& d = s["device_path"];
  ASSERT_EQ(d["counters"].size(), static_cast<std::size_t>(agents));
  // the commands robot i's controller sent: one per cycle it planned (agent-i's, or the cnmpc's for every robot)
  const auto sent = [&](const std::string& actuator) {
    const std::string agent = "agent-" + actuator.substr(actuator.find('-') + 1);
    const auto& steps = s["solver_steps"].contains(agent) ? s["solver_steps"][agent] : s["solver_steps"]["cnmpc"];
    int n = 0;
    for (const auto& [solver, count] : steps.items()) n += count.get<int>();
    return n;
  };
  for (const auto& [name, c] : d["counters"].items()) {
    // every command sent is taken (real time: also the final cycle's), and the robot takes one in at least 99 %
    // of the cycles: on the real-time clock a controller that wakes late plans from the newest state and skips
    // a cycle now and then (2 of 300 seen on a loaded host). Counted at the robot: the record's plans (`sent`)
    // once missed a follower's first 31 of 300 in a lock-step run whose controller planned every cycle
    EXPECT_GE(c["commands_taken"].get<int>(), sent(name)) << name;
    EXPECT_GE(c["commands_taken"].get<int>() * 100, s["steps"].get<int>() * 99) << name;
    EXPECT_EQ(c["commands_rejected"].get<int>(), 0) << name;
    // a reply later than its 15 ms timeout happens on a loaded 2-core host: rare, counted, never a fault here
    EXPECT_LE(c["arm_timeouts"].get<int>() * 100, c["arm_transactions"].get<int>()) << name;
    EXPECT_LE(c["arm_failed_reads"].get<int>() * 100, c["arm_transactions"].get<int>()) << name;
    EXPECT_EQ(c["arm_bad_checksums"].get<int>(), 0) << name;
    EXPECT_LE(c["base_missed_replies"].get<int>() * 100, c["base_transactions"].get<int>()) << name;
    EXPECT_GT(c["arm_transactions"].get<int>(), s["steps"].get<int>()) << name;
  }
  EXPECT_GT(d["frame_to_state_ms"]["median"].get<double>(), 0.0);
  EXPECT_GT(d["command_to_wire_ms"]["median"].get<double>(), 0.0);
}

}  // namespace

TEST(DeviceRun, Experiment631CnmpcConvergesThroughTheDevicesInLockstep) {
  const std::string out = temp_dir("631-lockstep");
  const auto r = coop_test::run_coop("run " + kScenarios + "thesis-6.3.1-experiment-cnmpc.yaml --devices simulated --quiet --no-report --domain 130 --out " + out);
  expect_converged_through_the_devices(r, out, 2);
}

TEST(DeviceRun, Experiment632DnmpcConvergesThroughTheDevicesInLockstep) {
  const std::string out = temp_dir("632-lockstep");
  const auto r = coop_test::run_coop("run " + kScenarios + "thesis-6.3.2-experiment-dnmpc.yaml --devices simulated --quiet --no-report --domain 131 --out " + out);
  expect_converged_through_the_devices(r, out, 2);
}

TEST(DeviceRun, TheScenarioKeyRunsThroughTheDevicesToo) {
  const std::string out = temp_dir("key");
  coop_test::write_scenario_variant(kScenarios + "thesis-6.3.1-experiment-cnmpc.yaml", "  clock: lockstep", "  clock: lockstep\n  devices: simulated",
                                    out + "/devices.yaml");
  coop_test::write_scenario_variant(out + "/devices.yaml", "duration: 40.0", "duration: 2.0", out + "/short.yaml");
  const auto r = coop_test::run_coop("run " + out + "/short.yaml --quiet --domain 132 --out " + out + "/run");
  EXPECT_EQ(r.exit_code, 1) << r.output;  // not converged in 2 s, but through the devices
  EXPECT_EQ(summary_of(out + "/run")["transport"], "dds+devices");
  const std::string report = coop_test::read_file(out + "/run/report.html");  // the device path's own tables
  EXPECT_NE(report.find("<h2>Device path</h2>"), std::string::npos);
  EXPECT_NE(report.find("<th>actuator-2</th>"), std::string::npos);
  EXPECT_NE(report.find("<th>arm_timeouts</th>"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(out + "/run/devices/robot-1.yaml"));
  EXPECT_TRUE(std::filesystem::exists(out + "/run/logs/actuator-2.log"));
}

TEST(DeviceRun, RealTimeExperiment631CnmpcConvergesThroughTheDevices) {
  const std::string out = temp_dir("631-realtime");
  coop_test::write_scenario_variant(kScenarios + "thesis-6.3.1-experiment-cnmpc.yaml", "  clock: lockstep", "  clock: realtime", out + "/rt.yaml");
  coop_test::write_scenario_variant(out + "/rt.yaml", "duration: 40.0", "duration: 16.0", out + "/short.yaml");  // converges at ~12 s
  const auto r = coop_test::run_coop("run " + out + "/short.yaml --devices simulated --quiet --no-report --domain 133 --out " + out + "/run");
  expect_converged_through_the_devices(r, out + "/run", 2);
}

// 6.3.2 on the real-time clock with the state estimator, for 40 s: on raw measurements the follower, catching
// up after the leader's turn with the motion capture's noise, drives its arm rates from bound to bound period
// by period, and its implied object came within -1.9 to +13 mm of the obstacle over 12 runs here (with a 1 or
// 2 cm margin, with and without the latency's compensation; timing-dependent): this test failed one run in
// four. Filtered, 3 of 3 runs kept 5.1-5.7 mm and converged at 28.8-30.9 s (docs/devices.md).
TEST(DeviceRun, RealTimeExperiment632DnmpcConvergesThroughTheDevices) {
  const std::string out = temp_dir("632-realtime");
  coop_test::write_scenario_variant(kScenarios + "thesis-6.3.2-experiment-dnmpc.yaml", "  clock: lockstep", "  clock: realtime", out + "/clock.yaml");
  coop_test::write_scenario_variant(out + "/clock.yaml", "\ncontroller:\n", "\ncontroller:\n  estimator: {}\n", out + "/filtered.yaml");
  coop_test::write_scenario_variant(out + "/filtered.yaml", "duration: 30.0", "duration: 40.0", out + "/rt.yaml");
  const auto r = coop_test::run_coop("run " + out + "/rt.yaml --devices simulated --quiet --no-report --domain 134 --out " + out + "/run");
  expect_converged_through_the_devices(r, out + "/run", 2);
}

// ------------------------------------------------------------------------------------------------- faults
// 6.3.1 on the real-time clock for 6 s, a fault at 2 s on robot 1: the run ends with exit 3 and the Stop's
// reason; every robot is at rest (the world's own speeds) within 2 sampling periods of the Stop; the record
// holds every cycle whose period ended before the fault.

struct DeviceFault {
  const char* name;
  const char* option;   // coop run's fault injection
  const char* reason;   // what the Stop must say
  double to_stop_s;     // the fault's injection -> its Stop, at most (detection: status reads, the pose's age)
  int domain;           // each case its own (ctest runs each case as a process of its own, some at once)
};

void PrintTo(const DeviceFault& f, std::ostream* os) { *os << f.name; }

class RealTimeDeviceFault : public ::testing::TestWithParam<DeviceFault> {};

TEST_P(RealTimeDeviceFault, StopsEveryRobotWithinTwoPeriodsNamingTheCause) {
  const auto& f = GetParam();
  const std::string out = temp_dir(std::string("fault-") + f.name);
  coop_test::write_scenario_variant(kScenarios + "thesis-6.3.1-experiment-cnmpc.yaml", "  clock: lockstep", "  clock: realtime", out + "/rt.yaml");
  coop_test::write_scenario_variant(out + "/rt.yaml", "duration: 40.0", "duration: 6.0", out + "/short.yaml");
  const auto r = coop_test::run_coop("run " + out + "/short.yaml --devices simulated --quiet --no-report --domain " + std::to_string(f.domain) +
                                     " " + f.option + " --out " + out + "/run");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find(f.reason), std::string::npos) << r.output;
  const auto s = summary_of(out + "/run");
  const auto& d = s["device_path"];
  const double h = 0.1;
  ASSERT_EQ(d["at_rest_after_stop_s"].size(), 2u) << d.dump();
  for (const auto& t : d["at_rest_after_stop_s"]) {
    EXPECT_GE(t.get<double>(), 0.0) << "a robot not at rest 1 s after the Stop";
    EXPECT_LE(t.get<double>(), 2 * h) << d.dump();
  }
  if (std::string(f.option).find("device-fault") != std::string::npos) {
    EXPECT_GE(d["fault_to_stop_s"].get<double>(), 0.0);
    EXPECT_LE(d["fault_to_stop_s"].get<double>(), f.to_stop_s) << d.dump();
  }
  const auto series = coop::report::Series2D::read_csv(out + "/run/trajectory.csv");
  // every cycle whose period ended before the fault (cycle 19's ends with it, at 2.0 s)
  EXPECT_GE(series.rows(), 19u) << "the record lost cycles before the fault";
}

INSTANTIATE_TEST_SUITE_P(
    Faults, RealTimeDeviceFault,
    ::testing::Values(
        // servo 2's status is read every 2nd driver period, round-robin over 4 servos: within 0.16 s
        DeviceFault{"ServoOverload", "--inject-device-fault servo-overload@2", "actuator-1 stopped the team: arm: servo 2: overload", 0.5, 140},
        DeviceFault{"ArmUnplugged", "--inject-device-fault arm-unplug@2", "actuator-1 stopped the team: arm: serial link lost", 0.2, 141},
        DeviceFault{"BaseBoardReboots", "--inject-device-fault base-reboot@2", "actuator-1 stopped the team: base: the board rebooted", 0.2, 142},
        // a pose older than 2.5 periods (mocap.timeout 0.25 s), judged every driver period: the last pose came
        // up to a period before the stall, so within 0.25 s + a driver period of it
        DeviceFault{"MocapStalls", "--inject-device-fault mocap-stall@2", "stopped the team: mocap: no pose of body base-", 0.35, 143},
        DeviceFault{"BodyUntracked", "--inject-device-fault untracked@2", "actuator-1 stopped the team: mocap: body base-1 not tracked", 0.3, 144}),
    [](const ::testing::TestParamInfo<DeviceFault>& info) { return std::string(info.param.name); });

TEST(DeviceRun, RealTimeSilentControllersLeaveEveryRobotAtRestWithinTwoPeriodsOfTheLastCommandsExpiry) {
  const std::string out = temp_dir("silence");
  coop_test::write_scenario_variant(kScenarios + "thesis-6.3.1-experiment-cnmpc.yaml", "  clock: lockstep", "  clock: realtime", out + "/rt.yaml");
  coop_test::write_scenario_variant(out + "/rt.yaml", "duration: 40.0", "duration: 6.0", out + "/short.yaml");
  const auto r = coop_test::run_coop("run " + out + "/short.yaml --devices simulated --quiet --no-report --domain 139 --inject-controller-silence 20 --out " +
                                     out + "/run");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("stopped the team: commands: none for 5 periods"), std::string::npos) << r.output;
  // the last command (cycle 19, ~1.9 s) expires 1.5 periods after it came (~2.05 s); the ramp from the rate
  // limits takes 2 periods: nothing on the wire over any cycle from 2.3 s on
  const auto series = coop::report::Series2D::read_csv(out + "/run/trajectory.csv");
  const auto& t = series.column("t_s");
  ASSERT_GE(t.size(), 24u);
  EXPECT_GT(std::abs(series.column("agent1_u0")[18]), 0.01) << "the robots were moving before the silence";
  for (const auto& name : series.names()) {
    const auto u = name.find("_u");
    if (name.rfind("agent", 0) != 0 || u == std::string::npos || name.find('-') != std::string::npos) continue;
    const auto& col = series.column(name);
    for (std::size_t k = 0; k + 1 < col.size(); ++k) {
      if (t[k] >= 2.3 - 1e-9) {
        EXPECT_EQ(col[k], 0.0) << name << " at " << t[k] << " s";
      }
    }
  }
}
