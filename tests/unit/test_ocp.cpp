// The transcription and the OCPs: layout, shift, and one derivative check per problem (gradient,
// sparse Jacobian and sparse Lagrangian Hessian of the NLP against central differences).
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Eigenvalues>

#include "coop/control/kinematic_problems.hpp"
#include "coop/control/terminal_cost.hpp"
#include "coop/core/error.hpp"
#include "coop/control/mpc.hpp"
#include "coop/model/rotation.hpp"
#include "coop/ocp/transcription.hpp"

using namespace coop;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

model::AgentModel thesis_agent(bool second) {
  model::Grasp g;
  g.translation_m = Eigen::Vector3d(0, 0, 0.065);
  g.rotation = model::rot_x(second ? M_PI : 0.0);
  model::AgentModel a({0.1513, 0.1432, 0.115}, g);
  if (second) {
    const model::AgentModel first = thesis_agent(false);
    a.align_angles(first.object_pose(VectorXd((VectorXd(6) << 0, 0, 0, 0, M_PI / 4, M_PI / 4).finished())),
                   (VectorXd(6) << 0, -0.56252, 0, 0, -M_PI / 4, -M_PI / 4).finished());
  }
  return a;
}

VectorXd start(bool second) {
  return second ? (VectorXd(6) << 0, -0.56252, 0, 0, -M_PI / 4, -M_PI / 4).finished()
                : (VectorXd(6) << 0, 0, 0, 0, M_PI / 4, M_PI / 4).finished();
}

control::AgentProblemConfig agent_config(bool follower) {
  control::AgentProblemConfig c(thesis_agent(follower));
  c.horizon = 3;
  c.goal = start(follower);
  c.goal(0) = 1.0;
  c.Q = (VectorXd(6) << 100, 100, 1, 1, 1, 1).finished();
  c.P = c.Q;
  c.R = (VectorXd(6) << 100, 100, 1, 10, 10, 10).finished();
  c.state_min = VectorXd::Constant(6, -10);
  c.state_max = VectorXd::Constant(6, 10);
  c.input_min = VectorXd::Constant(6, -0.7);
  c.input_max = VectorXd::Constant(6, 0.7);
  c.obstacles = {model::Ellipsoid::sphere({0.3, -0.28126, 0.35}, 0.07071)};
  model::Ellipsoid e;
  e.center_m = {0.5, -0.3, 0.3};
  e.semi_axes_m = {0.1, 0.05, 0.08};
  c.obstacles.push_back(e);
  c.object_radius_m = 0.04;
  c.follower = follower;
  c.coupling = {0.015, 0.05};
  return c;
}

control::TeamProblemConfig team_config(control::Integrator integrator) {
  control::TeamProblemConfig c;
  c.agents = {thesis_agent(false), thesis_agent(true)};
  c.horizon = 3;
  c.object_goal << 1.0, -0.28126, 0.25256, M_PI / 2, 0.0;
  for (bool second : {false, true}) {
    VectorXd g = start(second);
    g(0) = 1.0;
    c.agent_goals.push_back(g);
    c.state_min.push_back(VectorXd::Constant(6, -10));
    c.state_max.push_back(VectorXd::Constant(6, 10));
    c.rate_min.push_back(VectorXd::Constant(6, -0.7));
    c.rate_max.push_back(VectorXd::Constant(6, 0.7));
  }
  c.Q = VectorXd::Constant(17, 10.0);
  c.P = VectorXd::Constant(17, 20.0);
  c.R = VectorXd::Constant(5, 1.0);
  c.input_min = VectorXd::Constant(5, -0.2);
  c.input_max = VectorXd::Constant(5, 0.2);
  c.obstacles = {model::Ellipsoid::sphere({0.3, -0.28126, 0.35}, 0.07071)};
  c.object_radius_m = 0.04;
  c.integrator = integrator;
  return c;
}

// z near a trajectory that holds `x0`, perturbed; slacks positive.
VectorXd sample_point(const ocp::MultipleShootingNlp& nlp, const VectorXd& x0, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 0.05);
  const auto& p = nlp.problem();
  VectorXd z(nlp.num_variables());
  for (int i = 0; i < z.size(); ++i) z(i) = std::abs(noise(rng));
  for (int k = 0; k <= p.horizon(); ++k) {
    for (int i = 0; i < p.state_dim(); ++i) z(nlp.state_offset(k) + i) = x0(i) + noise(rng);
    if (k < p.horizon())
      for (int i = 0; i < p.input_dim(); ++i) z(nlp.input_offset(k) + i) = noise(rng);
  }
  return z;
}

MatrixXd dense_jacobian(ocp::MultipleShootingNlp& nlp, const VectorXd& z) {
  std::vector<double> values(nlp.jacobian_nonzeros(), NAN);
  nlp.jacobian_values(z.data(), values.data());
  MatrixXd j = MatrixXd::Zero(nlp.num_constraints(), nlp.num_variables());
  for (int i = 0; i < nlp.jacobian_nonzeros(); ++i) j(nlp.jacobian_rows()[i], nlp.jacobian_cols()[i]) += values[i];
  return j;
}

VectorXd lagrangian_gradient(ocp::MultipleShootingNlp& nlp, const VectorXd& z, double sigma, const VectorXd& lambda) {
  VectorXd g(nlp.num_variables());
  nlp.objective_gradient(z.data(), g.data());
  return sigma * g + dense_jacobian(nlp, z).transpose() * lambda;
}

void check_derivatives(const ocp::StageProblem& problem, const VectorXd& x0, int samples = 20, bool hessian = true) {
  ocp::MultipleShootingNlp nlp(problem);
  std::mt19937 rng(17);
  std::normal_distribution<double> normal;
  for (int s = 0; s < samples; ++s) {
    const VectorXd z = sample_point(nlp, x0, rng);
    const int n = nlp.num_variables(), m = nlp.num_constraints();
    VectorXd grad(n), c(m), lambda(m);
    for (int i = 0; i < m; ++i) lambda(i) = normal(rng);
    const double sigma = 0.7;
    nlp.objective_gradient(z.data(), grad.data());
    const MatrixXd jac = dense_jacobian(nlp, z);
    std::vector<double> hv(nlp.hessian_nonzeros(), NAN);
    nlp.hessian_values(z.data(), sigma, lambda.data(), hv.data());
    MatrixXd hess = MatrixXd::Zero(n, n);
    for (int i = 0; i < nlp.hessian_nonzeros(); ++i) {
      const int r = nlp.hessian_rows()[i], col = nlp.hessian_cols()[i];
      ASSERT_GE(r, col) << "Hessian entries must be in the lower triangle";
      ASSERT_TRUE(std::isfinite(hv[i]));
      hess(r, col) += hv[i];
      if (r != col) hess(col, r) += hv[i];
    }
    double worst_grad = 0, worst_jac = 0, worst_hess = 0;
    for (int i = 0; i < n; ++i) {
      const double h = 1e-6;
      VectorXd zp = z, zm = z;
      zp(i) += h;
      zm(i) -= h;
      const double fd = (nlp.objective(zp.data()) - nlp.objective(zm.data())) / (2 * h);
      worst_grad = std::max(worst_grad, std::abs(fd - grad(i)) / std::max(1.0, std::abs(grad(i))));
      VectorXd cp(m), cm(m);
      nlp.constraints(zp.data(), cp.data());
      nlp.constraints(zm.data(), cm.data());
      const VectorXd jfd = (cp - cm) / (2 * h);
      worst_jac = std::max(worst_jac, (jfd - jac.col(i)).cwiseAbs().maxCoeff() / std::max(1.0, jac.col(i).cwiseAbs().maxCoeff()));
      const VectorXd hfd = (lagrangian_gradient(nlp, zp, sigma, lambda) - lagrangian_gradient(nlp, zm, sigma, lambda)) / (2 * h);
      worst_hess = std::max(worst_hess, (hfd - hess.col(i)).cwiseAbs().maxCoeff() / std::max(1.0, hess.col(i).cwiseAbs().maxCoeff()));
    }
    EXPECT_LT(worst_grad, 1e-6);
    EXPECT_LT(worst_jac, 1e-6);
    if (hessian) {
      EXPECT_LT(worst_hess, 1e-5);
    }
  }
}

std::vector<model::Pose5> leader_plan(const model::AgentModel& leader) {
  std::vector<model::Pose5> plan;
  for (int k = 0; k <= 3; ++k) {
    VectorXd q = start(false);
    q(0) += 0.02 * k;
    plan.push_back(leader.object_pose(q));
  }
  return plan;
}

}  // namespace

TEST(Transcription, LayoutAndSparsityCounts) {
  control::AgentProblem leader(agent_config(false));
  ocp::MultipleShootingNlp nlp(leader);
  // 4 states + 3 inputs of 6, no slacks
  EXPECT_EQ(nlp.num_variables(), 4 * 6 + 3 * 6);
  // 3 defects of 6 + 2 obstacle rows on stages 1..3
  EXPECT_EQ(nlp.num_constraints(), 3 * 6 + 3 * 2);
  EXPECT_EQ(nlp.jacobian_nonzeros(), 3 * 6 * (12 + 1) + 2 * (12 + 12 + 6));
  EXPECT_EQ(nlp.hessian_nonzeros(), 3 * 78 + 21);
  VectorXd lo, hi, clo, chi;
  const VectorXd x0 = start(false);
  nlp.bounds(x0, lo, hi, clo, chi);
  EXPECT_EQ(lo.head(6), x0);
  EXPECT_EQ(hi.head(6), x0);
  EXPECT_DOUBLE_EQ(lo(nlp.input_offset(0)), -0.7);
}

TEST(Transcription, ShiftMovesEveryStageOneStepEarlier) {
  control::AgentProblem leader(agent_config(false));
  ocp::MultipleShootingNlp nlp(leader);
  VectorXd z = VectorXd::LinSpaced(nlp.num_variables(), 0, nlp.num_variables() - 1);
  const VectorXd s = nlp.shift_primal(z);
  EXPECT_EQ(s.segment(nlp.state_offset(0), 12), z.segment(nlp.state_offset(1), 12));
  EXPECT_EQ(s.segment(nlp.state_offset(1), 12), z.segment(nlp.state_offset(2), 12));
  EXPECT_EQ(s.segment(nlp.state_offset(2), 6), z.segment(nlp.state_offset(3), 6));   // x_{N-1} <- x_N
  EXPECT_EQ(s.segment(nlp.input_offset(2), 6), z.segment(nlp.input_offset(2), 6));   // last input repeated
  EXPECT_EQ(s.segment(nlp.state_offset(3), 6), z.segment(nlp.state_offset(3), 6));
}

TEST(OcpDerivatives, LeaderWithObstaclesAndSingularity) {
  auto c = agent_config(false);
  c.min_arm_manipulability = c.model.manipulability_for_margin(0.2);
  control::AgentProblem p(std::move(c));
  check_derivatives(p, start(false));
}

TEST(OcpDerivatives, FollowerWithHardCoupling) {
  control::AgentProblem p(agent_config(true));
  p.set_leader_plan(leader_plan(thesis_agent(false)));
  check_derivatives(p, start(true));
}

TEST(OcpDerivatives, FollowerWithSoftCouplingObstaclesAndAgentBounds) {
  auto c = agent_config(true);
  c.soft = {true, true, 500.0};
  model::AgentBound b;
  b.center_offset_m = {0.0, 0.0, 0.1};
  b.semi_axes_m = {0.2, 0.15, 0.25};
  c.bound = b;
  c.higher_ranked_bounds = {b};
  control::AgentProblem p(std::move(c));
  p.set_leader_plan(leader_plan(thesis_agent(false)));
  p.set_higher_ranked_bases({{{0, 0, 0.1}, {0.02, 0, 0.1}, {0.04, 0, 0.12}, {0.06, 0.01, 0.1}}});
  ocp::MultipleShootingNlp nlp(p);
  EXPECT_EQ(nlp.num_soft_rows(), 3 * (2 + 5 + 2));
  check_derivatives(p, start(true));
}

TEST(OcpDerivatives, TeamWithRk4) {
  control::TeamProblem p(team_config(control::Integrator::rk4));
  VectorXd x0(17);
  x0 << 0, -0.28126, 0.25256, M_PI / 2, 0, start(false), start(true);
  check_derivatives(p, x0, 8);
}

TEST(OcpDerivatives, TeamWithEulerAndSingularity) {
  auto c = team_config(control::Integrator::euler);
  c.min_arm_manipulability = c.agents[0].manipulability_for_margin(0.2);
  control::TeamProblem p(std::move(c));
  VectorXd x0(17);
  x0 << 0, -0.28126, 0.25256, M_PI / 2, 0, start(false), start(true);
  check_derivatives(p, x0, 8);
}

// The dynamic (order 2) problems: x = [q; q'] with u = q'' (DNMPC), and x = [x_o, v_o, q] with u the object's
// acceleration (CNMPC), whose flow q' = J^+ (v_o + t u) depends on v_o too; the follower's velocity coupling
// J(q) q' - v_o1 needs the pose's third derivatives in its Hessian.
control::AgentProblemConfig dynamic_agent_config(bool follower) {
  auto c = agent_config(follower);
  c.order = 2;
  c.Q = (VectorXd(12) << c.Q, VectorXd::Constant(6, 0.5)).finished();
  c.P = c.Q;
  c.velocity_coupling = {0.02, 0.03};
  return c;
}

VectorXd moving(const VectorXd& q) { return (VectorXd(12) << q, 0.1, -0.05, 0.02, 0.1, -0.1, 0.05).finished(); }

TEST(OcpDerivatives, DynamicLeaderWithObstaclesAndSingularity) {
  auto c = dynamic_agent_config(false);
  c.min_arm_manipulability = c.model.manipulability_for_margin(0.2);
  control::AgentProblem p(std::move(c));
  EXPECT_EQ(p.state_dim(), 12);
  check_derivatives(p, moving(start(false)));
}

TEST(OcpDerivatives, DynamicFollowerWithPoseAndVelocityCoupling) {
  control::AgentProblem p(dynamic_agent_config(true));
  EXPECT_THROW(p.set_leader_plan(leader_plan(thesis_agent(false))), coop::Error) << "an order-2 follower needs the leader's velocities";
  p.set_leader_plan(leader_plan(thesis_agent(false)), std::vector<model::Pose5>(4, (model::Pose5() << 0.2, 0.0, 0.01, 0.0, 0.0).finished()));
  EXPECT_EQ(p.constraint_dim(1), 5 + 2 + 5);  // velocity coupling, obstacles, pose coupling
  check_derivatives(p, moving(start(true)));
}

// the dynamic CNMPC (x = [x_o, v_o, q_1, q_2], u the object's acceleration) and a moving state of it
control::TeamProblemConfig dynamic_team_config() {
  auto c = team_config(control::Integrator::rk4);
  c.order = 2;
  c.rate_min.clear();
  c.rate_max.clear();
  c.Q = VectorXd::Constant(22, 10.0);
  c.P = VectorXd::Constant(22, 20.0);
  return c;
}

VectorXd moving_team() {
  VectorXd x0(22);
  x0 << 0, -0.28126, 0.25256, M_PI / 2, 0, 0.05, 0.01, -0.02, 0.03, 0.0, start(false), start(true);
  return x0;
}

TEST(OcpDerivatives, DynamicTeamWithRk4) {
  control::TeamProblem p(dynamic_team_config());
  check_derivatives(p, moving_team(), 6);
}

// The torque rows (controller.torque_rows): the agents' laws on the lab's WidowX team (hardware parameters),
// their Jacobians against central differences of the NLP (their curvature is left out of the Hessian by design),
// and their values the law's torques.
model::TorqueLaw widowx_law(bool second) {
  model::AgentInertia in;
  in.base_mass_kg = 4.5;
  in.base_inertia_kgm2 = 0.11;
  in.links = {{0.19, 0.127, 4.0e-4, 4.0e-4, 5e-5}, {0.112, 0.118, 2.2e-4, 2.2e-4, 3e-5}, {0.16, 0.058, 1.8e-4, 1.8e-4, 4e-5}};
  return model::TorqueLaw(model::AgentDynamics(thesis_agent(second), in), model::ObjectDynamics({0.1, Eigen::Vector3d(1.48e-4, 1.88e-4, 5.44e-5)}),
                          0.5, 10.0);
}

control::TorqueRows widowx_rows(bool second, model::TorqueInput input) {
  return control::TorqueRows(widowx_law(second), input, (VectorXd(6) << -20, -20, -4, -3, -3, -1.2).finished(),
                             (VectorXd(6) << 20, 20, 4, 3, 3, 1.2).finished());
}

TEST(OcpDerivatives, DynamicAgentWithTorqueRows) {
  auto c = dynamic_agent_config(false);
  c.torque_rows = widowx_rows(false, model::TorqueInput::joint_acceleration);
  control::AgentProblem p(std::move(c));
  EXPECT_EQ(p.constraint_dim(0), 6) << "stage 0's input is applied: its torques are rows too";
  EXPECT_EQ(p.constraint_dim(1), 2 + 6);
  EXPECT_EQ(p.constraint_dim(3), 2) << "none at the terminal stage";
  check_derivatives(p, moving(start(false)), 6, false);
  // the rows are the law's torques
  ocp::StageValues v = ocp::StageValues::sized(12, 6, p.constraint_dim(1), false);
  const VectorXd x = moving(start(false)), u = (VectorXd(6) << 0.3, -0.2, 0.1, 0.5, -0.4, 0.2).finished();
  auto data = p.make_data(1);
  p.evaluate(1, x, u, *data, v);
  const VectorXd tau = widowx_law(false).torque(model::TorqueInput::joint_acceleration, x.head(6), x.tail(6), u);
  EXPECT_LT((v.g.tail(6) - tau).cwiseAbs().maxCoeff(), 1e-12);
  const auto b = p.constraint_bounds(1);
  EXPECT_EQ(b.hi(2 + 4), 3.0);
  EXPECT_EQ(b.lo(2 + 5), -1.2) << "the wrist";
}

TEST(OcpDerivatives, DynamicTeamWithTorqueRows) {
  auto c = dynamic_team_config();
  c.torque_rows = {widowx_rows(false, model::TorqueInput::object_acceleration), widowx_rows(true, model::TorqueInput::object_acceleration)};
  control::TeamProblem p(std::move(c));
  EXPECT_EQ(p.input_rows(0), 12);
  check_derivatives(p, moving_team(), 6, false);
}

// x_o'' = u and q' = J^+ (v_o + t u) describe the same motion: after one step the arm's object pose is where
// the object state went, to RK4 accuracy.
TEST(OcpDerivatives, DynamicRk4FlowKeepsTheObjectOnItsAcceleratingTwist) {
  auto c = team_config(control::Integrator::rk4);
  c.order = 2;
  c.rate_min.clear();
  c.rate_max.clear();
  c.Q = VectorXd::Constant(22, 10.0);
  c.P = c.Q;
  control::TeamProblem p(std::move(c));
  const model::AgentModel a = thesis_agent(false);
  const VectorXd q = start(false);
  const VectorXd v = (VectorXd(5) << 0.1, 0.02, -0.02, 0.01, 0.0).finished();
  const VectorXd u = (VectorXd(5) << 0.5, -0.2, 0.1, 0.2, 0.0).finished();
  auto data = p.make_data(0);
  const auto& f = p.flow(*data, 0, 0, q, v, u);
  const model::Pose5 expected = a.object_pose(q) + 0.1 * v + 0.005 * u;
  EXPECT_LT((a.object_pose(f.next) - expected).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(OcpDerivatives, TeamRatesArePseudoInverseRates) {
  control::TeamProblem p(team_config(control::Integrator::rk4));
  const model::AgentModel a = thesis_agent(false);
  const VectorXd q = (VectorXd(6) << 0.1, -0.05, 0.1, 0.2, 0.7, 0.6).finished();
  const VectorXd u = (VectorXd(5) << 0.1, 0.02, -0.03, 0.01, 0.0).finished();
  MatrixXd j(5, 6);
  a.object_pose_jacobian(q, j);
  const VectorXd expected = model::weighted_pseudo_inverse(j, MatrixXd::Identity(6, 6)) * u;
  EXPECT_LT((p.joint_rates(0, q, u) - expected).norm(), 1e-12);
  EXPECT_LT((j * p.joint_rates(0, q, u) - u).norm(), 1e-12);
}

TEST(OcpDerivatives, Rk4FlowKeepsTheObjectOnItsTwist) {
  // x_o' = u and q' = J^+ u describe the same motion: after one RK4 step the arm's object pose is where the
  // object state went, to RK4 accuracy (model.md: 3.5e-6 m over the horizon; one step is far tighter).
  control::TeamProblem p(team_config(control::Integrator::rk4));
  const model::AgentModel a = thesis_agent(false);
  const VectorXd q = start(false);
  const VectorXd u = (VectorXd(5) << 0.2, 0.04, -0.04, 0.02, 0.0).finished();
  auto data = p.make_data(0);
  const auto& f = p.flow(*data, 0, 0, q, VectorXd(), u);
  const model::Pose5 moved = a.object_pose(f.next);
  const model::Pose5 expected = a.object_pose(q) + 0.1 * u;
  EXPECT_LT((moved - expected).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(MpcController, FallsBackToThePreviousPlanShiftedThenStops) {
  auto controller = std::make_unique<control::MpcController>(std::make_unique<control::AgentProblem>(agent_config(false)),
                                                             ocp::IpoptSettings{});
  const VectorXd x0 = start(false);
  const control::Plan first = controller->step(x0);
  ASSERT_EQ(first.source, policy::PlanSource::solved);
  controller->set_time_budget(1e-9);  // every solve now runs out of time
  const control::Plan& second = controller->step(first.states[1]);
  EXPECT_EQ(second.source, policy::PlanSource::fallback);
  EXPECT_EQ(second.result.status, ocp::SolveStatus::time_limit);
  EXPECT_LT((second.inputs[0] - first.inputs[1]).norm(), 1e-12);
  EXPECT_LT((second.inputs[1] - first.inputs[2]).norm(), 1e-12);
  EXPECT_EQ(second.inputs[2], VectorXd::Zero(6));
  controller->step(first.states[2]);
  const control::Plan& stopped = controller->step(first.states[3]);
  EXPECT_EQ(stopped.source, policy::PlanSource::stopped);
  for (const auto& u : stopped.inputs) EXPECT_EQ(u, VectorXd::Zero(6));
}

TEST(MpcController, NeverSolvedMeansStoppedWithZeroInput) {
  ocp::IpoptSettings s;
  s.max_wall_time_s = 1e-9;
  control::MpcController controller(std::make_unique<control::AgentProblem>(agent_config(false)), s);
  const control::Plan& plan = controller.step(start(false));
  EXPECT_EQ(plan.source, policy::PlanSource::stopped);
  ASSERT_EQ(plan.inputs.size(), 3u);
  EXPECT_EQ(plan.inputs[0], VectorXd::Zero(6));
}

TEST(MpcController, RefusesANonFiniteState) {
  control::MpcController controller(std::make_unique<control::AgentProblem>(agent_config(false)), ocp::IpoptSettings{});
  VectorXd x = start(false);
  x(2) = NAN;
  EXPECT_THROW(controller.step(x), coop::Error);
}

// The Riccati terminal cost (controller.terminal_cost: riccati, control/terminal_cost.hpp).
namespace {

// |A'PA - P + Q - A'PB (R + B'PB)^-1 B'PA| relative to |P|
double riccati_residual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R, const MatrixXd& P) {
  const MatrixXd K = (R + B.transpose() * P * B).ldlt().solve(B.transpose() * P * A);
  return (A.transpose() * P * A - P + Q - A.transpose() * P * B * K).norm() / P.norm();
}

}  // namespace

TEST(RiccatiTerminalCost, AKinematicAgentsWeightIsTheScalarRiccatiRootOfEachJoint) {
  // q+ = q + h u per joint: p = q/2 + sqrt(q^2/4 + q r / h^2), the positive root of p^2 h^2 = q (r + h^2 p)
  const auto c = agent_config(false);
  const control::AgentProblem p(c);
  const MatrixXd W = control::riccati_terminal_weight(p, p.goal_state(), c.Q, c.R, c.P);
  const double h = c.sampling_time_s;
  for (int j = 0; j < 6; ++j) {
    const double q = c.Q(j), r = c.R(j);
    EXPECT_NEAR(W(j, j), q / 2 + std::sqrt(q * q / 4 + q * r / (h * h)), 1e-9 * W(j, j)) << "joint " << j;
    for (int k = 0; k < 6; ++k) {
      if (k == j) continue;
      EXPECT_NEAR(W(j, k), 0.0, 1e-9) << j << "," << k;
    }
  }
}

TEST(RiccatiTerminalCost, ADynamicAgentsWeightSolvesTheRiccatiEquationAndItsGainStabilizes) {
  // the double integrator per joint, q+ = q + h q' + h^2/2 u, q'+ = q' + h u
  const auto c = dynamic_agent_config(false);
  const control::AgentProblem p(c);
  const MatrixXd W = control::riccati_terminal_weight(p, p.goal_state(), c.Q, c.R, c.P);
  const double h = c.sampling_time_s;
  MatrixXd A = MatrixXd::Identity(12, 12), B = MatrixXd::Zero(12, 6);
  A.topRightCorner(6, 6).diagonal().setConstant(h);
  B.topRows(6).diagonal().setConstant(0.5 * h * h);
  B.bottomRows(6).diagonal().setConstant(h);
  const MatrixXd Q = c.Q.asDiagonal(), R = c.R.asDiagonal();
  EXPECT_LT(riccati_residual(A, B, Q, R, W), 1e-12);
  const MatrixXd K = (R + B.transpose() * W * B).ldlt().solve(B.transpose() * W * A);
  const Eigen::VectorXcd poles = (A - B * K).eigenvalues();
  EXPECT_LT(poles.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(W).eigenvalues().minCoeff(), 0.0);
}

TEST(RiccatiTerminalCost, TheTeamsWeightIsTheRiccatiOneWhereTheTwistReachesAndPWhereItDoesNot) {
  // x = [x_o, q_1, q_2] (17), u the object's twist (5): at the goal A = I, B = h [I; J_1^+; J_2^+]; the twist
  // reaches a 5-dimensional subspace, the arms' self-motion (and any state the grasp would not allow) it does not
  auto c = team_config(control::Integrator::euler);
  const control::TeamProblem p(c);
  const MatrixXd W = control::riccati_terminal_weight(p, p.goal_state(), c.Q, c.R, c.P);
  auto data = p.make_data(0);
  auto values = ocp::StageValues::sized(17, 5, p.constraint_dim(0), false);
  p.evaluate(0, p.goal_state(), VectorXd::Zero(5), *data, values);
  EXPECT_LT((values.next_x - MatrixXd::Identity(17, 17)).norm(), 1e-12);
  const MatrixXd T = control::reachable_subspace(values.next_x, values.next_u);
  ASSERT_EQ(T.cols(), 5);
  EXPECT_LT((T.transpose() * T - MatrixXd::Identity(5, 5)).norm(), 1e-12);
  const MatrixXd Pr = T.transpose() * W * T;
  EXPECT_LT(riccati_residual(MatrixXd::Identity(5, 5), T.transpose() * values.next_u, T.transpose() * c.Q.asDiagonal() * T,
                             MatrixXd(c.R.asDiagonal()), Pr), 1e-12);
  // off the reachable subspace: the file's P
  const MatrixXd off = MatrixXd::Identity(17, 17) - T * T.transpose();
  EXPECT_LT((off * W * off - off * c.P.asDiagonal() * off).norm(), 1e-9);
  EXPECT_LT((off * W * T).norm(), 1e-9);
  // and the problems take it: the NLP's derivatives with a dense terminal weight against central differences
  c.terminal_weight = W;
  control::TeamProblem weighted(std::move(c));
  VectorXd x0(17);
  x0 << 0, -0.28126, 0.25256, M_PI / 2, 0, start(false), start(true);
  check_derivatives(weighted, x0, 8);
}

TEST(RiccatiTerminalCost, AnInputFreeUnstableModeOrAZeroInputWeightIsANamedError) {
  const MatrixXd A = MatrixXd::Constant(1, 1, 1.1), none = MatrixXd::Zero(1, 1), one = MatrixXd::Identity(1, 1);
  try {
    control::solve_discrete_riccati(A, none, one, one);
    FAIL() << "an unstable mode no input reaches has no Riccati solution";
  } catch (const coop::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no stabilizing solution"), std::string::npos) << e.what();
  }
  EXPECT_THROW(control::solve_discrete_riccati(one, one, one, none), coop::Error);
  auto c = agent_config(false);
  c.R(2) = 0.0;
  const control::AgentProblem p(c);
  try {
    control::riccati_terminal_weight(p, p.goal_state(), c.Q, c.R, c.P);
    FAIL() << "R = 0 leaves the LQR's input free";
  } catch (const coop::Error& e) {
    EXPECT_NE(std::string(e.what()).find("R entry must be > 0"), std::string::npos) << e.what();
  }
  auto t = team_config(control::Integrator::euler);
  t.terminal_weight = MatrixXd::Identity(16, 16);
  EXPECT_THROW(control::TeamProblem{t}, coop::Error) << "a weight of the wrong size";
  t.terminal_weight = MatrixXd::Identity(17, 17);
  t.terminal_weight(0, 1) = 1.0;
  EXPECT_THROW(control::TeamProblem{t}, coop::Error) << "an unsymmetric weight";
}
