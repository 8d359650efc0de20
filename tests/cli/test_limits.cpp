// Every size limit of a scenario (coop/core/limits.hpp) walked at its edge: at the limit the file is valid
// and runs (in-process, and over DDS where a topic carries the limited size), one past it `coop validate`
// and `coop run` exit 2 naming the key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "coop/core/limits.hpp"
#include "../scratch_dir.hpp"
#include "run_coop.hpp"

namespace {

namespace limits = coop::limits;

std::string list(int n, const std::string& value) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + value;
  return s + "]";
}

struct Shape {
  std::string scheme = "dnmpc";
  int agents = 1;
  int links = 3;
  int horizon = 3;
  int obstacles = 0;
};

// The thesis' 5.2 robots (or one robot with `links` links of equal length), in pairs on either side of the object
// as scenarios/make_team_scenarios.py places them, for two sampling periods.
std::string scenario_text(const Shape& s) {
  const int dof = limits::kBaseJoints + s.links;
  // three links: the thesis' arm and pose (several agents' grasps agree); otherwise one agent, equal links
  const bool thesis_arm = s.links == 3;
  const std::string links = thesis_arm ? "[0.1513, 0.1432, 0.115]" : list(s.links, std::to_string(0.41 / s.links));
  std::ostringstream y;
  y << "name: limits\nmodel: kinematic\nscheme: " << s.scheme << "\nsampling_time: 0.1\nhorizon: " << s.horizon
    << "\nduration: 0.2\ncoupling_tolerance: {position: 0.015, angle: 0.05}\nobject:\n  bounding_radius: 0.04\nagents:\n";
  for (int i = 0; i < s.agents; ++i) {
    const bool side_a = i % 2 == 0;
    const double x0 = 0.05 * (i / 2);
    std::string angles;  // a1 = 0, the rest bent by pi/4 / links each
    for (int j = 0; j < s.links; ++j)
      angles += ", " + std::to_string(j == 0 ? 0.0 : (side_a ? 1 : -1) * (thesis_arm ? 0.7853981634 : 1.5707963268 / s.links));
    y << "  - id: " << i + 1 << "\n    priority: " << i + 1 << "\n    links: " << links
      << "\n    grasp_offset: [" << -x0 << ", 0, 0.065]\n    grasp_rotation: " << (side_a ? "[0, 0, 0]" : "[3.1415926536, 0, 0]")
      << "\n    initial: [" << x0 << ", " << (side_a ? 0.0 : -0.56252) << ", 0" << angles << "]"
      << "\n    goal: [" << x0 + 0.1 << ", " << (side_a ? 0.0 : -0.56252) << ", 0" << angles << "]\n";
    if (s.scheme == "dnmpc")
      y << "    input_min: " << list(dof, "-0.2") << "\n    input_max: " << list(dof, "0.2") << "\n    Q: " << list(dof, "1")
        << "\n    P: " << list(dof, "1") << "\n    R: " << list(dof, "1") << "\n";
  }
  if (s.obstacles > 0) {
    y << "obstacles:\n";
    for (int o = 0; o < s.obstacles; ++o) y << "  - {center: [" << 5.0 + 0.2 * o << ", 5.0, 0.3], radius: 0.05}\n";
  }
  if (s.scheme == "cnmpc") {  // a goal near enough (the size is under test, not the task)
    y << "goal_tolerance: {position: 1.0, angle: 3.2}\n";
    const int nx = 5 + s.agents * dof;
    y << "cnmpc:\n  object_goal: [0.1, 0, 0.3, 0, 0]\n  input_min: " << list(5, "-0.1") << "\n  input_max: " << list(5, "0.1")
      << "\n  Q: " << list(nx, "1") << "\n  P: " << list(nx, "1") << "\n  R: " << list(5, "1") << "\n";
  }
  y << "simulation:\n  clock: lockstep\n";
  return y.str();
}

std::string write(const std::string& name, const Shape& s) {
  static const std::filesystem::path dir = coop_test::scratch_dir("limits");
  const auto path = (dir / (name + ".yaml")).string();
  std::ofstream(path) << scenario_text(s);
  return path;
}

// At the limit: valid, and a run of it records its two periods (exit 0 or 1: a task not met is not a refusal)
void expect_valid_and_runs(const std::string& name, const Shape& s, const std::string& transport) {
  const std::string file = write(name, s);
  const auto v = coop_test::run_coop("validate " + file);
  ASSERT_EQ(v.exit_code, 0) << v.output;
  const auto out = std::filesystem::path(file).replace_extension("").string() + "-" + transport;
  const auto r = coop_test::run_coop("run " + file + " --transport " + transport + " --quiet --no-report --out " + out);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.output;
  std::ifstream in(out + "/summary.json");
  ASSERT_TRUE(in) << "no summary.json: " << r.output;
  EXPECT_EQ(nlohmann::json::parse(in)["steps"], 2);
}

// One past: refused by validate and run alike, naming the key
void expect_refused(const std::string& name, const Shape& s, const std::string& key) {
  const std::string file = write(name, s);
  for (const std::string& cmd : {"validate " + file, "run " + file + " --transport inproc --quiet --no-report --out " + file + ".out"}) {
    const auto r = coop_test::run_coop(cmd);
    EXPECT_EQ(r.exit_code, 2) << cmd << ": " << r.output;
    EXPECT_NE(r.output.find(key), std::string::npos) << cmd << ": does not name " << key << ": " << r.output;
  }
}

// `field` of the shape at `limit` (valid, runs on each transport), then one past it (refused naming `key`)
void walk_limit(const std::string& name, Shape s, int Shape::*field, int limit, const std::string& key,
                const std::vector<std::string>& transports) {
  s.*field = limit;
  for (const auto& transport : transports) expect_valid_and_runs(name, s, transport);
  s.*field = limit + 1;
  expect_refused(name + "-past", s, key);
}

}  // namespace

// the ObjectPlan carries N + 1 poses
TEST(ScenarioLimits, Horizon) { walk_limit("horizon", {}, &Shape::horizon, limits::kMaxHorizon, "horizon", {"inproc", "dds"}); }

// the AgentState carries every joint
TEST(ScenarioLimits, ByteLinksUnderDnmpc) {
  walk_limit("links-dnmpc", {}, &Shape::links, limits::kMaxLinksDnmpc, "agents[0].links", {"inproc", "dds"});
}

TEST(ScenarioLimits, ByteLinksUnderCnmpc) {
  Shape cnmpc;
  cnmpc.scheme = "cnmpc";
  walk_limit("links-cnmpc", cnmpc, &Shape::links, limits::kMaxLinksCnmpc, "agents[0].links", {"inproc"});
}

TEST(ScenarioLimits, Agents) { walk_limit("agents", {}, &Shape::agents, limits::kMaxAgents, "agents", {"inproc"}); }

TEST(ScenarioLimits, Obstacles) { walk_limit("obstacles", {}, &Shape::obstacles, limits::kMaxObstacles, "obstacles", {"inproc"}); }
