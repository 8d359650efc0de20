#include "coop/run/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "coop/core/error.hpp"
#include "coop/core/files.hpp"
#include "coop/model/rotation.hpp"

namespace coop::run {
namespace {

constexpr double kBoundViolationTolerance = 1e-9;

double excess(const VectorXd& v, const VectorXd& lo, const VectorXd& hi) {
  double worst = 0.0;
  for (int i = 0; i < v.size(); ++i) worst = std::max({worst, lo(i) - v(i), v(i) - hi(i)});
  return worst;
}

double angle_error(const model::Pose5& a, const model::Pose5& b) {
  return std::max(std::abs(model::wrap_angle(a(3) - b(3))), std::abs(model::wrap_angle(a(4) - b(4))));
}

nlohmann::json stats_json(const Stats& s) { return {{"median", s.median}, {"p90", s.p90}, {"max", s.max}}; }

double finite_or(double v, double fallback) { return std::isfinite(v) ? v : fallback; }

}  // namespace

Stats stats_of(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(q * (v.size() - 1) + 0.5)))]; };
  s.median = at(0.5);
  s.p90 = at(0.9);
  s.max = v.back();
  return s;
}

Recorder::Recorder(const scenario::Scenario& sc) : scenario_(sc) {
  models_ = sc.agent_models();
  if (sc.cnmpc) {
    object_goal_ = sc.cnmpc->object_goal;
  } else {
    const auto leader = std::find_if(sc.agents.begin(), sc.agents.end(), [](const auto& a) { return a.priority == 1; });
    const std::size_t i = static_cast<std::size_t>(leader - sc.agents.begin());
    object_goal_ = models_.at(i).object_pose(sc.agents.at(i).goal);
  }
}

namespace {

std::vector<SolveSample> solve_samples(const std::vector<policy::SolveReport>& reports) {
  std::vector<SolveSample> solves;
  for (const auto& rep : reports)
    solves.push_back({rep.name, rep.result.status, rep.source, rep.result.solver, rep.result.iterations,
                      rep.result.solve_time_s * 1e3, rep.predicted_object_poses});
  return solves;
}

}  // namespace

void Recorder::record(double t_s, const std::vector<VectorXd>& q, const std::vector<VectorXd>& rates,
                      const std::vector<policy::SolveReport>& reports, double cycle_time_ms) {
  record(t_s, q, rates, solve_samples(reports), cycle_time_ms, std::nullopt);
}

void Recorder::record(double t_s, const std::vector<VectorXd>& q, const std::vector<VectorXd>& rates,
                      std::vector<SolveSample> solves, double cycle_time_ms) {
  record(t_s, q, rates, std::move(solves), cycle_time_ms, std::nullopt);
}

void Recorder::record(double t_s, const std::vector<VectorXd>& q, const std::vector<VectorXd>& inputs,
                      const std::vector<policy::SolveReport>& reports, double cycle_time_ms, DynamicSample dynamics) {
  record(t_s, q, inputs, solve_samples(reports), cycle_time_ms, std::move(dynamics));
}

int Recorder::input_size(std::size_t agent) const {
  const bool object_input = scenario_.model == scenario::Model::dynamic && scenario_.scheme == scenario::Scheme::cnmpc;
  return object_input ? model::kPoseDim : models_.at(agent).dof();
}

void Recorder::record(double t_s, const std::vector<VectorXd>& q, const std::vector<VectorXd>& rates, std::vector<SolveSample> solves,
                      double cycle_time_ms, std::optional<DynamicSample> dynamics) {
  if (q.size() != models_.size()) throw Error("Recorder: expected " + std::to_string(models_.size()) + " agent states");
  if (!rates.empty() && rates.size() != models_.size()) throw Error("Recorder: expected " + std::to_string(models_.size()) + " agent inputs");
  for (std::size_t i = 0; i < rates.size(); ++i)
    if (rates[i].size() != input_size(i))
      throw Error("Recorder: agent " + std::to_string(scenario_.agents[i].id) + "'s input has " + std::to_string(rates[i].size()) +
                  " entries, expected " + std::to_string(input_size(i)));
  if ((scenario_.model == scenario::Model::dynamic) != dynamics.has_value())
    throw Error("Recorder: a dynamic run records the plant's dynamic sample, a kinematic one none");
  StepRecord r;
  r.t_s = t_s;
  r.q = q;
  r.rates = rates;
  r.cycle_time_ms = cycle_time_ms;
  const bool object_input = scenario_.model == scenario::Model::dynamic && scenario_.scheme == scenario::Scheme::cnmpc;
  model::Pose5 sum = model::Pose5::Zero();
  for (std::size_t i = 0; i < q.size(); ++i) {
    r.object_poses.push_back(models_[i].object_pose(q[i]));
    sum += r.object_poses.back();
    r.singularity_margin.push_back(models_[i].singularity_margin(q[i]));
    const auto& spec = scenario_.agents[i];
    r.bound_violation = std::max(r.bound_violation, excess(q[i], spec.state_min, spec.state_max));
    if (!rates.empty())
      r.bound_violation = std::max(r.bound_violation, object_input ? excess(rates[i], scenario_.cnmpc->input_min, scenario_.cnmpc->input_max)
                                                                   : excess(rates[i], spec.input_min, spec.input_max));
  }
  r.object_pose = dynamics ? dynamics->object_pose : model::Pose5(sum / static_cast<double>(q.size()));
  r.dynamics = std::move(dynamics);
  r.object_error_position_m = (r.object_pose.head<3>() - object_goal_.head<3>()).norm();
  r.object_error_angle_rad = angle_error(r.object_pose, object_goal_);
  for (const auto& obstacle : scenario_.obstacles) {
    double worst = std::numeric_limits<double>::infinity();
    for (const auto& pose : r.object_poses)
      worst = std::min(worst, model::object_obstacle_clearance_m(pose.head<3>(), scenario_.object.bounding_radius_m, obstacle));
    r.obstacle_clearance_m.push_back(worst);
  }
  for (std::size_t i = 0; i < r.object_poses.size(); ++i)
    for (std::size_t j = i + 1; j < r.object_poses.size(); ++j) {
      r.grasp_error_position_m =
          std::max(r.grasp_error_position_m, (r.object_poses[i].head<3>() - r.object_poses[j].head<3>()).cwiseAbs().maxCoeff());
      r.grasp_error_angle_rad = std::max(r.grasp_error_angle_rad, angle_error(r.object_poses[i], r.object_poses[j]));
    }
  r.solves = std::move(solves);
  steps_.push_back(std::move(r));
}

double Recorder::clearance_between(const StepRecord& a, const StepRecord& b) const {
  double worst = std::numeric_limits<double>::infinity();
  const double dt = b.t_s - a.t_s;
  for (int j = 1; j < kRecordedSubsteps; ++j) {
    const double s = static_cast<double>(j) / kRecordedSubsteps;
    for (std::size_t i = 0; i < a.q.size(); ++i) {
      VectorXd q;
      if (a.dynamics && b.dynamics) {  // cubic Hermite through (q, q') at both ends
        const double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s, h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
        q = h00 * a.q[i] + h10 * dt * a.dynamics->qd[i] + h01 * b.q[i] + h11 * dt * b.dynamics->qd[i];
      } else {
        q = a.q[i] + s * (b.q[i] - a.q[i]);
      }
      const model::Pose5 pose = models_[i].object_pose(q);
      for (const auto& obstacle : scenario_.obstacles)
        worst = std::min(worst, model::object_obstacle_clearance_m(pose.head<3>(), scenario_.object.bounding_radius_m, obstacle));
    }
  }
  return worst;
}

Summary Recorder::summary(const std::string& transport, double wall_time_s) const {
  Summary s;
  s.scenario = scenario_.name;
  s.model = scenario::to_string(scenario_.model);
  s.scheme = scenario::to_string(scenario_.scheme);
  s.transport = transport;
  s.agents = static_cast<int>(models_.size());
  s.wall_time_s = wall_time_s;
  if (steps_.empty()) return s;
  s.steps = static_cast<int>(steps_.size()) - 1;
  s.sim_time_s = steps_.back().t_s;
  const auto& tol = scenario_.goal_tolerance;
  s.min_obstacle_clearance_m = std::numeric_limits<double>::infinity();
  s.min_obstacle_clearance_between_samples_m = std::numeric_limits<double>::infinity();
  if (!scenario_.obstacles.empty())
    for (std::size_t k = 0; k + 1 < steps_.size(); ++k)
      s.min_obstacle_clearance_between_samples_m = std::min(s.min_obstacle_clearance_between_samples_m, clearance_between(steps_[k], steps_[k + 1]));
  for (const StepRecord& r : steps_)  // the path's smallest clearance: between the samples or at one
    for (double c : r.obstacle_clearance_m) s.min_obstacle_clearance_between_samples_m = std::min(s.min_obstacle_clearance_between_samples_m, c);
  s.min_singularity_margin = std::numeric_limits<double>::infinity();
  std::vector<double> cycle;
  std::vector<std::pair<std::string, std::vector<double>>> times, iters;
  for (const StepRecord& r : steps_) {
    const bool within = r.object_error_position_m <= tol.position_m && r.object_error_angle_rad <= tol.angle_rad;
    if (!within) {
      s.converged_at_s = -1.0;
    } else if (s.converged_at_s < 0) {
      s.converged_at_s = r.t_s;
    }
    for (double c : r.obstacle_clearance_m) s.min_obstacle_clearance_m = std::min(s.min_obstacle_clearance_m, c);
    for (double m : r.singularity_margin) s.min_singularity_margin = std::min(s.min_singularity_margin, m);
    s.max_grasp_error_position_m = std::max(s.max_grasp_error_position_m, r.grasp_error_position_m);
    s.max_grasp_error_angle_rad = std::max(s.max_grasp_error_angle_rad, r.grasp_error_angle_rad);
    s.max_bound_violation = std::max(s.max_bound_violation, r.bound_violation);
    if (!r.solves.empty()) cycle.push_back(r.cycle_time_ms);
    for (const SolveSample& solve : r.solves) {
      auto find = [&](auto& list) -> std::vector<double>& {
        for (auto& [name, values] : list)
          if (name == solve.name) return values;
        list.emplace_back(solve.name, std::vector<double>{});
        return list.back().second;
      };
      find(times).push_back(solve.solve_time_ms);
      find(iters).push_back(solve.iterations);
      if (solve.status != ocp::SolveStatus::solved && solve.status != ocp::SolveStatus::acceptable) ++s.solver_failures;
      if (solve.source == policy::PlanSource::fallback) ++s.fallbacks;
      if (solve.source == policy::PlanSource::recovering) ++s.recoveries;
      auto per = std::find_if(s.solver_steps.begin(), s.solver_steps.end(), [&](const auto& e) { return e.first == solve.name; });
      if (per == s.solver_steps.end()) per = s.solver_steps.insert(s.solver_steps.end(), {solve.name, {}});
      ++per->second[ocp::to_string(solve.solver)];
      if (solve.source == policy::PlanSource::stopped) ++s.stops;
    }
  }
  s.converged = s.converged_at_s >= 0;
  const StepRecord& last = steps_.back();
  s.final_error_position_m = last.object_error_position_m;
  s.final_error_angle_rad = last.object_error_angle_rad;
  for (std::size_t i = 0; i < models_.size(); ++i) s.final_agent_errors.push_back((last.q[i] - scenario_.agents[i].goal).norm());
  for (auto& [name, values] : times) s.solve_time_ms.emplace_back(name, stats_of(values));
  for (auto& [name, values] : iters) s.iterations.emplace_back(name, stats_of(values));
  s.cycle_time_ms = stats_of(cycle);
  if (scenario_.model == scenario::Model::dynamic) {
    Summary::Dynamics d;
    d.plant = scenario::to_string(scenario_.simulation.plant);
    d.max_torque.assign(models_.size(), 0.0);
    const double e0 = steps_.front().dynamics->energy_j;
    const bool balanced = scenario_.simulation.plant == scenario::Plant::full;
    if (balanced) d.energy_balance_error_j = 0.0;
    for (const StepRecord& r : steps_) {
      const DynamicSample& x = *r.dynamics;
      d.max_internal_force = std::max(d.max_internal_force, x.max_internal_force);
      for (std::size_t i = 0; i < x.torque.size(); ++i) d.max_torque[i] = std::max(d.max_torque[i], x.torque[i].cwiseAbs().maxCoeff());
      if (x.saturated_agents > 0) ++d.saturated_samples;
      d.max_position_residual = std::max(d.max_position_residual, x.position_residual);
      d.max_velocity_residual = std::max(d.max_velocity_residual, x.velocity_residual);
      if (balanced) d.energy_balance_error_j = std::max(d.energy_balance_error_j, std::abs(x.energy_j - e0 - x.work_j));
    }
    s.dynamics = d;
  }
  return s;
}

std::vector<std::string> Summary::failures() const {
  std::vector<std::string> out;
  if (!converged) out.push_back("not converged");
  if (min_obstacle_clearance_m < 0) out.push_back("collision");
  if (max_bound_violation > kBoundViolationTolerance) out.push_back("bound violation");
  if (stops > 0) out.push_back("solver failure");
  return out;
}

std::string Summary::to_json() const {
  nlohmann::ordered_json j;
  j["scenario"] = scenario;
  j["model"] = model;
  j["scheme"] = scheme;
  j["transport"] = transport;
  j["agents"] = agents;
  j["steps"] = steps;
  j["sim_time_s"] = sim_time_s;
  j["wall_time_s"] = wall_time_s;
  j["converged"] = converged;
  j["converged_at_s"] = converged ? nlohmann::ordered_json(converged_at_s) : nlohmann::ordered_json(nullptr);
  j["final_object_error"] = {{"position", final_error_position_m}, {"angle", final_error_angle_rad}};
  j["final_agent_errors"] = final_agent_errors;
  j["min_obstacle_clearance"] = std::isfinite(min_obstacle_clearance_m) ? nlohmann::ordered_json(min_obstacle_clearance_m)
                                                                        : nlohmann::ordered_json(nullptr);
  j["min_obstacle_clearance_between_samples"] = std::isfinite(min_obstacle_clearance_between_samples_m)
                                                   ? nlohmann::ordered_json(min_obstacle_clearance_between_samples_m)
                                                   : nlohmann::ordered_json(nullptr);
  j["max_grasp_error"] = {{"position", max_grasp_error_position_m}, {"angle", max_grasp_error_angle_rad}};
  j["max_bound_violation"] = max_bound_violation;
  j["min_singularity_margin"] = finite_or(min_singularity_margin, 0.0);
  nlohmann::ordered_json times = nlohmann::ordered_json::object(), its = nlohmann::ordered_json::object();
  for (const auto& [name, st] : solve_time_ms) times[name] = stats_json(st);
  for (const auto& [name, st] : iterations) its[name] = stats_json(st);
  j["solve_time_ms"] = times;
  j["iterations"] = its;
  j["cycle_time_ms"] = stats_json(cycle_time_ms);
  j["solver_failures"] = solver_failures;
  j["deadline_misses"] = deadline_misses;
  j["fallbacks"] = fallbacks;
  nlohmann::json per_solver = nlohmann::json::object();
  for (const auto& [name, counts] : solver_steps) per_solver[name] = counts;
  j["solver_steps"] = per_solver;
  j["stops"] = stops;
  j["recoveries"] = recoveries;
  j["dropped_samples"] = dropped_samples;
  j["peak_memory_mb"] = peak_memory_mb;
  if (device_path) {
    const auto& d = *device_path;
    nlohmann::ordered_json dev;
    dev["frame_to_state_ms"] = stats_json(d.frame_to_state_ms);
    dev["command_to_wire_ms"] = stats_json(d.command_to_wire_ms);
    nlohmann::ordered_json counters = nlohmann::ordered_json::object();
    for (const auto& [name, c] : d.counters) counters[name] = c;
    dev["counters"] = counters;
    dev["fault"] = d.fault;
    dev["fault_to_stop_s"] = d.fault_to_stop_s;
    dev["at_rest_after_stop_s"] = d.at_rest_after_stop_s;
    j["device_path"] = dev;
  }
  if (dynamics) {
    const auto& d = *dynamics;
    j["dynamics"] = {{"plant", d.plant},
                     {"max_internal_force", d.max_internal_force},
                     {"max_torque", d.max_torque},
                     {"saturated_samples", d.saturated_samples},
                     {"max_position_residual", d.max_position_residual},
                     {"max_velocity_residual", d.max_velocity_residual},
                     {"energy_balance_error_j", d.energy_balance_error_j >= 0 ? nlohmann::json(d.energy_balance_error_j) : nlohmann::json(nullptr)}};
  }
  j["failures"] = failures();
  return j.dump(2) + "\n";
}

void Recorder::write_csv(const std::string& path) const {
  write_file(path, [&](std::ostream& out) { write_csv(out); });
}

void Recorder::write_csv(std::ostream& out) const {
  out.precision(12);
  // header
  out << "t_s";
  for (std::size_t i = 0; i < models_.size(); ++i) {
    const std::string a = "agent" + std::to_string(scenario_.agents[i].id);
    out << "," << a << "_xB_m," << a << "_yB_m," << a << "_psiB_rad";
    for (int j = 0; j < models_[i].links(); ++j) out << "," << a << "_a" << j + 1 << "_rad";
    for (int j = 0; j < input_size(i); ++j) out << "," << a << "_u" << j << "";
    for (const char* c : {"_obj_x_m", "_obj_y_m", "_obj_z_m", "_obj_roll_rad", "_obj_yaw_rad"}) out << "," << a << c;
    out << "," << a << "_singularity_margin";
    if (scenario_.model == scenario::Model::dynamic) {
      out << "," << a << "_vxB_m_s," << a << "_vyB_m_s," << a << "_vpsiB_rad_s";
      for (int j = 0; j < models_[i].links(); ++j) out << "," << a << "_va" << j + 1 << "_rad_s";
      out << "," << a << "_fx_n," << a << "_fy_n," << a << "_mz_nm";
      for (int j = 0; j < models_[i].links(); ++j) out << "," << a << "_tau" << j + 1 << "_nm";
    }
  }
  for (const char* c : {"obj_x_m", "obj_y_m", "obj_z_m", "obj_roll_rad", "obj_yaw_rad", "obj_error_position_m",
                        "obj_error_angle_rad", "grasp_error_position_m", "grasp_error_angle_rad", "bound_violation"})
    out << "," << c;
  for (std::size_t o = 0; o < scenario_.obstacles.size(); ++o) out << ",obstacle" << o << "_clearance_m";
  if (scenario_.model == scenario::Model::dynamic)
    for (const char* c : {"obj_vx_m_s", "obj_vy_m_s", "obj_vz_m_s", "obj_vroll_rad_s", "obj_vyaw_rad_s", "saturated_agents",
                          "internal_force", "energy_j", "work_j", "grasp_residual_position", "grasp_residual_velocity"})
      out << "," << c;
  std::vector<std::string> solvers;
  for (const auto& r : steps_)
    for (const auto& s : r.solves)
      if (std::find(solvers.begin(), solvers.end(), s.name) == solvers.end()) solvers.push_back(s.name);
  const char* pose_suffix[] = {"x_m", "y_m", "z_m", "roll_rad", "yaw_rad"};
  for (const auto& s : solvers) {
    out << "," << s << "_status," << s << "_source," << s << "_solver," << s << "_iterations," << s << "_solve_ms";
    for (int k = 1; k <= scenario_.horizon; ++k)
      for (const char* c : pose_suffix) out << "," << s << "_plan_k" << k << "_obj_" << c;
  }
  out << ",cycle_ms\n";
  for (const StepRecord& r : steps_) {
    out << r.t_s;
    for (std::size_t i = 0; i < models_.size(); ++i) {
      for (int j = 0; j < r.q[i].size(); ++j) out << "," << r.q[i](j);
      for (int j = 0; j < input_size(i); ++j) out << "," << (r.rates.empty() ? 0.0 : r.rates[i](j));
      for (int c = 0; c < model::kPoseDim; ++c) out << "," << r.object_poses[i](c);
      out << "," << r.singularity_margin[i];
      if (r.dynamics) {
        for (int j = 0; j < r.q[i].size(); ++j) out << "," << r.dynamics->qd[i](j);
        for (int j = 0; j < r.q[i].size(); ++j) out << "," << r.dynamics->torque[i](j);
      }
    }
    for (int c = 0; c < model::kPoseDim; ++c) out << "," << r.object_pose(c);
    out << "," << r.object_error_position_m << "," << r.object_error_angle_rad << "," << r.grasp_error_position_m << ","
        << r.grasp_error_angle_rad << "," << r.bound_violation;
    for (double c : r.obstacle_clearance_m) out << "," << c;
    if (r.dynamics) {
      const DynamicSample& d = *r.dynamics;
      for (int c = 0; c < model::kPoseDim; ++c) out << "," << d.object_velocity(c);
      out << "," << d.saturated_agents << "," << d.max_internal_force << "," << d.energy_j << "," << d.work_j << "," << d.position_residual
          << "," << d.velocity_residual;
    }
    for (const auto& name : solvers) {
      const auto it = std::find_if(r.solves.begin(), r.solves.end(), [&](const SolveSample& s) { return s.name == name; });
      if (it == r.solves.end()) {
        out << ",,,,," << std::string(static_cast<std::size_t>(scenario_.horizon * model::kPoseDim), ',');
      } else {
        out << "," << ocp::to_string(it->status) << "," << policy::to_string(it->source) << "," << ocp::to_string(it->solver)
            << "," << it->iterations << "," << it->solve_time_ms;
        for (int k = 1; k <= scenario_.horizon; ++k)
          for (int c = 0; c < model::kPoseDim; ++c)
            out << "," << (k < static_cast<int>(it->predicted_object_poses.size()) ? it->predicted_object_poses[k](c) : NAN);
      }
    }
    out << "," << r.cycle_time_ms << "\n";
  }
}

}  // namespace coop::run
