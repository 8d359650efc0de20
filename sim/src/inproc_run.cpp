#include "coop/sim/inproc_run.hpp"

#include <chrono>

#include "coop/control/team_controller.hpp"
#include "coop/sim/delay_line.hpp"
#include "coop/sim/kinematic_plant.hpp"

namespace coop::sim {

InprocResult run_inproc(const scenario::Scenario& sc, run::Recorder& recorder,
                        const std::function<void(const Progress&)>& progress) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  control::TeamController controller(sc);
  KinematicPlant plant(sc);
  const int steps = sc.steps();
  DelayLine delay(sc.simulation.delay_s, sc.sampling_time_s);  // the controller sees the past measurement
  for (int k = 0; k < steps; ++k) {
    const auto& measured = delay.push(plant.measure());
    const auto cycle_start = clock::now();
    control::TeamCommand cmd = controller.step(measured);
    const double cycle_ms = std::chrono::duration<double, std::milli>(clock::now() - cycle_start).count();
    recorder.record(k * sc.sampling_time_s, plant.states(), cmd.joint_rates, cmd.reports, cycle_ms);
    plant.advance(cmd.joint_rates, sc.sampling_time_s);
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
  recorder.record(steps * sc.sampling_time_s, plant.states(), {}, std::vector<run::SolveSample>{}, 0.0);
  InprocResult result;
  result.summary = recorder.summary("inproc", std::chrono::duration<double>(clock::now() - start).count());
  return result;
}

}  // namespace coop::sim
