// Scenario files: the six shipped thesis scenarios load with the numbers of model.md; every file of the
// bad-input table (tests/data/bad/expected.tsv) is refused with the key path it names.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "coop/model/rotation.hpp"
#include "coop/scenario/scenario.hpp"

using namespace coop::scenario;

namespace {

const std::string kSource = COOP_SOURCE_DIR;

std::vector<std::pair<std::string, std::string>> bad_table() {
  std::ifstream in(kSource + "/tests/data/bad/expected.tsv");
  std::vector<std::pair<std::string, std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    const auto tab = line.find('\t');
    if (tab != std::string::npos) rows.emplace_back(line.substr(0, tab), line.substr(tab + 1));
  }
  return rows;
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(Scenario, AllSixThesisScenariosLoad) {
  for (const char* name : {"thesis-5.1.1-dynamic-cnmpc", "thesis-5.1.2-dynamic-dnmpc", "thesis-5.2.1-kinematic-cnmpc",
                           "thesis-5.2.2-kinematic-dnmpc", "thesis-6.3.1-experiment-cnmpc", "thesis-6.3.2-experiment-dnmpc"}) {
    SCOPED_TRACE(name);
    const Scenario sc = load_scenario(kSource + "/scenarios/" + name + ".yaml");
    EXPECT_EQ(sc.name, name);
    EXPECT_EQ(sc.agents.size(), 2u);
    EXPECT_EQ(sc.obstacles.size(), 1u);
    EXPECT_DOUBLE_EQ(sc.sampling_time_s, 0.1);
  }
}

TEST(Scenario, Thesis522InSiUnits) {
  const Scenario sc = load_scenario(kSource + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml");
  EXPECT_EQ(sc.model, Model::kinematic);
  EXPECT_EQ(sc.scheme, Scheme::dnmpc);
  EXPECT_EQ(sc.horizon, 3);
  EXPECT_EQ(sc.steps(), 200);
  ASSERT_TRUE(sc.coupling_tolerance.has_value());
  EXPECT_DOUBLE_EQ(sc.coupling_tolerance->position_m, 0.015);
  EXPECT_DOUBLE_EQ(sc.object.bounding_radius_m, 0.04);
  const auto pose1 = sc.agents[0].model().object_pose(sc.agents[0].initial);
  const auto pose2 = sc.agents[1].model().object_pose(sc.agents[1].initial);
  EXPECT_NEAR(pose1(1), -0.28126, 1e-5);
  EXPECT_NEAR(pose1(2), 0.25256, 1e-5);
  EXPECT_LT((pose1.head<3>() - pose2.head<3>()).norm(), 1e-5);
  EXPECT_NEAR(coop::model::wrap_angle(pose1(3) - pose2(3)), 0.0, 1e-9);
  EXPECT_EQ(sc.agents[1].priority, 2);
  EXPECT_DOUBLE_EQ(sc.agents[0].R(3), 10.0);
  EXPECT_TRUE(std::isinf(sc.agents[0].state_min(0)));
}

TEST(Scenario, Thesis521CnmpcWeightsCoverPoseAndBothAgents) {
  const Scenario sc = load_scenario(kSource + "/scenarios/thesis-5.2.1-kinematic-cnmpc.yaml");
  ASSERT_TRUE(sc.cnmpc.has_value());
  EXPECT_EQ(sc.cnmpc->Q.size(), 17);
  EXPECT_DOUBLE_EQ(sc.cnmpc->input_max(4), 0.0);  // yaw rate held at 0
  EXPECT_TRUE(sc.agents[0].Q.size() == 0);
}

TEST(Scenario, DynamicScenariosCarryMassesAndLoadShares) {
  const Scenario sc = load_scenario(kSource + "/scenarios/thesis-5.1.2-dynamic-dnmpc.yaml");
  EXPECT_EQ(sc.model, Model::dynamic);
  ASSERT_TRUE(sc.object.mass_kg.has_value());
  ASSERT_TRUE(sc.agents[0].dynamics.has_value());
  EXPECT_DOUBLE_EQ(sc.agents[0].dynamics->load_share + sc.agents[1].dynamics->load_share, 1.0);
  EXPECT_EQ(sc.agents[0].Q.size(), 12);  // [q, qdot]
}

TEST(Scenario, TorqueRowsNeedALimitToKeepAndHeadroomBelowOne) {
  const std::string text = read(kSource + "/scenarios/thesis-5.1.2-dynamic-dnmpc.yaml");
  auto problems_of = [&](const std::string& controller) {
    std::string t = text;
    t.replace(t.find("controller:\n"), 12, "controller:\n" + controller);
    try {
      parse_scenario(t, "rows.yaml");
      return std::string();
    } catch (const coop::config::FileError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_NE(problems_of("  torque_rows: true\n").find("controller.torque_rows: no agent has a finite torque_min or torque_max"), std::string::npos)
      << "5.1.2 has no torque limits";
  EXPECT_NE(problems_of("  torque_headroom: 1.0\n").find("controller.torque_headroom"), std::string::npos);
  EXPECT_NE(problems_of("  torque_rows: yes\n").find("controller.torque_rows"), std::string::npos);
  const Scenario hw = load_scenario(kSource + "/scenarios/hardware-6.3.1-dynamic-cnmpc.yaml");
  EXPECT_FALSE(hw.controller.torque_rows) << "off unless asked";
  EXPECT_DOUBLE_EQ(hw.controller.torque_headroom, 0.1);
}

TEST(Scenario, BadInputTableHasAtLeastTwentyFiles) { EXPECT_GE(bad_table().size(), 20u); }

TEST(Scenario, EveryBadFileIsRefusedNamingTheKey) {
  for (const auto& [file, expected] : bad_table()) {
    SCOPED_TRACE(file);
    const auto problems = validate_scenario_file(kSource + "/tests/data/bad/" + file);
    ASSERT_FALSE(problems.empty());
    std::string all;
    for (const auto& p : problems) all += p.to_string() + "\n";
    EXPECT_NE(all.find(expected), std::string::npos) << all;
    EXPECT_NE(all.find(file), std::string::npos) << "the message names the file";
  }
}

TEST(Scenario, EveryProblemIsReportedNotJustTheFirst) {
  std::string text = read(kSource + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml");
  text.replace(text.find("horizon: 3"), 10, "horizon: x");
  text.replace(text.find("sampling_time: 0.1"), 18, "sampling_time: -1");
  try {
    parse_scenario(text, "two.yaml");
    FAIL() << "accepted";
  } catch (const coop::config::FileError& e) {
    EXPECT_EQ(e.problems().size(), 2u);
  }
}

TEST(Scenario, OversizedTextIsRefusedBeforeParsing) {
  const std::string text = "name: x\n" + std::string(2 << 20, '#') + "\n";
  try {
    parse_scenario(text, "big.yaml");
    FAIL() << "accepted";
  } catch (const coop::config::FileError& e) {
    EXPECT_NE(std::string(e.what()).find("must be under"), std::string::npos);
  }
}

TEST(Scenario, MissingFileIsAProblemNotACrash) {
  const auto problems = validate_scenario_file(kSource + "/tests/data/no-such-file.yaml");
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].message.find("cannot open"), std::string::npos);
}

TEST(Scenario, EllipsoidObstacleAndAgentBoundParse) {
  std::string text = read(kSource + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml");
  text.replace(text.find("radius: 0.07071}"), 16, "semi_axes: [0.1, 0.07, 0.05]}");
  text.replace(text.find("    priority: 1\n"), 16, "    priority: 1\n    bound: {center_offset: [0, 0, 0.1], semi_axes: [0.2, 0.15, 0.25]}\n");
  const Scenario sc = parse_scenario(text, "ellipsoid.yaml");
  EXPECT_FALSE(sc.obstacles[0].is_sphere());
  EXPECT_DOUBLE_EQ(sc.obstacles[0].semi_axes_m.y(), 0.07);
  ASSERT_TRUE(sc.agents[0].bound.has_value());
  EXPECT_DOUBLE_EQ(sc.agents[0].bound->semi_axes_m.z(), 0.25);
}
