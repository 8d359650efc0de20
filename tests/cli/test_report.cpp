// Reports: `coop run` writes figures and a self-contained report.html; every figure it names exists and is a
// non-empty SVG; the recorded series agrees with summary.json; `coop compare` puts runs side by side.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "coop/report/report.hpp"
#include "../scratch_dir.hpp"
#include "run_coop.hpp"

namespace {

int run(const std::string& args, std::string* output = nullptr) {
  const auto r = coop_test::run_coop(args);
  if (output) *output = r.output;
  return r.exit_code;
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The tags of an HTML document balance (void elements aside) and nothing follows </html>. Scanned by hand:
// std::regex recurses per character and overflows the stack on the top view's long attribute values.
bool well_formed(const std::string& html, std::string& why) {
  static const std::set<std::string> void_tags = {"meta", "br", "img", "hr", "link", "input"};
  std::vector<std::string> stack;
  for (std::size_t at = html.find('<'); at != std::string::npos; at = html.find('<', at + 1)) {
    std::size_t p = at + 1;
    const bool closing = p < html.size() && html[p] == '/';
    if (closing) ++p;
    if (p >= html.size() || !std::isalpha(static_cast<unsigned char>(html[p]))) continue;  // <!DOCTYPE>, text
    std::size_t name_end = p;
    while (name_end < html.size() && std::isalnum(static_cast<unsigned char>(html[name_end]))) ++name_end;
    const std::string name = html.substr(p, name_end - p);
    const std::size_t end = html.find('>', name_end);
    if (end == std::string::npos) {
      why = "<" + name + " never closed by '>'";
      return false;
    }
    const bool self = html[end - 1] == '/';
    at = end;
    if (self || void_tags.count(name)) continue;
    if (!closing) {
      stack.push_back(name);
    } else if (stack.empty() || stack.back() != name) {
      why = "unexpected </" + name + ">" + (stack.empty() ? "" : " inside <" + stack.back() + ">");
      return false;
    } else {
      stack.pop_back();
    }
  }
  if (!stack.empty()) why = "unclosed <" + stack.back() + ">";
  return stack.empty();
}

std::string make_run(const std::string& name, const std::string& scenario, const std::string& duration = "duration: 20.0",
                     const std::string& shorter = "duration: 3.0", int expected_exit = 1) {
  const std::filesystem::path dir = coop_test::scratch_dir("report-" + name);
  coop_test::write_scenario_variant(std::string(COOP_SOURCE_DIR) + "/scenarios/" + scenario, duration, shorter,
                                    (dir / "short.yaml").string());  // short: past the obstacle
  std::string out;
  const int code = run("run " + (dir / "short.yaml").string() + " --transport inproc --quiet --out " + (dir / "run").string(), &out);
  EXPECT_EQ(code, expected_exit) << out;  // 3 s is too short to arrive: exit 1, but the run is recorded
  return (dir / "run").string();
}

// The summary a person reads: a verdict line first, then numbers with their units, no raw JSON.
std::string verdict_of(const std::string& html) {
  const auto at = html.find("<p class=\"verdict");
  if (at == std::string::npos) return "";
  return html.substr(at, html.find("</p>", at) - at);
}

}  // namespace

TEST(Report, CoopRunWritesAReportWhoseFiguresExist) {
  const std::string dir = make_run("dnmpc", "thesis-5.2.2-kinematic-dnmpc.yaml");
  const std::string html = read(dir + "/report.html");
  ASSERT_FALSE(html.empty());
  std::string why;
  EXPECT_TRUE(well_formed(html, why)) << why;
  std::string without_namespace = html;
  for (std::size_t at; (at = without_namespace.find("http://www.w3.org/2000/svg")) != std::string::npos;)
    without_namespace.erase(at, std::string("http://www.w3.org/2000/svg").size());
  EXPECT_EQ(without_namespace.find("http://"), std::string::npos) << "opens offline: no network references";
  EXPECT_EQ(without_namespace.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  // every figure the report names is a file: non-empty SVG, also inline in the page
  std::vector<std::string> named;  // "(figures/NAME.svg)"
  for (auto at = html.find("(figures/"); at != std::string::npos; at = html.find("(figures/", at + 1)) {
    const auto from = at + 9, to = html.find(".svg)", from);
    if (to != std::string::npos) named.push_back(html.substr(from, to - from));
  }
  int figures = 0;
  for (const std::string& name : named) {
    const std::string svg = read(dir + "/figures/" + name + ".svg");
    EXPECT_EQ(svg.rfind("<svg", 0), 0u) << name;
    EXPECT_GT(svg.size(), 500u) << name;
    std::size_t rects = 0;
    for (auto p = svg.find("<rect"); p != std::string::npos; p = svg.find("<rect", p + 1)) ++rects;
    EXPECT_TRUE(svg.find("<polyline") != std::string::npos || rects > 2)
        << name << " draws no data";
    EXPECT_NE(html.find("<figure id=\"" + name + "\""), std::string::npos) << "inline in the page";
    ++figures;
  }
  EXPECT_NE(verdict_of(html).find("class=\"verdict fail\">Not converged: the object "), std::string::npos) << verdict_of(html);
  for (const char* f : {"top_view", "object_position_error", "object_orientation_error", "agent1_states", "agent2_inputs",
                        "obstacle_function", "object_path_3d", "object_path_side", "object_pose_by_agent_position",
                        "solve_time_histogram", "cycle_time_histogram", "grasp_error"})
    EXPECT_NE(html.find(std::string("(figures/") + f + ".svg)"), std::string::npos) << f;
  EXPECT_GE(figures, 15);
  std::filesystem::remove_all(std::filesystem::path(dir).parent_path());
}

TEST(Report, DynamicRunHasTheVerdictTheDynamicFiguresAndAnAnimatedTopView) {
  // 5.1.1 (dynamic CNMPC) converges at 6.2 s: 8 s of it is a converged run
  const std::string dir = make_run("dynamic", "thesis-5.1.1-dynamic-cnmpc.yaml", "duration: 40.0", "duration: 8.0", 0);
  const std::string html = read(dir + "/report.html");
  std::string why;
  EXPECT_TRUE(well_formed(html, why)) << why;
  const std::string verdict = verdict_of(html);
  EXPECT_NE(verdict.find("class=\"verdict ok\">Converged at 6.2 s"), std::string::npos) << verdict;
  EXPECT_LT(verdict.find("verdict"), html.find("<h2>Summary")) << "the verdict comes first";
  const std::string table = html.substr(html.find("<h2>Summary"), html.find("<h2>Figures") - html.find("<h2>Summary"));
  EXPECT_EQ(table.find('{'), std::string::npos) << "no raw JSON in the summary";
  EXPECT_NE(table.find("<th>smallest obstacle clearance</th><td>1 mm</td>"), std::string::npos) << table;  // 0.99989 mm
  EXPECT_NE(table.find("<th>plant</th><td>full</td>"), std::string::npos);
  EXPECT_NE(table.find("<th>samples with a saturated torque</th><td>0</td>"), std::string::npos);
  for (const char* f : {"top_view", "object_acceleration_input", "object_velocity", "internal_force", "energy", "grasp_residual",
                        "agent1_torques", "agent2_velocities", "obstacle_function"})
    EXPECT_NE(html.find(std::string("(figures/") + f + ".svg)"), std::string::npos) << f;
  EXPECT_EQ(html.find("(figures/agent1_inputs.svg)"), std::string::npos) << "the CNMPC's input is the object's acceleration";

  // the top view plays by itself: every moving shape has as many frames as the clock has key times, and
  // agent 1's arm starts at its base (the scenario's initial state) and ends at its end effector
  const std::string svg = read(dir + "/figures/top_view.svg");
  EXPECT_EQ(svg.find("<script"), std::string::npos);
  // (parsed by hand: std::regex recurses per character and overflows the stack on the long value lists)
  auto attribute = [](const std::string& element, const std::string& name) {
    const auto at = element.find(" " + name + "=\"");
    if (at == std::string::npos) return std::string();
    const auto from = at + name.size() + 3;
    return element.substr(from, element.find('"', from) - from);
  };
  int animations = 0;
  std::vector<std::string> first_values;
  for (auto at = svg.find("<animate "); at != std::string::npos; at = svg.find("<animate ", at + 1)) {
    const std::string element = svg.substr(at, svg.find("/>", at) - at);
    const std::string keys = attribute(element, "keyTimes"), values = attribute(element, "values");
    EXPECT_EQ(attribute(element, "repeatCount"), "indefinite");
    EXPECT_EQ(std::count(keys.begin(), keys.end(), ';'), std::count(values.begin(), values.end(), ';'));
    EXPECT_EQ(std::count(keys.begin(), keys.end(), ';'), 80) << "8 s at 0.1 s: 81 frames";
    EXPECT_EQ(attribute(element, "dur"), "8s") << "the loop lasts as long as the run, between 5 and 20 s";
    first_values.push_back(values.substr(0, values.find(';')));
    ++animations;
  }
  EXPECT_EQ(animations, 2 + 2 + 1 + 1 + 1) << "2 bases, 2 arms, the object, its circle, the clock";
  // agent 1's arm (the third animation): from the base at (0, 0) to the end effector at y = -(sin(pi/4) + sin(pi/2)) m
  // (links 1 m, a2 = a3 = pi/4), x = 0: the same two SVG points as agent 1's base centre and grasp
  ASSERT_GE(first_values.size(), 3u);
  double ux0, vy0, ux1, vy1;
  ASSERT_EQ(std::sscanf(first_values[2].c_str(), "%lf,%lf %lf,%lf", &ux0, &vy0, &ux1, &vy1), 4) << first_values[2];
  EXPECT_NEAR(ux0, ux1, 1e-3) << "the arm points along the base's y: straight down the picture";
  EXPECT_GT(vy1, vy0) << "towards -y: down in the picture";
  std::filesystem::remove_all(std::filesystem::path(dir).parent_path());
}

TEST(Report, SeriesAgreesWithTheSummary) {
  const std::string dir = make_run("cnmpc", "thesis-5.2.1-kinematic-cnmpc.yaml");
  const auto series = coop::report::Series2D::read_csv(dir + "/trajectory.csv");
  std::ifstream in(dir + "/summary.json");
  const auto summary = nlohmann::json::parse(in);
  double min_clearance = INFINITY, max_grasp = 0, max_violation = 0;
  for (double v : series.column("obstacle0_clearance_m")) min_clearance = std::min(min_clearance, v);
  for (double v : series.column("grasp_error_position_m")) max_grasp = std::max(max_grasp, v);
  for (double v : series.column("bound_violation")) max_violation = std::max(max_violation, v);
  EXPECT_NEAR(min_clearance, summary["min_obstacle_clearance"].get<double>(), 1e-10);
  EXPECT_NEAR(max_grasp, summary["max_grasp_error"]["position"].get<double>(), 1e-10);
  EXPECT_NEAR(max_violation, summary["max_bound_violation"].get<double>(), 1e-10);
  EXPECT_EQ(series.rows(), summary["steps"].get<std::size_t>() + 1);
  EXPECT_NEAR(series.column("obj_error_position_m").back(), summary["final_object_error"]["position"].get<double>(), 1e-10);
  std::filesystem::remove_all(std::filesystem::path(dir).parent_path());
}

TEST(Report, CompareTablesAndOverlaysTwoRuns) {
  const std::string a = make_run("a", "thesis-5.2.2-kinematic-dnmpc.yaml");
  const std::string b = make_run("b", "thesis-5.2.1-kinematic-cnmpc.yaml");
  const std::string out = std::filesystem::path(a).parent_path().string() + "/compare";
  std::string text;
  ASSERT_EQ(run("compare " + a + " " + b + " --out " + out, &text), 0) << text;
  const std::string html = read(out + "/compare.html");
  std::string why;
  EXPECT_TRUE(well_formed(html, why)) << why;
  EXPECT_NE(html.find("thesis-5.2.2-kinematic-dnmpc"), std::string::npos);
  EXPECT_NE(html.find("thesis-5.2.1-kinematic-cnmpc"), std::string::npos);
  EXPECT_GT(read(out + "/figures/compare_object_error.svg").size(), 500u);
  std::filesystem::remove_all(std::filesystem::path(a).parent_path());
  std::filesystem::remove_all(std::filesystem::path(b).parent_path());
}

TEST(Report, MissingRunFolderIsAClearError) {
  std::string out;
  EXPECT_NE(run("report /nonexistent/run", &out), 0);
  EXPECT_NE(out.find("/nonexistent/run"), std::string::npos) << out;
}
