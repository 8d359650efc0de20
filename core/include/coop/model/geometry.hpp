#pragma once
// Clearances between the object, the agents and the obstacles (thesis 2.49-2.51).
//
// Every body is an ellipsoid E(c, Q) = {x : (x - c)^T Q^-1 (x - c) <= 1}: an obstacle (axis-aligned semi-axes;
// a sphere is the case of equal axes), the object's bounding sphere (Q = r^2 I) and each agent's bounding
// ellipsoid (semi-axes fixed in the base frame, so Q turns with the base's yaw).
//
// The separation function used as a constraint is smooth and conservative:
//   h(c1, Q1, c2, Q2) = d^T M^-1 d - 1,   d = c1 - c2,   M = (1 + 1/p) Q1 + (1 + p) Q2,   p = sqrt(tr Q1 / tr Q2)
// E(0, M) contains the Minkowski sum E(0, Q1) + E(0, Q2) for every p > 0 (Kurzhanski & Valyi), and the two
// bodies are disjoint iff d lies outside that sum; so h >= 0 implies no contact. For two spheres of radii
// r1, r2 it is exact: M = (r1 + r2)^2 I. p minimizes tr M (the trace-optimal outer bound).
//
// The metric clearance (m) is what summaries report: exact for spheres, and for an ellipsoidal obstacle the
// exact distance from the object's centre to the ellipsoid minus the object's radius when outside; inside
// it is negative with a magnitude that bounds the penetration from below.
#include <Eigen/Core>

namespace coop::model {

struct Ellipsoid {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d semi_axes_m = Eigen::Vector3d::Ones();  ///< along world x, y, z; all > 0

  static Ellipsoid sphere(const Eigen::Vector3d& center_m, double radius_m);
  bool is_sphere() const;
  Eigen::Matrix3d shape() const;  ///< Q = diag(semi_axes^2)
};

/// h = d^T M^-1 d - 1 as above, for fixed shapes. Gradient and Hessian with respect to c1.
struct SeparationValue {
  double value = 0.0;
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
};
Eigen::Matrix3d minkowski_outer_shape(const Eigen::Matrix3d& q1, const Eigen::Matrix3d& q2);
SeparationValue separation(const Eigen::Vector3d& c1, const Eigen::Matrix3d& q1, const Eigen::Vector3d& c2,
                           const Eigen::Matrix3d& q2);

/// The obstacle function of the object's bounding sphere (centre p, radius r) against an obstacle: h >= 0
/// means clear. With derivatives with respect to p.
SeparationValue object_obstacle_function(const Eigen::Vector3d& object_center_m, double object_radius_m,
                                         const Ellipsoid& obstacle);

/// Metric clearance (m) between the object's bounding sphere and an obstacle, negative when they overlap.
double object_obstacle_clearance_m(const Eigen::Vector3d& object_center_m, double object_radius_m,
                                   const Ellipsoid& obstacle);

/// Euclidean distance (m) from a point outside an axis-aligned ellipsoid to it, by a safeguarded root find
/// on the Lagrange multiplier; 0 inside.
double distance_to_ellipsoid_m(const Eigen::Vector3d& point_m, const Ellipsoid& ellipsoid);

/// An agent's bounding ellipsoid A_i(q_i): centre offset and semi-axes fixed in the base frame.
struct AgentBound {
  Eigen::Vector3d center_offset_m = Eigen::Vector3d::Zero();  ///< in the base frame, from [xB, yB, 0]
  Eigen::Vector3d semi_axes_m = Eigen::Vector3d::Ones();      ///< along the base's x, y, z
};

/// Separation function between two agents' bounding ellipsoids (2.51), as a function of their base poses
/// [xB_i, yB_i, psiB_i, xB_j, yB_j, psiB_j]. Gradient (6) and Hessian (6 x 6) exact.
struct BasePairSeparation {
  double value = 0.0;
  Eigen::Matrix<double, 6, 1> gradient = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> hessian = Eigen::Matrix<double, 6, 6>::Zero();
};
BasePairSeparation agent_agent_separation(const Eigen::Vector3d& base_i, const AgentBound& bound_i,
                                          const Eigen::Vector3d& base_j, const AgentBound& bound_j);

/// Separation function between an agent's bounding ellipsoid and an obstacle (2.49), as a function of the
/// base pose [xB, yB, psiB]. Gradient (3) and Hessian (3 x 3) exact.
SeparationValue agent_obstacle_separation(const Eigen::Vector3d& base, const AgentBound& bound,
                                          const Ellipsoid& obstacle);

}  // namespace coop::model
