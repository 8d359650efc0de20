// Cost of the model's evaluations that every OCP iteration calls, per agent.
#include <benchmark/benchmark.h>

#include "coop/model/agent.hpp"
#include "coop/model/geometry.hpp"
#include "coop/model/rotation.hpp"

namespace {

coop::model::AgentModel thesis_agent() {
  coop::model::Grasp g;
  g.translation_m = Eigen::Vector3d(0, 0, 0.065);
  return coop::model::AgentModel({0.1513, 0.1432, 0.115}, g);
}

const Eigen::VectorXd kQ = (Eigen::VectorXd(6) << 0.1, -0.05, 0.2, 0.1, 0.7, 0.8).finished();

void BM_ObjectPose(benchmark::State& state) {
  const auto a = thesis_agent();
  for (auto _ : state) benchmark::DoNotOptimize(a.object_pose(kQ));
}
BENCHMARK(BM_ObjectPose);

void BM_ObjectPoseJacobian(benchmark::State& state) {
  const auto a = thesis_agent();
  Eigen::MatrixXd j(5, 6);
  for (auto _ : state) {
    a.object_pose_jacobian(kQ, j);
    benchmark::DoNotOptimize(j.data());
  }
}
BENCHMARK(BM_ObjectPoseJacobian);

void BM_ObjectPoseHessian(benchmark::State& state) {
  const auto a = thesis_agent();
  Eigen::MatrixXd h(6, 6);
  const coop::model::Pose5 w = coop::model::Pose5::Ones();
  for (auto _ : state) {
    a.object_pose_hessian(kQ, w, h);
    benchmark::DoNotOptimize(h.data());
  }
}
BENCHMARK(BM_ObjectPoseHessian);

void BM_ArmManipulabilityDerivatives(benchmark::State& state) {
  const auto a = thesis_agent();
  Eigen::VectorXd g(6);
  Eigen::MatrixXd h(6, 6);
  for (auto _ : state) {
    a.arm_manipulability_derivatives(kQ, g, h);
    benchmark::DoNotOptimize(h.data());
  }
}
BENCHMARK(BM_ArmManipulabilityDerivatives);

void BM_ObjectObstacleFunction(benchmark::State& state) {
  const auto obstacle = coop::model::Ellipsoid::sphere({0.3, -0.28126, 0.35}, 0.07071);
  const Eigen::Vector3d p(0.1, -0.28, 0.25);
  for (auto _ : state) benchmark::DoNotOptimize(coop::model::object_obstacle_function(p, 0.04, obstacle));
}
BENCHMARK(BM_ObjectObstacleFunction);

void BM_AgentAgentSeparation(benchmark::State& state) {
  coop::model::AgentBound b;
  b.semi_axes_m = Eigen::Vector3d(0.25, 0.2, 0.3);
  const Eigen::Vector3d bi(0, 0, 0.1), bj(0, -0.56, -0.1);
  for (auto _ : state) benchmark::DoNotOptimize(coop::model::agent_agent_separation(bi, b, bj, b));
}
BENCHMARK(BM_AgentAgentSeparation);

}  // namespace

BENCHMARK_MAIN();
