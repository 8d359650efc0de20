#pragma once
// The time series of a run and its summary (docs/run-format.md: summary.json), computed from the plant's true
// states. Knows nothing of transports: `coop run` feeds it from the in-process loop or from DDS samples.
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "coop/policy/object_plan.hpp"
#include "coop/scenario/scenario.hpp"

namespace coop::run {

using Eigen::VectorXd;

/// One solve as recorded.
struct SolveSample {
  std::string name;  ///< participant_name()
  ocp::SolveStatus status = ocp::SolveStatus::failed;
  policy::PlanSource source = policy::PlanSource::stopped;
  ocp::SolverKind solver = ocp::SolverKind::ipopt;  ///< whose plan this is
  int iterations = 0;
  double solve_time_ms = 0.0;
  std::vector<model::Pose5> predicted_object_poses;  ///< k = 0 .. N
};

/// One sampling instant: the true state at t and what was applied over [t, t + h).
struct StepRecord {
  double t_s = 0.0;
  std::vector<VectorXd> q;                    ///< per agent, true
  std::vector<VectorXd> rates;                ///< per agent, applied (empty at the final instant)
  std::vector<model::Pose5> object_poses;     ///< per agent: the pose its state implies
  model::Pose5 object_pose = model::Pose5::Zero();  ///< their mean
  double object_error_position_m = 0.0, object_error_angle_rad = 0.0;
  std::vector<double> obstacle_clearance_m;   ///< per obstacle, smallest over the agents' implied poses
  /// Largest pairwise spread of the agents' implied poses, componentwise (as the coupling bound is).
  double grasp_error_position_m = 0.0, grasp_error_angle_rad = 0.0;
  double bound_violation = 0.0;               ///< largest excess of any state or applied input over its bounds
  std::vector<double> singularity_margin;     ///< per agent
  std::vector<SolveSample> solves;
  double cycle_time_ms = 0.0;
};

struct Stats {
  double median = 0.0, p90 = 0.0, max = 0.0;
};
Stats stats_of(std::vector<double> values);

/// A run through the simulated devices: the device path's latencies, the drivers' counters, and what the
/// world did after a Stop.
struct DevicePathSummary {
  Stats frame_to_state_ms;    ///< a motion-capture frame's arrival at an actuator -> its AgentState out
  Stats command_to_wire_ms;   ///< a command's arrival at an actuator -> its bytes on the serial lines
  std::vector<std::pair<std::string, std::map<std::string, std::uint64_t>>> counters;  ///< per actuator
  std::string fault;                       ///< the injected fault (empty: none)
  double fault_to_stop_s = -1.0;           ///< its injection -> the Stop (< 0: no Stop)
  std::vector<double> at_rest_after_stop_s;  ///< per robot: the Stop -> at rest (< 0: not within 1 s)
};

struct Summary {
  std::string scenario, model, scheme, transport;
  int agents = 0, steps = 0;
  double sim_time_s = 0.0, wall_time_s = 0.0;
  bool converged = false;
  double converged_at_s = -1.0;  ///< < 0: never
  double final_error_position_m = 0.0, final_error_angle_rad = 0.0;
  std::vector<double> final_agent_errors;  ///< |q_i - q_i,des| (2-norm over all joints)
  double min_obstacle_clearance_m = 0.0;   ///< +inf without obstacles
  double max_grasp_error_position_m = 0.0, max_grasp_error_angle_rad = 0.0;
  double max_bound_violation = 0.0;
  double min_singularity_margin = 0.0;
  std::vector<std::pair<std::string, Stats>> solve_time_ms;
  std::vector<std::pair<std::string, Stats>> iterations;
  Stats cycle_time_ms;
  int solver_failures = 0, deadline_misses = 0, fallbacks = 0, stops = 0;
  std::vector<std::pair<std::string, std::map<std::string, int>>> solver_steps;  ///< per controller: steps per solver
  int dropped_samples = 0;      ///< invalid DDS samples the participants dropped (dds transport)
  double peak_memory_mb = 0.0;  ///< the running process's peak resident set (0: not measured)
  std::optional<DevicePathSummary> device_path;

  /// Why the task failed (empty when it did not): "not converged", "collision", "bound violation",
  /// "solver failure".
  std::vector<std::string> failures() const;
  std::string to_json() const;
};

class Recorder {
 public:
  explicit Recorder(const scenario::Scenario& scenario);
  /// The true states at t, the applied rates (empty at the final instant) and what the controllers did.
  void record(double t_s, const std::vector<VectorXd>& q, const std::vector<VectorXd>& rates,
              const std::vector<policy::SolveReport>& reports, double cycle_time_ms);
  /// The same with the solves as they arrive from DDS samples.
  void record(double t_s, const std::vector<VectorXd>& q, const std::vector<VectorXd>& rates,
              std::vector<SolveSample> solves, double cycle_time_ms);
  const std::vector<StepRecord>& steps() const { return steps_; }
  const model::Pose5& object_goal() const { return object_goal_; }
  Summary summary(const std::string& transport, double wall_time_s) const;
  /// The series as CSV, one row per instant, a header line naming every column (with units).
  void write_csv(const std::string& path) const;  ///< throws Error naming the file when it cannot be written
  void write_csv(std::ostream& out) const;

 private:
  const scenario::Scenario& scenario_;
  std::vector<model::AgentModel> models_;
  model::Pose5 object_goal_;
  std::vector<StepRecord> steps_;
};

}  // namespace coop::run
