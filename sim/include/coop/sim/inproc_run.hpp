#pragma once
// The closed loop in one process (no DDS): the scenario's controllers and the plant (kinematic, or the
// dynamic team with its inner loops), step by step, recorded for the summary. The lock-step clock: each
// period is solved, then the plant advances.
#include <functional>

#include "coop/run/recorder.hpp"
#include "coop/scenario/scenario.hpp"
#include "coop/sim/dynamic_plant.hpp"

namespace coop::sim {

struct Progress {
  double sim_time_s = 0.0, duration_s = 0.0;
  double object_error_m = 0.0;
  double last_solve_ms = 0.0;
  double wall_time_s = 0.0;
};

struct InprocResult {
  run::Summary summary;
};

/// The dynamic plant's sample as the run record keeps it.
run::DynamicSample dynamic_sample(const model::TeamState& state, const PlantSample& sample);

/// Runs the scenario to its duration. `progress` (optional) is called once per period.
InprocResult run_inproc(const scenario::Scenario& scenario, run::Recorder& recorder,
                        const std::function<void(const Progress&)>& progress = {});

}  // namespace coop::sim
