#include "coop/scenario/scenario.hpp"

#include "coop/core/limits.hpp"

#include "coop/config/yaml_file.hpp"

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

using limits::kMaxAgents;
using limits::kMaxHorizon;
using limits::kMaxObstacles;
static_assert(limits::kMaxJoints == model::Dual2::kMaxInputs && limits::kBaseJoints == model::kBaseDof,
              "limits.hpp and the model's derivative storage disagree");
constexpr double kInf = std::numeric_limits<double>::infinity();

using config::Reader;
using config::format_number;

// {position, angle}: both > 0 (tolerances), or >= 0 with `zero_allowed` (noise levels)
std::optional<Tolerance> read_tolerance(Reader& r, const YAML::Node& node, const std::string& path, bool zero_allowed = false) {
  if (!r.check_map(node, path, {"position", "angle"}, {"position", "angle"})) return std::nullopt;
  if (!node["position"] || !node["angle"]) return std::nullopt;  // check_map named it (reading it would not parse)
  const auto read = [&](const char* key) {
    return zero_allowed ? r.non_negative(node[key], Reader::join(path, key)) : r.positive(node[key], Reader::join(path, key));
  };
  auto p = read("position");
  auto a = read("angle");
  if (!p || !a) return std::nullopt;
  return Tolerance{*p, *a};
}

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
    allowed.insert({"base_mass", "base_inertia", "link_masses", "link_com", "link_inertia", "damping", "load_share", "torque_min", "torque_max"});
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
        if (!((*v)(j) > 0.0)) r.problem(Reader::index(at("links"), j), "link length must be > 0, got " + format_number((*v)(j)));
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
        if (w(i) < 0.0) r.problem(Reader::index(at(key), i), "weight must be >= 0, got " + format_number(w(i)));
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
    AgentDynamicsSpec d;
    const int m = static_cast<int>(agent.links_m.size());
    auto& in = d.inertia;
    if (auto v = r.positive(node["base_mass"], at("base_mass"))) in.base_mass_kg = *v;
    if (auto v = r.positive(node["base_inertia"], at("base_inertia"))) in.base_inertia_kgm2 = *v;
    in.links.resize(m);
    if (auto v = r.vector(node["link_masses"], at("link_masses"), m)) {
      for (int j = 0; j < m; ++j) {
        if (!((*v)(j) > 0.0)) r.problem(Reader::index(at("link_masses"), j), "mass must be > 0");
        in.links[j] = model::LinkInertia::uniform((*v)(j), agent.links_m[j]);  // the defaults of link_com, link_inertia
      }
    }
    if (node["link_com"])
      if (auto v = r.vector(node["link_com"], at("link_com"), m))
        for (int j = 0; j < m; ++j) {
          if ((*v)(j) < 0.0 || (*v)(j) > agent.links_m[j])
            r.problem(Reader::index(at("link_com"), j), "the centre of mass must be on the link, in [0, " + format_number(agent.links_m[j]) + "] m");
          in.links[j].com_m = (*v)(j);
        }
    if (node["link_inertia"]) {
      const YAML::Node li = node["link_inertia"];
      if (!li.IsSequence() || static_cast<int>(li.size()) != m) {
        r.problem(at("link_inertia"), "expected " + std::to_string(m) + " triples [Ixx, Iyy, Izz] (kg m^2), one per link");
      } else {
        for (int j = 0; j < m; ++j)
          if (auto v = r.vector(li[j], Reader::index(at("link_inertia"), j), 3)) {
            if ((v->array() < 0.0).any()) r.problem(Reader::index(at("link_inertia"), j), "moments of inertia must be >= 0");
            in.links[j].ixx_kgm2 = (*v)(0), in.links[j].iyy_kgm2 = (*v)(1), in.links[j].izz_kgm2 = (*v)(2);
          }
      }
    }
    if (node["damping"])
      if (auto v = r.vector(node["damping"], at("damping"), n)) {
        for (int k = 0; k < n; ++k)
          if ((*v)(k) < 0.0) r.problem(Reader::index(at("damping"), k), "damping must be >= 0");
        in.damping.assign(v->data(), v->data() + n);
      }
    if (auto v = r.number(node["load_share"], at("load_share"))) {
      if (*v < 0.0 || *v > 1.0) r.problem(at("load_share"), "must be in [0, 1], got " + format_number(*v));
      d.load_share = *v;
    }
    d.torque_min = read_or("torque_min", n, true, constant(n, -kInf));
    d.torque_max = read_or("torque_max", n, true, constant(n, kInf));
    for (int k = 0; k < n; ++k)
      if (!(d.torque_min(k) < d.torque_max(k)))
        r.problem(Reader::index(at("torque_min"), k), format_number(d.torque_min(k)) + " is not below torque_max[" + std::to_string(k) + "] = " +
                                                          format_number(d.torque_max(k)));
    agent.dynamics = d;
  }
  // bounds: min <= max, and the initial and goal states inside them
  auto check_bounds = [&](const char* lo_key, const char* hi_key, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
    for (int i = 0; i < lo.size(); ++i)
      if (lo(i) > hi(i))
        r.problem(Reader::index(at(lo_key), i), format_number(lo(i)) + " is above " + hi_key + "[" + std::to_string(i) +
                                                    "] = " + format_number(hi(i)));
  };
  check_bounds("state_min", "state_max", agent.state_min, agent.state_max);
  check_bounds("input_min", "input_max", agent.input_min, agent.input_max);
  for (const char* key : {"initial", "goal"}) {
    const Eigen::VectorXd& q = key[0] == 'i' ? agent.initial : agent.goal;
    for (int i = 0; i < n; ++i)
      if (q(i) < agent.state_min(i) || q(i) > agent.state_max(i))
        r.problem(Reader::index(at(key), i), format_number(q(i)) + " is outside the state bounds [" +
                                                 format_number(agent.state_min(i)) + ", " + format_number(agent.state_max(i)) + "]");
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
                          format_number(c) + " m)");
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
    if (auto v = read_tolerance(r, root["goal_tolerance"], "goal_tolerance")) sc.goal_tolerance = *v;
  if (root["coupling_tolerance"]) {
    const YAML::Node c = root["coupling_tolerance"];
    const bool rates = sc.model == Model::dynamic && sc.scheme == Scheme::dnmpc;  // the followers couple pose and pose rate
    if (rates) {
      if (r.check_map(c, "coupling_tolerance", {"position", "angle", "velocity", "angular_velocity"},
                      {"position", "angle", "velocity", "angular_velocity"})) {
        auto p = r.positive(c["position"], "coupling_tolerance.position");
        auto a = r.positive(c["angle"], "coupling_tolerance.angle");
        auto v = r.positive(c["velocity"], "coupling_tolerance.velocity");
        auto w = r.positive(c["angular_velocity"], "coupling_tolerance.angular_velocity");
        if (p && a) sc.coupling_tolerance = Tolerance{*p, *a};
        if (v && w) sc.coupling_velocity_tolerance = Tolerance{*v, *w};
      }
    } else if (auto v = read_tolerance(r, c, "coupling_tolerance")) {
      sc.coupling_tolerance = *v;
    }
  }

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
              r.problem(Reader::index("cnmpc.input_min", i), format_number(spec.input_min(i)) + " is above cnmpc.input_max[" +
                                                                 std::to_string(i) + "] = " + format_number(spec.input_max(i)));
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
    if (std::abs(share - 1.0) > 1e-9) r.problem("agents", "load_share values must sum to 1, they sum to " + format_number(share));
  }

  if (root["controller"]) {
    const YAML::Node c = root["controller"];
    ControllerSpec& spec = sc.controller;
    std::set<std::string> keys = {"integrator", "obstacle_margin", "state_margin", "singularity_margin", "soft_constraints", "time_budget", "max_iterations", "solver", "terminal_cost", "estimator", "measurement_delay", "latency_compensation", "follower_rate_share"};
    if (sc.model == Model::dynamic) keys.insert({"inner_loop", "null_space_gain", "model_scale", "tracking_bandwidth", "torque_rows", "torque_headroom"});
    if (r.check_map(c, "controller", keys, {})) {
      if (c["inner_loop"]) {
        const YAML::Node il = c["inner_loop"];
        const std::string text = il.IsScalar() ? il.Scalar() : "";
        if (text == "continuous" || text == "hold") {
          spec.inner_loop.kind = text == "hold" ? InnerLoop::Kind::hold : InnerLoop::Kind::continuous;
        } else if (auto v = r.positive(il, "controller.inner_loop")) {
          if (*v * sc.sampling_time_s < 1.0 - 1e-9)
            r.problem("controller.inner_loop", "a rate of " + format_number(*v) + " Hz is slower than the sampling rate");
          spec.inner_loop = {InnerLoop::Kind::rate, *v};
        }
      }
      if (c["null_space_gain"])
        if (auto v = r.non_negative(c["null_space_gain"], "controller.null_space_gain")) spec.null_space_gain = *v;
      if (c["model_scale"])
        if (auto v = r.positive(c["model_scale"], "controller.model_scale")) spec.model_scale = *v;
      if (c["tracking_bandwidth"])
        if (auto v = r.non_negative(c["tracking_bandwidth"], "controller.tracking_bandwidth")) spec.tracking_bandwidth_rad_s = *v;
      if (c["torque_headroom"])
        if (auto v = r.non_negative(c["torque_headroom"], "controller.torque_headroom")) {
          if (*v >= 1.0) r.problem("controller.torque_headroom", format_number(*v) + " leaves the rows no torque: it must be below 1");
          else spec.torque_headroom = *v;
        }
      if (c["torque_rows"])
        if (auto v = r.choice<bool>(c["torque_rows"], "controller.torque_rows", {{"true", true}, {"false", false}})) {
          spec.torque_rows = *v;
          bool limited = false;
          for (const auto& a : sc.agents)
            if (a.dynamics) limited = limited || a.dynamics->torque_min.array().isFinite().any() || a.dynamics->torque_max.array().isFinite().any();
          if (*v && agents_good && !limited) r.problem("controller.torque_rows", "no agent has a finite torque_min or torque_max to keep");
        }
      if (c["integrator"])
        if (auto v = r.choice<bool>(c["integrator"], "controller.integrator", {{"rk4", true}, {"euler", false}})) spec.rk4 = *v;
      if (c["terminal_cost"])
        if (auto v = r.choice<TerminalCost>(c["terminal_cost"], "controller.terminal_cost",
                                            {{"P", TerminalCost::diagonal_P}, {"riccati", TerminalCost::riccati}})) {
          spec.terminal_cost = *v;
          // the LQR behind it weighs every input: R > 0
          if (*v == TerminalCost::riccati && sc.scheme == Scheme::cnmpc && sc.cnmpc && (sc.cnmpc->R.array() <= 0.0).any())
            r.problem("controller.terminal_cost", "riccati needs every cnmpc.R entry > 0");
          if (*v == TerminalCost::riccati && sc.scheme == Scheme::dnmpc)
            for (std::size_t i = 0; i < sc.agents.size(); ++i)
              if (sc.agents[i].R.size() > 0 && (sc.agents[i].R.array() <= 0.0).any()) {
                r.problem("controller.terminal_cost", "riccati needs every R entry > 0, agents[" + std::to_string(i) + "].R has one <= 0");
                break;
              }
        }
      if (c["estimator"]) {
        const YAML::Node e = c["estimator"];
        if (r.check_map(e, "controller.estimator", {"measurement_std", "process_std"}, {})) {
          EstimatorSpec est;
          if (e["measurement_std"]) est.measurement_std = read_tolerance(r, e["measurement_std"], "controller.estimator.measurement_std", true);
          if (e["process_std"])
            if (auto v = read_tolerance(r, e["process_std"], "controller.estimator.process_std", true)) est.process_std = *v;
          spec.estimator = est;
        }
      }
      if (c["measurement_delay"])
        if (auto v = r.non_negative(c["measurement_delay"], "controller.measurement_delay")) {
          const double periods = *v / sc.sampling_time_s;
          if (sc.sampling_time_s > 0 && std::abs(periods - std::round(periods)) > 1e-6)
            r.problem("controller.measurement_delay", format_number(*v) + " s is not a whole number of sampling periods");
          else spec.measurement_delay_s = *v;
        }
      if (c["latency_compensation"])
        if (auto v = r.choice<bool>(c["latency_compensation"], "controller.latency_compensation", {{"true", true}, {"false", false}}))
          spec.latency_compensation = *v;
      if (c["follower_rate_share"])
        if (auto v = r.non_negative(c["follower_rate_share"], "controller.follower_rate_share")) {
          if (sc.model != Model::kinematic || sc.scheme != Scheme::dnmpc)
            r.problem("controller.follower_rate_share", "is for the kinematic DNMPC (a leader planning its followers' joint rates)");
          else if (*v > 1.0) r.problem("controller.follower_rate_share", format_number(*v) + " would ask more than a follower's rate bounds: it must be at most 1");
          else spec.follower_rate_share = *v;
        }
      if (c["obstacle_margin"])
        if (auto v = r.non_negative(c["obstacle_margin"], "controller.obstacle_margin")) spec.obstacle_margin_m = *v;
      if (c["state_margin"])
        if (auto v = r.non_negative(c["state_margin"], "controller.state_margin")) {
          spec.state_margin = *v;
          for (std::size_t i = 0; i < sc.agents.size(); ++i)  // every bound pair keeps room, and q(0), q_des inside
            for (int j = 0; j < sc.agents[i].state_min.size(); ++j) {
              const auto& a = sc.agents[i];
              const double lo = a.state_min(j) + *v, hi = a.state_max(j) - *v;
              if (lo > hi || a.initial(j) < lo - 1e-12 || a.initial(j) > hi + 1e-12 || a.goal(j) < lo - 1e-12 || a.goal(j) > hi + 1e-12) {
                r.problem("controller.state_margin", format_number(*v) + " leaves agents[" + std::to_string(i) + "]'s initial or goal state " +
                                                         std::to_string(j) + " outside its tightened bounds");
                break;
              }
            }
        }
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
    std::set<std::string> keys = {"clock", "devices", "noise", "delay", "seed"};
    if (sc.model == Model::dynamic) keys.insert({"plant", "gravity"});
    if (r.check_map(s, "simulation", keys, {})) {
      if (s["plant"])
        if (auto v = r.choice<Plant>(s["plant"], "simulation.plant", {{"full", Plant::full}, {"linearized", Plant::linearized}}))
          sc.simulation.plant = *v;
      if (s["gravity"])
        if (auto v = r.non_negative(s["gravity"], "simulation.gravity")) sc.simulation.gravity_m_s2 = *v;
      if (s["clock"])
        if (auto v = r.choice<Clock>(s["clock"], "simulation.clock", {{"lockstep", Clock::lockstep}, {"realtime", Clock::realtime}}))
          sc.simulation.clock = *v;
      if (s["devices"])
        if (auto v = r.choice<Devices>(s["devices"], "simulation.devices", {{"none", Devices::none}, {"simulated", Devices::simulated}}))
          sc.simulation.devices = *v;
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

model::TeamDynamics Scenario::team_dynamics(double inertia_scale) const {
  if (model != Model::dynamic || !object.mass_kg || !object.inertia_kgm2) throw Error("team dynamics: the scenario '" + name + "' has no dynamic model");
  const auto models = agent_models();
  std::vector<model::AgentDynamics> team;
  for (std::size_t i = 0; i < agents.size(); ++i)
    team.emplace_back(models[i], agents[i].dynamics->inertia.scaled(inertia_scale), simulation.gravity_m_s2);
  return model::TeamDynamics(std::move(team),
                             model::ObjectDynamics(model::ObjectInertia{*object.mass_kg, *object.inertia_kgm2}.scaled(inertia_scale), simulation.gravity_m_s2));
}

int Scenario::steps() const { return static_cast<int>(std::lround(duration_s / sampling_time_s)); }

Scenario parse_scenario(const std::string& text, const std::string& file) {
  const YAML::Node doc = config::parse_document(text, file, "a scenario");
  Reader r(file);
  Scenario sc;
  try {
    sc = read_scenario(r, doc);
  } catch (const YAML::Exception& e) {
    r.problem("", std::string("malformed YAML: ") + e.what());
  }
  if (!r.ok()) throw config::FileError(std::move(r.problems()));
  return sc;
}

Scenario load_scenario(const std::string& path) { return parse_scenario(config::read_text_file(path), path); }

std::vector<config::Problem> validate_scenario_file(const std::string& path) {
  try {
    (void)load_scenario(path);
    return {};
  } catch (const config::FileError& e) {
    return e.problems();
  }
}

std::string to_string(Model m) { return m == Model::kinematic ? "kinematic" : "dynamic"; }
std::string to_string(Scheme s) { return s == Scheme::dnmpc ? "dnmpc" : "cnmpc"; }
std::string to_string(Clock c) { return c == Clock::lockstep ? "lockstep" : "realtime"; }
std::string to_string(Devices d) { return d == Devices::none ? "none" : "simulated"; }
std::string to_string(Plant p) { return p == Plant::full ? "full" : "linearized"; }

}  // namespace coop::scenario
