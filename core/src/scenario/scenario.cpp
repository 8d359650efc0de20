#include "coop/scenario/scenario.hpp"

#include "coop/core/limits.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "coop/model/dual2.hpp"
#include "coop/model/rotation.hpp"

namespace coop::scenario {
namespace {

constexpr std::size_t kMaxFileBytes = 1 << 20;  // a scenario is a few kB; anything past 1 MiB is not one
constexpr int kMaxFlowDepth = 32;
constexpr int kMaxLineIndent = 256;
using limits::kMaxAgents;
using limits::kMaxHorizon;
using limits::kMaxObstacles;
static_assert(limits::kMaxJoints == model::Dual2::kMaxInputs && limits::kBaseJoints == model::kBaseDof,
              "limits.hpp and the model's derivative storage disagree");
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string fmt_double(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// Checks done on the raw bytes before the YAML parser sees them: the parser recurses per nesting level
// and has no depth limit of its own, so absurd nesting must be refused here.
std::optional<std::string> raw_text_problem(const std::string& text) {
  if (text.size() > kMaxFileBytes)
    return "file is " + std::to_string(text.size()) + " bytes; a scenario must be under " + std::to_string(kMaxFileBytes);
  // UTF-8 and control characters
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      if (c < 0x20 && c != '\n' && c != '\r' && c != '\t')
        return "not a text file: control byte 0x" + [&] {
          std::ostringstream s;
          s << std::hex << static_cast<int>(c);
          return s.str();
        }() + " at offset " + std::to_string(i);
      if (c == 0x7f) return "not a text file: DEL byte at offset " + std::to_string(i);
      ++i;
      continue;
    }
    const int extra = (c >> 5) == 0x6 ? 1 : (c >> 4) == 0xe ? 2 : (c >> 3) == 0x1e ? 3 : -1;
    if (extra < 0 || i + static_cast<std::size_t>(extra) >= text.size())
      return "not a text file: invalid UTF-8 at offset " + std::to_string(i);
    for (int k = 1; k <= extra; ++k)
      if ((static_cast<unsigned char>(text[i + k]) >> 6) != 0x2)
        return "not a text file: invalid UTF-8 at offset " + std::to_string(i);
    i += extra + 1;
  }
  // flow nesting ([ {) outside quotes and comments, and block nesting (indentation and "- " runs)
  int depth = 0, line = 1;
  char quote = 0;
  bool comment = false, line_start = true;
  int lead = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      comment = false;
      line_start = true;
      lead = 0;
      continue;
    }
    if (line_start) {
      if (c == ' ' || c == '-' || c == '?' || c == '\t') {
        if (++lead > kMaxLineIndent)
          return "nesting too deep: line " + std::to_string(line) + " is indented more than " +
                 std::to_string(kMaxLineIndent) + " columns";
      } else {
        line_start = false;
      }
    }
    if (comment) continue;
    if (quote) {
      if (c == '\\' && quote == '"') {
        ++i;
      } else if (c == quote) {
        quote = 0;
      }
      continue;
    }
    if (c == '#' && (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t' || text[i - 1] == '\n')) {
      comment = true;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxFlowDepth)
        return "nesting too deep: more than " + std::to_string(kMaxFlowDepth) + " levels of [ or { at line " +
               std::to_string(line);
    } else if (c == ']' || c == '}') {
      depth = std::max(0, depth - 1);
    }
  }
  return std::nullopt;
}

// Reads a YAML tree into a Scenario, recording every problem instead of stopping at the first.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  void problem(const std::string& path, const std::string& message) { problems_.push_back({file_, path, message}); }
  std::vector<Problem>& problems() { return problems_; }
  bool ok() const { return problems_.empty(); }

  static std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }
  static std::string index(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

  // A map with only the allowed keys; `required` must be present. Returns false when `node` is no map.
  bool check_map(const YAML::Node& node, const std::string& path, const std::set<std::string>& allowed,
                 const std::set<std::string>& required) {
    if (!node.IsMap()) {
      problem(path, "expected a mapping, got " + kind(node));
      return false;
    }
    std::set<std::string> seen;
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) {
        problem(path, "keys must be plain names");
        continue;
      }
      const std::string key = kv.first.Scalar();
      if (!seen.insert(key).second) problem(join(path, key), "duplicate key");
      if (!allowed.count(key)) problem(join(path, key), "unknown key" + suggestion(key, allowed));
    }
    for (const auto& key : required)
      if (!seen.count(key)) problem(join(path, key), "missing required key");
    return true;
  }

  static std::string kind(const YAML::Node& node) {
    switch (node.Type()) {
      case YAML::NodeType::Null: return "nothing (null)";
      case YAML::NodeType::Scalar: return "the scalar '" + node.Scalar() + "'";
      case YAML::NodeType::Sequence: return "a list";
      case YAML::NodeType::Map: return "a mapping";
      default: return "an undefined node";
    }
  }

  std::optional<double> number(const YAML::Node& node, const std::string& path, bool allow_infinite = false) {
    if (!node.IsScalar() || node.Tag() == "!") {
      problem(path, "expected a number, got " + (node.IsScalar() ? "the quoted string '" + node.Scalar() + "'" : kind(node)));
      return std::nullopt;
    }
    const std::string& s = node.Scalar();
    double v = 0.0;
    static const std::set<std::string> pos_inf = {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"};
    static const std::set<std::string> neg_inf = {"-.inf", "-.Inf", "-.INF"};
    static const std::set<std::string> nan = {".nan", ".NaN", ".NAN"};
    if (pos_inf.count(s)) {
      v = kInf;
    } else if (neg_inf.count(s)) {
      v = -kInf;
    } else if (nan.count(s)) {
      problem(path, "NaN is not a value");
      return std::nullopt;
    } else {
      const bool plain_decimal = !s.empty() && s.find_first_not_of("0123456789+-.eE") == std::string::npos;
      char* end = nullptr;
      errno = 0;
      v = std::strtod(s.c_str(), &end);
      if (!plain_decimal || end != s.c_str() + s.size()) {
        problem(path, "expected a number, got '" + s + "'");
        return std::nullopt;
      }
      if (errno == ERANGE && std::isinf(v)) {
        problem(path, "number '" + s + "' is out of range");
        return std::nullopt;
      }
    }
    if (std::isinf(v) && !allow_infinite) {
      problem(path, "must be finite, got " + s);
      return std::nullopt;
    }
    return v;
  }

  std::optional<double> positive(const YAML::Node& node, const std::string& path) {
    auto v = number(node, path);
    if (v && !(*v > 0.0)) {
      problem(path, "must be > 0, got " + fmt_double(*v));
      return std::nullopt;
    }
    return v;
  }

  std::optional<double> non_negative(const YAML::Node& node, const std::string& path) {
    auto v = number(node, path);
    if (v && *v < 0.0) {
      problem(path, "must be >= 0, got " + fmt_double(*v));
      return std::nullopt;
    }
    return v;
  }

  std::optional<long long> integer(const YAML::Node& node, const std::string& path, long long lo, long long hi) {
    if (!node.IsScalar() || node.Tag() == "!") {
      problem(path, "expected an integer, got " + kind(node));
      return std::nullopt;
    }
    const std::string& s = node.Scalar();
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(s.c_str(), &end, 10);
    if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || s.find_first_not_of("0123456789+-") != std::string::npos) {
      problem(path, "expected an integer, got '" + s + "'");
      return std::nullopt;
    }
    if (v < lo || v > hi) {
      problem(path, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + s);
      return std::nullopt;
    }
    return v;
  }

  std::optional<std::string> text(const YAML::Node& node, const std::string& path) {
    if (!node.IsScalar() || node.Scalar().empty()) {
      problem(path, "expected a non-empty string, got " + kind(node));
      return std::nullopt;
    }
    return node.Scalar();
  }

  template <class Enum>
  std::optional<Enum> choice(const YAML::Node& node, const std::string& path,
                             const std::vector<std::pair<std::string, Enum>>& options) {
    auto s = text(node, path);
    if (!s) return std::nullopt;
    std::string names;
    for (const auto& [name, value] : options) {
      if (*s == name) return value;
      names += (names.empty() ? "" : " | ") + name;
    }
    problem(path, "must be one of " + names + ", got '" + *s + "'");
    return std::nullopt;
  }

  /// A list of numbers, of exactly `length` entries when length >= 0 (else 1 .. max_length).
  std::optional<Eigen::VectorXd> vector(const YAML::Node& node, const std::string& path, int length,
                                        bool allow_infinite = false, int max_length = 64) {
    if (!node.IsSequence()) {
      problem(path, "expected a list of numbers, got " + kind(node));
      return std::nullopt;
    }
    const int size = static_cast<int>(node.size());
    if (length >= 0 && size != length) {
      problem(path, "expected " + std::to_string(length) + " entries, got " + std::to_string(size));
      return std::nullopt;
    }
    if (length < 0 && (size < 1 || size > max_length)) {
      problem(path, "expected 1 to " + std::to_string(max_length) + " entries, got " + std::to_string(size));
      return std::nullopt;
    }
    Eigen::VectorXd out(size);
    bool good = true;
    for (int i = 0; i < size; ++i) {
      auto v = number(node[i], index(path, i), allow_infinite);
      if (v) {
        out(i) = *v;
      } else {
        good = false;
      }
    }
    if (!good) return std::nullopt;
    return out;
  }

  std::optional<Tolerance> tolerance(const YAML::Node& node, const std::string& path) {
    if (!check_map(node, path, {"position", "angle"}, {"position", "angle"})) return std::nullopt;
    auto p = positive(node["position"], join(path, "position"));
    auto a = positive(node["angle"], join(path, "angle"));
    if (!p || !a) return std::nullopt;
    return Tolerance{*p, *a};
  }

 private:
  static std::string suggestion(const std::string& key, const std::set<std::string>& allowed) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    (void)key;
    return " (allowed here: " + list + ")";
  }

  std::string file_;
  std::vector<Problem> problems_;
};

Eigen::VectorXd constant(int n, double v) { return Eigen::VectorXd::Constant(n, v); }

void read_agent(Reader& r, const YAML::Node& node, const std::string& path, const Scenario& sc, AgentSpec& agent,
                bool& good) {
  const bool dynamic = sc.model == Model::dynamic;
  const bool dnmpc = sc.scheme == Scheme::dnmpc;
  std::set<std::string> allowed = {"id",    "priority",  "links",     "grasp_offset", "grasp_rotation", "initial",
                                   "goal",  "state_min", "state_max", "input_min",    "input_max",      "bound"};
  std::set<std::string> required = {"id", "priority", "links", "grasp_offset", "grasp_rotation", "initial", "goal"};
  if (dnmpc) {
    allowed.insert({"Q", "P", "R"});
    required.insert({"Q", "P", "R"});
  }
  if (dynamic) {
    allowed.insert({"base_mass", "base_inertia", "link_masses", "load_share"});
    required.insert({"base_mass", "base_inertia", "link_masses", "load_share"});
  }
  if (!r.check_map(node, path, allowed, required)) {
    good = false;
    return;
  }
  const std::size_t before = r.problems().size();
  auto at = [&](const char* key) { return Reader::join(path, key); };
  if (node["id"]) {
    if (auto v = r.integer(node["id"], at("id"), 0, std::numeric_limits<std::int32_t>::max())) agent.id = static_cast<int>(*v);
  }
  if (node["priority"]) {
    if (auto v = r.integer(node["priority"], at("priority"), 1, kMaxAgents)) agent.priority = static_cast<int>(*v);
  }
  if (node["links"]) {
    if (auto v = r.vector(node["links"], at("links"), -1, false, limits::kMaxLinksDnmpc)) {
      for (int j = 0; j < v->size(); ++j)
        if (!((*v)(j) > 0.0)) r.problem(Reader::index(at("links"), j), "link length must be > 0, got " + fmt_double((*v)(j)));
      agent.links_m.assign(v->data(), v->data() + v->size());
    }
  }
  if (node["grasp_offset"])
    if (auto v = r.vector(node["grasp_offset"], at("grasp_offset"), 3)) agent.grasp_offset_m = *v;
  if (node["grasp_rotation"])
    if (auto v = r.vector(node["grasp_rotation"], at("grasp_rotation"), 3)) agent.grasp_rotation_rpy_rad = *v;
  if (r.problems().size() != before || agent.links_m.empty()) {
    good = false;
    return;  // the lengths of everything else depend on the links
  }
  const int n = agent.dof();
  const int state_len = dynamic && dnmpc ? 2 * n : n;  // dynamic DNMPC weighs [q, qdot]
  auto read_or = [&](const char* key, int len, bool inf, Eigen::VectorXd fallback) -> Eigen::VectorXd {
    if (!node[key]) return fallback;
    auto v = r.vector(node[key], at(key), len, inf);
    return v ? *v : fallback;
  };
  agent.initial = read_or("initial", n, false, constant(n, 0.0));
  agent.goal = read_or("goal", n, false, constant(n, 0.0));
  agent.state_min = read_or("state_min", n, true, constant(n, -kInf));
  agent.state_max = read_or("state_max", n, true, constant(n, kInf));
  agent.input_min = read_or("input_min", n, true, constant(n, -kInf));
  agent.input_max = read_or("input_max", n, true, constant(n, kInf));
  if (dnmpc) {
    agent.Q = read_or("Q", state_len, false, Eigen::VectorXd());
    agent.P = read_or("P", state_len, false, Eigen::VectorXd());
    agent.R = read_or("R", n, false, Eigen::VectorXd());
    for (const char* key : {"Q", "P", "R"}) {
      const Eigen::VectorXd& w = key[0] == 'Q' ? agent.Q : key[0] == 'P' ? agent.P : agent.R;
      for (int i = 0; i < w.size(); ++i)
        if (w(i) < 0.0) r.problem(Reader::index(at(key), i), "weight must be >= 0, got " + fmt_double(w(i)));
    }
  }
  if (node["bound"]) {
    const YAML::Node b = node["bound"];
    if (r.check_map(b, at("bound"), {"center_offset", "semi_axes"}, {"center_offset", "semi_axes"})) {
      auto off = r.vector(b["center_offset"], Reader::join(at("bound"), "center_offset"), 3);
      auto ax = r.vector(b["semi_axes"], Reader::join(at("bound"), "semi_axes"), 3);
      if (ax && !(ax->array() > 0.0).all()) r.problem(Reader::join(at("bound"), "semi_axes"), "semi-axes must be > 0");
      if (off && ax) agent.bound = model::AgentBound{*off, *ax};
    }
  }
  if (dynamic) {
    AgentDynamics d;
    if (auto v = r.positive(node["base_mass"], at("base_mass"))) d.base_mass_kg = *v;
    if (auto v = r.positive(node["base_inertia"], at("base_inertia"))) d.base_inertia_kgm2 = *v;
    if (auto v = r.vector(node["link_masses"], at("link_masses"), static_cast<int>(agent.links_m.size()))) {
      for (int j = 0; j < v->size(); ++j)
        if (!((*v)(j) > 0.0)) r.problem(Reader::index(at("link_masses"), j), "mass must be > 0");
      d.link_masses_kg.assign(v->data(), v->data() + v->size());
    }
    if (auto v = r.number(node["load_share"], at("load_share"))) {
      if (*v < 0.0 || *v > 1.0) r.problem(at("load_share"), "must be in [0, 1], got " + fmt_double(*v));
      d.load_share = *v;
    }
    agent.dynamics = d;
  }
  // bounds: min <= max, and the initial and goal states inside them
  auto check_bounds = [&](const char* lo_key, const char* hi_key, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
    for (int i = 0; i < lo.size(); ++i)
      if (lo(i) > hi(i))
        r.problem(Reader::index(at(lo_key), i), fmt_double(lo(i)) + " is above " + hi_key + "[" + std::to_string(i) +
                                                    "] = " + fmt_double(hi(i)));
  };
  check_bounds("state_min", "state_max", agent.state_min, agent.state_max);
  check_bounds("input_min", "input_max", agent.input_min, agent.input_max);
  for (const char* key : {"initial", "goal"}) {
    const Eigen::VectorXd& q = key[0] == 'i' ? agent.initial : agent.goal;
    for (int i = 0; i < n; ++i)
      if (q(i) < agent.state_min(i) || q(i) > agent.state_max(i))
        r.problem(Reader::index(at(key), i), fmt_double(q(i)) + " is outside the state bounds [" +
                                                 fmt_double(agent.state_min(i)) + ", " + fmt_double(agent.state_max(i)) + "]");
  }
  try {
    (void)agent.model();
  } catch (const Error& e) {
    r.problem(at("grasp_rotation"), e.what());
  }
  if (r.problems().size() != before) good = false;
}

std::optional<model::Ellipsoid> read_obstacle(Reader& r, const YAML::Node& node, const std::string& path) {
  if (!r.check_map(node, path, {"center", "radius", "semi_axes"}, {"center"})) return std::nullopt;
  const bool has_radius = static_cast<bool>(node["radius"]), has_axes = static_cast<bool>(node["semi_axes"]);
  if (has_radius == has_axes) {
    r.problem(path, "give exactly one of radius (sphere) or semi_axes (ellipsoid)");
    return std::nullopt;
  }
  auto c = r.vector(node["center"], Reader::join(path, "center"), 3);
  model::Ellipsoid e;
  if (has_radius) {
    auto rad = r.positive(node["radius"], Reader::join(path, "radius"));
    if (!c || !rad) return std::nullopt;
    return model::Ellipsoid::sphere(*c, *rad);
  }
  auto ax = r.vector(node["semi_axes"], Reader::join(path, "semi_axes"), 3);
  if (ax && !(ax->array() > 0.0).all()) {
    r.problem(Reader::join(path, "semi_axes"), "semi-axes must be > 0");
    return std::nullopt;
  }
  if (!c || !ax) return std::nullopt;
  e.center_m = *c;
  e.semi_axes_m = *ax;
  return e;
}

double pose_angle_gap(const model::Pose5& a, const model::Pose5& b) {
  return std::max(std::abs(model::wrap_angle(a(3) - b(3))), std::abs(model::wrap_angle(a(4) - b(4))));
}

// Cross-checks once every part has been read: priorities, agreement of the grasps, obstacles.
void check_team(Reader& r, const Scenario& sc) {
  const int n_agents = static_cast<int>(sc.agents.size());
  std::set<int> ids, priorities;
  for (int i = 0; i < n_agents; ++i) {
    const std::string path = Reader::index("agents", i);
    if (!ids.insert(sc.agents[i].id).second) r.problem(path + ".id", "duplicate agent id " + std::to_string(sc.agents[i].id));
    if (!priorities.insert(sc.agents[i].priority).second)
      r.problem(path + ".priority", "duplicate priority " + std::to_string(sc.agents[i].priority));
    else if (sc.agents[i].priority > n_agents)
      r.problem(path + ".priority", "priorities must be a permutation of 1.." + std::to_string(n_agents) + ", got " +
                                        std::to_string(sc.agents[i].priority));
  }
  const Tolerance agree = sc.coupling_tolerance.value_or(sc.goal_tolerance);
  const std::string agree_name = sc.coupling_tolerance ? "coupling_tolerance" : "goal_tolerance";
  for (const char* which : {"initial", "goal"}) {
    const bool initial = which[0] == 'i';
    std::vector<model::Pose5> poses;
    for (const auto& a : sc.agents) poses.push_back(a.model().object_pose(initial ? a.initial : a.goal));
    for (int i = 1; i < n_agents; ++i) {
      const double dp = (poses[i].head<3>() - poses[0].head<3>()).cwiseAbs().maxCoeff();
      const double da = pose_angle_gap(poses[i], poses[0]);
      if (dp > agree.position_m || da > agree.angle_rad) {
        std::ostringstream msg;
        msg << "the object pose this agent's " << which << " state implies differs from agents[0]'s by " << dp
            << " m and " << da << " rad, more than the " << agree_name << " (" << agree.position_m << " m, "
            << agree.angle_rad << " rad): the grasp cannot be rigid";
        r.problem(Reader::index("agents", i) + "." + which, msg.str());
      }
    }
    if (!initial && sc.cnmpc) {
      const double dp = (sc.cnmpc->object_goal.head<3>() - poses[0].head<3>()).cwiseAbs().maxCoeff();
      const double da = pose_angle_gap(sc.cnmpc->object_goal, poses[0]);
      if (dp > sc.goal_tolerance.position_m || da > sc.goal_tolerance.angle_rad) {
        std::ostringstream msg;
        msg << "differs from the object pose the agents' goals imply by " << dp << " m and " << da
            << " rad, more than the goal_tolerance";
        r.problem("cnmpc.object_goal", msg.str());
      }
    }
    if (initial) {
      for (int i = 0; i < n_agents; ++i)
        for (std::size_t o = 0; o < sc.obstacles.size(); ++o) {
          const double c = model::object_obstacle_clearance_m(poses[i].head<3>(), sc.object.bounding_radius_m, sc.obstacles[o]);
          if (c < 0.0)
            r.problem(Reader::index("agents", i) + ".initial",
                      "the object's bounding sphere starts inside obstacles[" + std::to_string(o) + "] (clearance " +
                          fmt_double(c) + " m)");
        }
    }
  }
}

Scenario read_scenario(Reader& r, const YAML::Node& root) {
  Scenario sc;
  const std::set<std::string> top = {"name",       "model",    "scheme",    "sampling_time",      "horizon",
                                     "duration",   "goal_tolerance", "object", "agents", "coupling_tolerance",
                                     "obstacles",  "cnmpc",    "controller", "simulation"};
  if (!r.check_map(root, "", top, {"name", "model", "scheme", "sampling_time", "horizon", "duration", "agents"}))
    return sc;
  bool kinds_known = true;
  if (root["name"])
    if (auto v = r.text(root["name"], "name")) sc.name = *v;
  if (root["model"]) {
    if (auto v = r.choice<Model>(root["model"], "model", {{"kinematic", Model::kinematic}, {"dynamic", Model::dynamic}})) {
      sc.model = *v;
    } else {
      kinds_known = false;
    }
  } else {
    kinds_known = false;
  }
  if (root["scheme"]) {
    if (auto v = r.choice<Scheme>(root["scheme"], "scheme", {{"dnmpc", Scheme::dnmpc}, {"cnmpc", Scheme::cnmpc}})) {
      sc.scheme = *v;
    } else {
      kinds_known = false;
    }
  } else {
    kinds_known = false;
  }
  if (root["sampling_time"])
    if (auto v = r.positive(root["sampling_time"], "sampling_time")) sc.sampling_time_s = *v;
  if (root["horizon"])
    if (auto v = r.integer(root["horizon"], "horizon", 1, kMaxHorizon)) sc.horizon = static_cast<int>(*v);
  if (root["duration"])
    if (auto v = r.positive(root["duration"], "duration")) sc.duration_s = *v;
  if (sc.sampling_time_s > 0.0 && sc.duration_s > 0.0 && sc.duration_s < sc.sampling_time_s)
    r.problem("duration", "is shorter than one sampling_time");
  if (sc.sampling_time_s > 0.0 && sc.duration_s / sc.sampling_time_s > 1e7)
    r.problem("duration", "more than 10^7 sampling periods");
  if (root["goal_tolerance"])
    if (auto v = r.tolerance(root["goal_tolerance"], "goal_tolerance")) sc.goal_tolerance = *v;
  if (root["coupling_tolerance"])
    if (auto v = r.tolerance(root["coupling_tolerance"], "coupling_tolerance")) sc.coupling_tolerance = *v;

  if (root["object"]) {
    const YAML::Node o = root["object"];
    std::set<std::string> allowed = {"bounding_radius"};
    std::set<std::string> required;
    if (sc.model == Model::dynamic) {
      allowed.insert({"mass", "inertia"});
      required.insert({"mass", "inertia"});
    }
    if (r.check_map(o, "object", allowed, required)) {
      if (o["bounding_radius"])
        if (auto v = r.non_negative(o["bounding_radius"], "object.bounding_radius")) sc.object.bounding_radius_m = *v;
      if (o["mass"])
        if (auto v = r.positive(o["mass"], "object.mass")) sc.object.mass_kg = *v;
      if (o["inertia"])
        if (auto v = r.vector(o["inertia"], "object.inertia", 3)) {
          if (!(v->array() > 0.0).all()) r.problem("object.inertia", "principal moments must be > 0");
          sc.object.inertia_kgm2 = *v;
        }
    }
  } else if (kinds_known && sc.model == Model::dynamic) {
    r.problem("object", "missing required key (the dynamic model needs the object's mass and inertia)");
  }

  if (root["obstacles"]) {
    const YAML::Node obs = root["obstacles"];
    if (!obs.IsSequence()) {
      r.problem("obstacles", "expected a list, got " + Reader::kind(obs));
    } else if (obs.size() > static_cast<std::size_t>(kMaxObstacles)) {
      r.problem("obstacles", "more than " + std::to_string(kMaxObstacles) + " obstacles");
    } else {
      for (std::size_t i = 0; i < obs.size(); ++i)
        if (auto e = read_obstacle(r, obs[i], Reader::index("obstacles", i))) sc.obstacles.push_back(*e);
    }
    if (!sc.obstacles.empty() && !(sc.object.bounding_radius_m > 0.0) && !root["object"])
      r.problem("object.bounding_radius", "missing: obstacles need the object's bounding radius");
  }

  if (!kinds_known) return sc;  // the shapes of agents and cnmpc depend on model and scheme

  bool agents_good = true;
  const YAML::Node agents = root["agents"];
  if (agents) {
    if (!agents.IsSequence() || agents.size() == 0) {
      r.problem("agents", "expected a list of at least one agent, got " + Reader::kind(agents));
      agents_good = false;
    } else if (agents.size() > static_cast<std::size_t>(kMaxAgents)) {
      r.problem("agents", "more than " + std::to_string(kMaxAgents) + " agents");
      agents_good = false;
    } else {
      sc.agents.resize(agents.size());
      for (std::size_t i = 0; i < agents.size(); ++i)
        read_agent(r, agents[i], Reader::index("agents", i), sc, sc.agents[i], agents_good);
    }
  } else {
    agents_good = false;
  }

  if (sc.scheme == Scheme::cnmpc)
    for (std::size_t i = 0; i < sc.agents.size(); ++i)
      if (sc.agents[i].links_m.size() > static_cast<std::size_t>(limits::kMaxLinksCnmpc))
        r.problem(Reader::join(Reader::index("agents", i), "links"),
                  "scheme cnmpc supports at most " + std::to_string(limits::kMaxLinksCnmpc) + " links per agent, got " +
                      std::to_string(sc.agents[i].links_m.size()));
  if (sc.scheme == Scheme::dnmpc && root["cnmpc"]) r.problem("cnmpc", "only allowed with scheme: cnmpc");
  if (sc.scheme == Scheme::dnmpc && agents_good && sc.agents.size() > 1 && !sc.coupling_tolerance)
    r.problem("coupling_tolerance", "missing: DNMPC followers need it (with more than one agent)");
  if (sc.scheme == Scheme::cnmpc) {
    if (!root["cnmpc"]) {
      r.problem("cnmpc", "missing required key (scheme: cnmpc)");
    } else if (agents_good) {
      const YAML::Node c = root["cnmpc"];
      const std::set<std::string> keys = {"object_goal", "input_min", "input_max", "Q", "P", "R"};
      if (r.check_map(c, "cnmpc", keys, keys)) {
        int total = 0;
        for (const auto& a : sc.agents) total += a.dof();
        const int state_len = (sc.model == Model::dynamic ? 2 * model::kPoseDim : model::kPoseDim) + total;
        CnmpcSpec spec;
        const std::size_t before = r.problems().size();
        if (auto v = r.vector(c["object_goal"], "cnmpc.object_goal", model::kPoseDim)) spec.object_goal = *v;
        if (auto v = r.vector(c["input_min"], "cnmpc.input_min", model::kPoseDim, true)) spec.input_min = *v;
        if (auto v = r.vector(c["input_max"], "cnmpc.input_max", model::kPoseDim, true)) spec.input_max = *v;
        if (auto v = r.vector(c["Q"], "cnmpc.Q", state_len)) spec.Q = *v;
        if (auto v = r.vector(c["P"], "cnmpc.P", state_len)) spec.P = *v;
        if (auto v = r.vector(c["R"], "cnmpc.R", model::kPoseDim)) spec.R = *v;
        if (r.problems().size() == before) {
          for (int i = 0; i < model::kPoseDim; ++i)
            if (spec.input_min(i) > spec.input_max(i))
              r.problem(Reader::index("cnmpc.input_min", i), fmt_double(spec.input_min(i)) + " is above cnmpc.input_max[" +
                                                                 std::to_string(i) + "] = " + fmt_double(spec.input_max(i)));
          for (const char* key : {"Q", "P", "R"}) {
            const Eigen::VectorXd& w = key[0] == 'Q' ? spec.Q : key[0] == 'P' ? spec.P : spec.R;
            if ((w.array() < 0.0).any()) r.problem(std::string("cnmpc.") + key, "weights must be >= 0");
          }
          sc.cnmpc = spec;
        }
      }
    }
  }
  if (sc.model == Model::dynamic && agents_good) {
    double share = 0.0;
    for (const auto& a : sc.agents) share += a.dynamics ? a.dynamics->load_share : 0.0;
    if (std::abs(share - 1.0) > 1e-9) r.problem("agents", "load_share values must sum to 1, they sum to " + fmt_double(share));
  }

  if (root["controller"]) {
    const YAML::Node c = root["controller"];
    ControllerSpec& spec = sc.controller;
    if (r.check_map(c, "controller", {"integrator", "obstacle_margin", "singularity_margin", "soft_constraints", "time_budget", "max_iterations", "solver"}, {})) {
      if (c["integrator"])
        if (auto v = r.choice<bool>(c["integrator"], "controller.integrator", {{"rk4", true}, {"euler", false}})) spec.rk4 = *v;
      if (c["obstacle_margin"])
        if (auto v = r.non_negative(c["obstacle_margin"], "controller.obstacle_margin")) spec.obstacle_margin_m = *v;
      if (c["singularity_margin"])
        if (auto v = r.non_negative(c["singularity_margin"], "controller.singularity_margin")) {
          if (*v >= 1.0) r.problem("controller.singularity_margin", "must be below 1 (1 is a right-angled elbow)");
          spec.singularity_margin = *v;
        }
      if (c["soft_constraints"]) {
        const YAML::Node s = c["soft_constraints"];
        if (r.check_map(s, "controller.soft_constraints", {"coupling", "obstacles", "penalty"}, {})) {
          if (s["coupling"])
            if (auto v = r.choice<bool>(s["coupling"], "controller.soft_constraints.coupling", {{"true", true}, {"false", false}}))
              spec.soft_coupling = *v;
          if (s["obstacles"])
            if (auto v = r.choice<bool>(s["obstacles"], "controller.soft_constraints.obstacles", {{"true", true}, {"false", false}}))
              spec.soft_obstacles = *v;
          if (s["penalty"])
            if (auto v = r.positive(s["penalty"], "controller.soft_constraints.penalty")) spec.soft_penalty = *v;
        }
      }
      if (c["time_budget"])
        if (auto v = r.positive(c["time_budget"], "controller.time_budget")) spec.time_budget_s = *v;
      if (c["solver"])
        if (auto v = r.choice<ocp::SolverKind>(c["solver"], "controller.solver", {{"ipopt", ocp::SolverKind::ipopt},
                                                                                   {"sqp", ocp::SolverKind::sqp},
                                                                                   {"rti", ocp::SolverKind::rti}}))
          spec.solver = *v;
      if (c["max_iterations"])
        if (auto v = r.integer(c["max_iterations"], "controller.max_iterations", 1, 10000)) spec.max_iterations = static_cast<int>(*v);
    }
  }

  if (root["simulation"]) {
    const YAML::Node s = root["simulation"];
    if (r.check_map(s, "simulation", {"clock", "noise", "delay", "seed"}, {})) {
      if (s["clock"])
        if (auto v = r.choice<Clock>(s["clock"], "simulation.clock", {{"lockstep", Clock::lockstep}, {"realtime", Clock::realtime}}))
          sc.simulation.clock = *v;
      if (s["noise"] && r.check_map(s["noise"], "simulation.noise", {"position_std", "angle_std"}, {})) {
        if (s["noise"]["position_std"])
          if (auto v = r.non_negative(s["noise"]["position_std"], "simulation.noise.position_std"))
            sc.simulation.position_noise_std_m = *v;
        if (s["noise"]["angle_std"])
          if (auto v = r.non_negative(s["noise"]["angle_std"], "simulation.noise.angle_std"))
            sc.simulation.angle_noise_std_rad = *v;
      }
      if (s["delay"])
        if (auto v = r.non_negative(s["delay"], "simulation.delay")) sc.simulation.delay_s = *v;
      if (s["seed"])
        if (auto v = r.integer(s["seed"], "simulation.seed", 0, std::numeric_limits<long long>::max()))
          sc.simulation.seed = static_cast<std::uint64_t>(*v);
    }
  }

  if (agents_good && r.ok()) check_team(r, sc);
  return sc;
}

}  // namespace

model::AgentModel AgentSpec::model() const {
  model::Grasp g;
  g.translation_m = grasp_offset_m;
  g.rotation = model::rpy_to_matrix(grasp_rotation_rpy_rad);
  return model::AgentModel(links_m, g);
}

std::vector<model::AgentModel> Scenario::agent_models() const {
  std::vector<model::AgentModel> models;
  for (const auto& a : agents) {
    models.push_back(a.model());
    if (models.size() > 1) models.back().align_angles(models.front().object_pose(agents.front().initial), a.initial);
  }
  return models;
}

int Scenario::steps() const { return static_cast<int>(std::lround(duration_s / sampling_time_s)); }

std::string Problem::to_string() const {
  return file + ": " + (key_path.empty() ? "" : key_path + ": ") + message;
}

namespace {
std::string join_problems(const std::vector<Problem>& problems) {
  std::string s;
  for (const auto& p : problems) s += (s.empty() ? "" : "\n") + p.to_string();
  return s;
}
}  // namespace

ScenarioError::ScenarioError(std::vector<Problem> problems) : Error(join_problems(problems)), problems_(std::move(problems)) {}

Scenario parse_scenario(const std::string& text, const std::string& file) {
  Reader r(file);
  if (auto bad = raw_text_problem(text)) throw ScenarioError({{file, "", *bad}});
  std::vector<YAML::Node> docs;
  try {
    docs = YAML::LoadAll(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError({{file, "", "malformed YAML at line " + std::to_string(e.mark.line + 1) + ", column " +
                                        std::to_string(e.mark.column + 1) + ": " + e.msg}});
  }
  if (docs.empty() || docs[0].IsNull()) throw ScenarioError({{file, "", "empty file: a scenario is a YAML mapping"}});
  if (docs.size() > 1) throw ScenarioError({{file, "", "more than one YAML document; a scenario file holds one"}});
  Scenario sc;
  try {
    sc = read_scenario(r, docs[0]);
  } catch (const YAML::Exception& e) {
    r.problem("", std::string("malformed YAML: ") + e.what());
  }
  if (!r.ok()) throw ScenarioError(std::move(r.problems()));
  return sc;
}

Scenario load_scenario(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError({{path, "", "cannot open the file"}});
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxFileBytes) break;  // raw_text_problem names it
  }
  if (in.bad()) throw ScenarioError({{path, "", "read error"}});
  return parse_scenario(text, path);
}

std::vector<Problem> validate_scenario_file(const std::string& path) {
  try {
    (void)load_scenario(path);
    return {};
  } catch (const ScenarioError& e) {
    return e.problems();
  }
}

std::string to_string(Model m) { return m == Model::kinematic ? "kinematic" : "dynamic"; }
std::string to_string(Scheme s) { return s == Scheme::dnmpc ? "dnmpc" : "cnmpc"; }
std::string to_string(Clock c) { return c == Clock::lockstep ? "lockstep" : "realtime"; }

}  // namespace coop::scenario
