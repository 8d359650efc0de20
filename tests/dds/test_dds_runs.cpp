// The DDS system end to end: `coop run --transport dds` starts the participants as processes on a private
// domain (each test its own domain id), pinned to loopback; bounded in time; no process left behind.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <cctype>
#include <cmath>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <map>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "../cli/run_coop.hpp"
#include "processes.hpp"
#include "coop/dds/messages.hpp"
#include "coop/dds/node.hpp"
#include "coop/report/report.hpp"
#include "coop/scenario/scenario.hpp"

namespace {

using coop_test::read_file;
using coop_test::spawn_participant;
using coop_test::summary_of;
std::string temp_dir(const std::string& name) { return coop_test::temp_dir("dds", name); }

const std::string kScenarios = std::string(COOP_SOURCE_DIR) + "/scenarios/";

/// `coop run` of the thesis' 5.2.2 DNMPC, quiet, without a report, with `options`, into `out`.
coop_test::CommandResult run_thesis_522(const std::string& options, const std::string& out) {
  return coop_test::run_coop("run " + kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml --quiet --no-report " + options + " --out " + out);
}

// Largest difference over every state and input column of two runs' series (`inputs` false: states and
// implied poses only).
double max_series_difference(const std::string& a, const std::string& b, bool inputs = true) {
  const auto sa = coop::report::Series2D::read_csv(a + "/trajectory.csv");
  const auto sb = coop::report::Series2D::read_csv(b + "/trajectory.csv");
  EXPECT_EQ(sa.rows(), sb.rows());
  double worst = 0.0;
  for (const auto& name : sa.names()) {
    if (name.rfind("agent", 0) != 0 || name.find("-") != std::string::npos) continue;  // states, inputs, poses
    const auto u = name.find("_u");
    if (!inputs && u != std::string::npos && u + 2 < name.size() && std::isdigit(static_cast<unsigned char>(name[u + 2])))
      continue;
    const auto& x = sa.column(name);
    const auto& y = sb.column(name);
    for (std::size_t k = 0; k < std::min(x.size(), y.size()); ++k) worst = std::max(worst, std::abs(x[k] - y[k]));
  }
  return worst;
}

// Processes whose argv[0] ends with `program` (empty: any) and whose arguments hold `flag value` pairs.
std::vector<pid_t> processes(const std::string& program, const std::vector<std::pair<std::string, std::string>>& flags) {
  std::vector<pid_t> out;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "cmdline");
    std::vector<std::string> argv;
    for (std::string arg; std::getline(in, arg, '\0');) argv.push_back(arg);
    if (argv.empty()) continue;
    if (!program.empty() && (argv[0].size() < program.size() || argv[0].compare(argv[0].size() - program.size(), program.size(), program) != 0))
      continue;
    bool all = true;
    for (const auto& [flag, value] : flags) {
      bool found = false;
      for (std::size_t i = 0; i + 1 < argv.size(); ++i) found = found || (argv[i] == flag && argv[i + 1] == value);
      all = all && found;
    }
    if (all) out.push_back(static_cast<pid_t>(std::stoi(pid)));
  }
  return out;
}

/// Seconds from `t` to the spdlog time stamp ("[YYYY-MM-DD HH:MM:SS.mmm]", local time) of the first line of
/// `log` that contains `text` (a large number when there is none).
double seconds_from_to_log_line(std::chrono::system_clock::time_point t, const std::string& log, const std::string& text) {
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    if (line.find(text) == std::string::npos || line.size() < 25 || line[0] != '[') continue;
    std::tm tm{};
    std::istringstream stamp(line.substr(1, 19));
    stamp >> std::get_time(&tm, "%Y-%m-%d %H:%M:%S");
    if (stamp.fail()) continue;
    tm.tm_isdst = -1;
    const auto at = std::chrono::system_clock::from_time_t(std::mktime(&tm)) + std::chrono::milliseconds(std::stoi(line.substr(21, 3)));
    return std::chrono::duration<double>(at - t).count();
  }
  return 1e9;
}

}  // namespace

TEST(DdsRun, Thesis522DnmpcConvergesAndEqualsTheInprocRun) {
  const std::string out = temp_dir("522");
  const auto dds = run_thesis_522("--domain 101", out + "/dds");
  ASSERT_EQ(dds.exit_code, 0) << dds.output;
  const auto inproc = run_thesis_522("--transport inproc", out + "/inproc");
  ASSERT_EQ(inproc.exit_code, 0) << inproc.output;
  const auto s = summary_of(out + "/dds");
  EXPECT_EQ(s["transport"], "dds");
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_GE(s["min_obstacle_clearance"].get<double>(), 0.0);
  EXPECT_LE(s["max_bound_violation"].get<double>(), 1e-9);
  EXPECT_LE(max_series_difference(out + "/dds", out + "/inproc"), 1e-9) << "lock-step over DDS = in process";
  EXPECT_EQ(s["dropped_samples"].get<int>(), 0) << "a run of our own participants drops nothing";
  EXPECT_TRUE(std::filesystem::exists(out + "/dds/cyclonedds.xml"));
  std::filesystem::remove_all(out);
}

// The dynamic model over DDS, lock-step: the sim's plant of the closed chain with each robot's inner loop,
// the NMPC's inputs in the commands, the leader's object velocities in its plans, the plant's own sample in the
// record: the same trajectory, torques and plant sample as the run in one process.
void expect_dynamic_run_equals_inproc(const std::string& scenario, const std::string& duration, const std::string& shorter, int domain,
                                      bool converges) {
  const std::string out = temp_dir("dynamic-" + std::to_string(domain));
  coop_test::write_scenario_variant(kScenarios + scenario, duration, shorter, out + "/short.yaml");
  const auto dds = coop_test::run_coop("run " + out + "/short.yaml --quiet --no-report --domain " + std::to_string(domain) + " --out " + out + "/dds");
  const auto inproc = coop_test::run_coop("run " + out + "/short.yaml --quiet --no-report --transport inproc --out " + out + "/inproc");
  ASSERT_EQ(dds.exit_code, converges ? 0 : 1) << dds.output << read_file(out + "/dds/logs/coop-sim.log");
  EXPECT_EQ(inproc.exit_code, dds.exit_code) << inproc.output;
  EXPECT_LE(max_series_difference(out + "/dds", out + "/inproc"), 1e-9) << "lock-step over DDS = in process";
  const auto a = coop::report::Series2D::read_csv(out + "/dds/trajectory.csv");
  const auto b = coop::report::Series2D::read_csv(out + "/inproc/trajectory.csv");
  for (const char* c : {"obj_x_m", "obj_vx_m_s", "agent1_tau2_nm", "agent2_fx_n", "internal_force", "energy_j", "work_j", "grasp_residual_position"}) {
    double worst = 0.0;
    for (std::size_t k = 0; k < std::min(a.rows(), b.rows()); ++k) worst = std::max(worst, std::abs(a.column(c)[k] - b.column(c)[k]));
    EXPECT_LE(worst, 1e-9) << c << ": the plant's sample over DDS is the plant's own";
  }
  const auto s = summary_of(out + "/dds");
  EXPECT_EQ(s["model"], "dynamic");
  EXPECT_EQ(s["dropped_samples"].get<int>(), 0);
  EXPECT_GE(s["min_obstacle_clearance"].get<double>(), 0.0);
  EXPECT_EQ(s["dynamics"]["plant"], "full");
  EXPECT_EQ(s["dynamics"]["max_torque"].size(), 2u);
  std::filesystem::remove_all(out);
}

TEST(DdsRun, DynamicCnmpcThesis511ConvergesAndEqualsTheInprocRun) {
  // converged at 6.2 s in one process: 8 s of it
  expect_dynamic_run_equals_inproc("thesis-5.1.1-dynamic-cnmpc.yaml", "duration: 40.0", "duration: 8.0", 160, true);
}

TEST(DdsRun, DynamicDnmpcThesis512EqualsTheInprocRun) {
  // past the obstacle (it converges at 21 s; 12 s keeps the test short)
  expect_dynamic_run_equals_inproc("thesis-5.1.2-dynamic-dnmpc.yaml", "duration: 40.0", "duration: 12.0", 161, false);
}

TEST(DdsRun, DynamicCnmpcOnTheRealTimeClockTracksTheLockstepRun) {
  // 8 s of 5.1.1 on the wall clock against the same in lock-step; the plant is driven piecewise between the
  // commands' arrivals (each robot's inner loop on its held object acceleration, braking once one expires).
  // Past the obstacle: the RTI's corrections keep every step after the start-up its own (before them it
  // handed a few steps there to Ipopt, 5-8 ms an iteration, which on a slow machine missed the 0.1 s period
  // and the team braked, metres off).
  const std::string out = temp_dir("dynamic-realtime");
  coop_test::write_scenario_variant(kScenarios + "thesis-5.1.1-dynamic-cnmpc.yaml", "duration: 40.0", "duration: 8.0", out + "/short.yaml");
  coop_test::write_scenario_variant(out + "/short.yaml", "  clock: lockstep", "  clock: realtime", out + "/realtime.yaml");
  const auto rt = coop_test::run_coop("run " + out + "/realtime.yaml --quiet --no-report --domain 162 --out " + out + "/rt");
  const auto ls = coop_test::run_coop("run " + out + "/short.yaml --quiet --no-report --domain 162 --out " + out + "/ls");
  EXPECT_NE(rt.exit_code, 3) << rt.output;
  ASSERT_EQ(ls.exit_code, 0) << ls.output;
  const auto s = summary_of(out + "/rt");
  EXPECT_EQ(s["steps"].get<int>(), 80);
  EXPECT_GE(s["wall_time_s"].get<double>(), 8.0) << "one period per 0.1 s of wall clock";
  EXPECT_LE(s["max_bound_violation"].get<double>(), 1e-9);
  EXPECT_EQ(s["dropped_samples"].get<int>(), 0) << rt.output;
  EXPECT_EQ(s["stops"].get<int>(), 0) << "a plan at every step";
  // the states and the implied object poses (m, rad): not the torques, which the piecewise drive changes most
  const auto a = coop::report::Series2D::read_csv(out + "/rt/trajectory.csv");
  const auto b = coop::report::Series2D::read_csv(out + "/ls/trajectory.csv");
  double difference = 0.0;
  for (const auto& name : a.names()) {
    auto ends_with = [&](const std::string& tail) { return name.size() >= tail.size() && name.compare(name.size() - tail.size(), tail.size(), tail) == 0; };
    const bool pose = ends_with("_m") || ends_with("_rad");
    if (name.rfind("agent", 0) != 0 || !pose || name.find("_f") != std::string::npos) continue;
    for (std::size_t k = 0; k < std::min(a.rows(), b.rows()); ++k) difference = std::max(difference, std::abs(a.column(name)[k] - b.column(name)[k]));
  }
  std::cout << "dynamic real time: wall " << s["wall_time_s"] << " s, cycle median " << s["cycle_time_ms"]["median"]
            << " ms, deadline misses " << s["deadline_misses"] << ", largest state difference to lock-step " << difference << "\n";
  // 6-9 cm here (2-3 ms cycles; the object travels 5 m at up to 1.5 m/s); a wrong clock or hold is metres off
  EXPECT_LE(difference, 0.3) << "the real-time run follows the lock-step one";
  // the commands act 1-2 ms after the state they answer: the object touches the obstacle by 0.2-0.4 mm here
  // (exit 1), within its 1 mm margin; compensating that delay is the controllers' open work
  EXPECT_GE(s["min_obstacle_clearance"].get<double>(), -1e-3);
  EXPECT_LE(s["final_object_error"]["position"].get<double>(), 0.1) << "and carries the object to its goal";
  if (!HasFailure()) std::filesystem::remove_all(out);
}

TEST(DdsRun, Thesis521CnmpcConverges) {
  const std::string out = temp_dir("521");
  const auto r = coop_test::run_coop("run " + kScenarios + "thesis-5.2.1-kinematic-cnmpc.yaml --quiet --no-report --domain 102 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = summary_of(out);
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_GE(s["min_obstacle_clearance"].get<double>(), 0.0);
  EXPECT_LE(s["max_bound_violation"].get<double>(), 1e-9);
  EXPECT_TRUE(s["solve_time_ms"].contains("cnmpc"));
  std::filesystem::remove_all(out);
}

TEST(DdsRun, FourAgentDnmpcConverges) {
  const std::string out = temp_dir("4");
  const auto r = coop_test::run_coop("run " + kScenarios + "team-4-kinematic-dnmpc.yaml --quiet --no-report --domain 103 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = summary_of(out);
  EXPECT_EQ(s["agents"], 4);
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_EQ(s["solve_time_ms"].size(), 4u);
  std::filesystem::remove_all(out);
}

TEST(DdsRun, KilledAgentStopsTheRunWithExitThreeNamingIt) {
  const std::string out = temp_dir("kill");
  // a long run (a 20 s one takes 0.4 s of wall time), killed mid-run
  coop_test::write_scenario_variant(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml", "duration: 20.0", "duration: 600.0",
                                    out + "/long.yaml");
  // start the run in the background, kill agent 2 once it is running
  std::thread runner([&] {
    const auto r = coop_test::run_coop("run " + out + "/long.yaml --quiet --no-report --domain 104 --out " + out + "/run");
    EXPECT_EQ(r.exit_code, 3) << r.output;
    EXPECT_NE(r.output.find("agent-2"), std::string::npos) << r.output;
  });
  bool killed = false;
  for (int i = 0; i < 400 && !killed; ++i) {  // up to 20 s
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const auto agent = processes("coop-agent", {{"--domain", "104"}, {"--agent", "2"}});
    const auto sim = processes("coop-sim", {{"--domain", "104"}});
    if (agent.size() == 1 && sim.size() == 1) {
      std::this_thread::sleep_for(std::chrono::milliseconds(400));  // mid-run
      killed = kill(agent[0], SIGKILL) == 0;
    }
  }
  runner.join();
  EXPECT_TRUE(killed);
  EXPECT_TRUE(processes("", {{"--domain", "104"}}).empty()) << "a participant was left running";
  std::filesystem::remove_all(out);
}

TEST(DdsRun, LateLeaderPlansAreReplacedByTheNewestShiftedAndCounted) {
  const std::string out = temp_dir("delay");
  const auto r = run_thesis_522("--domain 105 --plan-wait 0.05 --inject-leader-plan-delay 0.2", out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = summary_of(out);
  EXPECT_GE(s["fallbacks"].get<int>(), 20) << "one late plan every 10th of 200 cycles";
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_GE(s["min_obstacle_clearance"].get<double>(), 0.0);
  std::filesystem::remove_all(out);
}

TEST(DdsRun, GarbageOnEveryTopicIsDroppedAndCountedAndTheRunConverges) {
  const std::string out = temp_dir("garbage");
  std::thread runner([&] {
    const auto r = run_thesis_522("--domain 106", out);
    EXPECT_EQ(r.exit_code, 0) << r.output;
  });
  // the hostile participant, on the same domain and the same loopback profile
  const std::string profile = std::string(COOP_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml";
  const auto g = coop_test::run_coop_raw("CYCLONEDDS_URI=file://" + profile + " " + COOP_GARBAGE + " 106 4 2 6");
  runner.join();
  EXPECT_EQ(g.exit_code, 0) << g.output;
  const auto s = summary_of(out);
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_GT(s["dropped_samples"].get<int>(), 100) << "dropped and counted";
  EXPECT_LE(s["max_bound_violation"].get<double>(), 1e-9);
  std::filesystem::remove_all(out);
}

// Without DDS Security any process can publish: well-formed commands and plans for robot 1 with valid ids, at
// the run's next cycles and far ahead, and Stops in the sim's name, from a writer that is not the stream's.
// Each stream belongs to the writer that first published it in the mission, and no cycle may be far ahead of
// the newest: the run is exactly the run without the intruder, and its samples are dropped and counted.
// (The leader's plans are late by 0.1 s every 10th cycle, which the follower waits for: a lock-step run of
// 2-3 s, long enough for the intruder to join it, and the same trajectory.)
TEST(DdsRun, WellFormedForgeriesFromAnotherWriterAreDroppedAndTheRunIsUnchanged) {
  const std::string out = temp_dir("forgeries");
  const std::string slow = "--inject-leader-plan-delay 0.1";
  const auto alone = run_thesis_522("--domain 118 " + slow, out + "/alone");
  ASSERT_EQ(alone.exit_code, 0) << alone.output;
  std::thread runner([&] {
    const auto r = run_thesis_522("--domain 119 " + slow, out + "/attacked");
    EXPECT_EQ(r.exit_code, 0) << r.output;
  });
  // the team's writers first: the intruder forges from cycle 2 on (with a fixed delay instead, an ASan run whose
  // team started late let the intruder's plans be the leader's stream's first)
  const std::string profile = std::string(COOP_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml";
  const auto intruder = coop_test::run_coop_raw("CYCLONEDDS_URI=file://" + profile + " COOP_INTRUDER_AFTER_CYCLE=2 " + COOP_INTRUDER +
                                                " 119 3 1 6 3");
  runner.join();
  EXPECT_EQ(intruder.exit_code, 0) << intruder.output;
  EXPECT_EQ(intruder.output.find("matched at most 0 readers"), std::string::npos) << "the intruder reached the team: " << intruder.output;
  const auto a = summary_of(out + "/alone"), b = summary_of(out + "/attacked");
  EXPECT_TRUE(b["converged"].get<bool>());
  EXPECT_EQ(b["converged_at_s"], a["converged_at_s"]);
  EXPECT_EQ(b["steps"], a["steps"]);
  EXPECT_EQ(max_series_difference(out + "/alone", out + "/attacked"), 0.0) << "the attacked run is the run alone";
  EXPECT_GT(b["dropped_samples"].get<int>(), 100) << "the forgeries dropped and counted";
  EXPECT_EQ(a["dropped_samples"].get<int>(), 0);
  std::filesystem::remove_all(out);
}

TEST(DdsRun, ARecorderThatStallsLosesNoCycle) {
  // coop takes no sample for 1 s at cycle 10 (as when it is starved on a loaded host) while the team runs on
  // and finishes: a keep-last 32 record lost cycles 10-168 and coop then waited ~35 min for them (once in
  // a full-suite run here, as a ctest timeout); now nothing is lost, and a cycle that never came would be
  // named at once
  const std::string out = temp_dir("stall");
  const auto r = run_thesis_522("--domain 115 --inject-recorder-stall 1.0", out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = summary_of(out);
  EXPECT_EQ(s["steps"].get<int>(), 200);
  EXPECT_TRUE(s["converged"].get<bool>());
  std::filesystem::remove_all(out);
}

TEST(DdsRun, TransportDelayIsTheSameOverDdsAsInProcess) {
  const std::string out = temp_dir("transport-delay");
  coop_test::write_scenario_variant(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml", "  delay: 0.0", "  delay: 0.1",
                                    out + "/delayed.yaml");
  const auto dds = coop_test::run_coop("run " + out + "/delayed.yaml --quiet --no-report --domain 107 --out " + out + "/dds");
  const auto inproc = coop_test::run_coop("run " + out + "/delayed.yaml --quiet --no-report --transport inproc --out " + out + "/inproc");
  EXPECT_EQ(dds.exit_code, inproc.exit_code) << dds.output << inproc.output;
  EXPECT_LE(max_series_difference(out + "/dds", out + "/inproc"), 1e-9);
  std::filesystem::remove_all(out);
}

TEST(DdsRun, CommandsLaterThanTheLockstepTimeoutAreDeadlineMissesAndTheRunGoesOn) {
  const std::string out = temp_dir("deadline");
  // the follower waits 0.4 s for a plan that is 0.3 s late every 10th cycle; the sim waits only 0.1 s. Its robot
  // then stands for periods, farther behind than the hard coupling's recovery reaches (the team would stop,
  // agent-2 saying it cannot follow): the follower's coupling is soft here, so it always has a plan
  coop_test::write_scenario_variant(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml", "simulation:",
                                    "controller:\n  soft_constraints: {coupling: true}\nsimulation:", out + "/soft.yaml");
  const auto r = coop_test::run_coop("run " + out + "/soft.yaml --quiet --no-report --domain 108 --lockstep-timeout 0.1 "
                                     "--plan-wait 0.4 --inject-leader-plan-delay 0.3 --out " + out + "/run");
  const std::string run_dir = out + "/run";
  EXPECT_NE(r.exit_code, 3) << r.output;  // the run ends normally, whatever became of the task
  const auto s = summary_of(run_dir);
  EXPECT_GE(s["deadline_misses"].get<int>(), 20);
  EXPECT_EQ(s["steps"].get<int>(), 200) << "every cycle recorded, missed commands as the zero the sim applied";
  EXPECT_LE(s["max_bound_violation"].get<double>(), 1e-9);
  std::filesystem::remove_all(out);
}

// Waits (at most `timeout_s`) for every process; the exit code of each (-1: killed by a signal, or still running
// at the end and then killed).
std::vector<int> exit_codes_of(const std::vector<pid_t>& pids, double timeout_s) {
  std::vector<int> codes(pids.size(), -2);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    bool all = true;
    for (std::size_t i = 0; i < pids.size(); ++i) {
      int status = 0;
      if (codes[i] == -2 && waitpid(pids[i], &status, WNOHANG) == pids[i]) codes[i] = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      all = all && codes[i] != -2;
    }
    if (all || std::chrono::steady_clock::now() > deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (std::size_t i = 0; i < pids.size(); ++i)
    if (codes[i] == -2) {
      kill(pids[i], SIGKILL);
      waitpid(pids[i], nullptr, 0);
      codes[i] = -1;
    }
  return codes;
}

TEST(DdsRun, CoopRecordRecordsADeploymentsRunAsCoopRunWould) {
  // the participants started on their own, as systemd units start them, and `coop record` beside them (the
  // coop-recorder unit): the sim waits for the recorder, the record is the run `coop run` makes in one process
  const std::string out = temp_dir("record");
  const std::string scenario = kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml";
  const std::vector<std::string> common{"--scenario", scenario, "--domain", "116"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), common.begin(), common.end());
    return extra;
  };
  const std::vector<pid_t> pids{
      spawn_participant("coop", [&] {
        auto a = with({"--runs-dir", out + "/runs", "--no-report"});
        a.insert(a.begin(), "record");
        return a;
      }(), out + "/record.log"),
      spawn_participant("coop-agent", with({"--agent", "1"}), out + "/agent-1.log"),
      spawn_participant("coop-agent", with({"--agent", "2"}), out + "/agent-2.log"),
      spawn_participant("coop-sim", with({}), out + "/sim.log")};
  const auto codes = exit_codes_of(pids, 120.0);
  EXPECT_EQ(codes, (std::vector<int>{0, 0, 0, 0})) << read_file(out + "/record.log") << read_file(out + "/sim.log");
  std::vector<std::string> runs;
  for (const auto& e : std::filesystem::directory_iterator(out + "/runs")) runs.push_back(e.path().string());
  ASSERT_EQ(runs.size(), 1u) << "one folder per run";
  EXPECT_NE(runs[0].find("thesis-5.2.2-kinematic-dnmpc-"), std::string::npos) << runs[0];
  const auto s = summary_of(runs[0]);
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_EQ(s["steps"].get<int>(), 200);
  // the run in one process in the participants' environment (spawn_participant's: no OPENBLAS_CORETYPE):
  // OpenBLAS picks its kernels by the CPU unless told, and Ipopt's first step in another kernel differs in its
  // last digits, which the closed loop amplifies to ~1e-9
  const auto inproc = coop_test::run_coop_raw("env -i " + std::string(COOP_BINARY) + " run " + scenario +
                                              " --quiet --no-report --transport inproc --out " + out + "/inproc");
  ASSERT_EQ(inproc.exit_code, 0) << inproc.output;
  EXPECT_LE(max_series_difference(runs[0], out + "/inproc"), 1e-9) << "the recorded run = the run in one process";
  EXPECT_NE(read_file(out + "/record.log").find("coop record: ended: converged"), std::string::npos);
  EXPECT_NE(read_file(out + "/agent-1.log").find("agent-1: ended: finished"), std::string::npos) << "each logs its end";
  std::filesystem::remove_all(out);
}

TEST(DdsRun, CoopRecordWithoutARunSaysSoAndExitsThree) {
  const std::string out = temp_dir("record-none");
  const pid_t p = spawn_participant("coop", {"record", "--scenario", kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml", "--domain", "117",
                                             "--runs-dir", out + "/runs", "--start-timeout", "0.5"},
                                    out + "/record.log");
  EXPECT_EQ(exit_codes_of({p}, 30.0), std::vector<int>{3});
  EXPECT_NE(read_file(out + "/record.log").find("no run of thesis-5.2.2-kinematic-dnmpc came within"), std::string::npos)
      << read_file(out + "/record.log");
  EXPECT_FALSE(std::filesystem::exists(out + "/runs")) << "no folder for a run that did not happen";
  std::filesystem::remove_all(out);
}

TEST(DdsRun, AnOperatorsStopEndsTheRunWithExitThreeNamingTheOperator) {
  const std::string out = temp_dir("operator-stop");
  coop_test::write_scenario_variant(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml", "duration: 20.0", "duration: 600.0",
                                    out + "/long.yaml");
  std::thread runner([&] {
    const auto r = coop_test::run_coop("run " + out + "/long.yaml --quiet --no-report --domain 122 --out " + out + "/run");
    EXPECT_EQ(r.exit_code, 3) << r.output;
    EXPECT_NE(r.output.find("operator:lab-operator stopped the team: hands off"), std::string::npos) << r.output;
  });
  for (int i = 0; i < 400 && read_file(out + "/run/logs/sim.log").find("coop-sim: running") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const pid_t stop = spawn_participant("coop", {"stop", "--domain", "122", "--operator", "lab-operator", "--reason", "hands off"},
                                       out + "/stop.log");
  EXPECT_EQ(exit_codes_of({stop}, 30.0), std::vector<int>{0}) << read_file(out + "/stop.log");
  runner.join();
  EXPECT_NE(read_file(out + "/run/logs/sim.log").find("Stop from operator:lab-operator: hands off: stopping"), std::string::npos)
      << read_file(out + "/run/logs/sim.log");
  EXPECT_TRUE(processes("", {{"--domain", "122"}}).empty()) << "a participant was left running";
  // no one is there: it says so
  const pid_t alone = spawn_participant("coop", {"stop", "--domain", "122", "--operator", "lab-operator"}, out + "/alone.log");
  EXPECT_EQ(exit_codes_of({alone}, 30.0), std::vector<int>{3});
  EXPECT_NE(read_file(out + "/alone.log").find("coop stop: no participant on domain 122 within 3 s"), std::string::npos);
  std::filesystem::remove_all(out);
}

TEST(DdsRun, ARecorderOfAnotherMissionEndsNamingIt) {
  // the team runs one scenario file, the recorder was given another (30 s instead of 600 s): it must not record
  // the run as its own; it ends with exit 3 naming the sim's mission
  const std::string out = temp_dir("other-mission");
  coop_test::write_scenario_variant(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml", "duration: 20.0", "duration: 600.0",
                                    out + "/long.yaml");
  coop_test::write_scenario_variant(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml", "duration: 20.0", "duration: 30.0",
                                    out + "/other.yaml");
  const std::vector<std::string> common{"--scenario", out + "/long.yaml", "--domain", "121"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), common.begin(), common.end());
    return extra;
  };
  const std::vector<pid_t> team = {spawn_participant("coop-sim", with({}), out + "/sim.log"),
                                   spawn_participant("coop-agent", with({"--agent", "1"}), out + "/agent-1.log"),
                                   spawn_participant("coop-agent", with({"--agent", "2"}), out + "/agent-2.log")};
  const pid_t recorder = spawn_participant(
      "coop", {"record", "--scenario", out + "/other.yaml", "--domain", "121", "--runs-dir", out + "/runs", "--no-report"},
      out + "/record.log");
  int status = 0, code = -1;
  for (int i = 0; i < 600 && code < 0; ++i) {
    if (waitpid(recorder, &status, WNOHANG) == recorder) code = WIFEXITED(status) ? WEXITSTATUS(status) : -2;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (code < 0) kill(recorder, SIGKILL), waitpid(recorder, &status, 0);
  for (pid_t p : team) kill(p, SIGKILL), waitpid(p, &status, 0);
  const std::string log = read_file(out + "/record.log");
  EXPECT_EQ(code, 3) << log;
  EXPECT_NE(log.find("the sim runs another mission: Mission: thesis-5.2.2-kinematic-dnmpc is another scenario file"), std::string::npos)
      << log;
}

TEST(DdsRun, WithoutCoopThePeersStopTheTeamWhenAnAgentIsLost) {
  // a deployment without `coop` as the parent: the participants notice the lost agent by its liveliness
  // (0.2 s lease), long before the sim's 10 s lock-step timeout would
  const std::string out = temp_dir("peers");
  coop_test::write_scenario_variant(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml", "duration: 20.0", "duration: 600.0",
                                    out + "/long.yaml");
  const std::vector<std::string> common{"--scenario", out + "/long.yaml", "--domain", "109"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), common.begin(), common.end());
    return extra;
  };
  const pid_t sim = spawn_participant("coop-sim", with({"--without-recorder"}), out + "/sim.log");
  const pid_t leader = spawn_participant("coop-agent", with({"--agent", "1"}), out + "/agent-1.log");
  const pid_t follower = spawn_participant("coop-agent", with({"--agent", "2"}), out + "/agent-2.log");
  // until the sim runs (discovery and the start barrier can take long on a loaded machine), then mid-run
  for (int i = 0; i < 600 && read_file(out + "/sim.log").find("coop-sim: running") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  int status = 0;
  ASSERT_EQ(waitpid(sim, &status, WNOHANG), 0) << "the sim is running: " << read_file(out + "/sim.log");
  const auto killed_wall = std::chrono::system_clock::now();
  ASSERT_EQ(kill(follower, SIGKILL), 0);
  waitpid(follower, &status, 0);
  const auto killed_at = std::chrono::steady_clock::now();
  std::map<pid_t, int> exit_codes;
  std::map<pid_t, double> exit_after_s;
  while (exit_codes.size() < 2 && std::chrono::steady_clock::now() - killed_at < std::chrono::seconds(8)) {
    for (pid_t p : {sim, leader})
      if (!exit_codes.count(p) && waitpid(p, &status, WNOHANG) == p) {
        exit_codes[p] = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        exit_after_s[p] = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
      }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (pid_t p : {sim, leader})
    if (!exit_codes.count(p)) {
      kill(p, SIGKILL);
      waitpid(p, &status, 0);
    }
  ASSERT_EQ(exit_codes.size(), 2u) << "both ended within 8 s (the lock-step timeout is 10 s)";
  EXPECT_EQ(exit_codes[sim], 3);
  EXPECT_EQ(exit_codes[leader], 3);
  const std::string sim_log = read_file(out + "/sim.log"), leader_log = read_file(out + "/agent-1.log");
  EXPECT_NE(sim_log.find("lost participant agent-2"), std::string::npos) << sim_log;
  EXPECT_NE(leader_log.find("agent-2"), std::string::npos) << leader_log;
  // when the sim stopped the plant: its log line's time (spdlog: local time, ms) after the kill; the exit
  // itself comes later (Cyclone lingers on the writers whose data the dead reader never acknowledges)
  const double noticed_s = seconds_from_to_log_line(killed_wall, sim_log, "lost participant agent-2");
  EXPECT_LE(noticed_s, 1.0) << "the 0.2 s lease, and the sim's 50 ms wake-ups";
  std::cout << "the sim stopped the plant " << noticed_s << " s after the kill; processes ended after " << exit_after_s[sim]
            << " s (sim), " << exit_after_s[leader] << " s (leader)\n";
  EXPECT_TRUE(processes("", {{"--domain", "109"}}).empty()) << "a participant was left running";
  if (!HasFailure()) std::filesystem::remove_all(out);
}

TEST(DdsRun, RealTimeClockRunsOnTheWallClockAndTracksTheLockstepRun) {
  // 5 s of the thesis' DNMPC on the wall clock (past the obstacle at 1.4 s), against the same in lock-step;
  // the controllers keep a 5 mm obstacle margin: on the real-time clock a command acts ~1-2 ms after the
  // state it answers, and nothing compensates that (docs/dds.md)
  const std::string out = temp_dir("realtime");
  coop_test::write_scenario_variant(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml", "duration: 20.0", "duration: 5.0",
                                    out + "/short.yaml");
  std::ofstream(out + "/short.yaml", std::ios::app) << "controller:\n  obstacle_margin: 0.005\n";
  coop_test::write_scenario_variant(out + "/short.yaml", "  clock: lockstep", "  clock: realtime", out + "/realtime.yaml");
  const auto rt = coop_test::run_coop("run " + out + "/realtime.yaml --quiet --no-report --domain 110 --out " + out + "/rt");
  const auto ls = coop_test::run_coop("run " + out + "/short.yaml --quiet --no-report --domain 110 --out " + out + "/ls");
  EXPECT_NE(rt.exit_code, 3) << rt.output;  // 5 s is too short to converge: exit 1 ("not converged") is expected
  const auto s = summary_of(out + "/rt");
  EXPECT_EQ(s["steps"].get<int>(), 50);
  EXPECT_GE(s["wall_time_s"].get<double>(), 5.0) << "one period per 0.1 s of wall clock";
  EXPECT_LE(s["wall_time_s"].get<double>(), 15.0);
  EXPECT_GE(s["min_obstacle_clearance"].get<double>(), 0.0);
  EXPECT_LE(s["max_bound_violation"].get<double>(), 1e-9);
  EXPECT_EQ(s["dropped_samples"].get<int>(), 0) << rt.output;  // (the stop commands once went back to cycle 0)
  // the states (m, rad): the commands' latency moves them by 0.4 mm (1.4 ms cycles), 5.4 mm under ASan (5 ms);
  // a wrong clock or hold would be off by tenths (the object travels 0.26 m in these 5 s)
  EXPECT_LE(max_series_difference(out + "/rt", out + "/ls", false), 2e-2) << "the real-time run follows the lock-step one";
  std::cout << "real time: wall " << s["wall_time_s"] << " s, cycle median " << s["cycle_time_ms"]["median"]
            << " ms, deadline misses " << s["deadline_misses"] << ", largest difference to lock-step "
            << max_series_difference(out + "/rt", out + "/ls", false) << "\n";
  if (!HasFailure()) std::filesystem::remove_all(out);
}

namespace {

// The sim on the real-time clock (1 s), and this process as both robots' controllers: agent 1 gets one
// velocity command at cycle 0, valid for `expiry_s`, and never another. Returns how far agent 1's true
// state moved by the end (q' = u: the rates times how long the command was held), and the sim's log.
std::pair<Eigen::VectorXd, std::string> hold_one_command(const Eigen::VectorXd& rates, double expiry_s, std::uint32_t domain) {
  const std::string out = temp_dir("hold-" + std::to_string(domain));
  coop_test::write_scenario_variant(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml", "duration: 20.0", "duration: 1.0",
                                    out + "/short.yaml");
  coop_test::write_scenario_variant(out + "/short.yaml", "  clock: lockstep", "  clock: realtime", out + "/realtime.yaml");
  const auto sc = coop::scenario::load_scenario(out + "/realtime.yaml");
  const std::string uri = "file://" + std::string(COOP_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml";
  setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  using namespace coop::dds;
  Participant p(domain);
  Topics t(p);
  auto status = make_writer(p, t.status(), qos::status);
  std::vector<Writer<coop_AgentCommand>> commands;
  std::vector<Reader<coop_AgentState>> states;
  for (int i = 0; i < 2; ++i) {  // one writer and reader per robot, as two controllers would have
    commands.emplace_back(p, t.command(), qos::command_for(sc));
    states.push_back(make_reader(p, t.state(), qos::state));
  }
  auto true_states = make_reader(p, t.true_state(), qos::state);
  // the controllers, and the recorder (this process reads the true states): the sim starts when all are READY
  // (this process is the controllers and the recorder: its readers have every writer of its own)
  for (const char* name : {"agent-1", "agent-2"}) write_status(status, name, coop_LIFECYCLE_READY, 0, 0.0, 0, 0, kRecorderMatched);
  write_status(status, "coop", coop_LIFECYCLE_READY, 0, 0.0, 0, 0, "");
  const pid_t sim = spawn_participant("coop-sim", {"--scenario", out + "/realtime.yaml", "--domain", std::to_string(domain)},
                                      out + "/sim.log");
  std::map<std::uint32_t, std::map<std::uint32_t, Eigen::VectorXd>> q;  // cycle -> agent -> true state
  auto take_true_states = [&] {
    true_states.take_each([&](const coop_AgentState& s) {
      q[s.cycle][s.agent_id] = Eigen::Map<const Eigen::VectorXd>(s.q._buffer, s.q._length);
    });
  };
  bool commanded = false, ended = false;
  int status_code = 0;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!ended && std::chrono::steady_clock::now() < give_up) {
    take_true_states();
    if (!commanded && q.count(0) && q[0].size() == 2) {
      write_command(commands[0], 1, 0, rates, "agent-1", expiry_s);
      write_command(commands[1], 2, 0, Eigen::VectorXd::Zero(6), "agent-2", expiry_s);
      for (const char* name : {"agent-1", "agent-2"}) write_status(status, name, coop_LIFECYCLE_RUNNING, 0, 0.0, 0, 0, "");
      commanded = true;
    }
    ended = waitpid(sim, &status_code, WNOHANG) == sim;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!ended) {
    kill(sim, SIGKILL);
    waitpid(sim, &status_code, 0);
  }
  take_true_states();
  const std::string log = read_file(out + "/sim.log");
  EXPECT_TRUE(ended && WIFEXITED(status_code) && WEXITSTATUS(status_code) == 0) << log;
  if (!(q.count(0) && q.count(10) && q[10].size() == 2 && q[0].size() == 2)) {
    ADD_FAILURE() << "no true states of cycles 0 and 10: " << log;
    return {Eigen::VectorXd::Constant(6, std::nan("")), log};
  }
  EXPECT_LE((q[10][2] - q[0][2]).cwiseAbs().maxCoeff(), 1e-12) << "agent 2 was commanded zero";
  std::filesystem::remove_all(out);
  return {q[10][1] - q[0][1], log};
}

Eigen::VectorXd some_rates() {
  Eigen::VectorXd rates(6);
  rates << 0.1, 0.0, 0.0, 0.2, 0.0, 0.0;  // m/s, m/s, rad/s x 4: inside the bounds
  return rates;
}

TEST(DdsRun, OnTheRealTimeClockACommandIsHeldNoLongerThanItsExpiry) {
  // the controllers' expiry, 1.5 periods: the robot moves for exactly 0.15 s (held to the 3-period
  // watchdog it would be 0.3 s, and before the watchdog looked at every robot, the whole second)
  const Eigen::VectorXd rates = some_rates();
  const auto [moved, log] = hold_one_command(rates, coop::dds::kCommandHoldPeriods * 0.1, 113);
  EXPECT_LE((moved - 0.15 * rates).cwiseAbs().maxCoeff(), 1e-6) << "moved " << moved.transpose() << "\n" << log;
  EXPECT_NE(log.find("agent 1: its command expired"), std::string::npos) << log;
}

TEST(DdsRun, OnTheRealTimeClockTheWatchdogStopsARobotThatHeldOneCommandForThreePeriods) {
  // a command valid for 10 s, never followed: the watchdog stops the robot after 3 periods, 0.3 s
  const Eigen::VectorXd rates = some_rates();
  const auto [moved, log] = hold_one_command(rates, 10.0, 114);
  EXPECT_LE((moved - 0.3 * rates).cwiseAbs().maxCoeff(), 1e-6) << "moved " << moved.transpose() << "\n" << log;
  EXPECT_NE(log.find("agent 1: the same command for 3 periods"), std::string::npos) << log;
}

}  // namespace
