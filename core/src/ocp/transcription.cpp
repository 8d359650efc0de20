#include "coop/ocp/transcription.hpp"

#include <limits>

#include "coop/core/error.hpp"

namespace coop::ocp {

MultipleShootingNlp::MultipleShootingNlp(const StageProblem& problem)
    : problem_(problem), nx_(problem.state_dim()), nu_(problem.input_dim()), horizon_(problem.horizon()) {
  if (nx_ < 1 || nu_ < 1 || horizon_ < 1)
    throw Error("MultipleShootingNlp: dimensions must be positive (nx " + std::to_string(nx_) + ", nu " +
                std::to_string(nu_) + ", N " + std::to_string(horizon_) + ")");
  const int w = nx_ + nu_;
  con_offset_.resize(horizon_ + 1);
  soft_index_.resize(horizon_ + 1);
  con_bounds_.resize(horizon_ + 1);
  int row = 0;
  for (int k = 0; k <= horizon_; ++k) {
    con_offset_[k] = row;
    const int ng = problem.constraint_dim(k);
    con_bounds_[k] = problem.constraint_bounds(k);
    if (con_bounds_[k].lo.size() != ng || con_bounds_[k].hi.size() != ng || static_cast<int>(con_bounds_[k].soft.size()) != ng)
      throw Error("MultipleShootingNlp: constraint bounds of stage " + std::to_string(k) + " do not have " +
                  std::to_string(ng) + " rows");
    soft_index_[k].assign(ng, -1);
    for (int r = 0; r < ng; ++r)
      if (con_bounds_[k].soft[r]) {
        soft_index_[k][r] = static_cast<int>(soft_rows_.size());
        soft_rows_.emplace_back(k, r);
      }
    row += (k < horizon_ ? nx_ : 0) + ng;
  }
  num_constraints_ = row;
  slack_offset_ = horizon_ * w + nx_;
  num_variables_ = slack_offset_ + 2 * num_soft_rows();

  // Jacobian pattern, in the order jacobian_values writes it
  for (int k = 0; k <= horizon_; ++k) {
    const int r0 = con_offset_[k];
    const int cols = k < horizon_ ? w : nx_;
    if (k < horizon_) {
      for (int i = 0; i < nx_; ++i) {
        for (int c = 0; c < w; ++c) {
          jac_rows_.push_back(r0 + i);
          jac_cols_.push_back(state_offset(k) + c);
        }
        jac_rows_.push_back(r0 + i);
        jac_cols_.push_back(state_offset(k + 1) + i);
      }
    }
    const int g0 = r0 + (k < horizon_ ? nx_ : 0);
    for (int r = 0; r < problem.constraint_dim(k); ++r) {
      for (int c = 0; c < cols; ++c) {
        jac_rows_.push_back(g0 + r);
        jac_cols_.push_back(state_offset(k) + c);
      }
      if (soft_index_[k][r] >= 0) {
        jac_rows_.push_back(g0 + r);
        jac_cols_.push_back(slack_offset_ + 2 * soft_index_[k][r]);
        jac_rows_.push_back(g0 + r);
        jac_cols_.push_back(slack_offset_ + 2 * soft_index_[k][r] + 1);
      }
    }
  }
  // Hessian pattern: lower triangles of the stage blocks
  for (int k = 0; k <= horizon_; ++k) {
    const int size = k < horizon_ ? w : nx_;
    for (int r = 0; r < size; ++r)
      for (int c = 0; c <= r; ++c) {
        hess_rows_.push_back(state_offset(k) + r);
        hess_cols_.push_back(state_offset(k) + c);
      }
  }
  values_.resize(horizon_ + 1);
  hess_blocks_.resize(horizon_ + 1);
  for (int k = 0; k <= horizon_; ++k) {
    const int ng = problem.constraint_dim(k);
    const int cols = k < horizon_ ? w : nx_;
    values_[k] = StageValues::sized(nx_, nu_, ng, k == horizon_);
    data_.push_back(problem_.make_data(k));
    hess_blocks_[k].setZero(cols, cols);
  }
  cached_z_.resize(num_variables_);
}

void MultipleShootingNlp::bounds(const VectorXd& initial_state, VectorXd& z_lo, VectorXd& z_hi, VectorXd& c_lo,
                                 VectorXd& c_hi) const {
  if (initial_state.size() != nx_)
    throw Error("MultipleShootingNlp: initial state has " + std::to_string(initial_state.size()) + " entries, expected " +
                std::to_string(nx_));
  const double inf = std::numeric_limits<double>::infinity();
  z_lo.resize(num_variables_);
  z_hi.resize(num_variables_);
  VectorXd lo, hi;
  for (int k = 0; k <= horizon_; ++k) {
    if (k == 0) {
      z_lo.segment(0, nx_) = initial_state;
      z_hi.segment(0, nx_) = initial_state;
    } else {
      problem_.state_bounds(k, lo, hi);
      z_lo.segment(state_offset(k), nx_) = lo;
      z_hi.segment(state_offset(k), nx_) = hi;
    }
    if (k < horizon_) {
      problem_.input_bounds(k, lo, hi);
      z_lo.segment(input_offset(k), nu_) = lo;
      z_hi.segment(input_offset(k), nu_) = hi;
    }
  }
  z_lo.tail(2 * num_soft_rows()).setZero();
  z_hi.tail(2 * num_soft_rows()).setConstant(inf);
  c_lo.setZero(num_constraints_);
  c_hi.setZero(num_constraints_);
  for (int k = 0; k <= horizon_; ++k) {
    const int g0 = con_offset_[k] + (k < horizon_ ? nx_ : 0);
    const int ng = static_cast<int>(con_bounds_[k].lo.size());
    c_lo.segment(g0, ng) = con_bounds_[k].lo;
    c_hi.segment(g0, ng) = con_bounds_[k].hi;
  }
}

void MultipleShootingNlp::evaluate_at(const double* z) {
  const Eigen::Map<const VectorXd> zv(z, num_variables_);
  if (cache_valid_ && zv == cached_z_) return;
  for (int k = 0; k <= horizon_; ++k) {
    const auto x = zv.segment(state_offset(k), nx_);
    if (k < horizon_) {
      problem_.evaluate(k, x, zv.segment(input_offset(k), nu_), *data_[k], values_[k]);
    } else {
      problem_.evaluate(k, x, zv.segment(0, 0), *data_[k], values_[k]);
    }
  }
  cached_z_ = zv;
  cache_valid_ = true;
}

double MultipleShootingNlp::objective(const double* z) {
  evaluate_at(z);
  double f = 0.0;
  for (const auto& v : values_) f += v.cost;
  const Eigen::Map<const VectorXd> zv(z, num_variables_);
  return f + problem_.soft_penalty() * zv.tail(2 * num_soft_rows()).sum();
}

void MultipleShootingNlp::objective_gradient(const double* z, double* grad) {
  evaluate_at(z);
  Eigen::Map<VectorXd> g(grad, num_variables_);
  for (int k = 0; k <= horizon_; ++k) g.segment(state_offset(k), values_[k].cost_grad.size()) = values_[k].cost_grad;
  g.tail(2 * num_soft_rows()).setConstant(problem_.soft_penalty());
}

void MultipleShootingNlp::constraints(const double* z, double* c) {
  evaluate_at(z);
  const Eigen::Map<const VectorXd> zv(z, num_variables_);
  Eigen::Map<VectorXd> cv(c, num_constraints_);
  for (int k = 0; k <= horizon_; ++k) {
    const int r0 = con_offset_[k];
    int g0 = r0;
    if (k < horizon_) {
      cv.segment(r0, nx_) = values_[k].next - zv.segment(state_offset(k + 1), nx_);
      g0 += nx_;
    }
    const VectorXd& g = values_[k].g;
    cv.segment(g0, g.size()) = g;
    for (int r = 0; r < g.size(); ++r)
      if (soft_index_[k][r] >= 0) {
        const int s = slack_offset_ + 2 * soft_index_[k][r];
        cv(g0 + r) += zv(s) - zv(s + 1);
      }
  }
}

void MultipleShootingNlp::jacobian_values(const double* z, double* out) {
  evaluate_at(z);
  int i = 0;
  for (int k = 0; k <= horizon_; ++k) {
    const StageValues& v = values_[k];
    if (k < horizon_) {
      for (int r = 0; r < nx_; ++r) {
        for (int c = 0; c < nx_; ++c) out[i++] = v.next_x(r, c);
        for (int c = 0; c < nu_; ++c) out[i++] = v.next_u(r, c);
        out[i++] = -1.0;
      }
    }
    for (int r = 0; r < v.g.size(); ++r) {
      for (int c = 0; c < v.g_jac.cols(); ++c) out[i++] = v.g_jac(r, c);
      if (soft_index_[k][r] >= 0) {
        out[i++] = 1.0;
        out[i++] = -1.0;
      }
    }
  }
}

void MultipleShootingNlp::hessian_values(const double* z, double objective_weight, const double* multipliers,
                                         double* out) {
  const Eigen::Map<const VectorXd> zv(z, num_variables_);
  const Eigen::Map<const VectorXd> lambda(multipliers, num_constraints_);
  int i = 0;
  for (int k = 0; k <= horizon_; ++k) {
    const int r0 = con_offset_[k];
    const int ng = static_cast<int>(con_bounds_[k].lo.size());
    const auto x = zv.segment(state_offset(k), nx_);
    MatrixXd& h = hess_blocks_[k];
    if (k < horizon_) {
      problem_.lagrangian_hessian(k, x, zv.segment(input_offset(k), nu_), objective_weight, lambda.segment(r0, nx_),
                                  lambda.segment(r0 + nx_, ng), *data_[k], h);
    } else {
      problem_.lagrangian_hessian(k, x, zv.segment(0, 0), objective_weight, lambda.segment(0, 0), lambda.segment(r0, ng), *data_[k], h);
    }
    for (int r = 0; r < h.rows(); ++r)
      for (int c = 0; c <= r; ++c) out[i++] = h(r, c);
  }
}

VectorXd MultipleShootingNlp::shift_primal(const VectorXd& z) const {
  VectorXd out = z;
  const int w = nx_ + nu_;
  for (int k = 0; k + 1 < horizon_; ++k) out.segment(state_offset(k), w) = z.segment(state_offset(k + 1), w);
  out.segment(state_offset(horizon_ - 1), nx_) = z.segment(state_offset(horizon_), nx_);
  out.segment(input_offset(horizon_ - 1), nu_) = z.segment(input_offset(horizon_ - 1), nu_);
  out.segment(state_offset(horizon_), nx_) = z.segment(state_offset(horizon_), nx_);
  // slacks: take the pair of the same row one stage later, where that row is soft too
  for (int s = 0; s < num_soft_rows(); ++s) {
    const auto [k, r] = soft_rows_[s];
    if (k + 1 > horizon_) continue;
    const std::vector<int>& later = soft_index_[k + 1];
    if (r < static_cast<int>(later.size()) && later[r] >= 0)
      out.segment(slack_offset_ + 2 * s, 2) = z.segment(slack_offset_ + 2 * later[r], 2);
  }
  return out;
}

VectorXd MultipleShootingNlp::shift_constraint_multipliers(const VectorXd& lambda) const {
  VectorXd out = lambda;
  for (int k = 0; k + 1 < horizon_; ++k) {
    out.segment(con_offset_[k], nx_) = lambda.segment(con_offset_[k + 1], nx_);
    const int ng = static_cast<int>(con_bounds_[k].lo.size()), ng_next = static_cast<int>(con_bounds_[k + 1].lo.size());
    if (ng == ng_next) out.segment(con_offset_[k] + nx_, ng) = lambda.segment(con_offset_[k + 1] + nx_, ng);
  }
  return out;
}

double MultipleShootingNlp::max_slack(const VectorXd& z) const {
  return num_soft_rows() == 0 ? 0.0 : z.tail(2 * num_soft_rows()).maxCoeff();
}

void MultipleShootingNlp::split(const VectorXd& z, std::vector<VectorXd>& states, std::vector<VectorXd>& inputs) const {
  states.resize(horizon_ + 1);
  inputs.resize(horizon_);
  for (int k = 0; k <= horizon_; ++k) {
    states[k] = z.segment(state_offset(k), nx_);
    if (k < horizon_) inputs[k] = z.segment(input_offset(k), nu_);
  }
}

VectorXd MultipleShootingNlp::join(const std::vector<VectorXd>& states, const std::vector<VectorXd>& inputs) const {
  VectorXd z = VectorXd::Zero(num_variables_);
  for (int k = 0; k <= horizon_; ++k) {
    z.segment(state_offset(k), nx_) = states[k];
    if (k < horizon_) z.segment(input_offset(k), nu_) = inputs[k];
  }
  return z;
}

}  // namespace coop::ocp
