// Clearances and separation functions against hand-computed cases, and the conservativeness of the
// ellipsoidal measures checked by sampling the bodies' surfaces.
#include <gtest/gtest.h>

#include <random>

#include "coop/model/geometry.hpp"
#include "coop/model/rotation.hpp"

using namespace coop::model;

TEST(Geometry, SphereClearanceIsTheGapBetweenSurfaces) {
  const Ellipsoid obstacle = Ellipsoid::sphere({1.0, 0.0, 0.0}, 0.2);
  EXPECT_NEAR(object_obstacle_clearance_m({0, 0, 0}, 0.1, obstacle), 0.7, 1e-15);
  EXPECT_NEAR(object_obstacle_clearance_m({1.0, 0.25, 0}, 0.1, obstacle), -0.05, 1e-15);
  // the thesis' obstacle against the straight path of 5.2 (model.md: it passes 0.97 dm below the centre)
  const Ellipsoid thesis = Ellipsoid::sphere({0.3, -0.28126, 0.35}, 0.07071);
  EXPECT_NEAR(object_obstacle_clearance_m({0.3, -0.28126, 0.25256}, 0.04, thesis), 0.09744 - 0.07071 - 0.04, 1e-12);
}

TEST(Geometry, SphereObstacleFunctionIsExact) {
  const Ellipsoid obstacle = Ellipsoid::sphere({1.0, 0.0, 0.0}, 0.2);
  const SeparationValue h = object_obstacle_function({0, 0, 0}, 0.1, obstacle);
  EXPECT_NEAR(h.value, 1.0 / 0.09 - 1.0, 1e-12);
  EXPECT_NEAR(h.gradient.x(), -2.0 / 0.09, 1e-12);
  EXPECT_NEAR(object_obstacle_function({0.7, 0, 0}, 0.1, obstacle).value, 0.0, 1e-12);  // touching
  EXPECT_LT(object_obstacle_function({0.75, 0, 0}, 0.1, obstacle).value, 0.0);
}

TEST(Geometry, DistanceToEllipsoidOnAnAxisAndAgainstSampling) {
  Ellipsoid e;
  e.center_m = {0.1, -0.2, 0.3};
  e.semi_axes_m = {0.5, 0.2, 0.1};
  EXPECT_NEAR(distance_to_ellipsoid_m({1.1, -0.2, 0.3}, e), 0.5, 1e-12);
  EXPECT_NEAR(distance_to_ellipsoid_m({0.1, -0.2, 0.3}, e), 0.0, 0.0);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d p = e.center_m + Eigen::Vector3d(u(rng), u(rng), u(rng));
    double brute = 1e9;
    for (int i = 0; i <= 400; ++i)
      for (int k = 0; k < 400; ++k) {
        const double th = M_PI * i / 400.0, ph = 2 * M_PI * k / 400.0;
        const Eigen::Vector3d s = e.center_m + Eigen::Vector3d(e.semi_axes_m.x() * std::sin(th) * std::cos(ph),
                                                               e.semi_axes_m.y() * std::sin(th) * std::sin(ph),
                                                               e.semi_axes_m.z() * std::cos(th));
        brute = std::min(brute, (p - s).norm());
      }
    const Eigen::Array3d scaled = (p - e.center_m).array() / e.semi_axes_m.array();
    if (scaled.square().sum() <= 1.0) continue;
    const double d = distance_to_ellipsoid_m(p, e);
    EXPECT_LE(d, brute + 1e-12);
    EXPECT_NEAR(d, brute, 5e-3);  // the grid's resolution
  }
}

TEST(Geometry, EllipsoidObstacleFunctionIsConservative) {
  // h >= 0 must imply a positive metric clearance; sample points near the obstacle.
  Ellipsoid e;
  e.center_m = {0.3, -0.28, 0.35};
  e.semi_axes_m = {0.15, 0.06, 0.04};
  const double radius = 0.04;
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.35, 0.35);
  int cleared = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const Eigen::Vector3d p = e.center_m + Eigen::Vector3d(u(rng), u(rng), u(rng));
    if (object_obstacle_function(p, radius, e).value >= 0.0) {
      ++cleared;
      EXPECT_GE(object_obstacle_clearance_m(p, radius, e), 0.0) << p.transpose();
    }
  }
  EXPECT_GT(cleared, 1000);
}

TEST(Geometry, TwoSphericalAgentsSeparateExactly) {
  AgentBound b;
  b.center_offset_m = {0.0, 0.0, 0.2};
  b.semi_axes_m = Eigen::Vector3d::Constant(0.3);
  // bases 1.0 m apart, radii 0.3 + 0.3: h = 1/0.36 - 1
  const BasePairSeparation h = agent_agent_separation({0, 0, 0.4}, b, {1.0, 0, -1.0}, b);
  EXPECT_NEAR(h.value, 1.0 / 0.36 - 1.0, 1e-12);
  EXPECT_NEAR(agent_agent_separation({0, 0, 0}, b, {0.6, 0, 0}, b).value, 0.0, 1e-12);
}

TEST(Geometry, AgentSeparationIsConservativeForTurnedEllipsoids) {
  AgentBound bi, bj;
  bi.center_offset_m = {0.05, -0.1, 0.15};
  bi.semi_axes_m = {0.3, 0.12, 0.25};
  bj.center_offset_m = {-0.02, 0.04, 0.1};
  bj.semi_axes_m = {0.2, 0.15, 0.3};
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  int cleared = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::Vector3d base_i(u(rng), u(rng), 4 * u(rng)), base_j(u(rng), u(rng), 4 * u(rng));
    if (agent_agent_separation(base_i, bi, base_j, bj).value < 0.0) continue;
    ++cleared;
    // no point of ellipsoid i lies inside ellipsoid j
    const Eigen::Matrix3d rj = rot_z(base_j.z());
    const Eigen::Vector3d cj = Eigen::Vector3d(base_j.x(), base_j.y(), 0) + rj * bj.center_offset_m;
    const Eigen::Matrix3d ri = rot_z(base_i.z());
    const Eigen::Vector3d ci = Eigen::Vector3d(base_i.x(), base_i.y(), 0) + ri * bi.center_offset_m;
    double worst = 1e9;
    for (int a = 0; a <= 24; ++a)
      for (int k = 0; k < 48; ++k) {
        const double th = M_PI * a / 24.0, ph = 2 * M_PI * k / 48.0;
        const Eigen::Vector3d local(bi.semi_axes_m.x() * std::sin(th) * std::cos(ph),
                                    bi.semi_axes_m.y() * std::sin(th) * std::sin(ph), bi.semi_axes_m.z() * std::cos(th));
        const Eigen::Vector3d in_j = rj.transpose() * (ci + ri * local - cj);
        worst = std::min(worst, (in_j.array() / bj.semi_axes_m.array()).square().sum());
      }
    EXPECT_GT(worst, 1.0);
  }
  EXPECT_GT(cleared, 500);
}

TEST(Geometry, AgentObstacleSeparationMatchesTheFixedShapeFormula) {
  AgentBound b;
  b.center_offset_m = {0.1, 0.0, 0.2};
  b.semi_axes_m = {0.2, 0.2, 0.2};
  const Ellipsoid obstacle = Ellipsoid::sphere({1.0, 0.0, 0.2}, 0.3);
  // centre at x = 0.1, distance 0.9, radii 0.5: exact for spheres
  EXPECT_NEAR(agent_obstacle_separation({0, 0, 0}, b, obstacle).value, 0.81 / 0.25 - 1.0, 1e-12);
}
