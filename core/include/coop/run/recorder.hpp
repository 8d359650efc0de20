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

/// The dynamic model's plant at one instant (docs/dynamics.md: what it logs per sample).
struct DynamicSample {
  std::vector<VectorXd> qd;                  ///< per agent, true
  model::Pose5 object_pose = model::Pose5::Zero(), object_velocity = model::Pose5::Zero();  ///< the plant's own
  std::vector<VectorXd> torque;              ///< per agent, applied at t (after saturation)
  int saturated_agents = 0;                  ///< agents whose torque hit a limit at t
  double max_internal_force = 0.0;           ///< max_i |F_i - c_i (M_o x_o'' + h_o)| (N and N m mixed: the 5-D wrench's norm)
  double energy_j = 0.0, work_j = 0.0;       ///< kinetic + potential; the work of the torques and damping since t = 0
  double position_residual = 0.0, velocity_residual = 0.0;  ///< the grasp constraints' max |k_i - x_o|, |J_i q_i' - x_o'|
};

/// One sampling instant: the true state at t and what was applied over [t, t + h).
struct StepRecord {
  double t_s = 0.0;
  std::vector<VectorXd> q;                    ///< per agent, true
  std::vector<VectorXd> rates;                ///< per agent, the input applied (empty at the final instant): joint rates,
                                              ///< or (dynamic) joint accelerations (DNMPC) / the object's acceleration (CNMPC)
  std::vector<model::Pose5> object_poses;     ///< per agent: the pose its state implies
  model::Pose5 object_pose = model::Pose5::Zero();  ///< their mean (kinematic), the plant's own (dynamic)
  std::optional<DynamicSample> dynamics;      ///< the dynamic model only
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
  /// The same on the plant's whole path, the samples and between them (kRecordedSubsteps points per period: the joints
  /// interpolated linearly, which is the kinematic plant's motion under the zero-order hold; the dynamic
  /// model's by the cubic through q and q' at both ends). Reported, not judged: the controllers constrain
  /// the samples only. +inf without obstacles.
  double min_obstacle_clearance_between_samples_m = 0.0;
  double max_grasp_error_position_m = 0.0, max_grasp_error_angle_rad = 0.0;
  double max_bound_violation = 0.0;
  double min_singularity_margin = 0.0;
  std::vector<std::pair<std::string, Stats>> solve_time_ms;
  std::vector<std::pair<std::string, Stats>> iterations;
  Stats cycle_time_ms;
  int solver_failures = 0, deadline_misses = 0, fallbacks = 0, stops = 0;
  int recoveries = 0;  ///< follower steps planned with the coupling relaxed (a follower catching up)
  std::vector<std::pair<std::string, std::map<std::string, int>>> solver_steps;  ///< per controller: steps per solver
  int dropped_samples = 0;      ///< invalid DDS samples the participants dropped (dds transport)
  double peak_memory_mb = 0.0;  ///< the running process's peak resident set (0: not measured)
  std::optional<DevicePathSummary> device_path;
  /// The dynamic model's plant over the run.
  struct Dynamics {
    std::string plant;                      ///< full | linearized
    double max_internal_force = 0.0;        ///< the largest internal wrench (norm)
    std::vector<double> max_torque;         ///< per agent: max |tau| over coordinates and time (N, N m)
    int saturated_samples = 0;              ///< samples at which some agent's torque was saturated
    double max_position_residual = 0.0, max_velocity_residual = 0.0;
    double energy_balance_error_j = -1.0;   ///< full plant: max |E(t) - E(0) - W(t)| (the integration's error); < 0: not
                                            ///< measured (the linearized plant is not driven by the torques)
  };
  std::optional<Dynamics> dynamics;

  /// Why the task failed (empty when it did not): "not converged", "collision", "bound violation",
  /// "solver failure".
  std::vector<std::string> failures() const;
  std::string to_json() const;
};

/// Points per sampling period at which Summary::min_obstacle_clearance_between_samples_m looks.
constexpr int kRecordedSubsteps = 20;

class Recorder {
 public:
  explicit Recorder(const scenario::Scenario& scenario);
  /// The true states at t, the applied rates (empty at the final instant) and what the controllers did.
  void record(double t_s, const std::vector<VectorXd>& q, const std::vector<VectorXd>& rates,
              const std::vector<policy::SolveReport>& reports, double cycle_time_ms);
  /// The same with the solves as they arrive from DDS samples.
  void record(double t_s, const std::vector<VectorXd>& q, const std::vector<VectorXd>& rates,
              std::vector<SolveSample> solves, double cycle_time_ms);
  /// Either, for the dynamic model: the plant's sample (its object pose is the record's).
  void record(double t_s, const std::vector<VectorXd>& q, const std::vector<VectorXd>& inputs,
              const std::vector<policy::SolveReport>& reports, double cycle_time_ms, DynamicSample dynamics);
  void record(double t_s, const std::vector<VectorXd>& q, const std::vector<VectorXd>& inputs, std::vector<SolveSample> solves,
              double cycle_time_ms, std::optional<DynamicSample> dynamics);
  /// What agent i's input has: its n joints, or 5 (the dynamic CNMPC's object acceleration).
  int input_size(std::size_t agent) const;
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
  /// The smallest clearance of any agent's implied object on the path from sample a to sample b.
  double clearance_between(const StepRecord& a, const StepRecord& b) const;
};

}  // namespace coop::run
