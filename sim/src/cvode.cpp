#include "coop/sim/cvode.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_proj.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <string>

#include "coop/core/error.hpp"

namespace coop::sim {

struct CvodeIntegrator::Impl {
  int size = 0;
  Rhs rhs;
  Options options;
  SUNContext context = nullptr;
  N_Vector y = nullptr;
  void* mem = nullptr;
  SUNNonlinearSolver solver = nullptr;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver linear = nullptr;
  bool initialized = false;
  Eigen::VectorXd y_view, ydot_view, correction;
  std::string callback_error;  // a throw inside a callback, reported after CVode returns

  static int f(realtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    // a failure at a trial point (Newton's iterate, a step too long) is recoverable: CVODE retries with a
    // shorter step, and reports the last failure if it gives up
    try {
      self->y_view = Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(y), self->size);
      self->rhs(t, self->y_view, self->ydot_view);
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return 1;
    }
    if (self->ydot_view.size() != self->size) return -1;
    if (!self->ydot_view.allFinite()) {
      self->callback_error = "the right-hand side is not finite at t = " + std::to_string(t) + " s";
      return 1;
    }
    Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(ydot), self->size) = self->ydot_view;
    return 0;
  }

  static int project(realtype t, N_Vector y, N_Vector corr, realtype, N_Vector err, void* user) {
    auto* self = static_cast<Impl*>(user);
    try {
      self->y_view = Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(y), self->size);
      self->correction.setZero(self->size);
      Eigen::Map<Eigen::VectorXd> error(err ? N_VGetArrayPointer(err) : nullptr, err ? self->size : 0);
      self->options.projection(t, self->y_view, self->correction, error);
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
    if (self->correction.size() != self->size || !self->correction.allFinite()) return -1;
    Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(corr), self->size) = self->correction;
    return 0;
  }
};

namespace {
void check_flag(int flag, const char* call) {
  if (flag < 0) throw Error(std::string("CVODE: ") + call + " failed with flag " + std::to_string(flag));
}
}  // namespace

CvodeIntegrator::CvodeIntegrator(int size, Rhs rhs, double rtol, double atol)
    : CvodeIntegrator(size, std::move(rhs), Options{Method::adams, rtol, atol, {}}) {}

CvodeIntegrator::CvodeIntegrator(int size, Rhs rhs, Options options) : impl_(std::make_unique<Impl>()) {
  if (size < 1) throw Error("CvodeIntegrator: the state needs at least one entry");
  if (options.projection && options.method != Method::bdf) throw Error("CvodeIntegrator: a projection needs BDF (SUNDIALS offers none for Adams)");
  impl_->size = size;
  impl_->rhs = std::move(rhs);
  impl_->options = std::move(options);
  impl_->ydot_view.setZero(size);
  check_flag(SUNContext_Create(nullptr, &impl_->context), "SUNContext_Create");
  impl_->y = N_VNew_Serial(size, impl_->context);
  impl_->mem = CVodeCreate(impl_->options.method == Method::bdf ? CV_BDF : CV_ADAMS, impl_->context);
  if (impl_->y == nullptr || impl_->mem == nullptr) throw Error("CVODE: out of memory");
}

CvodeIntegrator::~CvodeIntegrator() {
  if (impl_->mem) CVodeFree(&impl_->mem);
  if (impl_->solver) SUNNonlinSolFree(impl_->solver);
  if (impl_->linear) SUNLinSolFree(impl_->linear);
  if (impl_->matrix) SUNMatDestroy(impl_->matrix);
  if (impl_->y) N_VDestroy(impl_->y);
  if (impl_->context) SUNContext_Free(&impl_->context);
}

void CvodeIntegrator::integrate(Eigen::VectorXd& y, double t0, double t1) {
  if (y.size() != impl_->size) throw Error("CvodeIntegrator: the state has the wrong size");
  if (!(t1 > t0)) return;
  Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(impl_->y), impl_->size) = y;
  if (!impl_->initialized) {
    check_flag(CVodeInit(impl_->mem, Impl::f, t0, impl_->y), "CVodeInit");
    check_flag(CVodeSetUserData(impl_->mem, impl_.get()), "CVodeSetUserData");
    check_flag(CVodeSStolerances(impl_->mem, impl_->options.relative_tolerance, impl_->options.absolute_tolerance), "CVodeSStolerances");
    if (impl_->options.method == Method::adams) {
      impl_->solver = SUNNonlinSol_FixedPoint(impl_->y, 0, impl_->context);
      check_flag(CVodeSetNonlinearSolver(impl_->mem, impl_->solver), "CVodeSetNonlinearSolver");
    } else {  // Newton (CVODE's default) on a dense difference-quotient Jacobian
      impl_->matrix = SUNDenseMatrix(impl_->size, impl_->size, impl_->context);
      impl_->linear = SUNLinSol_Dense(impl_->y, impl_->matrix, impl_->context);
      if (impl_->matrix == nullptr || impl_->linear == nullptr) throw Error("CVODE: out of memory");
      check_flag(CVodeSetLinearSolver(impl_->mem, impl_->linear, impl_->matrix), "CVodeSetLinearSolver");
      if (impl_->options.projection) {
        check_flag(CVodeSetProjFn(impl_->mem, Impl::project), "CVodeSetProjFn");
      }
    }
    check_flag(CVodeSetMaxNumSteps(impl_->mem, 100000), "CVodeSetMaxNumSteps");
    impl_->initialized = true;
  } else {
    check_flag(CVodeReInit(impl_->mem, t0, impl_->y), "CVodeReInit");
  }
  check_flag(CVodeSetStopTime(impl_->mem, t1), "CVodeSetStopTime");
  realtype t = t0;
  impl_->callback_error.clear();
  const int flag = CVode(impl_->mem, t1, impl_->y, &t, CV_NORMAL);
  if (flag < 0 && !impl_->callback_error.empty())
    throw Error("CVODE: CVode failed with flag " + std::to_string(flag) + " at t = " + std::to_string(t) + " s: " + impl_->callback_error);
  check_flag(flag, "CVode");
  y = Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(impl_->y), impl_->size);
}

long CvodeIntegrator::steps() const {
  long n = 0;
  if (impl_->initialized) CVodeGetNumSteps(impl_->mem, &n);
  return n;
}

long CvodeIntegrator::rhs_evaluations() const {
  long n = 0;
  if (impl_->initialized) CVodeGetNumRhsEvals(impl_->mem, &n);
  return n;
}

}  // namespace coop::sim
