// The DDS system end to end: `coop run --transport dds` starts the participants as processes on a private
// domain (each test its own domain id), pinned to loopback; bounded in time; no process left behind.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "../cli/run_coop.hpp"
#include "coop/report/report.hpp"

namespace {

const std::string kScenarios = std::string(COOP_SOURCE_DIR) + "/scenarios/";

std::string temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("coop-dds-" + name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

nlohmann::json summary_of(const std::string& dir) {
  std::ifstream in(dir + "/summary.json");
  return nlohmann::json::parse(in);
}

// Largest difference over every state and input column of two runs' series.
double max_series_difference(const std::string& a, const std::string& b) {
  const auto sa = coop::report::Series2D::read_csv(a + "/trajectory.csv");
  const auto sb = coop::report::Series2D::read_csv(b + "/trajectory.csv");
  EXPECT_EQ(sa.rows(), sb.rows());
  double worst = 0.0;
  for (const auto& name : sa.names()) {
    if (name.rfind("agent", 0) != 0 || name.find("-") != std::string::npos) continue;  // states, inputs, poses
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

}  // namespace

TEST(DdsRun, Thesis522DnmpcConvergesAndEqualsTheInprocRun) {
  const std::string out = temp_dir("522");
  const auto dds = coop_test::run_coop("run " + kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml --quiet --no-report --domain 101 --out " + out + "/dds");
  ASSERT_EQ(dds.exit_code, 0) << dds.output;
  const auto inproc = coop_test::run_coop("run " + kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml --quiet --no-report --transport inproc --out " + out + "/inproc");
  ASSERT_EQ(inproc.exit_code, 0) << inproc.output;
  const auto s = summary_of(out + "/dds");
  EXPECT_EQ(s["transport"], "dds");
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_GE(s["min_obstacle_clearance"].get<double>(), 0.0);
  EXPECT_LE(s["max_bound_violation"].get<double>(), 1e-9);
  EXPECT_LE(max_series_difference(out + "/dds", out + "/inproc"), 1e-9) << "lock-step over DDS = in process";
  EXPECT_TRUE(std::filesystem::exists(out + "/dds/cyclonedds.xml"));
  std::filesystem::remove_all(out);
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
  const auto r = coop_test::run_coop("run " + kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml --quiet --no-report --domain 105 "
                                     "--plan-wait 0.05 --inject-leader-plan-delay 0.2 --out " + out);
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
    const auto r = coop_test::run_coop("run " + kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml --quiet --no-report --domain 106 --out " + out);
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
  // the follower waits 0.4 s for a plan that is 0.3 s late every 10th cycle; the sim waits only 0.1 s
  const auto r = coop_test::run_coop("run " + kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml --quiet --no-report --domain 108 "
                                     "--lockstep-timeout 0.1 --plan-wait 0.4 --inject-leader-plan-delay 0.3 --out " + out);
  EXPECT_NE(r.exit_code, 3) << r.output;  // the run ends normally, whatever became of the task
  const auto s = summary_of(out);
  EXPECT_GE(s["deadline_misses"].get<int>(), 20);
  EXPECT_EQ(s["steps"].get<int>(), 200) << "every cycle recorded, missed commands as the zero the sim applied";
  EXPECT_LE(s["max_bound_violation"].get<double>(), 1e-9);
  std::filesystem::remove_all(out);
}
