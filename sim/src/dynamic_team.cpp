#include "coop/sim/dynamic_team.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "coop/core/error.hpp"

namespace coop::sim {
namespace {

constexpr int kPose = model::kPoseDim;
constexpr int kLinearizedSubsteps = 10;  // RK4 steps per period of the CNMPC's J^+ flow (as its prediction, finer)

Eigen::VectorXd pseudo_inverse_times(const model::AgentModel& a, const Eigen::VectorXd& q, const model::Pose5& w) {
  Eigen::MatrixXd j(kPose, a.dof());
  a.object_pose_jacobian(q, j);
  return j.transpose() * (j * j.transpose()).ldlt().solve(w);
}

}  // namespace

DynamicTeam::DynamicTeam(const scenario::Scenario& sc)
    : plant_kind_(sc.simulation.plant),
      inner_loop_(sc.controller.inner_loop),
      input_(sc.scheme == scenario::Scheme::cnmpc ? model::TorqueInput::object_acceleration : model::TorqueInput::joint_acceleration),
      h_(sc.sampling_time_s),
      truth_(sc.team_dynamics(1.0)),
      bandwidth_(sc.controller.tracking_bandwidth_rad_s),
      noise_(sc.simulation) {
  const model::TeamDynamics controller = sc.team_dynamics(sc.controller.model_scale);
  const auto models = sc.agent_models();
  model::TeamState initial;
  DynamicPlantOptions options;
  model::Pose5 pose = model::Pose5::Zero();
  for (std::size_t i = 0; i < sc.agents.size(); ++i) {
    const auto& a = sc.agents[i];
    shares_.push_back(a.dynamics->load_share);
    leads_.push_back(a.priority == 1);
    laws_.emplace_back(controller.agents()[i], controller.object(), a.dynamics->load_share, sc.controller.null_space_gain);
    initial.q.push_back(a.initial);
    initial.qd.push_back(Eigen::VectorXd::Zero(a.dof()));
    pose += models[i].object_pose(a.initial) / static_cast<double>(sc.agents.size());
    options.torque_min.push_back(a.dynamics->torque_min);
    options.torque_max.push_back(a.dynamics->torque_max);
    inputs_.push_back(Eigen::VectorXd::Zero(input_ == model::TorqueInput::object_acceleration ? kPose : a.dof()));
    input_min_.push_back(sc.cnmpc ? sc.cnmpc->input_min : a.input_min);
    input_max_.push_back(sc.cnmpc ? sc.cnmpc->input_max : a.input_max);
  }
  initial.object_pose = pose;
  options.load_shares = shares_;
  if (plant_kind_ == scenario::Plant::full) {
    plant_ = std::make_unique<DynamicPlant>(truth_, initial, options);
    sample_ = plant_->last_sample();
  } else {
    linearized_ = initial;
    log_linearized_sample();
  }
}

DynamicTeam::~DynamicTeam() = default;

const model::TeamState& DynamicTeam::state() const { return plant_ ? plant_->state() : linearized_; }

void DynamicTeam::start_period(double duration_s) {
  constexpr double kReseed = 0.1;  // m, rad: a reference this far off the measurement starts again from it
  const auto& s = state();
  const bool object_space = input_ == model::TorqueInput::object_acceleration;
  period_start_s_ = plant_ ? plant_->time_s() : t_s_;
  const bool first = reference_position_.empty();
  reference_position_.resize(s.q.size());
  reference_rate_.resize(s.q.size());
  reference_joints_.resize(s.q.size());
  for (std::size_t i = 0; i < s.q.size(); ++i) {
    const auto& a = truth_.agents()[i].kinematics();  // the robot's own kinematics: exact in every parameter set
    Eigen::VectorXd position = s.q[i], rate = s.qd[i];
    if (object_space) {
      Eigen::MatrixXd j(kPose, a.dof());
      a.object_pose_jacobian(s.q[i], j);
      position = a.object_pose(s.q[i]);
      rate = j * s.qd[i];
    }
    bool reseed = first;
    if (!first) {  // the last period's input over its duration
      const double h = previous_duration_s_;
      const Eigen::VectorXd& u = previous_inputs_[i];
      if (object_space) reference_joints_[i] += h * pseudo_inverse_times(a, reference_joints_[i], reference_rate_[i] + 0.5 * h * u);
      reference_position_[i] += h * reference_rate_[i] + (0.5 * h * h) * u;
      reference_rate_[i] += h * u;
      Eigen::VectorXd off = reference_position_[i] - position;
      if (object_space)
        for (int c = 3; c < kPose; ++c) off(c) = std::remainder(off(c), 2.0 * M_PI);
      reseed = off.cwiseAbs().maxCoeff() > kReseed || (object_space && (reference_joints_[i] - s.q[i]).cwiseAbs().maxCoeff() > kReseed);
    }
    if (reseed) {
      reference_position_[i] = position;
      reference_rate_[i] = rate;
      reference_joints_[i] = s.q[i];
    }
  }
  previous_inputs_ = inputs_;
  previous_duration_s_ = duration_s;
}

Eigen::VectorXd DynamicTeam::law_torque(std::size_t i, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const {
  if (bandwidth_ <= 0.0 || reference_position_.empty()) return laws_[i].torque(input_, q, qd, inputs_[i]);
  // the input, plus a PD on the deviation from what it predicts since the period's start
  const double tau = t - period_start_s_, kp = bandwidth_ * bandwidth_, kd = 2.0 * bandwidth_;
  const Eigen::VectorXd& u = inputs_[i];
  const Eigen::VectorXd position_ref = reference_position_[i] + tau * reference_rate_[i] + (0.5 * tau * tau) * u;
  const Eigen::VectorXd rate_ref = reference_rate_[i] + tau * u;
  Eigen::VectorXd position, rate;
  if (input_ == model::TorqueInput::joint_acceleration) {
    position = q;
    rate = qd;
  } else {
    const auto& a = truth_.agents()[i].kinematics();
    Eigen::MatrixXd j(kPose, a.dof());
    a.object_pose_jacobian(q, j);
    position = a.object_pose(q);
    rate = j * qd;
  }
  Eigen::VectorXd error = position_ref - position, rate_error = rate_ref - rate;
  if (input_ == model::TorqueInput::joint_acceleration) {
    if (!leads_[i]) {
      // a follower: the PD in its self-motion only (Pi = I - J^+ J); in the object's directions it is compliant,
      // its input fed forward, and the leader's PD holds the object for the team
      const auto& a = truth_.agents()[i].kinematics();
      Eigen::MatrixXd j(kPose, a.dof());
      a.object_pose_jacobian(q, j);
      const Eigen::LDLT<Eigen::MatrixXd> jjt = (j * j.transpose()).ldlt();
      error -= j.transpose() * jjt.solve(j * error);
      rate_error -= j.transpose() * jjt.solve(j * rate_error);
    }
    return laws_[i].torque(input_, q, qd, u + kd * rate_error + kp * error);
  }
  for (int c = 3; c < kPose; ++c) error(c) = std::remainder(error(c), 2.0 * M_PI);  // roll and yaw wrapped
  // and the self-motion held at the reference's (its rate damped by the law's k_N)
  return laws_[i].torque(q, qd, u + kd * rate_error + kp * error, kp * (reference_joints_[i] - q));
}

void DynamicTeam::advance(const std::vector<Eigen::VectorXd>& inputs, double duration_s) {
  if (inputs.size() != inputs_.size()) throw Error("dynamic team: " + std::to_string(inputs.size()) + " inputs for " + std::to_string(inputs_.size()) + " agents");
  for (std::size_t i = 0; i < inputs.size(); ++i)
    if (inputs[i].size() != inputs_[i].size() || !inputs[i].allFinite())
      throw Error("dynamic team: agent " + std::to_string(i + 1) + "'s input must have " + std::to_string(inputs_[i].size()) + " finite entries");
  inputs_ = inputs;
  start_period(duration_s);
  if (!plant_) {
    advance_linearized(duration_s);
    return;
  }
  if (inner_loop_.kind == scenario::InnerLoop::Kind::continuous) {
    const DynamicPlant::TorqueSource law = [this](std::size_t i, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
      return law_torque(i, t, q, qd);
    };
    sample_ = plant_->advance(duration_s, law);
    return;
  }
  // a digital loop: the torques computed from the state at each tick, held until the next
  const int ticks = inner_loop_.kind == scenario::InnerLoop::Kind::hold ? 1 : std::max(1, static_cast<int>(std::lround(duration_s * inner_loop_.rate_hz)));
  for (int t = 0; t < ticks; ++t) {
    std::vector<Eigen::VectorXd> held;
    for (std::size_t i = 0; i < laws_.size(); ++i) held.push_back(law_torque(i, plant_->time_s(), plant_->state().q[i], plant_->state().qd[i]));
    const DynamicPlant::TorqueSource zoh = [&held](std::size_t i, double, const Eigen::VectorXd&, const Eigen::VectorXd&) { return held[i]; };
    sample_ = plant_->advance(duration_s / ticks, zoh);
  }
}

void DynamicTeam::advance_linearized(double h) {
  auto& s = linearized_;
  if (input_ == model::TorqueInput::joint_acceleration) {
    for (std::size_t i = 0; i < s.q.size(); ++i) {  // q'' = u, exactly
      s.q[i] += h * s.qd[i] + (0.5 * h * h) * inputs_[i];
      s.qd[i] += h * inputs_[i];
    }
    s.object_pose.setZero();
    s.object_velocity.setZero();
    for (std::size_t i = 0; i < s.q.size(); ++i) {
      const auto& a = truth_.agents()[i].kinematics();
      Eigen::MatrixXd j(kPose, a.dof());
      a.object_pose_jacobian(s.q[i], j);
      s.object_pose += a.object_pose(s.q[i]) / static_cast<double>(s.q.size());
      s.object_velocity += j * s.qd[i] / static_cast<double>(s.q.size());
    }
  } else {  // x_o'' = u; q_i' = J_i^+(q_i) (v_o + t u) by RK4
    const model::Pose5 u = inputs_[0], v0 = s.object_velocity;
    const double dt = h / kLinearizedSubsteps;
    for (std::size_t i = 0; i < s.q.size(); ++i) {
      const auto& a = truth_.agents()[i].kinematics();
      auto f = [&](const Eigen::VectorXd& q, double t) { return pseudo_inverse_times(a, q, v0 + t * u); };
      Eigen::VectorXd q = s.q[i];
      for (int k = 0; k < kLinearizedSubsteps; ++k) {
        const double t = k * dt;
        const Eigen::VectorXd k1 = f(q, t), k2 = f(q + 0.5 * dt * k1, t + 0.5 * dt), k3 = f(q + 0.5 * dt * k2, t + 0.5 * dt),
                              k4 = f(q + dt * k3, t + dt);
        q += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
      s.q[i] = q;
    }
    s.object_pose += h * v0 + (0.5 * h * h) * u;
    s.object_velocity += h * u;
    for (std::size_t i = 0; i < s.q.size(); ++i) s.qd[i] = pseudo_inverse_times(truth_.agents()[i].kinematics(), s.q[i], s.object_velocity);
  }
  t_s_ += h;
  log_linearized_sample();
}

void DynamicTeam::log_linearized_sample() {
  const auto& s = linearized_;
  sample_.time_s = t_s_;
  sample_.energy_j = truth_.energy(s);
  sample_.work_j = 0.0;  // not integrated: the prediction model is not driven by the torques
  sample_.saturated_agents = 0;
  sample_.torque.clear();
  std::vector<model::AgentTerms> terms(s.q.size());
  double position = 0.0, velocity = 0.0;
  for (std::size_t i = 0; i < s.q.size(); ++i) {
    sample_.torque.push_back(laws_[i].torque(input_, s.q[i], s.qd[i], inputs_[i]));
    truth_.agents()[i].terms(s.q[i], s.qd[i], terms[i]);
    model::Pose5 c = truth_.agents()[i].kinematics().object_pose(s.q[i]) - s.object_pose;
    position = std::max(position, c.cwiseAbs().maxCoeff());
    velocity = std::max(velocity, (terms[i].jacobian * s.qd[i] - s.object_velocity).cwiseAbs().maxCoeff());
  }
  sample_.position_residual = position;
  sample_.velocity_residual = velocity;
  model::TeamAccelerations acc;
  truth_.accelerations(s, terms, sample_.torque, acc);
  sample_.max_internal_force = 0.0;
  for (const auto& f : truth_.internal_force(s, acc, shares_)) sample_.max_internal_force = std::max(sample_.max_internal_force, f.norm());
}

Eigen::VectorXd DynamicTeam::braking_input(std::size_t agent) const {
  const Eigen::VectorXd rate = input_ == model::TorqueInput::object_acceleration ? Eigen::VectorXd(state().object_velocity) : state().qd.at(agent);
  return (-rate / h_).cwiseMax(input_min_.at(agent)).cwiseMin(input_max_.at(agent));
}

std::pair<std::vector<Eigen::VectorXd>, std::vector<Eigen::VectorXd>> DynamicTeam::measure() {
  const auto& s = state();
  return {noise_.measure(s.q), s.qd};
}

}  // namespace coop::sim
