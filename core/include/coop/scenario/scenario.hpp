#pragma once
// A scenario: everything one run needs (docs/scenario.md). Loading validates every key and
// collects every problem, each with the file, the key path (agents[1].links, 0-based) and what is wrong.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "coop/ocp/solve_result.hpp"
#include "coop/config/problem.hpp"
#include "coop/core/error.hpp"
#include "coop/model/agent.hpp"
#include "coop/model/dynamics.hpp"
#include "coop/model/geometry.hpp"

namespace coop::scenario {

enum class Model { kinematic, dynamic };
enum class Scheme { dnmpc, cnmpc };
enum class Clock { lockstep, realtime };
/// What the robots are in a simulated run: the plant alone, or simulated hardware behind the real drivers.
enum class Devices { none, simulated };

struct Tolerance {
  double position_m = 0.0;
  double angle_rad = 0.0;
};

/// Dynamic model only (the thesis gives no masses; scenario files state them with their source).
struct AgentDynamicsSpec {
  /// base_mass, base_inertia, link_masses; link_com (default l/2) and link_inertia (default a uniform
  /// slender link: m l^2 / 12, m l^2 / 12, 0), damping (default none)
  model::AgentInertia inertia;
  double load_share = 0.0;                  ///< c_i in [0, 1], sum over agents 1 (2.44)
  Eigen::VectorXd torque_min, torque_max;   ///< n each (N, N, N m, N m...); default -inf / +inf
};

struct AgentSpec {
  int id = 0;
  int priority = 0;  ///< 1 = leader
  std::vector<double> links_m;
  Eigen::Vector3d grasp_offset_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d grasp_rotation_rpy_rad = Eigen::Vector3d::Zero();
  Eigen::VectorXd initial, goal;                           ///< q(0), q_des
  Eigen::VectorXd state_min, state_max;                    ///< default -inf / +inf
  /// default -inf / +inf: joint rates (kinematic DNMPC) or joint accelerations (dynamic DNMPC)
  Eigen::VectorXd input_min, input_max;
  Eigen::VectorXd Q, P, R;                                 ///< DNMPC diagonal weights (empty for CNMPC)
  std::optional<model::AgentBound> bound;                  ///< bounding ellipsoid for agent-agent/obstacle
  std::optional<AgentDynamicsSpec> dynamics;

  int dof() const { return 3 + static_cast<int>(links_m.size()); }
  model::AgentModel model() const;
};

struct ObjectSpec {
  double bounding_radius_m = 0.0;
  std::optional<double> mass_kg;
  std::optional<Eigen::Vector3d> inertia_kgm2;  ///< principal moments, object frame
};

struct CnmpcSpec {
  model::Pose5 object_goal = model::Pose5::Zero();
  Eigen::VectorXd input_min, input_max;  ///< object twist (kinematic) or acceleration (dynamic), 5 entries
  Eigen::VectorXd Q, P, R;
};

/// Dynamic model: the torque law evaluated continuously (state feedback inside the plant), at a fixed rate
/// (zero-order held, a digital loop), or once per sample and held (for study: it degrades).
struct InnerLoop {
  enum class Kind { continuous, rate, hold } kind = Kind::continuous;
  double rate_hz = 0.0;  ///< Kind::rate
};

/// Controller options (optional key `controller`; docs/scenario.md).
/// The controllers' terminal cost: the file's diagonal P, or the Riccati weight of the linearization at the
/// goal (control/terminal_cost.hpp)
enum class TerminalCost { diagonal_P, riccati };

/// A Kalman filter on each controller's measured state (control/state_estimator.hpp).
struct EstimatorSpec {
  std::optional<Tolerance> measurement_std;  ///< per coordinate of q (positions m, angles rad); unset: simulation.noise
  Tolerance process_std{5e-4, 5e-4};         ///< the plant's deviation from the prediction, per period
};

struct ControllerSpec {
  /// CNMPC discretization of q' = J^+ u: rk4 or euler; unset: euler for the kinematic model (exactly what its
  /// plant does under the zero-order hold), rk4 for the dynamic one (its twist grows over the step)
  std::optional<bool> rk4;
  TerminalCost terminal_cost = TerminalCost::diagonal_P;
  std::optional<EstimatorSpec> estimator;  ///< unset: the controllers plan from the measurement as it is
  /// The measurement delay the controllers compensate (s, whole periods): they predict the state forward over
  /// it with the inputs they applied. 0: none
  double measurement_delay_s = 0.0;
  /// On the real-time clock: the controllers plan from the state at the instant their command will act, the
  /// command latency they measure on their own clock (policy::CommandLatency), and a DNMPC follower takes the
  /// higher ranks' plans from that instant too. No effect on the lock-step clock (the plant waits).
  bool latency_compensation = true;
  /// Kinematic DNMPC: the share of each follower's rate bounds the leader's plan may ask of it (its
  /// follower-rate rows, control/follower_rates.hpp); 0: none (the thesis' leader, which ignores its followers)
  double follower_rate_share = 0.0;
  double obstacle_margin_m = 0.0;   ///< added to the object's radius in the controllers (noise, delay)
  double state_margin = 0.0;        ///< the controllers keep the agents' finite state bounds tightened by this (m, rad)
  double singularity_margin = 0.0;  ///< > 0: constrain AgentModel::singularity_margin >= this (else bounds only)
  bool soft_coupling = false;       ///< exact L1 penalty instead of hard coupling rows (DNMPC followers)
  bool soft_obstacles = false;      ///< exact L1 penalty instead of hard obstacle rows
  double soft_penalty = 1e3;        ///< cost per unit of soft-constraint violation
  double time_budget_s = 0.0;       ///< a solve's wall-clock budget (s); 0: none in lock-step, the sampling time on the real-time clock
  int max_iterations = 100;
  ocp::SolverKind solver = ocp::SolverKind::rti;  ///< ipopt | sqp | rti (docs/ocp.md); rti: the fastest that passes every test
  // dynamic model only
  InnerLoop inner_loop;             ///< how each robot's torque law runs between samples
  double null_space_gain = 10.0;    ///< k_N (1/s): damps the self-motion the dynamic CNMPC does not predict
  double model_scale = 1.0;         ///< the controllers' masses and inertias are the true ones times this (mismatch)
  /// w (rad/s): the inner loop's PD (w^2, 2 w) on the deviation from the period's predicted trajectory; 0: none
  double tracking_bandwidth_rad_s = 20.0;
  /// The agents' torque limits as rows of the OCP (every stage k < N; control/torque_rows.hpp); else only the
  /// plant saturates the torques
  bool torque_rows = false;
  /// The fraction of every torque limit the rows leave to the inner loop's feedback (its PD, the controller's
  /// model error): the rows keep (1 - this) of each limit
  double torque_headroom = 0.1;
};

/// Dynamic model: the full closed chain (the default), or the controllers' own prediction model (the thesis'
/// closed loop, docs/dynamics.md).
enum class Plant { full, linearized };

struct SimulationSpec {
  Clock clock = Clock::lockstep;
  Plant plant = Plant::full;
  double gravity_m_s2 = model::kStandardGravity;
  Devices devices = Devices::none;
  double position_noise_std_m = 0.0;
  double angle_noise_std_rad = 0.0;
  double delay_s = 0.0;
  std::uint64_t seed = 1;
};

struct Scenario {
  std::string name;
  Model model = Model::kinematic;
  Scheme scheme = Scheme::dnmpc;
  double sampling_time_s = 0.0;
  int horizon = 0;
  double duration_s = 0.0;
  Tolerance goal_tolerance{0.01, 0.03};
  ObjectSpec object;
  std::vector<AgentSpec> agents;
  std::optional<Tolerance> coupling_tolerance;
  /// Dynamic DNMPC: the followers' pose-rate coupling (m/s, rad/s), coupling_tolerance.velocity / .angular_velocity.
  std::optional<Tolerance> coupling_velocity_tolerance;
  std::vector<model::Ellipsoid> obstacles;
  std::optional<CnmpcSpec> cnmpc;
  ControllerSpec controller;
  SimulationSpec simulation;

  int steps() const;  ///< duration / sampling time, rounded
  /// Every agent's model, with roll and yaw on the branch of agents[0]'s initial object pose, so that the
  /// agents' unwrapped angles of the one object agree (not only modulo 2 pi).
  std::vector<model::AgentModel> agent_models() const;
  /// Dynamic model: the team's dynamics (agent_models(), the masses and inertias times `inertia_scale`,
  /// simulation.gravity). Throws coop::Error for a kinematic scenario.
  model::TeamDynamics team_dynamics(double inertia_scale = 1.0) const;
};

/// Parses and validates scenario text; `file` names it in the problems. Throws config::FileError.
Scenario parse_scenario(const std::string& text, const std::string& file);
/// Reads and parses a file. Throws config::FileError (also for an unreadable file).
Scenario load_scenario(const std::string& path);
/// All problems of a file; empty when it is valid.
std::vector<config::Problem> validate_scenario_file(const std::string& path);

std::string to_string(Model m);
std::string to_string(Scheme s);
std::string to_string(Clock c);
std::string to_string(Devices d);
std::string to_string(Plant p);

}  // namespace coop::scenario
