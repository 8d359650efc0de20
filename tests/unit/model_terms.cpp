// Registers the differentiable terms for the derivative checks over every term (see terms.hpp): the model's
// (kinematics, manipulability, separations) and the OCP's constraint terms as the solvers see them.
#include <cmath>

#include "coop/control/constraint_terms.hpp"
#include "coop/control/follower_rates.hpp"
#include "coop/model/agent.hpp"
#include "coop/model/geometry.hpp"
#include "coop/model/rotation.hpp"
#include "terms.hpp"

namespace coop::model {
namespace {

/// A term given by three callables and a sampling box.
class FunctionTerm : public DifferentiableTerm {
 public:
  using ValueFn = std::function<void(const Eigen::VectorXd&, Eigen::VectorXd&)>;
  using JacobianFn = std::function<void(const Eigen::VectorXd&, Eigen::MatrixXd&)>;
  using HessianFn = std::function<void(const Eigen::VectorXd&, const Eigen::VectorXd&, Eigen::MatrixXd&)>;

  FunctionTerm(std::string name, int out, Eigen::VectorXd lo, Eigen::VectorXd hi, ValueFn f, JacobianFn j, HessianFn h)
      : name_(std::move(name)), out_(out), lo_(std::move(lo)), hi_(std::move(hi)), f_(std::move(f)), j_(std::move(j)),
        h_(std::move(h)) {}
  std::string name() const override { return name_; }
  int input_dim() const override { return static_cast<int>(lo_.size()); }
  int output_dim() const override { return out_; }
  void value(const Eigen::VectorXd& x, Eigen::VectorXd& f) const override { f_(x, f); }
  void jacobian(const Eigen::VectorXd& x, Eigen::MatrixXd& jac) const override { j_(x, jac); }
  void hessian(const Eigen::VectorXd& x, const Eigen::VectorXd& w, Eigen::MatrixXd& hess) const override {
    h_(x, w, hess);
  }
  Eigen::VectorXd sample_input(std::mt19937& rng) const override {
    Eigen::VectorXd x(lo_.size());
    for (int i = 0; i < x.size(); ++i) x(i) = std::uniform_real_distribution<double>(lo_(i), hi_(i))(rng);
    return x;
  }

 private:
  std::string name_;
  int out_;
  Eigen::VectorXd lo_, hi_;
  ValueFn f_;
  JacobianFn j_;
  HessianFn h_;
};

Eigen::VectorXd agent_box(int links, double lo_or_hi) {
  Eigen::VectorXd b(kBaseDof + links);
  b.head<2>().setConstant(2.0 * lo_or_hi);
  b(2) = M_PI * lo_or_hi;
  b.tail(links).setConstant(1.5 * lo_or_hi);
  return b;
}

AgentModel sample_agent(int links, bool rotated_grasp) {
  std::vector<double> l;
  for (int j = 0; j < links; ++j) l.push_back(0.15 - 0.01 * j);
  Grasp g;
  g.translation_m = Eigen::Vector3d(0.02, -0.01, 0.065);
  g.rotation = rotated_grasp ? Eigen::Matrix3d(rot_z(M_PI) * rot_x(0.3)) : Eigen::Matrix3d(rot_x(-0.2));
  return AgentModel(l, g);
}

std::unique_ptr<DifferentiableTerm> object_pose_term(int links, bool rotated_grasp) {
  const AgentModel a = sample_agent(links, rotated_grasp);
  return std::make_unique<FunctionTerm>(
      "agent.object_pose/" + std::to_string(links) + "-link" + (rotated_grasp ? "-flipped" : ""), kPoseDim,
      agent_box(links, -1.0), agent_box(links, 1.0), [a](const Eigen::VectorXd& q, Eigen::VectorXd& f) { f = a.object_pose(q); },
      [a](const Eigen::VectorXd& q, Eigen::MatrixXd& j) {
        j.resize(kPoseDim, a.dof());
        a.object_pose_jacobian(q, j);
      },
      [a](const Eigen::VectorXd& q, const Eigen::VectorXd& w, Eigen::MatrixXd& h) {
        h.resize(a.dof(), a.dof());
        a.object_pose_hessian(q, Pose5(w), h);
      });
}

std::unique_ptr<DifferentiableTerm> manipulability_term(int links) {
  const AgentModel a = sample_agent(links, false);
  return std::make_unique<FunctionTerm>(
      "agent.arm_manipulability/" + std::to_string(links) + "-link", 1, agent_box(links, -1.0), agent_box(links, 1.0),
      [a](const Eigen::VectorXd& q, Eigen::VectorXd& f) { f = Eigen::VectorXd::Constant(1, a.arm_manipulability(q)); },
      [a](const Eigen::VectorXd& q, Eigen::MatrixXd& j) {
        Eigen::VectorXd g(a.dof());
        Eigen::MatrixXd h(a.dof(), a.dof());
        a.arm_manipulability_derivatives(q, g, h);
        j = g.transpose();
      },
      [a](const Eigen::VectorXd& q, const Eigen::VectorXd& w, Eigen::MatrixXd& h) {
        Eigen::VectorXd g(a.dof());
        h.resize(a.dof(), a.dof());
        a.arm_manipulability_derivatives(q, g, h);
        h *= w(0);
      });
}

std::unique_ptr<DifferentiableTerm> object_obstacle_term(const Ellipsoid& obstacle, const std::string& kind) {
  const double radius = 0.04;
  return std::make_unique<FunctionTerm>(
      "geometry.object_obstacle_function/" + kind, 1, Eigen::VectorXd::Constant(3, -1.0), Eigen::VectorXd::Constant(3, 1.0),
      [=](const Eigen::VectorXd& p, Eigen::VectorXd& f) {
        f = Eigen::VectorXd::Constant(1, object_obstacle_function(p, radius, obstacle).value);
      },
      [=](const Eigen::VectorXd& p, Eigen::MatrixXd& j) { j = object_obstacle_function(p, radius, obstacle).gradient.transpose(); },
      [=](const Eigen::VectorXd& p, const Eigen::VectorXd& w, Eigen::MatrixXd& h) {
        h = w(0) * object_obstacle_function(p, radius, obstacle).hessian;
      });
}

AgentBound sample_bound(double scale) {
  AgentBound b;
  b.center_offset_m = Eigen::Vector3d(0.05, -0.1, 0.15) * scale;
  b.semi_axes_m = Eigen::Vector3d(0.25, 0.18, 0.3) * scale;
  return b;
}

std::unique_ptr<DifferentiableTerm> agent_agent_term() {
  const AgentBound bi = sample_bound(1.0), bj = sample_bound(0.8);
  const Eigen::VectorXd lo = (Eigen::VectorXd(6) << -1, -1, -M_PI, -1, -1, -M_PI).finished();
  return std::make_unique<FunctionTerm>(
      "geometry.agent_agent_separation", 1, lo, -lo,
      [=](const Eigen::VectorXd& x, Eigen::VectorXd& f) {
        f = Eigen::VectorXd::Constant(1, agent_agent_separation(x.head<3>(), bi, x.tail<3>(), bj).value);
      },
      [=](const Eigen::VectorXd& x, Eigen::MatrixXd& j) { j = agent_agent_separation(x.head<3>(), bi, x.tail<3>(), bj).gradient.transpose(); },
      [=](const Eigen::VectorXd& x, const Eigen::VectorXd& w, Eigen::MatrixXd& h) {
        h = w(0) * agent_agent_separation(x.head<3>(), bi, x.tail<3>(), bj).hessian;
      });
}

std::unique_ptr<DifferentiableTerm> agent_obstacle_term() {
  const AgentBound b = sample_bound(1.0);
  Ellipsoid obstacle;
  obstacle.center_m = Eigen::Vector3d(0.3, -0.2, 0.35);
  obstacle.semi_axes_m = Eigen::Vector3d(0.1, 0.2, 0.07);
  const Eigen::VectorXd lo = (Eigen::VectorXd(3) << -1, -1, -M_PI).finished();
  return std::make_unique<FunctionTerm>(
      "geometry.agent_obstacle_separation", 1, lo, -lo,
      [=](const Eigen::VectorXd& x, Eigen::VectorXd& f) {
        f = Eigen::VectorXd::Constant(1, agent_obstacle_separation(x, b, obstacle).value);
      },
      [=](const Eigen::VectorXd& x, Eigen::MatrixXd& j) { j = agent_obstacle_separation(x, b, obstacle).gradient.transpose(); },
      [=](const Eigen::VectorXd& x, const Eigen::VectorXd& w, Eigen::MatrixXd& h) {
        h = w(0) * agent_obstacle_separation(x, b, obstacle).hessian;
      });
}

Ellipsoid sample_ellipsoid() {
  Ellipsoid e;
  e.center_m = Eigen::Vector3d(0.3, -0.28, 0.35);
  e.semi_axes_m = Eigen::Vector3d(0.12, 0.07, 0.05);
  return e;
}

COOP_REGISTER_TERM("agent.object_pose/1-link", [] { return object_pose_term(1, false); });
COOP_REGISTER_TERM("agent.object_pose/3-link", [] { return object_pose_term(3, false); });
COOP_REGISTER_TERM("agent.object_pose/3-link-flipped", [] { return object_pose_term(3, true); });
COOP_REGISTER_TERM("agent.object_pose/5-link", [] { return object_pose_term(5, false); });
COOP_REGISTER_TERM("agent.arm_manipulability/1-link", [] { return manipulability_term(1); });
COOP_REGISTER_TERM("agent.arm_manipulability/2-link", [] { return manipulability_term(2); });
COOP_REGISTER_TERM("agent.arm_manipulability/3-link", [] { return manipulability_term(3); });
COOP_REGISTER_TERM("agent.arm_manipulability/4-link", [] { return manipulability_term(4); });
COOP_REGISTER_TERM("geometry.object_obstacle_function/sphere",
                   [] { return object_obstacle_term(Ellipsoid::sphere({0.3, -0.28, 0.35}, 0.07), "sphere"); });
COOP_REGISTER_TERM("geometry.object_obstacle_function/ellipsoid",
                   [] { return object_obstacle_term(sample_ellipsoid(), "ellipsoid"); });
COOP_REGISTER_TERM("geometry.agent_agent_separation", agent_agent_term);
COOP_REGISTER_TERM("geometry.agent_obstacle_separation", agent_obstacle_term);

// A constraint term through a StageConstraints of its own (with the pose chain after a pose term): its rows'
// values, Jacobian and multiplier-weighted Hessian on one agent's joints, at stage 1 of a horizon-3 problem.
struct TermUnderTest {
  explicit TermUnderTest(AgentModel a) : agent(std::move(a)), constraints({{&agent, 0}}) {}
  AgentModel agent;
  control::StageConstraints constraints;
};

std::unique_ptr<DifferentiableTerm> constraint_term(const std::string& name, int links,
                                                    const std::function<void(control::StageConstraints&)>& add) {
  auto t = std::make_shared<TermUnderTest>(sample_agent(links, false));
  add(t->constraints);
  const int n = t->agent.dof(), rows = t->constraints.rows();
  return std::make_unique<FunctionTerm>(
      "control." + name, rows, agent_box(links, -1.0), agent_box(links, 1.0),
      [t, rows](const Eigen::VectorXd& q, Eigen::VectorXd& f) {
        Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(rows, q.size());
        f.resize(rows);
        t->constraints.evaluate(1, q, 0, f, jac);
      },
      [t, rows](const Eigen::VectorXd& q, Eigen::MatrixXd& j) {
        Eigen::VectorXd f(rows);
        j.setZero(rows, q.size());
        t->constraints.evaluate(1, q, 0, f, j);
      },
      [t, n](const Eigen::VectorXd& q, const Eigen::VectorXd& w, Eigen::MatrixXd& h) {
        h.setZero(n, n);
        t->constraints.add_hessian(1, q, w, h);
      });
}

std::vector<Ellipsoid> sample_obstacles() { return {Ellipsoid::sphere({0.3, -0.28, 0.35}, 0.07), sample_ellipsoid()}; }

std::unique_ptr<DifferentiableTerm> coupling_term() {
  return constraint_term("coupling", 3, [](control::StageConstraints& c) {
    auto* term = c.add(0, std::make_unique<control::CouplingTerm>(control::PoseTolerance{0.015, 0.05}, false, 3));
    std::vector<Pose5> plan(4);
    for (int k = 0; k < 4; ++k) plan[k] << 0.1 * k, -0.2, 0.3, 0.05 * k, -0.1;
    term->set_plan(0, plan);
    c.add_pose_chain(0);
  });
}

// a third agent's grasp: coupled to the leader's plan and to the second agent's
std::unique_ptr<DifferentiableTerm> coupling_to_two_plans_term() {
  return constraint_term("coupling-two-plans", 3, [](control::StageConstraints& c) {
    auto* term = c.add(0, std::make_unique<control::CouplingTerm>(control::PoseTolerance{0.015, 0.05}, false, 3, 2));
    std::vector<Pose5> leader(4), second(4);
    for (int k = 0; k < 4; ++k) {
      leader[k] << 0.1 * k, -0.2, 0.3, 0.05 * k, -0.1;
      second[k] << 0.1 * k + 0.01, -0.19, 0.31, 0.05 * k - 0.02, -0.12;
    }
    term->set_plan(0, leader);
    term->set_plan(1, second);
    c.add_pose_chain(0);
  });
}

std::unique_ptr<DifferentiableTerm> agent_agent_constraint() {
  return constraint_term("agent-agent", 3, [](control::StageConstraints& c) {
    auto* term = c.add(0, std::make_unique<control::AgentAgentTerm>(sample_bound(1.0),
                                                                    std::vector<AgentBound>{sample_bound(0.8), sample_bound(0.5)}, 3));
    std::vector<std::vector<Eigen::Vector3d>> bases(2);
    for (int k = 0; k < 4; ++k) {
      bases[0].emplace_back(0.5, 0.2 * k, 0.1);
      bases[1].emplace_back(-0.4, 0.3, -0.2 * k);
    }
    term->set_other_bases(bases);
  });
}

// every term of a DNMPC follower with a bound, in the agent problem's order
std::unique_ptr<DifferentiableTerm> follower_constraints() {
  return constraint_term("follower-stage", 3, [](control::StageConstraints& c) {
    c.add(0, std::make_unique<control::ObjectObstacleTerm>(sample_obstacles(), 0.04, false));
    c.add(0, std::make_unique<control::ArmSingularityTerm>(1e-4));
    auto* coupling = c.add(0, std::make_unique<control::CouplingTerm>(control::PoseTolerance{0.015, 0.05}, true, 3));
    coupling->set_plan(0, std::vector<Pose5>(4, Pose5::Constant(0.1)));
    c.add_pose_chain(0);
    c.add(0, std::make_unique<control::AgentAgentTerm>(sample_bound(1.0), std::vector<AgentBound>{sample_bound(0.8)}, 3));
    c.add(0, std::make_unique<control::AgentObstacleTerm>(sample_bound(1.0), sample_obstacles(), false));
  });
}

// A leader's follower-rate rows on [q; u] (its joints and rates): a 2-link and a 3-link follower (the second
// with its grasp turned round), each a heading apart from the leader.
std::unique_ptr<DifferentiableTerm> follower_rate_rows(int links) {
  const AgentModel leader = sample_agent(links, false);
  const AgentModel first = sample_agent(2, false), second = sample_agent(3, true);
  Eigen::VectorXd q1(leader.dof()), qa(first.dof()), qb(second.dof());
  q1.setConstant(0.3);
  qa << 0.1, -0.6, 0.4, 0.5, -0.7;
  qb << 0.2, 0.5, -2.8, -0.4, 0.6, 0.9;
  auto bounds = [](const AgentModel& a) { return std::pair{Eigen::VectorXd::Constant(a.dof(), -0.7), Eigen::VectorXd::Constant(a.dof(), 0.7)}; };
  std::vector<control::FollowerRates> followers;
  for (const auto& [model, q] : {std::pair{first, qa}, std::pair{second, qb}}) {
    const auto [lo, hi] = bounds(model);
    followers.push_back(control::follower_rates(leader, q1, model, q, lo, hi, 0.8));
  }
  auto rows = std::make_shared<control::FollowerRateRows>(leader, followers);
  const int n = leader.dof(), m = rows->rows();
  Eigen::VectorXd lo(2 * n), hi(2 * n);
  lo << agent_box(links, -1.0), Eigen::VectorXd::Constant(n, -1.0);
  hi << agent_box(links, 1.0), Eigen::VectorXd::Constant(n, 1.0);
  return std::make_unique<FunctionTerm>(
      "control.follower-rates/" + std::to_string(links) + "-link", m, lo, hi,
      [rows, n, m](const Eigen::VectorXd& x, Eigen::VectorXd& f) {
        Eigen::MatrixXd jq(m, n), ju(m, n);
        f.resize(m);
        rows->evaluate(x.head(n), x.tail(n), f, jq, ju);
      },
      [rows, n, m](const Eigen::VectorXd& x, Eigen::MatrixXd& j) {
        Eigen::VectorXd f(m);
        j.resize(m, 2 * n);
        rows->evaluate(x.head(n), x.tail(n), f, j.leftCols(n), j.rightCols(n));
      },
      [rows, n](const Eigen::VectorXd& x, const Eigen::VectorXd& w, Eigen::MatrixXd& h) {
        h.setZero(2 * n, 2 * n);
        rows->add_hessian(x.head(n), x.tail(n), w, h);
      });
}

COOP_REGISTER_TERM("control.follower-rates/1-link", [] { return follower_rate_rows(1); });
COOP_REGISTER_TERM("control.follower-rates/3-link", [] { return follower_rate_rows(3); });
COOP_REGISTER_TERM("control.object-obstacle", [] {
  return constraint_term("object-obstacle", 3, [](control::StageConstraints& c) {
    c.add(0, std::make_unique<control::ObjectObstacleTerm>(sample_obstacles(), 0.04, false));
    c.add_pose_chain(0);
  });
});
COOP_REGISTER_TERM("control.arm-singularity", [] {
  return constraint_term("arm-singularity", 3,
                         [](control::StageConstraints& c) { c.add(0, std::make_unique<control::ArmSingularityTerm>(1e-3)); });
});
COOP_REGISTER_TERM("control.coupling", coupling_term);
COOP_REGISTER_TERM("control.coupling-two-plans", coupling_to_two_plans_term);
COOP_REGISTER_TERM("control.agent-agent", agent_agent_constraint);
COOP_REGISTER_TERM("control.agent-obstacle", [] {
  return constraint_term("agent-obstacle", 3, [](control::StageConstraints& c) {
    c.add(0, std::make_unique<control::AgentObstacleTerm>(sample_bound(1.0), sample_obstacles(), false));
  });
});
COOP_REGISTER_TERM("control.follower-stage", follower_constraints);

}  // namespace
}  // namespace coop::model
