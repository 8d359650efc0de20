#include "coop/sim/cvode.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <string>

#include "coop/core/error.hpp"

namespace coop::sim {

struct CvodeIntegrator::Impl {
  int size = 0;
  Rhs rhs;
  SUNContext context = nullptr;
  N_Vector y = nullptr;
  void* mem = nullptr;
  SUNNonlinearSolver solver = nullptr;
  bool initialized = false;
  double rtol = 0, atol = 0;
  Eigen::VectorXd y_view, ydot_view;

  static int f(realtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    self->y_view = Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(y), self->size);
    self->rhs(t, self->y_view, self->ydot_view);
    if (self->ydot_view.size() != self->size || !self->ydot_view.allFinite()) return -1;  // unrecoverable
    Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(ydot), self->size) = self->ydot_view;
    return 0;
  }
};

namespace {
void check_flag(int flag, const char* call) {
  if (flag < 0) throw Error(std::string("CVODE: ") + call + " failed with flag " + std::to_string(flag));
}
}  // namespace

CvodeIntegrator::CvodeIntegrator(int size, Rhs rhs, double rtol, double atol) : impl_(std::make_unique<Impl>()) {
  if (size < 1) throw Error("CvodeIntegrator: the state needs at least one entry");
  impl_->size = size;
  impl_->rhs = std::move(rhs);
  impl_->rtol = rtol;
  impl_->atol = atol;
  impl_->ydot_view.setZero(size);
  check_flag(SUNContext_Create(nullptr, &impl_->context), "SUNContext_Create");
  impl_->y = N_VNew_Serial(size, impl_->context);
  impl_->mem = CVodeCreate(CV_ADAMS, impl_->context);
  if (impl_->y == nullptr || impl_->mem == nullptr) throw Error("CVODE: out of memory");
}

CvodeIntegrator::~CvodeIntegrator() {
  if (impl_->mem) CVodeFree(&impl_->mem);
  if (impl_->solver) SUNNonlinSolFree(impl_->solver);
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
    check_flag(CVodeSStolerances(impl_->mem, impl_->rtol, impl_->atol), "CVodeSStolerances");
    impl_->solver = SUNNonlinSol_FixedPoint(impl_->y, 0, impl_->context);
    check_flag(CVodeSetNonlinearSolver(impl_->mem, impl_->solver), "CVodeSetNonlinearSolver");
    check_flag(CVodeSetMaxNumSteps(impl_->mem, 100000), "CVodeSetMaxNumSteps");
    impl_->initialized = true;
  } else {
    check_flag(CVodeReInit(impl_->mem, t0, impl_->y), "CVodeReInit");
  }
  check_flag(CVodeSetStopTime(impl_->mem, t1), "CVodeSetStopTime");
  realtype t = t0;
  check_flag(CVode(impl_->mem, t1, impl_->y, &t, CV_NORMAL), "CVode");
  y = Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(impl_->y), impl_->size);
}

}  // namespace coop::sim
