#include "coop/ocp/symmetric_eigen.hpp"

#include <algorithm>
#include <string>

#include "coop/core/error.hpp"

namespace coop::ocp {

SymmetricEigen::SymmetricEigen(int n)
    : n_(n), tri_(std::max(n, 1)), tridiagonal_(std::max(n, 1)), diagonal_(n), subdiagonal_(std::max(n - 1, 0)), workspace_(n),
      vectors_(n, n) {
  compute(Eigen::MatrixXd::Identity(n, n));  // the decompositions' storage, once
}

void SymmetricEigen::compute(const Eigen::MatrixXd& a) {
  if (a.rows() != n_ || a.cols() != n_)
    throw Error("SymmetricEigen: expected a " + std::to_string(n_) + " x " + std::to_string(n_) + " matrix");
  if (n_ == 0) return;
  tri_.compute(a);  // a = Q T Q', T tridiagonal, Q = H_0 H_1 .. H_{n-2} (reflectors below the subdiagonal)
  diagonal_ = tri_.diagonal();
  subdiagonal_ = tri_.subDiagonal();
  tridiagonal_.computeFromTridiagonal(diagonal_, subdiagonal_, Eigen::ComputeEigenvectors);  // T = V D V'
  vectors_ = tridiagonal_.eigenvectors();
  const Eigen::MatrixXd& reflectors = tri_.packedMatrix();
  const Eigen::VectorXd& tau = tri_.reflector_coefficients();
  for (int k = n_ - 2; k >= 0; --k)  // Q V = H_0 (H_1 (.. (H_{n-2} V)))
    vectors_.bottomRows(n_ - 1 - k).applyHouseholderOnTheLeft(reflectors.col(k).tail(n_ - k - 2), tau(k), workspace_.data());
}

}  // namespace coop::ocp
