#pragma once
// The eigendecomposition of a symmetric matrix with no allocation after construction, for the real-time
// solvers' Hessian regularization. Eigen's SelfAdjointEigenSolver::compute allocates in every call (its
// Householder back-transformation makes a workspace, a blocked one from 48 rows on); this is the same
// algorithm (Householder tridiagonalization, implicit symmetric QR on the tridiagonal matrix) with the
// back-transformation applied reflector by reflector into storage of its own.
#include <Eigen/Eigenvalues>

namespace coop::ocp {

class SymmetricEigen {
 public:
  explicit SymmetricEigen(int n = 0);
  /// a: n x n symmetric (its lower triangle is read). Eigenvalues ascending; eigenvectors the columns.
  void compute(const Eigen::MatrixXd& a);
  const Eigen::VectorXd& eigenvalues() const { return tridiagonal_.eigenvalues(); }
  const Eigen::MatrixXd& eigenvectors() const { return vectors_; }
  bool ok() const { return tridiagonal_.info() == Eigen::Success; }

 private:
  struct Tridiagonalization : Eigen::Tridiagonalization<Eigen::MatrixXd> {
    using Eigen::Tridiagonalization<Eigen::MatrixXd>::Tridiagonalization;
    /// the reflectors' coefficients without the copy householderCoefficients() returns
    const Eigen::VectorXd& reflector_coefficients() const { return m_hCoeffs; }
  };
  int n_;
  Tridiagonalization tri_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> tridiagonal_;
  Eigen::VectorXd diagonal_, subdiagonal_, workspace_;
  Eigen::MatrixXd vectors_;
};

}  // namespace coop::ocp
