#pragma once
// A CVODE (SUNDIALS) integrator for y' = f(t, y) between samples: Adams-Moulton with fixed-point iteration
// (the kinematic plant is non-stiff), re-initialized at every sample because the zero-order-held input
// jumps there. Only sim/ links SUNDIALS, so the robots' runtime needs none of it (docs/toolchain.md).
#include <Eigen/Core>
#include <functional>
#include <memory>

namespace coop::sim {

class CvodeIntegrator {
 public:
  using Rhs = std::function<void(double t, const Eigen::VectorXd& y, Eigen::VectorXd& ydot)>;
  /// Throws coop::Error when SUNDIALS cannot be set up.
  CvodeIntegrator(int size, Rhs rhs, double relative_tolerance = 1e-12, double absolute_tolerance = 1e-14);
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  /// Integrates y from t0 to t1 (in place). Throws coop::Error naming CVODE's flag on failure.
  void integrate(Eigen::VectorXd& y, double t0, double t1);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coop::sim
