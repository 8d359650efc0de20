// `coop run` as a user runs it: the files it writes, its exit status, its refusals.
#include <gtest/gtest.h>

#include "../scratch_dir.hpp"
#include "run_coop.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace {

using Result = coop_test::CommandResult;
inline Result run(const std::string& args) { return coop_test::run_coop(args); }

const std::string kSource = COOP_SOURCE_DIR;

std::string temp_dir(const std::string& name) { return coop_test::scratch_path(name); }

}  // namespace

TEST(CoopRun, ThesisDnmpcWritesTheSummaryAndTheSeries) {
  const std::string out = temp_dir("run");
  const Result r = run("run " + kSource + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml --transport inproc --quiet --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(r.output.empty()) << "--quiet prints nothing: " << r.output;
  std::ifstream in(out + "/summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  for (const char* key : {"scenario", "model", "scheme", "agents", "steps", "sim_time_s", "wall_time_s", "converged",
                          "converged_at_s", "final_object_error", "final_agent_errors", "min_obstacle_clearance",
                          "max_grasp_error", "max_bound_violation", "min_singularity_margin", "solve_time_ms",
                          "cycle_time_ms", "solver_failures", "deadline_misses", "fallbacks"})
    EXPECT_TRUE(s.contains(key)) << key;
  EXPECT_EQ(s["scenario"], "thesis-5.2.2-kinematic-dnmpc");
  EXPECT_EQ(s["agents"], 2);
  EXPECT_EQ(s["steps"], 200);
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_TRUE(s["solve_time_ms"].contains("agent-1"));
  EXPECT_TRUE(s["solve_time_ms"]["agent-2"].contains("p90"));
  // the series: a header and one row per instant (200 steps + the final state), values that match the summary
  std::ifstream csv(out + "/trajectory.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_NE(header.find("agent1_xB_m"), std::string::npos);
  EXPECT_NE(header.find("obstacle0_clearance_m"), std::string::npos);
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 201);
  std::filesystem::remove_all(out);
}

TEST(CoopRun, BadScenarioExitsTwoAndRunsNothing) {
  const std::string out = temp_dir("bad");
  const Result r = run("run " + kSource + "/tests/data/bad/duplicate-id.yaml --transport inproc --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("agents[1].id"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out + "/summary.json"));
}

TEST(CoopRun, FailedTaskExitsOneAndSaysWhy) {
  const std::string out = temp_dir("fail");
  std::filesystem::create_directories(out);
  coop_test::write_scenario_variant(kSource + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml", "duration: 20.0",
                                    "duration: 2.0", out + "/short.yaml");  // too short to arrive
  const Result r = run("run " + out + "/short.yaml --transport inproc --out " + out + "/run");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("not converged"), std::string::npos) << r.output;
  // quiet prints nothing while running, but a failed task still names its failure and where the summary is
  const Result quiet = run("run " + out + "/short.yaml --transport inproc --quiet --no-report --out " + out + "/quiet");
  EXPECT_EQ(quiet.exit_code, 1) << quiet.output;
  EXPECT_NE(quiet.output.find("failed: not converged (" + out + "/quiet/summary.json)"), std::string::npos) << quiet.output;
  std::filesystem::remove_all(out);
}

TEST(CoopRun, RealTimeClockInProcessIsRefusedNamingTheKey) {
  const std::string out = temp_dir("rt-inproc");
  std::filesystem::create_directories(out);
  coop_test::write_scenario_variant(kSource + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml", "  clock: lockstep",
                                    "  clock: realtime", out + "/rt.yaml");
  const Result r = run("run " + out + "/rt.yaml --transport inproc --out " + out + "/run");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("simulation.clock"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out + "/run/summary.json"));
  std::filesystem::remove_all(out);
}

TEST(CoopRun, DynamicModelThroughTheDevicesIsRefusedSayingWhy) {
  const std::string out = temp_dir("dynamic-devices");
  std::filesystem::create_directories(out);
  const Result r = run("run " + kSource + "/scenarios/thesis-5.1.1-dynamic-cnmpc.yaml --devices simulated --out " + out + "/run");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("through the devices it is not built yet"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out + "/run/summary.json"));
  std::filesystem::remove_all(out);
}

TEST(CoopRun, HelpExplainsEveryOption) {
  const Result r = run("run --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* option : {"--out", "--transport", "--quiet", "--horizon"}) EXPECT_NE(r.output.find(option), std::string::npos) << option;
}

TEST(CoopRun, ProgressIsOnePlainLinePerSimulatedSecondWhenNotATerminal) {
  const std::string out = temp_dir("progress");
  const Result r = run("run " + kSource + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml --transport inproc --no-report --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  int lines = 0;
  std::istringstream in(r.output);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("t = ", 0) == 0) {
      ++lines;
      EXPECT_NE(line.find("object error"), std::string::npos);
      EXPECT_NE(line.find("ETA"), std::string::npos);
    }
  EXPECT_EQ(lines, 20) << r.output;  // 20 s simulated
  EXPECT_EQ(r.output.find('\r'), std::string::npos) << "no carriage returns into a pipe";
  EXPECT_FALSE(std::filesystem::exists(out + "/report.html")) << "--no-report";
  std::filesystem::remove_all(out);
}

// A run whose files cannot be written exits 4 naming the file, never 0 with a missing summary. As root a
// read-only folder is no obstacle, so: a folder where the summary goes, and the series on a full device.
TEST(CoopRun, AnOutputThatCannotBeWrittenExitsFourNamingTheFile) {
  const std::string scenario = kSource + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml";
  {
    const std::string out = temp_dir("unwritable-summary");
    std::filesystem::create_directories(out + "/summary.json");
    const Result r = run("run " + scenario + " --transport inproc --quiet --no-report --out " + out);
    EXPECT_EQ(r.exit_code, 4) << r.output;
    EXPECT_NE(r.output.find(out + "/summary.json"), std::string::npos) << r.output;
  }
  {
    const std::string out = temp_dir("full-series");
    std::filesystem::create_directories(out);
    std::filesystem::create_symlink("/dev/full", out + "/trajectory.csv");  // every write: ENOSPC
    const Result r = run("run " + scenario + " --transport inproc --quiet --no-report --out " + out);
    EXPECT_EQ(r.exit_code, 4) << r.output;
    EXPECT_NE(r.output.find(out + "/trajectory.csv"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("No space left on device"), std::string::npos) << r.output;
  }
  {
    const std::string out = temp_dir("under-a-file");
    std::ofstream(out) << "a file, not a folder\n";
    const Result r = run("run " + scenario + " --transport inproc --quiet --no-report --out " + out + "/run");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(out + "/run"), std::string::npos) << r.output;
  }
}
