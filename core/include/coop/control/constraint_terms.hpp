#pragma once
// Constraint terms: each a group of rows of a stage with its dimension, bounds and soft flags, its value and
// Jacobian on its slice of the stage variables (one agent's joints q_i), and its multiplier-weighted Hessian.
// A StageConstraints collection owns the terms' row offsets; the kinematic problems compose terms.
//
// Terms on the object pose an agent implies, k_i(q) (obstacle, coupling), share the pose and its Jacobian,
// computed once per slice, and their Hessians need the pose's second derivatives: such a term adds its
// multiplier-weighted pose gradient to the slice's pose weights, and a `pose chain` entry of the collection
// adds sum_c w_c d2 k_c / dq2 once for all of them (one second-derivative evaluation instead of one per term).
#include <memory>
#include <string>
#include <vector>

#include "coop/core/limits.hpp"
#include "coop/model/agent.hpp"
#include "coop/model/geometry.hpp"
#include "coop/ocp/stage_problem.hpp"

namespace coop::control {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct PoseTolerance {
  double position_m = 0.0;
  double angle_rad = 0.0;
};

/// d k_i / d q on the stack (5 x n, n <= limits::kMaxJoints): evaluating a stage allocates nothing.
using PoseJacobian = Eigen::Matrix<double, model::kPoseDim, Eigen::Dynamic, 0, model::kPoseDim, limits::kMaxJoints>;

/// One agent's joints, where a term is evaluated: the agent's model and q_i (a slice of the stage's x), and
/// (for terms that use_pose()) the object pose it implies with its Jacobian.
struct TermPoint {
  const model::AgentModel& model;
  ocp::ConstVec q;
  int stage;
  const model::Pose5& pose;            ///< k_i(q)
  const PoseJacobian& pose_jacobian;   ///< d k_i / d q
};

class ConstraintTerm {
 public:
  virtual ~ConstraintTerm() = default;
  /// What it constrains, for messages and the per-term tests ("obstacle", "coupling", ...).
  virtual std::string name() const = 0;
  virtual int rows() const = 0;
  /// Whether it is a function of the object pose k_i(q) (then TermPoint carries it, and its Hessian needs the
  /// slice's pose chain after it).
  virtual bool uses_pose() const { return false; }
  /// Whether its values depend on parameters set between solves while its derivatives do not (refresh()
  /// then brings them up to date without a new evaluation).
  virtual bool has_value_parameters() const { return false; }
  /// Rewrites g after its value parameters changed (has_value_parameters() terms).
  virtual void refresh(const TermPoint&, Eigen::Ref<VectorXd>) const {}
  /// Its rows' bounds and soft flags, from row `first` of `bounds` (which starts as g >= 0, hard).
  virtual void bounds(ocp::ConstraintBounds& bounds, int first) const = 0;
  /// g (rows) and dg/dq (rows x n) at the point; `jacobian` is zero on entry.
  virtual void evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const = 0;
  /// hessian += sum_r mu_r d2 g_r / dq2 except through the pose's second derivatives, for which it adds
  /// sum_r mu_r d g_r / d k to `pose_weights` (terms not on the pose leave them).
  virtual void add_hessian(const TermPoint& p, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian,
                           model::Pose5& pose_weights) const = 0;
};

/// The object's bounding sphere against each obstacle: h_o(k_i(q)) >= 0, one row per obstacle.
class ObjectObstacleTerm : public ConstraintTerm {
 public:
  ObjectObstacleTerm(std::vector<model::Ellipsoid> obstacles, double object_radius_m, bool soft);
  std::string name() const override { return "object-obstacle"; }
  bool uses_pose() const override { return true; }
  int rows() const override { return static_cast<int>(obstacles_.size()); }
  void bounds(ocp::ConstraintBounds& b, int first) const override;
  void evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const override;
  void add_hessian(const TermPoint& p, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian,
                   model::Pose5& pose_weights) const override;

 private:
  std::vector<model::Ellipsoid> obstacles_;
  double radius_;
  bool soft_;
};

/// The arm away from its singularity: its manipulability w(q) >= w_min, one row.
class ArmSingularityTerm : public ConstraintTerm {
 public:
  explicit ArmSingularityTerm(double min_manipulability) : min_(min_manipulability) {}
  std::string name() const override { return "arm-singularity"; }
  int rows() const override { return 1; }
  void bounds(ocp::ConstraintBounds& b, int first) const override;
  void evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const override;
  void add_hessian(const TermPoint& p, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian,
                   model::Pose5& pose_weights) const override;

 private:
  double min_;
};

/// A DNMPC follower's grasp: |k_i(q_k) - x_oj(k)| <= eps componentwise (5 rows per plan), x_oj the object
/// plans of this cycle it couples to: the leader's first, then the other higher-ranked agents' (parameters,
/// set between solves). Coupled to every higher-ranked plan, every pair of agents is within eps.
class CouplingTerm : public ConstraintTerm {
 public:
  CouplingTerm(PoseTolerance tolerance, bool soft, int horizon, int plans = 1);
  std::string name() const override { return "coupling"; }
  bool has_value_parameters() const override { return true; }  ///< the leader's plan moves g, not dg/dq
  void refresh(const TermPoint& p, Eigen::Ref<VectorXd> g) const override;
  bool uses_pose() const override { return true; }
  int rows() const override { return model::kPoseDim * static_cast<int>(plans_.size()); }
  void bounds(ocp::ConstraintBounds& b, int first) const override;
  void evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const override;
  void add_hessian(const TermPoint& p, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian,
                   model::Pose5& pose_weights) const override;
  /// Plan `which`'s object poses k = 0 .. N (0: the leader's).
  void set_plan(int which, const std::vector<model::Pose5>& object_poses);
  int plan_count() const { return static_cast<int>(plans_.size()); }
  const std::vector<model::Pose5>& plan(int which) const { return plans_.at(static_cast<std::size_t>(which)); }

 private:
  PoseTolerance tolerance_;
  bool soft_;
  std::vector<std::vector<model::Pose5>> plans_;
};

/// This agent's bounding ellipsoid against each higher-ranked agent's predicted one (a parameter, set between
/// solves): h(A_i(q_k), A_j(k)) >= 0, one row per agent, on the base [xB, yB, psiB].
class AgentAgentTerm : public ConstraintTerm {
 public:
  AgentAgentTerm(model::AgentBound bound, std::vector<model::AgentBound> others, int horizon);
  std::string name() const override { return "agent-agent"; }
  int rows() const override { return static_cast<int>(others_.size()); }
  void bounds(ocp::ConstraintBounds&, int) const override {}
  void evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const override;
  void add_hessian(const TermPoint& p, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian,
                   model::Pose5& pose_weights) const override;
  /// Each other agent's predicted base [xB, yB, psiB], k = 0 .. N.
  void set_other_bases(const std::vector<std::vector<Eigen::Vector3d>>& bases);
  const std::vector<std::vector<Eigen::Vector3d>>& other_bases() const { return bases_; }

 private:
  model::AgentBound bound_;
  std::vector<model::AgentBound> others_;
  std::vector<std::vector<Eigen::Vector3d>> bases_;
};

/// This agent's bounding ellipsoid against each obstacle: h(A_i(q), O) >= 0, one row per obstacle, on the base.
class AgentObstacleTerm : public ConstraintTerm {
 public:
  AgentObstacleTerm(model::AgentBound bound, std::vector<model::Ellipsoid> obstacles, bool soft);
  std::string name() const override { return "agent-obstacle"; }
  int rows() const override { return static_cast<int>(obstacles_.size()); }
  void bounds(ocp::ConstraintBounds& b, int first) const override;
  void evaluate(const TermPoint& p, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const override;
  void add_hessian(const TermPoint& p, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian,
                   model::Pose5& pose_weights) const override;

 private:
  model::AgentBound bound_;
  std::vector<model::Ellipsoid> obstacles_;
  bool soft_;
};

/// The constraint rows of a stage made of terms, each on one agent's slice of x, in the order they were
/// added; the collection owns the row offsets (from `first_row`, after rows the problem keeps itself).
class StageConstraints {
 public:
  /// Agent `slice` of the stage's x: its model and where its joints start.
  struct Slice {
    const model::AgentModel* model;
    int offset;
  };
  explicit StageConstraints(std::vector<Slice> slices) : slices_(std::move(slices)) {}

  /// Adds a term on `slice`'s joints; returns it, or null when it has no rows (it is dropped).
  /// A pose term's chain must come before a pose term of another slice (one accumulator of pose weights).
  template <class Term>
  Term* add(int slice, std::unique_ptr<Term> term) {
    if (term->rows() == 0) return nullptr;
    Term* raw = term.get();
    add_entry(slice, std::move(term));
    return raw;
  }
  /// From here on, the pose weights the terms so far left on `slice` enter its Hessian (see the top).
  void add_pose_chain(int slice);

  int rows() const;
  /// Writes the terms' bounds from row `first_row` of `b`, the hard rows tightened (tighten_hard_rows).
  void bounds(ocp::ConstraintBounds& b, int first_row) const;
  /// g and its Jacobian (columns: the stage's x) from row `first_row`.
  void evaluate(int stage, const ocp::ConstVec& x, int first_row, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> jacobian) const;
  /// Rewrites the rows of terms with value parameters (from row `first_row` of g), at x.
  void refresh(int stage, const ocp::ConstVec& x, int first_row, Eigen::Ref<VectorXd> g) const;
  /// hessian (the x-block) += sum mu_r d2 g_r / dx2, `mu` from the collection's first row. A term whose
  /// multipliers are all zero adds nothing (a Gauss-Newton call costs no second derivatives).
  void add_hessian(int stage, const ocp::ConstVec& x, const ocp::ConstVec& mu, Eigen::Ref<MatrixXd> hessian) const;
  /// The terms in row order, with their first rows (relative to the collection's first row).
  std::vector<std::pair<const ConstraintTerm*, int>> terms() const;

 private:
  struct Entry {
    int slice;
    std::unique_ptr<ConstraintTerm> term;  // null: a pose chain
  };
  void add_entry(int slice, std::unique_ptr<ConstraintTerm> term);
  std::vector<Slice> slices_;
  std::vector<Entry> entries_;
  int pending_chain_ = -1;  // the slice whose pose weights wait for their chain (construction check)
};

/// Tightens rows [first, first + rows) of `b` that are hard by ocp::kHardRowTolerance (lower bounds up, upper
/// bounds down): a plan that breaks them by at most the solvers' acceptance still keeps the rows as stated.
/// These rows are nonlinear in the state; a linear row (a rate bound at stage 0) is met exactly and is not here.
void tighten_hard_rows(ocp::ConstraintBounds& b, int first, int rows);

}  // namespace coop::control
