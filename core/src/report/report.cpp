#include "coop/report/report.hpp"

#include <cmath>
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

std::string summary_table(const nlohmann::ordered_json& s) {
  std::ostringstream o;
  o << "<table>\n";
  for (const auto& [key, value] : s.items()) {
    if (key == "device_path") continue;  // its own table
    std::string text = value.is_string() ? value.get<std::string>() : value.dump();
    o << "<tr><th>" << xml_escape(key) << "</th><td>" << xml_escape(text) << "</td></tr>\n";
  }
  o << "</table>\n";
  return o.str();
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
    "th,td{border:1px solid #ccc;padding:2px 8px;text-align:left;font-size:13px}th{background:#f4f4f4}</style>\n";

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

  // per agent: errors, states, inputs with their bounds (thesis 5.12-5.16, 5.18-5.24)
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
      (j < 2 ? pos_err : ang_err).add({joint[j] + " - goal", t, minus(col, a.goal(j)), false});
      states.add({joint[j], t, col, false});
    }
    fw.add(p + "_position_error", "Agent " + std::to_string(a.id) + ": errors of the base position", pos_err.svg());
    fw.add(p + "_orientation_error", "Agent " + std::to_string(a.id) + ": errors of the base yaw and the joints", ang_err.svg());
    fw.add(p + "_states", "Agent " + std::to_string(a.id) + ": states", states.svg());
    LinePlot inputs("Agent " + std::to_string(a.id) + ": applied inputs and their bounds", "t (s)", "m/s, rad/s");
    std::vector<double> bounds;
    for (int j = 0; j < a.dof(); ++j) {
      inputs.add({"u" + std::to_string(j) + " (" + joint[j].substr(0, joint[j].find('_')) + ")", t, s.column(p + "_u" + std::to_string(j)), false});
      for (double b : {a.input_min(j), a.input_max(j)})
        if (std::isfinite(b) && std::find(bounds.begin(), bounds.end(), b) == bounds.end()) bounds.push_back(b);
    }
    for (double b : bounds) {
      std::ostringstream label;
      label << "bound " << b;
      inputs.add_reference({label.str(), b});
    }
    fw.add(p + "_inputs", "Agent " + std::to_string(a.id) + ": joint-space inputs with their bounds (dashed)", inputs.svg());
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

  const std::string body = "<h2>Summary</h2>\n" + summary_table(r.summary) + device_path_tables(r.summary) + "<h2>Figures</h2>\n" +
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
  // the table: one column per run
  std::vector<std::string> keys;
  for (const auto& [key, value] : runs.front().summary.items()) keys.push_back(key);
  std::ostringstream table;
  table << "<table>\n<tr><th></th>";
  for (const auto& r : runs) table << "<th>" << xml_escape(r.label) << "</th>";
  table << "</tr>\n";
  for (const auto& key : keys) {
    table << "<tr><th>" << xml_escape(key) << "</th>";
    for (const auto& r : runs) {
      const auto it = r.summary.find(key);
      const std::string text = it == r.summary.end() ? "" : it->is_string() ? it->get<std::string>() : it->dump();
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
