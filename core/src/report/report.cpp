#include "coop/report/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "coop/core/error.hpp"
#include "coop/core/files.hpp"
#include "coop/report/svg.hpp"
#include "coop/scenario/scenario.hpp"

namespace coop::report {
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kTopViewFrames = 240;  // at most, spread evenly over the run
constexpr double kSmallestBaseDrawn_m = 0.1, kLargestBaseDrawn_m = 0.8,  // a base is drawn 0.3 of its arm's reach
                  kShortestLoop_s = 5.0, kLongestLoop_s = 20.0;
const char* const kAgentColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

nlohmann::ordered_json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("report: cannot read " + path);
  try {
    return nlohmann::ordered_json::parse(in);
  } catch (const std::exception& e) {
    throw Error("report: " + path + " is not valid JSON: " + e.what());
  }
}

struct Run {
  std::string dir, label;
  nlohmann::ordered_json summary;
  scenario::Scenario scenario;
  Series2D series;
};

Run load_run(const std::string& dir) {
  Run r;
  r.dir = dir;
  r.summary = read_json(dir + "/summary.json");
  r.scenario = scenario::load_scenario(dir + "/scenario.yaml");
  r.series = Series2D::read_csv(dir + "/trajectory.csv");
  r.label = r.scenario.name + " (" + fs::path(dir).filename().string() + ")";
  return r;
}

std::vector<double> minus(const std::vector<double>& v, double c) {
  std::vector<double> out(v);
  for (double& x : out) x -= c;
  return out;
}

void add_bounds(LinePlot& plot, const std::vector<double>& bounds) {
  for (double b : bounds) {
    std::ostringstream label;
    label << "bound " << b;
    plot.add_reference({label.str(), b});
  }
}

std::string agent_prefix(int id) { return "agent" + std::to_string(id); }

// The object goal pose a run was judged against.
std::vector<double> object_goal(const Run& r) {
  if (r.scenario.cnmpc) {
    const auto& g = r.scenario.cnmpc->object_goal;
    return {g(0), g(1), g(2), g(3), g(4)};
  }
  const auto models = r.scenario.agent_models();
  for (std::size_t i = 0; i < r.scenario.agents.size(); ++i)
    if (r.scenario.agents[i].priority == 1) {
      const auto g = models[i].object_pose(r.scenario.agents[i].goal);
      return {g(0), g(1), g(2), g(3), g(4)};
    }
  return {0, 0, 0, 0, 0};
}

class FigureWriter {
 public:
  explicit FigureWriter(std::string dir) : dir_(std::move(dir)) { fs::create_directories(dir_ + "/figures"); }
  void add(const std::string& name, const std::string& caption, const std::string& svg) {
    const std::string path = dir_ + "/figures/" + name + ".svg";
    write_text_file(path, svg);
    figures_.push_back({name, caption, svg});
    result.figure_paths.push_back(path);
  }
  std::string html_body() const {
    std::ostringstream o;
    for (const auto& f : figures_)
      o << "<figure id=\"" << f.name << "\">\n" << f.svg << "<figcaption>" << xml_escape(f.caption) << " (figures/"
        << f.name << ".svg)</figcaption>\n</figure>\n";
    return o.str();
  }
  ReportResult result;

 private:
  struct Figure {
    std::string name, caption, svg;
  };
  std::string dir_;
  std::vector<Figure> figures_;
};

std::string plain(double v, const char* format = "%.3g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// A number in its unit with an SI prefix, 3 significant digits: 0.00252 m -> "2.52 mm". Beyond the prefixes
// (below nano), scientific notation in the base unit.
std::string si(double v, const std::string& unit) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  if (v == 0.0) return "0 " + unit;
  const double a = std::abs(v);
  if (a < 1e-9 || a >= 1e6) {
    std::snprintf(buf, sizeof buf, "%.2e %s", v, unit.c_str());
    return buf;
  }
  static const struct {
    double scale;
    const char* prefix;
  } prefixes[] = {{1e3, "k"}, {1.0, ""}, {1e-3, "m"}, {1e-6, "\u00b5"}, {1e-9, "n"}};
  for (const auto& p : prefixes)
    if (a >= p.scale * 0.9995) {
      std::snprintf(buf, sizeof buf, "%.3g %s%s", v / p.scale, p.prefix, unit.c_str());
      return buf;
    }
  return plain(v) + " " + unit;  // not reached: a >= 1e-9 meets the last prefix
}

double number(const nlohmann::ordered_json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : kNaN;
}

std::string stats_text(const nlohmann::ordered_json& st, const std::string& unit) {
  if (!st.is_object()) return "-";
  auto one = [&](const char* key) { return unit.empty() ? plain(number(st, key), "%.0f") : si(number(st, key) * 1e-3, unit); };
  return "median " + one("median") + ", p90 " + one("p90") + ", max " + one("max");
}

// The run's summary as rows a person reads: a label, the value in its unit with sensible rounding. Every key of
// summary.json shows (those this does not know as their JSON), but the device path, which has its own tables.
std::vector<std::pair<std::string, std::string>> summary_rows(const nlohmann::ordered_json& s) {
  std::vector<std::pair<std::string, std::string>> rows;
  for (const auto& [key, v] : s.items()) {
    if (key == "device_path") continue;
    if (key == "scenario" || key == "model" || key == "scheme" || key == "transport") {
      rows.emplace_back(key, v.is_string() ? v.get<std::string>() : v.dump());
    } else if (key == "sim_time_s") {
      const double sim = v.get<double>(), wall = number(s, "wall_time_s");
      rows.emplace_back("simulated", plain(sim, "%.4g") + " s in " + std::to_string(s.value("steps", 0)) + " steps, " + si(wall, "s") +
                                         " of wall time (" + plain(sim / wall, "%.3g") + "x real time)");
    } else if (key == "steps" || key == "wall_time_s") {
      continue;  // in "simulated"
    } else if (key == "converged") {
      rows.emplace_back("converged", v.get<bool>() ? "yes, at " + plain(number(s, "converged_at_s"), "%.4g") + " s" : "no");
    } else if (key == "converged_at_s") {
      continue;
    } else if (key == "final_object_error") {
      rows.emplace_back("final object error", si(number(v, "position"), "m") + ", " + si(number(v, "angle"), "rad"));
    } else if (key == "final_agent_errors") {
      std::string t;
      for (const auto& e : v) t += (t.empty() ? "" : ", ") + plain(e.get<double>());
      rows.emplace_back("final agent state errors (norm, m and rad)", t);
    } else if (key == "min_obstacle_clearance") {
      rows.emplace_back("smallest obstacle clearance", v.is_number() ? si(v.get<double>(), "m") : "no obstacle");
    } else if (key == "max_grasp_error") {
      rows.emplace_back("largest spread of the implied object poses", si(number(v, "position"), "m") + ", " + si(number(v, "angle"), "rad"));
    } else if (key == "max_bound_violation") {
      rows.emplace_back("largest bound violation", v.get<double>() > 0 ? plain(v.get<double>()) + " (m, rad or their rates)" : "none");
    } else if (key == "min_singularity_margin") {
      rows.emplace_back("smallest singularity margin", plain(v.get<double>()));
    } else if (key == "solve_time_ms" || key == "iterations") {
      for (const auto& [name, st] : v.items())
        rows.emplace_back((key == "iterations" ? "iterations, " : "solve time, ") + name, stats_text(st, key == "iterations" ? "" : "s"));
    } else if (key == "cycle_time_ms") {
      rows.emplace_back("cycle time", stats_text(v, "s"));
    } else if (key == "solver_steps") {
      for (const auto& [name, counts] : v.items()) {
        std::string t;
        for (const auto& [solver, n] : counts.items()) t += (t.empty() ? "" : ", ") + solver + " " + n.dump();
        rows.emplace_back("steps by solver, " + name, t);
      }
    } else if (key == "peak_memory_mb") {
      rows.emplace_back("peak memory", plain(v.get<double>(), "%.1f") + " MB");
    } else if (key == "dynamics" && v.is_object()) {
      rows.emplace_back("plant", v.value("plant", std::string()));
      rows.emplace_back("largest internal force", si(number(v, "max_internal_force"), "N"));
      std::string t;
      for (const auto& e : v["max_torque"]) t += (t.empty() ? "" : ", ") + si(e.get<double>(), "N m");
      rows.emplace_back("largest joint torque or base force, per agent", t);
      rows.emplace_back("samples with a saturated torque", v["saturated_samples"].dump());
      rows.emplace_back("largest grasp-constraint residual", plain(number(v, "max_position_residual"), "%.2g") + " (pose, m and rad), " +
                                                                 plain(number(v, "max_velocity_residual"), "%.2g") + " (velocity)");
      rows.emplace_back("energy balance error", v["energy_balance_error_j"].is_number() ? si(number(v, "energy_balance_error_j"), "J")
                                                                                        : "not measured (the linearized plant)");
    } else if (key == "failures") {
      std::string t;
      for (const auto& f : v) t += (t.empty() ? "" : ", ") + f.get<std::string>();
      rows.emplace_back("failures", t.empty() ? "none" : t);
    } else {  // counts (solver_failures, stops, ...) and whatever a later summary adds
      std::string label = key;
      std::replace(label.begin(), label.end(), '_', ' ');
      rows.emplace_back(label, v.is_string() ? v.get<std::string>() : v.dump());
    }
  }
  return rows;
}

std::string summary_table(const nlohmann::ordered_json& s) {
  std::ostringstream o;
  o << "<table>\n";
  for (const auto& [label, text] : summary_rows(s)) o << "<tr><th>" << xml_escape(label) << "</th><td>" << xml_escape(text) << "</td></tr>\n";
  o << "</table>\n<p class=\"note\">summary.json has every number unrounded.</p>\n";
  return o.str();
}

// One line at the top: did the team carry the object to its goal, and if not, what failed.
std::string verdict(const nlohmann::ordered_json& s) {
  std::vector<std::string> failures;
  if (s.contains("failures"))
    for (const auto& f : s["failures"]) failures.push_back(f.get<std::string>());
  std::string text;
  const auto& err = s.value("final_object_error", nlohmann::ordered_json::object());
  if (s.value("converged", false))
    text = "Converged at " + plain(number(s, "converged_at_s"), "%.4g") + " s";
  else
    text = "Not converged: the object " + si(number(err, "position"), "m") + " and " + si(number(err, "angle"), "rad") +
           " from its goal at " + plain(number(s, "sim_time_s"), "%.4g") + " s";
  if (s.contains("min_obstacle_clearance") && s["min_obstacle_clearance"].is_number()) {
    const double c = s["min_obstacle_clearance"].get<double>();
    text += c >= 0 ? "; " + si(c, "m") + " clear of the obstacles" : "; collision: " + si(-c, "m") + " into an obstacle";
  }
  for (const auto& f : failures)
    if (f != "not converged" && f != "collision") text += "; " + f;
  if (failures.empty()) text += "; no bound violated, no solver failure";
  return "<p class=\"verdict " + std::string(failures.empty() ? "ok" : "fail") + "\">" + xml_escape(text) + "</p>\n";
}

// A run through the devices: the device path's latencies, then the drivers' counters, an actuator a column.
std::string device_path_tables(const nlohmann::ordered_json& s) {
  const auto it = s.find("device_path");
  if (it == s.end() || !it->is_object()) return "";
  const auto& d = *it;
  std::ostringstream o;
  o << "<h2>Device path</h2>\n<table>\n<tr><th></th><th>median</th><th>p90</th><th>max</th></tr>\n";
  for (const char* key : {"frame_to_state_ms", "command_to_wire_ms"})
    if (d.contains(key) && d[key].is_object())
      o << "<tr><th>" << key << "</th><td>" << d[key].value("median", 0.0) << "</td><td>" << d[key].value("p90", 0.0) << "</td><td>"
        << d[key].value("max", 0.0) << "</td></tr>\n";
  o << "</table>\n";
  if (d.contains("counters") && d["counters"].is_object() && !d["counters"].empty()) {
    o << "<table>\n<tr><th>counter</th>";
    for (const auto& [name, c] : d["counters"].items()) o << "<th>" << xml_escape(name) << "</th>";
    o << "</tr>\n";
    for (const auto& [counter, value] : d["counters"].begin().value().items()) {
      o << "<tr><th>" << xml_escape(counter) << "</th>";
      for (const auto& [name, c] : d["counters"].items()) o << "<td>" << (c.contains(counter) ? c[counter].dump() : "") << "</td>";
      o << "</tr>\n";
      (void)value;
    }
    o << "</table>\n";
  }
  if (!d.value("fault", std::string()).empty())
    o << "<p>Injected fault: " << xml_escape(d.value("fault", std::string())) << "; its Stop after " << d.value("fault_to_stop_s", -1.0)
      << " s; the robots at rest after the Stop: " << xml_escape(d["at_rest_after_stop_s"].dump()) << " s</p>\n";
  return o.str();
}

const char* kStyle =
    "<style>body{font-family:sans-serif;margin:2em;max-width:1400px}figure{display:inline-block;margin:0.5em;"
    "vertical-align:top}figcaption{font-size:12px;color:#444}table{border-collapse:collapse}"
    "th,td{border:1px solid #ccc;padding:2px 8px;text-align:left;font-size:13px}th{background:#f4f4f4}"
    ".verdict{font-size:18px;font-weight:bold;padding:0.4em 0.8em;border-radius:4px}.ok{background:#e3f4e1;color:#1d5e1a}"
    ".fail{background:#fbe3e3;color:#8a1c1c}.note{font-size:12px;color:#666}</style>\n";

std::string html_page(const std::string& title, const std::string& body) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>" + xml_escape(title) +
         "</title>\n" + kStyle + "</head>\n<body>\n<h1>" + xml_escape(title) + "</h1>\n" + body + "</body>\n</html>\n";
}

std::vector<double> all_values_of(const Series2D& s, const std::string& suffix) {
  std::vector<double> out;
  for (const auto& name : s.names())
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      for (double v : s.column(name))
        if (std::isfinite(v)) out.push_back(v);
  return out;
}

// The top view's frames: each base a square turned by its yaw, each arm a line from the base to its end
// effector (the arm moves in the base's y-z plane, so seen from above it is a line), the object the line or
// polygon through the grasps with its bounding circle, the obstacles' horizontal extent, the goal.
std::string top_view(const Run& r) {
  const Series2D& s = r.series;
  const auto models = r.scenario.agent_models();
  const auto& t = s.column("t_s");
  const std::size_t stride = std::max<std::size_t>(1, (t.size() + kTopViewFrames - 1) / kTopViewFrames);
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < t.size(); k += stride) rows.push_back(k);
  if (!t.empty() && rows.back() != t.size() - 1) rows.push_back(t.size() - 1);
  TopView view;
  view.title = "Top view: " + r.scenario.name;
  for (std::size_t k : rows) view.times.push_back(t[k]);
  MovingPolygon object{"object, through the grasps", {}, "#222", "none", 4.0};
  MovingPolygon bound{"its bounding circle", {}, "#888", "none", 1.0};
  std::vector<MovingPolygon> bases, arms;
  for (std::size_t i = 0; i < r.scenario.agents.size(); ++i) {
    const auto& a = r.scenario.agents[i];
    const char* color = kAgentColors[i % (sizeof kAgentColors / sizeof *kAgentColors)];
    bases.push_back({"agent " + std::to_string(a.id) + (a.priority == 1 ? " (leader)" : ""), {}, color, color, 1.5});
    arms.push_back({"", {}, color, "none", 3.0});
  }
  for (std::size_t k : rows) {
    std::vector<std::array<double, 2>> grasps;
    for (std::size_t i = 0; i < r.scenario.agents.size(); ++i) {
      const auto& a = r.scenario.agents[i];
      const std::string p = agent_prefix(a.id);
      Eigen::VectorXd q(a.dof());
      q(0) = s.column(p + "_xB_m")[k];
      q(1) = s.column(p + "_yB_m")[k];
      q(2) = s.column(p + "_psiB_rad")[k];
      for (int j = 0; j < models[i].links(); ++j) q(3 + j) = s.column(p + "_a" + std::to_string(j + 1) + "_rad")[k];
      if (!q.allFinite()) q.setZero();
      double reach = 0.0;
      for (double l : models[i].link_lengths_m()) reach += l;
      const double half = 0.5 * std::clamp(0.3 * reach, kSmallestBaseDrawn_m, kLargestBaseDrawn_m), c = std::cos(q(2)), sn = std::sin(q(2));
      std::vector<std::array<double, 2>> square;
      for (const auto& [u, v] : {std::pair{1.0, 1.0}, {-1.0, 1.0}, {-1.0, -1.0}, {1.0, -1.0}})
        square.push_back({q(0) + half * (c * u - sn * v), q(1) + half * (sn * u + c * v)});
      bases[i].frames.push_back(square);
      const Eigen::Vector3d ee = models[i].end_effector_position(q);
      arms[i].frames.push_back({{q(0), q(1)}, {ee.x(), ee.y()}});
      grasps.push_back({ee.x(), ee.y()});
    }
    object.frames.push_back(grasps);
    std::vector<std::array<double, 2>> circle;
    const double ox = s.column("obj_x_m")[k], oy = s.column("obj_y_m")[k], rad = r.scenario.object.bounding_radius_m;
    for (int m = 0; m < 24; ++m) circle.push_back({ox + rad * std::cos(m * M_PI / 12), oy + rad * std::sin(m * M_PI / 12)});
    bound.frames.push_back(circle);
    view.trail.push_back({ox, oy});
  }
  for (auto& b : bases) view.shapes.push_back(std::move(b));
  for (auto& a : arms) view.shapes.push_back(std::move(a));
  view.shapes.push_back(std::move(object));
  view.shapes.push_back(std::move(bound));
  const auto goal = object_goal(r);
  const double g = 0.5 * std::max(0.05, r.scenario.object.bounding_radius_m);
  view.shapes.push_back({"object's goal", {{{goal[0] + g, goal[1]}, {goal[0], goal[1] + g}, {goal[0] - g, goal[1]}, {goal[0], goal[1] - g}}}, "#2ca02c", "#2ca02c", 1.0});
  for (const auto& o : r.scenario.obstacles) {
    const double extent = std::max(o.semi_axes_m.x(), o.semi_axes_m.y());
    view.circles.push_back({o.center_m.x(), o.center_m.y(), extent, "#555", "#999", false});
    view.circles.push_back({o.center_m.x(), o.center_m.y(), extent + r.scenario.object.bounding_radius_m, "#777", "none", true});
  }
  view.notes = {"grey: obstacles, seen from above", "  (the object may pass under them)", "dashed: grown by the object's bound",
                "faint: the object's path"};
  const double run_s = t.empty() ? 1.0 : t.back() - t.front();
  return top_view_svg(view, std::clamp(run_s, kShortestLoop_s, kLongestLoop_s));
}

}  // namespace

Series2D Series2D::read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("report: cannot read " + path);
  Series2D s;
  std::string line;
  if (!std::getline(in, line)) throw Error("report: " + path + " is empty");
  s.names_ = split_csv_line(line);
  for (std::size_t i = 0; i < s.names_.size(); ++i) s.index_[s.names_[i]] = i;
  s.columns_.resize(s.names_.size());
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const auto cells = split_csv_line(line);
    if (cells.size() != s.names_.size())
      throw Error("report: " + path + " line " + std::to_string(line_no) + " has " + std::to_string(cells.size()) +
                  " cells, the header " + std::to_string(s.names_.size()));
    for (std::size_t i = 0; i < cells.size(); ++i) {
      char* end = nullptr;
      const double v = std::strtod(cells[i].c_str(), &end);
      s.columns_[i].push_back(end != cells[i].c_str() && *end == 0 ? v : kNaN);
    }
    ++s.rows_;
  }
  return s;
}

const std::vector<double>& Series2D::column(const std::string& name) const {
  const auto it = index_.find(name);
  if (it == index_.end()) throw Error("report: the series has no column '" + name + "'");
  return columns_[it->second];
}

ReportResult write_report(const std::string& run_dir) {
  const Run r = load_run(run_dir);
  const Series2D& s = r.series;
  const auto& t = s.column("t_s");
  FigureWriter fw(run_dir);
  const auto goal = object_goal(r);
  const char* pose_names[] = {"x", "y", "z", "roll", "yaw"};
  const char* pose_cols[] = {"_obj_x_m", "_obj_y_m", "_obj_z_m", "_obj_roll_rad", "_obj_yaw_rad"};
  fw.add("top_view", "The team carrying the object, seen from above (plays by itself; bases as squares not to scale, arms as lines to the grasps)",
         top_view(r));

  // errors of the object (thesis 5.12c / 5.13c)
  LinePlot obj_pos("Object position error", "t (s)", "m"), obj_ang("Object orientation error", "t (s)", "rad");
  for (int c = 0; c < 5; ++c) {
    const std::string col = std::string("obj") + (pose_cols[c] + 4);
    (c < 3 ? obj_pos : obj_ang).add({std::string(pose_names[c]) + " - goal", t, minus(s.column(col), goal[c]), false});
  }
  obj_pos.add_reference({"goal tolerance", r.scenario.goal_tolerance.position_m});
  obj_pos.add_reference({"-tolerance", -r.scenario.goal_tolerance.position_m});
  fw.add("object_position_error", "Errors of the object's position (mean of the agents' implied poses)", obj_pos.svg());
  fw.add("object_orientation_error", "Errors of the object's orientation", obj_ang.svg());

  // the object pose as each agent computes it (thesis 5.22 / 6.25)
  LinePlot by_agent_pos("Object position as each agent computes it", "t (s)", "m");
  LinePlot by_agent_ang("Object orientation as each agent computes it", "t (s)", "rad");
  for (const auto& a : r.scenario.agents)
    for (int c = 0; c < 5; ++c)
      (c < 3 ? by_agent_pos : by_agent_ang)
          .add({"agent " + std::to_string(a.id) + " " + pose_names[c], t, s.column(agent_prefix(a.id) + pose_cols[c]), a.priority != 1});
  fw.add("object_pose_by_agent_position", "The object's position implied by each agent's state (dashed: followers)", by_agent_pos.svg());
  fw.add("object_pose_by_agent_orientation", "The object's orientation implied by each agent's state", by_agent_ang.svg());

  // per agent: errors, states, inputs with their bounds (thesis 5.12-5.16, 5.18-5.24); dynamic: velocities, torques
  const bool object_input = r.scenario.model == scenario::Model::dynamic && r.scenario.scheme == scenario::Scheme::cnmpc;
  for (const auto& a : r.scenario.agents) {
    const std::string p = agent_prefix(a.id);
    const int links = static_cast<int>(a.links_m.size());
    std::vector<std::string> joint = {"xB_m", "yB_m", "psiB_rad"};
    for (int j = 0; j < links; ++j) joint.push_back("a" + std::to_string(j + 1) + "_rad");
    LinePlot pos_err("Agent " + std::to_string(a.id) + ": position errors", "t (s)", "m");
    LinePlot ang_err("Agent " + std::to_string(a.id) + ": orientation errors", "t (s)", "rad");
    LinePlot states("Agent " + std::to_string(a.id) + ": states", "t (s)", "m, rad");
    for (int j = 0; j < a.dof(); ++j) {
      const auto& col = s.column(p + "_" + joint[j]);
      (j < model::kBasePositions ? pos_err : ang_err).add({joint[j] + " - goal", t, minus(col, a.goal(j)), false});
      states.add({joint[j], t, col, false});
    }
    fw.add(p + "_position_error", "Agent " + std::to_string(a.id) + ": errors of the base position", pos_err.svg());
    fw.add(p + "_orientation_error", "Agent " + std::to_string(a.id) + ": errors of the base yaw and the joints", ang_err.svg());
    fw.add(p + "_states", "Agent " + std::to_string(a.id) + ": states", states.svg());
    if (!object_input) {
      const bool dynamic = r.scenario.model == scenario::Model::dynamic;
      LinePlot inputs("Agent " + std::to_string(a.id) + (dynamic ? ": joint accelerations" : ": applied inputs") + " and their bounds", "t (s)",
                      dynamic ? "m/s^2, rad/s^2" : "m/s, rad/s");
      std::vector<double> bounds;
      for (int j = 0; j < a.dof(); ++j) {
        inputs.add({"u" + std::to_string(j) + " (" + joint[j].substr(0, joint[j].find('_')) + ")", t, s.column(p + "_u" + std::to_string(j)), false});
        for (double b : {a.input_min(j), a.input_max(j)})
          if (std::isfinite(b) && std::find(bounds.begin(), bounds.end(), b) == bounds.end()) bounds.push_back(b);
      }
      add_bounds(inputs, bounds);
      fw.add(p + "_inputs", "Agent " + std::to_string(a.id) + (dynamic ? ": the NMPC's joint-space accelerations" : ": joint-space inputs") +
                                " with their bounds (dashed)", inputs.svg());
    }
    if (r.scenario.model == scenario::Model::dynamic) {
      LinePlot rates("Agent " + std::to_string(a.id) + ": joint velocities", "t (s)", "m/s, rad/s");
      LinePlot torques("Agent " + std::to_string(a.id) + ": base forces and joint torques", "t (s)", "N, N m");
      for (const auto& [c, label] : {std::pair{"vxB_m_s", "xB' (m/s)"}, {"vyB_m_s", "yB' (m/s)"}, {"vpsiB_rad_s", "psiB' (rad/s)"}})
        rates.add({label, t, s.column(p + "_" + c), false});
      for (int j = 0; j < links; ++j)
        rates.add({"a" + std::to_string(j + 1) + "' (rad/s)", t, s.column(p + "_va" + std::to_string(j + 1) + "_rad_s"), false});
      for (const auto& [c, label] : {std::pair{"fx_n", "base fx (N)"}, {"fy_n", "base fy (N)"}, {"mz_nm", "base mz (N m)"}})
        torques.add({label, t, s.column(p + "_" + c), false});
      for (int j = 0; j < links; ++j)
        torques.add({"tau" + std::to_string(j + 1) + " (N m)", t, s.column(p + "_tau" + std::to_string(j + 1) + "_nm"), false});
      if (a.dynamics) {
        std::vector<double> bounds;
        for (int j = 0; j < a.dof(); ++j)
          for (double b : {a.dynamics->torque_min(j), a.dynamics->torque_max(j)})
            if (std::isfinite(b) && std::find(bounds.begin(), bounds.end(), b) == bounds.end()) bounds.push_back(b);
        add_bounds(torques, bounds);
      }
      fw.add(p + "_velocities", "Agent " + std::to_string(a.id) + ": joint velocities (the plant's)", rates.svg());
      fw.add(p + "_torques", "Agent " + std::to_string(a.id) + ": the torque law's output, base forces and joint torques, with the limits (dashed)",
             torques.svg());
    }
  }
  if (object_input) {  // the dynamic CNMPC's input: the object's acceleration
    LinePlot inputs("Object acceleration (the CNMPC's input) and its bounds", "t (s)", "m/s^2, rad/s^2");
    const auto& first = r.scenario.agents.front();
    std::vector<double> bounds;
    for (int c = 0; c < 5; ++c) {
      inputs.add({std::string("u ") + pose_names[c], t, s.column(agent_prefix(first.id) + "_u" + std::to_string(c)), false});
      for (double b : {r.scenario.cnmpc->input_min(c), r.scenario.cnmpc->input_max(c)})
        if (std::isfinite(b) && std::find(bounds.begin(), bounds.end(), b) == bounds.end()) bounds.push_back(b);
    }
    add_bounds(inputs, bounds);
    fw.add("object_acceleration_input", "The CNMPC's input, the object's acceleration, with its bounds (dashed)", inputs.svg());
  }
  if (r.scenario.model == scenario::Model::dynamic) {
    LinePlot velocity("Object velocity", "t (s)", "m/s, rad/s");
    for (const char* c : {"obj_vx_m_s", "obj_vy_m_s", "obj_vz_m_s", "obj_vroll_rad_s", "obj_vyaw_rad_s"}) velocity.add({c + 4, t, s.column(c), false});
    fw.add("object_velocity", "The object's velocity (the plant's state)", velocity.svg());
    LinePlot internal("Internal force", "t (s)", "N");
    internal.add({"|internal wrench|", t, s.column("internal_force"), false});
    fw.add("internal_force", "The size of the internal wrench the grasps carry (the squeeze; zero with exact load sharing)", internal.svg());
    LinePlot energy("Energy", "t (s)", "J");
    energy.add({"kinetic + potential", t, s.column("energy_j"), false});
    energy.add({"work of the torques and the damping", t, s.column("work_j"), true});
    fw.add("energy", "The team's and the object's energy against the work done on them (full plant: they differ by the energy balance error)",
           energy.svg());
    LinePlot residual("Grasp-constraint residual", "t (s)", "m, rad; m/s, rad/s");
    residual.add({"pose", t, s.column("grasp_residual_position"), false});
    residual.add({"velocity", t, s.column("grasp_residual_velocity"), true});
    fw.add("grasp_residual", "How far the plant's state is off the grasp constraints (the projection holds it near zero)", residual.svg());
  }

  // obstacle function (thesis 5.17 / 5.25), grasp error, singularity margin
  if (!r.scenario.obstacles.empty()) {
    LinePlot obstacle("Obstacle clearance", "t (s)", "m");
    for (std::size_t o = 0; o < r.scenario.obstacles.size(); ++o)
      obstacle.add({"obstacle " + std::to_string(o), t, s.column("obstacle" + std::to_string(o) + "_clearance_m"), false});
    obstacle.add_reference({"contact (0)", 0.0});
    fw.add("obstacle_function", "Clearance between the object's bounding sphere and each obstacle, smallest over the agents' implied poses", obstacle.svg());
  }
  LinePlot grasp("Grasp error", "t (s)", "m, rad");
  grasp.add({"position (m)", t, s.column("grasp_error_position_m"), false});
  grasp.add({"angle (rad)", t, s.column("grasp_error_angle_rad"), true});
  if (r.scenario.coupling_tolerance && r.scenario.scheme == scenario::Scheme::dnmpc)
    grasp.add_reference({"coupling bound (m)", r.scenario.coupling_tolerance->position_m});
  fw.add("grasp_error", "Largest spread between the agents' implied object poses (componentwise)", grasp.svg());
  LinePlot margin("Singularity margin", "t (s)", "|sin a2| equivalent");
  for (const auto& a : r.scenario.agents) margin.add({"agent " + std::to_string(a.id), t, s.column(agent_prefix(a.id) + "_singularity_margin"), false});
  fw.add("singularity_margin", "Each arm's singularity margin sqrt(det(Ja Ja^T)) / (l1 l2)", margin.svg());

  // the object's path in 3-D with the obstacles (thesis 6.20 / 6.29)
  std::vector<Path3> paths;
  for (const auto& a : r.scenario.agents) {
    const std::string p = agent_prefix(a.id);
    paths.push_back({"agent " + std::to_string(a.id) + "'s object", s.column(p + "_obj_x_m"), s.column(p + "_obj_y_m"), s.column(p + "_obj_z_m")});
  }
  std::vector<Sphere3> spheres;
  for (const auto& o : r.scenario.obstacles)
    spheres.push_back({o.center_m.x(), o.center_m.y(), o.center_m.z(), o.semi_axes_m.maxCoeff() + r.scenario.object.bounding_radius_m});
  fw.add("object_path_3d", "The object's path around the obstacle (isometric view; the sphere is the obstacle grown by the object's bound)",
         path3d_svg("Object path", paths, spheres));
  // the same from the side (x-z), where the dip under the obstacle shows
  LinePlot side("Object path, side view", "x (m)", "z (m)");
  side.set_equal_aspect(true);
  for (const auto& path : paths) side.add({path.label, path.x, path.z, false});
  for (const auto& sp : spheres) {
    std::vector<double> cx, cz;
    for (int k = 0; k <= 72; ++k) {
      cx.push_back(sp.x + sp.radius * std::cos(k * M_PI / 36));
      cz.push_back(sp.z + sp.radius * std::sin(k * M_PI / 36));
    }
    side.add({"obstacle + bound", cx, cz, true});
  }
  fw.add("object_path_side", "The object's path seen along y, with the obstacle grown by the object's bound (dashed)", side.svg());

  // solver and cycle time
  fw.add("solve_time_histogram", "Solve times of every controller", histogram_svg("Solve time", "ms", all_values_of(s, "_solve_ms")));
  std::vector<double> cycle;
  for (double v : s.column("cycle_ms"))
    if (std::isfinite(v) && v > 0) cycle.push_back(v);
  fw.add("cycle_time_histogram", "Cycle times (states published -> last command received)", histogram_svg("Cycle time", "ms", cycle));

  const std::string body = verdict(r.summary) + "<h2>Summary</h2>\n" + summary_table(r.summary) + device_path_tables(r.summary) + "<h2>Figures</h2>\n" +
                           fw.html_body();
  fw.result.html_path = run_dir + "/report.html";
  write_text_file(fw.result.html_path, html_page("coop run: " + r.scenario.name, body));
  return fw.result;
}

ReportResult write_comparison(const std::vector<std::string>& run_dirs, const std::string& out_dir) {
  if (run_dirs.empty()) throw Error("compare: no runs given");
  std::vector<Run> runs;
  for (const auto& d : run_dirs) runs.push_back(load_run(d));
  fs::create_directories(out_dir);
  FigureWriter fw(out_dir);
  // the table: one column per run, the rows of the first run's summary and then any only a later run has
  std::vector<std::vector<std::pair<std::string, std::string>>> rows;
  std::vector<std::string> labels;
  for (const auto& r : runs) {
    rows.push_back(summary_rows(r.summary));
    for (const auto& [label, text] : rows.back())
      if (std::find(labels.begin(), labels.end(), label) == labels.end()) labels.push_back(label);
  }
  std::ostringstream table;
  table << "<table>\n<tr><th></th>";
  for (const auto& r : runs) table << "<th>" << xml_escape(r.label) << "</th>";
  table << "</tr>\n";
  for (const auto& label : labels) {
    table << "<tr><th>" << xml_escape(label) << "</th>";
    for (const auto& run_rows : rows) {
      std::string text;
      for (const auto& [l, t] : run_rows)
        if (l == label) text += (text.empty() ? "" : "; ") + t;
      table << "<td>" << xml_escape(text) << "</td>";
    }
    table << "</tr>\n";
  }
  table << "</table>\n";
  LinePlot err("Object position error", "t (s)", "m"), clearance("Obstacle clearance", "t (s)", "m");
  std::vector<Path3> paths;
  for (const auto& r : runs) {
    const auto goal = object_goal(r);
    const auto& t = r.series.column("t_s");
    std::vector<double> e(t.size());
    for (std::size_t k = 0; k < t.size(); ++k)
      e[k] = std::hypot(r.series.column("obj_x_m")[k] - goal[0], r.series.column("obj_y_m")[k] - goal[1],
                        r.series.column("obj_z_m")[k] - goal[2]);
    err.add({r.label, t, e, false});
    if (r.series.has("obstacle0_clearance_m")) clearance.add({r.label, t, r.series.column("obstacle0_clearance_m"), false});
    paths.push_back({r.label, r.series.column("obj_x_m"), r.series.column("obj_y_m"), r.series.column("obj_z_m")});
  }
  clearance.add_reference({"contact (0)", 0.0});
  std::vector<Sphere3> spheres;
  for (const auto& o : runs.front().scenario.obstacles)
    spheres.push_back({o.center_m.x(), o.center_m.y(), o.center_m.z(), o.semi_axes_m.maxCoeff() + runs.front().scenario.object.bounding_radius_m});
  fw.add("compare_object_error", "Distance of the object from its goal", err.svg(760, 340));
  fw.add("compare_obstacle_clearance", "Clearance to the first obstacle", clearance.svg(760, 340));
  fw.add("compare_object_path_3d", "The object's paths (obstacles of the first run)", path3d_svg("Object paths", paths, spheres, 760, 480));
  fw.result.html_path = out_dir + "/compare.html";
  write_text_file(fw.result.html_path, html_page("coop compare", "<h2>Summary</h2>\n" + table.str() + "<h2>Figures</h2>\n" + fw.html_body()));
  return fw.result;
}

}  // namespace coop::report
