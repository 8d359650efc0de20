#include "coop/sim/inproc_run.hpp"

#include <chrono>

#include "coop/control/team_controller.hpp"
#include "coop/sim/delay_line.hpp"
#include "coop/sim/dynamic_team.hpp"
#include "coop/sim/kinematic_plant.hpp"

namespace coop::sim {

run::DynamicSample dynamic_sample(const model::TeamState& state, const PlantSample& p) {
  run::DynamicSample d;
  d.qd = state.qd;
  d.object_pose = state.object_pose;
  d.object_velocity = state.object_velocity;
  d.torque = p.torque;
  d.saturated_agents = p.saturated_agents;
  d.max_internal_force = p.max_internal_force;
  d.energy_j = p.energy_j;
  d.work_j = p.work_j;
  d.position_residual = p.position_residual;
  d.velocity_residual = p.velocity_residual;
  return d;
}

namespace {

// [q; q'] per agent, for the delay line, and back
std::vector<Eigen::VectorXd> stack(const std::vector<Eigen::VectorXd>& q, const std::vector<Eigen::VectorXd>& qd) {
  std::vector<Eigen::VectorXd> out;
  for (std::size_t i = 0; i < q.size(); ++i) out.push_back((Eigen::VectorXd(2 * q[i].size()) << q[i], qd[i]).finished());
  return out;
}

}  // namespace

InprocResult run_inproc(const scenario::Scenario& sc, run::Recorder& recorder,
                        const std::function<void(const Progress&)>& progress) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  control::TeamController controller(sc);
  const bool dynamic = sc.model == scenario::Model::dynamic;
  std::unique_ptr<KinematicPlant> plant;
  std::unique_ptr<DynamicTeam> team;
  if (dynamic) team = std::make_unique<DynamicTeam>(sc);
  else plant = std::make_unique<KinematicPlant>(sc);
  auto record = [&](double t, const std::vector<Eigen::VectorXd>& inputs, const std::vector<policy::SolveReport>& reports, double ms) {
    if (dynamic) recorder.record(t, team->state().q, inputs, reports, ms, dynamic_sample(team->state(), team->sample()));
    else recorder.record(t, plant->states(), inputs, reports, ms);
  };
  const int steps = sc.steps();
  DelayLine delay(sc.simulation.delay_s, sc.sampling_time_s);  // the controller sees the past measurement
  for (int k = 0; k < steps; ++k) {
    const auto cycle_start = clock::now();
    control::TeamCommand cmd;
    if (dynamic) {
      auto [q, qd] = team->measure();
      const auto& seen = delay.push(stack(q, qd));
      for (std::size_t i = 0; i < seen.size(); ++i) {
        const auto n = seen[i].size() / 2;
        q[i] = seen[i].head(n);
        qd[i] = seen[i].tail(n);
      }
      cmd = controller.step(q, qd);
    } else {
      const auto& measured = delay.push(plant->measure());
      cmd = controller.step(measured);
    }
    const double cycle_ms = std::chrono::duration<double, std::milli>(clock::now() - cycle_start).count();
    record(k * sc.sampling_time_s, cmd.inputs, cmd.reports, cycle_ms);
    if (dynamic) team->advance(cmd.inputs, sc.sampling_time_s);
    else plant->advance(cmd.inputs, sc.sampling_time_s);
    if (progress) {
      Progress p;
      p.sim_time_s = (k + 1) * sc.sampling_time_s;
      p.duration_s = steps * sc.sampling_time_s;
      p.object_error_m = recorder.steps().back().object_error_position_m;
      for (const auto& r : cmd.reports) p.last_solve_ms = std::max(p.last_solve_ms, r.result.solve_time_s * 1e3);
      p.wall_time_s = std::chrono::duration<double>(clock::now() - start).count();
      progress(p);
    }
  }
  record(steps * sc.sampling_time_s, {}, {}, 0.0);
  InprocResult result;
  result.summary = recorder.summary("inproc", std::chrono::duration<double>(clock::now() - start).count());
  return result;
}

}  // namespace coop::sim
