// The real-time solvers allocate no heap memory per step once set up: MpcController::step with sqp / rti
// (after its Ipopt start-up) must not allocate.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>

#include "coop/control/team_controller.hpp"
#include "coop/ocp/symmetric_eigen.hpp"

// Every heap allocation of the process is counted, whoever makes it (operator new, Eigen's aligned malloc,
// the C library): malloc and friends are interposed here, or, under AddressSanitizer (which owns malloc),
// counted by its allocation hook.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
// the sanitizer runtime's hook (GCC ships no header for it; declared as in compiler-rt's allocator_interface.h)
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void on_malloc(const volatile void*, std::size_t) { ++g_allocations; }
void on_free(const volatile void*) {}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* malloc(std::size_t size) {
  ++g_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  ++g_allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  ++g_allocations;
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  ++g_allocations;
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) { return memalign(alignment, size); }
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  *out = memalign(alignment, size);
  return *out ? 0 : ENOMEM;
}
}
#endif

using namespace coop;
using Eigen::VectorXd;

namespace {

const std::string kScenarios = std::string(COOP_SOURCE_DIR) + "/scenarios/";

/// Allocations during the steps after `warmup` that the real-time solver planned (a step it hands to Ipopt,
/// beside the obstacle, is Ipopt's and allocates); at least `min_steps` of them. x moves by the plan.
long allocations_per_step(control::MpcController& mpc, VectorXd x, int warmup, int steps, int min_steps) {
  long during = 0;
  int counted = 0;
  for (int k = 0; k < warmup + steps; ++k) {
    const long before = g_allocations.load();
    const control::Plan& plan = mpc.step(x);
    if (k >= warmup && plan.result.solver != ocp::SolverKind::ipopt) {
      during += g_allocations.load() - before;
      ++counted;
    }
    EXPECT_EQ(plan.source, policy::PlanSource::solved) << "step " << k;
    x = plan.states[1];
  }
  EXPECT_GE(counted, min_steps);
  return during;
}

control::SolverSettings settings_for(const scenario::Scenario& sc, ocp::SolverKind kind) {
  auto s = sc;
  s.controller.solver = kind;
  return control::solver_settings(s);
}

}  // namespace

TEST(NoAllocation, CounterSeesAllocations) {
  const long before = g_allocations.load();
  auto* v = new VectorXd(VectorXd::Zero(100));  // operator new, then Eigen's malloc
  delete v;
  EXPECT_GE(g_allocations.load() - before, 2) << "the counting allocator is in place";
}

// The SQP's Hessian regularization clips eigenvalues: Eigen's SelfAdjointEigenSolver allocated in every
// compute (the NoAllocation SQP case with a dense terminal weight caught it); ocp::SymmetricEigen does not, and
// agrees with it.
TEST(NoAllocation, SymmetricEigenAllocatesNothingAndAgreesWithEigensSolver) {
  for (int n : {1, 2, 17, 50, 120}) {  // 50 and 120: past the blocked back-transformation's 48 rows
    SCOPED_TRACE(n);
    Eigen::MatrixXd a = Eigen::MatrixXd::Random(n, n);
    a = (a + a.transpose()).eval();
    ocp::SymmetricEigen eigen(n);
    const long before = g_allocations.load();
    eigen.compute(a);
    EXPECT_EQ(g_allocations.load() - before, 0);
    ASSERT_TRUE(eigen.ok());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> reference(a);
    EXPECT_LT((eigen.eigenvalues() - reference.eigenvalues()).norm(), 1e-12 * n);
    const Eigen::MatrixXd& v = eigen.eigenvectors();
    EXPECT_LT((v * eigen.eigenvalues().asDiagonal() * v.transpose() - a).norm(), 1e-12 * n);
    EXPECT_LT((v.transpose() * v - Eigen::MatrixXd::Identity(n, n)).norm(), 1e-12 * n);
  }
}

TEST(NoAllocation, DnmpcFollowerStepsAllocateNothing) {
  const auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  control::DnmpcAgent leader(sc, 0);
  leader.step(sc.agents[0].initial, nullptr, {});
  auto follower = std::make_unique<control::AgentProblem>(control::DnmpcAgent(sc, 1).problem());
  follower->set_leader_plan(leader.object_plan().object_poses);
  for (auto kind : {ocp::SolverKind::rti, ocp::SolverKind::sqp}) {
    SCOPED_TRACE(ocp::to_string(kind));
    control::MpcController mpc(std::make_unique<control::AgentProblem>(*follower), settings_for(sc, kind));
    EXPECT_EQ(allocations_per_step(mpc, sc.agents[1].initial, 3, 20, 20), 0);
    EXPECT_EQ(mpc.ipopt_fallbacks(), 0);
  }
}

TEST(NoAllocation, DnmpcLeaderWithObstacleAndSingularityRowsAllocatesNothing) {
  auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  sc.controller.singularity_margin = 0.1;
  sc.controller.soft_obstacles = true;
  sc.controller.terminal_cost = scenario::TerminalCost::riccati;  // a dense terminal weight
  for (auto kind : {ocp::SolverKind::rti, ocp::SolverKind::sqp}) {
    SCOPED_TRACE(ocp::to_string(kind));
    control::MpcController mpc(std::make_unique<control::AgentProblem>(control::DnmpcAgent(sc, 0).problem()),
                               settings_for(sc, kind));
    EXPECT_EQ(allocations_per_step(mpc, sc.agents[0].initial, 3, 20, 15), 0);
  }
}

// 5.2.1 with the file's diagonal P and with the dense Riccati terminal weight (controller.terminal_cost); the
// 8-agent team with its P, whose QP keeps the Riccati recursion's P in block form (OcpQpDims::state_blocks)
TEST(NoAllocation, CnmpcStepsAllocateNothing) {
  for (const char* file : {"thesis-5.2.1-kinematic-cnmpc.yaml", "team-8-kinematic-cnmpc.yaml"})
  for (auto terminal : {scenario::TerminalCost::diagonal_P, scenario::TerminalCost::riccati}) {
    auto sc = scenario::load_scenario(kScenarios + file);
    SCOPED_TRACE(file);
    if (terminal == scenario::TerminalCost::riccati && sc.agents.size() > 2) continue;
    sc.controller.terminal_cost = terminal;
    control::CnmpcTeam team(sc);
    VectorXd x(team.problem().state_dim());
    std::vector<VectorXd> q;
    for (const auto& a : sc.agents) q.push_back(a.initial);
    x.head<model::kPoseDim>() = control::CnmpcTeam::mean_object_pose(sc.agent_models(), q);
    for (std::size_t i = 0; i < q.size(); ++i) x.segment(team.problem().agent_offset(static_cast<int>(i)), q[i].size()) = q[i];
    for (auto kind : {ocp::SolverKind::rti, ocp::SolverKind::sqp}) {
      SCOPED_TRACE(ocp::to_string(kind) + (terminal == scenario::TerminalCost::riccati ? std::string(" riccati") : std::string()));
      control::MpcController mpc(std::make_unique<control::TeamProblem>(team.problem()), settings_for(sc, kind));
      EXPECT_EQ(allocations_per_step(mpc, x, 3, 20, 15), 0);
    }
  }
}
