#pragma once
// The closed loop in one process (no DDS): the scenario's controllers and the kinematic plant, step by step,
// recorded for the summary. The lock-step clock: each period is solved, then the plant advances.
#include <functional>

#include "coop/run/recorder.hpp"
#include "coop/scenario/scenario.hpp"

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

/// Runs the scenario to its duration. `progress` (optional) is called once per period.
InprocResult run_inproc(const scenario::Scenario& scenario, run::Recorder& recorder,
                        const std::function<void(const Progress&)>& progress = {});

}  // namespace coop::sim
