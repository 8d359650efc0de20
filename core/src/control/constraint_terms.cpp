#include "coop/control/constraint_terms.hpp"

#include <algorithm>
#include <cmath>

#include "coop/core/error.hpp"

namespace coop::control {
namespace {

constexpr int kMaxDof = limits::kMaxJoints;
using DofVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using DofMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;

void mark_soft(ocp::ConstraintBounds& b, int first, int rows, bool soft) {
  for (int r = first; r < first + rows; ++r) b.soft[r] = soft;
}

}  // namespace

// ---------------------------------------------------------------------------------------- object-obstacle

ObjectObstacleTerm::ObjectObstacleTerm(std::vector<model::Ellipsoid> obstacles, double object_radius_m, bool soft)
    : obstacles_(std::move(obstacles)), radius_(object_radius_m), soft_(soft) {
  if (!obstacles_.empty() && !(radius_ > 0.0)) throw Error("ObjectObstacleTerm: obstacles need an object radius > 0");
}

void ObjectObstacleTerm::bounds(ocp::ConstraintBounds& b, int first) const { mark_soft(b, first, rows(), soft_); }

void ObjectObstacleTerm::evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const {
  for (std::size_t o = 0; o < obstacles_.size(); ++o) {
    const auto sv = model::object_obstacle_function(p.pose.head<3>(), radius_, obstacles_[o]);
    g(o) = sv.value;
    jacobian.row(o).noalias() = sv.gradient.transpose() * p.pose_jacobian.topRows<3>();
  }
}

void ObjectObstacleTerm::add_hessian(const TermPoint& p, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian,
                                     model::Pose5& pose_weights) const {
  for (std::size_t o = 0; o < obstacles_.size(); ++o) {
    const auto sv = model::object_obstacle_function(p.pose.head<3>(), radius_, obstacles_[o]);
    const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxDof> hj = sv.hessian * p.pose_jacobian.topRows<3>();
    hessian.noalias() += mu(o) * p.pose_jacobian.topRows<3>().transpose() * hj;
    pose_weights.head<3>() += mu(o) * sv.gradient;
  }
}

// ---------------------------------------------------------------------------------------- arm singularity

void ArmSingularityTerm::bounds(ocp::ConstraintBounds& b, int first) const { b.lo(first) = min_; }

void ArmSingularityTerm::evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const {
  const int n = p.model.dof();
  DofVector grad(n);
  DofMatrix hess(n, n);
  p.model.arm_manipulability_derivatives(p.q, grad, hess);
  g(0) = p.model.arm_manipulability(p.q);
  jacobian.row(0) = grad.transpose();
}

void ArmSingularityTerm::add_hessian(const TermPoint& p, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian,
                                     model::Pose5&) const {
  const int n = p.model.dof();
  DofVector grad(n);
  DofMatrix h(n, n);
  p.model.arm_manipulability_derivatives(p.q, grad, h);
  hessian += mu(0) * h;
}

// ----------------------------------------------------------------------------------------------- coupling

CouplingTerm::CouplingTerm(PoseTolerance tolerance, bool soft, int horizon, int plans)
    : tolerance_(tolerance), soft_(soft), plans_(static_cast<std::size_t>(std::max(plans, 1)), std::vector<model::Pose5>(horizon + 1, model::Pose5::Zero())) {}

void CouplingTerm::set_plan(int which, const std::vector<model::Pose5>& poses) {
  if (which < 0 || which >= plan_count())
    throw Error("coupled plan " + std::to_string(which) + " of " + std::to_string(plan_count()));
  auto& plan = plans_[static_cast<std::size_t>(which)];
  if (poses.size() != plan.size())
    throw Error(std::string(which == 0 ? "the leader's plan" : "a higher-ranked agent's plan") + " has " + std::to_string(poses.size()) +
                " poses, expected " + std::to_string(plan.size()));
  plan = poses;
}

void CouplingTerm::bounds(ocp::ConstraintBounds& b, int first) const {
  for (int r = 0; r < rows(); ++r) {
    const int c = r % model::kPoseDim;
    const double eps = c < 3 ? tolerance_.position_m : tolerance_.angle_rad;
    b.lo(first + r) = -eps;
    b.hi(first + r) = eps;
  }
  mark_soft(b, first, rows(), soft_);
}

void CouplingTerm::evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const {
  refresh(p, g);
  for (int r = 0; r < rows(); ++r) jacobian.row(r) = p.pose_jacobian.row(r % model::kPoseDim);
}

void CouplingTerm::refresh(const TermPoint& p, Eigen::Ref<VectorXd> g) const {
  for (std::size_t j = 0; j < plans_.size(); ++j)
    for (int c = 0; c < model::kPoseDim; ++c)
      g(static_cast<int>(j) * model::kPoseDim + c) = p.pose(c) - plans_[j][static_cast<std::size_t>(p.stage)](c);
}

void CouplingTerm::add_hessian(const TermPoint&, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd>,
                               model::Pose5& pose_weights) const {
  for (std::size_t j = 0; j < plans_.size(); ++j) pose_weights += mu.segment<model::kPoseDim>(static_cast<int>(j) * model::kPoseDim);
}

// -------------------------------------------------------------------------------------------- agent-agent

AgentAgentTerm::AgentAgentTerm(model::AgentBound bound, std::vector<model::AgentBound> others, int horizon)
    : bound_(std::move(bound)),
      others_(std::move(others)),
      bases_(others_.size(), std::vector<Eigen::Vector3d>(horizon + 1, Eigen::Vector3d::Zero())) {}

void AgentAgentTerm::set_other_bases(const std::vector<std::vector<Eigen::Vector3d>>& bases) {
  if (bases.size() != others_.size())
    throw Error(std::to_string(bases.size()) + " higher-ranked trajectories, expected " + std::to_string(others_.size()));
  for (const auto& b : bases)
    if (b.size() != bases_.front().size()) throw Error("a higher-ranked trajectory has the wrong length");
  bases_ = bases;
}

void AgentAgentTerm::evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const {
  for (std::size_t j = 0; j < others_.size(); ++j) {
    const auto sv = model::agent_agent_separation(p.q.head<3>(), bound_, bases_[j][p.stage], others_[j]);
    g(j) = sv.value;
    jacobian.row(j).head<3>() = sv.gradient.head<3>().transpose();
  }
}

void AgentAgentTerm::add_hessian(const TermPoint& p, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian,
                                 model::Pose5&) const {
  for (std::size_t j = 0; j < others_.size(); ++j) {
    const auto sv = model::agent_agent_separation(p.q.head<3>(), bound_, bases_[j][p.stage], others_[j]);
    hessian.topLeftCorner<3, 3>() += mu(j) * sv.hessian.topLeftCorner<3, 3>();
  }
}

// ----------------------------------------------------------------------------------------- agent-obstacle

AgentObstacleTerm::AgentObstacleTerm(model::AgentBound bound, std::vector<model::Ellipsoid> obstacles, bool soft)
    : bound_(std::move(bound)), obstacles_(std::move(obstacles)), soft_(soft) {}

void AgentObstacleTerm::bounds(ocp::ConstraintBounds& b, int first) const { mark_soft(b, first, rows(), soft_); }

void AgentObstacleTerm::evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const {
  for (std::size_t o = 0; o < obstacles_.size(); ++o) {
    const auto sv = model::agent_obstacle_separation(p.q.head<3>(), bound_, obstacles_[o]);
    g(o) = sv.value;
    jacobian.row(o).head<3>() = sv.gradient.transpose();
  }
}

void AgentObstacleTerm::add_hessian(const TermPoint& p, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian,
                                    model::Pose5&) const {
  for (std::size_t o = 0; o < obstacles_.size(); ++o) {
    const auto sv = model::agent_obstacle_separation(p.q.head<3>(), bound_, obstacles_[o]);
    hessian.topLeftCorner<3, 3>() += mu(o) * sv.hessian;
  }
}

// --------------------------------------------------------------------------------------------- collection

void StageConstraints::add_entry(int slice, std::unique_ptr<ConstraintTerm> term) {
  if (slice < 0 || slice >= static_cast<int>(slices_.size()))
    throw Error("StageConstraints: no slice " + std::to_string(slice) + " for term " + term->name());
  if (term->uses_pose()) {
    if (pending_chain_ >= 0 && pending_chain_ != slice)
      throw Error("StageConstraints: term " + term->name() + " on slice " + std::to_string(slice) +
                  " before the pose chain of slice " + std::to_string(pending_chain_));
    pending_chain_ = slice;
  }
  entries_.push_back({slice, std::move(term)});
}

void StageConstraints::add_pose_chain(int slice) {
  if (pending_chain_ != slice)
    throw Error("StageConstraints: a pose chain on slice " + std::to_string(slice) + " with no pose term before it");
  pending_chain_ = -1;
  entries_.push_back({slice, nullptr});
}

int StageConstraints::rows() const {
  int rows = 0;
  for (const auto& e : entries_)
    if (e.term) rows += e.term->rows();
  return rows;
}

std::vector<std::pair<const ConstraintTerm*, int>> StageConstraints::terms() const {
  std::vector<std::pair<const ConstraintTerm*, int>> out;
  int r = 0;
  for (const auto& e : entries_)
    if (e.term) {
      out.emplace_back(e.term.get(), r);
      r += e.term->rows();
    }
  return out;
}

void StageConstraints::bounds(ocp::ConstraintBounds& b, int first_row) const {
  int r = first_row;
  for (const auto& e : entries_)
    if (e.term) {
      e.term->bounds(b, r);
      r += e.term->rows();
    }
  tighten_hard_rows(b, first_row, r - first_row);
}

void tighten_hard_rows(ocp::ConstraintBounds& b, int first, int rows) {
  constexpr double d = ocp::kHardRowTolerance;
  for (int r = first; r < first + rows; ++r) {
    if (b.soft[static_cast<std::size_t>(r)]) continue;
    const bool lo = std::isfinite(b.lo(r)), hi = std::isfinite(b.hi(r));
    if (lo && hi && b.hi(r) - b.lo(r) <= 4 * d) continue;  // a band narrower than the tightening stays as it is
    if (lo) b.lo(r) += d;
    if (hi) b.hi(r) -= d;
  }
}

void StageConstraints::evaluate(int stage, const ocp::ConstVec& x, int first_row, Eigen::Ref<VectorXd> g,
                                Eigen::Ref<MatrixXd> jacobian) const {
  int r = first_row;
  int posed = -1;  // the slice whose pose is in `pose` / `jac`
  model::Pose5 pose = model::Pose5::Zero();
  PoseJacobian jac;
  for (const auto& e : entries_) {
    if (!e.term) continue;
    const Slice& s = slices_[e.slice];
    const int n = s.model->dof(), rows = e.term->rows();
    const auto q = x.segment(s.offset, n);
    if (e.term->uses_pose() && posed != e.slice) {
      pose = s.model->object_pose(q);
      jac.resize(model::kPoseDim, n);
      s.model->object_pose_jacobian(q, jac);
      posed = e.slice;
    }
    e.term->evaluate({*s.model, q, stage, pose, jac}, g.segment(r, rows), jacobian.block(r, s.offset, rows, n));
    r += rows;
  }
}

void StageConstraints::refresh(int stage, const ocp::ConstVec& x, int first_row, Eigen::Ref<VectorXd> g) const {
  int r = first_row;
  for (const auto& e : entries_) {
    if (!e.term) continue;
    const int rows = e.term->rows();
    if (e.term->has_value_parameters()) {
      const Slice& s = slices_[e.slice];
      const int n = s.model->dof();
      const auto q = x.segment(s.offset, n);
      const model::Pose5 pose = e.term->uses_pose() ? s.model->object_pose(q) : model::Pose5::Zero();
      PoseJacobian none;  // refresh() reads the pose only
      e.term->refresh({*s.model, q, stage, pose, none}, g.segment(r, rows));
    }
    r += rows;
  }
}

void StageConstraints::add_hessian(int stage, const ocp::ConstVec& x, const ocp::ConstVec& mu,
                                   Eigen::Ref<MatrixXd> hessian) const {
  int r = 0;
  int posed = -1;
  model::Pose5 pose = model::Pose5::Zero();
  model::Pose5 weights = model::Pose5::Zero();
  PoseJacobian jac;
  for (const auto& e : entries_) {
    const Slice& s = slices_[e.slice];
    const int n = s.model->dof();
    const auto q = x.segment(s.offset, n);
    if (!e.term) {  // the pose chain: sum_c w_c d2 k_c / dq2, once for every pose term before it
      if (!weights.isZero(0.0)) {
        DofMatrix pose_hess(n, n);
        s.model->object_pose_hessian(q, weights, pose_hess);
        hessian.block(s.offset, s.offset, n, n) += pose_hess;
      }
      weights.setZero();
      continue;
    }
    const int rows = e.term->rows();
    const auto m = mu.segment(r, rows);
    r += rows;
    if (m.isZero(0.0)) continue;  // nothing to weigh
    if (e.term->uses_pose() && posed != e.slice) {
      pose = s.model->object_pose(q);
      jac.resize(model::kPoseDim, n);
      s.model->object_pose_jacobian(q, jac);
      posed = e.slice;
    }
    e.term->add_hessian({*s.model, q, stage, pose, jac}, m, hessian.block(s.offset, s.offset, n, n), weights);
  }
}

}  // namespace coop::control
