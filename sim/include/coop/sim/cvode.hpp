#pragma once
// A CVODE (SUNDIALS) integrator for y' = f(t, y) between samples, re-initialized at every sample because the
// zero-order-held input jumps there. Two methods: Adams-Moulton with fixed-point iteration (non-stiff: the
// kinematic plant), and BDF with Newton's method on a dense difference-quotient Jacobian, optionally with a
// projection onto invariants after every step (CVodeSetProjFn, which SUNDIALS 6.4 offers for BDF only: the
// dynamic plant's grasp constraints). Only sim/ links SUNDIALS, so the robots' runtime needs none of it.
#include <Eigen/Core>
#include <functional>
#include <memory>

namespace coop::sim {

class CvodeIntegrator {
 public:
  using Rhs = std::function<void(double t, const Eigen::VectorXd& y, Eigen::VectorXd& ydot)>;
  /// y + correction lies on the invariants; `error` (the step's local error estimate) is projected in place onto
  /// their tangent space (CVODE's error projection, which keeps its step control from counting the
  /// correction as error).
  using Projection = std::function<void(double t, const Eigen::VectorXd& y, Eigen::VectorXd& correction, Eigen::Ref<Eigen::VectorXd> error)>;
  enum class Method { adams, bdf };
  struct Options {
    Method method = Method::adams;
    double relative_tolerance = 1e-12;
    double absolute_tolerance = 1e-14;
    Projection projection;  ///< BDF only
  };
  /// Throws coop::Error when SUNDIALS cannot be set up, or a projection is asked of Adams.
  CvodeIntegrator(int size, Rhs rhs, Options options);
  CvodeIntegrator(int size, Rhs rhs, double relative_tolerance = 1e-12, double absolute_tolerance = 1e-14);
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  /// Integrates y from t0 to t1 (in place). Throws coop::Error naming CVODE's flag on failure (a right-hand
  /// side or projection that throws is reported with its own message).
  void integrate(Eigen::VectorXd& y, double t0, double t1);

  /// Steps and right-hand-side evaluations so far (the latter without the Jacobian's).
  long steps() const;
  long rhs_evaluations() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coop::sim
