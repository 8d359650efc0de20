#include "coop/model/geometry.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>

#include "coop/core/error.hpp"
#include "coop/model/dual2.hpp"

namespace coop::model {
namespace {

template <class S>
using Vec3 = std::array<S, 3>;
template <class S>
using Mat3 = std::array<std::array<S, 3>, 3>;

// h = d^T M^-1 d - 1 with M = (1 + 1/p) Q1 + (1 + p) Q2, p = sqrt(tr Q1 / tr Q2), for any scalar type.
template <class S>
S separation_generic(const Vec3<S>& c1, const Mat3<S>& q1, const Vec3<S>& c2, const Mat3<S>& q2) {
  using std::sqrt;
  const S p = sqrt((q1[0][0] + q1[1][1] + q1[2][2]) / (q2[0][0] + q2[1][1] + q2[2][2]));
  const S k1 = 1.0 + reciprocal(p), k2 = 1.0 + p;
  Mat3<S> m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m[r][c] = k1 * q1[r][c] + k2 * q2[r][c];
  // adj(M) / det(M)
  Mat3<S> adj;
  adj[0][0] = m[1][1] * m[2][2] - m[1][2] * m[2][1];
  adj[0][1] = m[0][2] * m[2][1] - m[0][1] * m[2][2];
  adj[0][2] = m[0][1] * m[1][2] - m[0][2] * m[1][1];
  adj[1][0] = m[1][2] * m[2][0] - m[1][0] * m[2][2];
  adj[1][1] = m[0][0] * m[2][2] - m[0][2] * m[2][0];
  adj[1][2] = m[0][2] * m[1][0] - m[0][0] * m[1][2];
  adj[2][0] = m[1][0] * m[2][1] - m[1][1] * m[2][0];
  adj[2][1] = m[0][1] * m[2][0] - m[0][0] * m[2][1];
  adj[2][2] = m[0][0] * m[1][1] - m[0][1] * m[1][0];
  const S det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0] + m[0][2] * adj[2][0];
  const Vec3<S> d = {c1[0] - c2[0], c1[1] - c2[1], c1[2] - c2[2]};
  S quad = zero_like(d[0]);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) quad += d[r] * adj[r][c] * d[c];
  return quad / det - 1.0;
}

// The agent's bounding ellipsoid in the world for base pose (x, y, psi).
template <class S>
void agent_ellipsoid(const S& x, const S& y, const S& psi, const AgentBound& bound, Vec3<S>& center, Mat3<S>& shape) {
  using std::cos;
  using std::sin;
  const S c = cos(psi), s = sin(psi);
  const Eigen::Vector3d& o = bound.center_offset_m;
  center = {x + c * o.x() - s * o.y(), y + s * o.x() + c * o.y(), zero_like(x) + o.z()};
  const Eigen::Vector3d a2 = bound.semi_axes_m.cwiseProduct(bound.semi_axes_m);
  // Rz diag(a^2) Rz^T: the xy block turns, z stays
  shape[0][0] = c * c * a2.x() + s * s * a2.y();
  shape[0][1] = c * s * (a2.x() - a2.y());
  shape[1][0] = shape[0][1];
  shape[1][1] = s * s * a2.x() + c * c * a2.y();
  shape[0][2] = shape[1][2] = shape[2][0] = shape[2][1] = zero_like(x);
  shape[2][2] = zero_like(x) + a2.z();
}

template <class S>
Vec3<S> constant_vec(const Eigen::Vector3d& v, const S& like) {
  return {zero_like(like) + v.x(), zero_like(like) + v.y(), zero_like(like) + v.z()};
}
template <class S>
Mat3<S> constant_mat(const Eigen::Matrix3d& m, const S& like) {
  Mat3<S> out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out[r][c] = zero_like(like) + m(r, c);
  return out;
}

void check_bound(const AgentBound& bound) {
  if (!(bound.semi_axes_m.array() > 0.0).all() || !bound.semi_axes_m.allFinite() || !bound.center_offset_m.allFinite())
    throw Error("AgentBound: semi-axes must be finite and positive, offset finite");
}

}  // namespace

Ellipsoid Ellipsoid::sphere(const Eigen::Vector3d& center_m, double radius_m) {
  Ellipsoid e;
  e.center_m = center_m;
  e.semi_axes_m = Eigen::Vector3d::Constant(radius_m);
  return e;
}

bool Ellipsoid::is_sphere() const {
  return semi_axes_m.x() == semi_axes_m.y() && semi_axes_m.y() == semi_axes_m.z();
}

Eigen::Matrix3d Ellipsoid::shape() const { return semi_axes_m.cwiseProduct(semi_axes_m).asDiagonal(); }

Eigen::Matrix3d minkowski_outer_shape(const Eigen::Matrix3d& q1, const Eigen::Matrix3d& q2) {
  const double p = std::sqrt(q1.trace() / q2.trace());
  return (1.0 + 1.0 / p) * q1 + (1.0 + p) * q2;
}

SeparationValue separation(const Eigen::Vector3d& c1, const Eigen::Matrix3d& q1, const Eigen::Vector3d& c2,
                           const Eigen::Matrix3d& q2) {
  const Eigen::Matrix3d m_inv = minkowski_outer_shape(q1, q2).inverse();
  const Eigen::Vector3d d = c1 - c2;
  SeparationValue out;
  out.value = d.dot(m_inv * d) - 1.0;
  out.gradient = 2.0 * m_inv * d;
  out.hessian = 2.0 * m_inv;
  return out;
}

SeparationValue object_obstacle_function(const Eigen::Vector3d& object_center_m, double object_radius_m,
                                         const Ellipsoid& obstacle) {
  if (!(object_radius_m > 0.0))
    throw Error("object_obstacle_function: object radius " + std::to_string(object_radius_m) + " m must be > 0");
  return separation(object_center_m, Eigen::Matrix3d::Identity() * object_radius_m * object_radius_m,
                    obstacle.center_m, obstacle.shape());
}

double distance_to_ellipsoid_m(const Eigen::Vector3d& point_m, const Ellipsoid& e) {
  const Eigen::Array3d y = (point_m - e.center_m).cwiseAbs().array();
  const Eigen::Array3d a = e.semi_axes_m.array();
  if ((y / a).square().sum() <= 1.0) return 0.0;
  auto excess = [&](double t) { return (a * y / (t + a.square())).square().sum() - 1.0; };
  double lo = 0.0, hi = std::sqrt(y.square().sum()) * a.maxCoeff();  // excess(lo) > 0 >= excess(hi)
  for (int i = 0; i < 200 && hi - lo > 1e-15 * std::max(1.0, hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    (excess(mid) > 0.0 ? lo : hi) = mid;
  }
  const double t = 0.5 * (lo + hi);
  const Eigen::Array3d closest = a.square() * y / (t + a.square());
  return std::sqrt((y - closest).square().sum());
}

double object_obstacle_clearance_m(const Eigen::Vector3d& p, double r, const Ellipsoid& obstacle) {
  if (obstacle.is_sphere()) return (p - obstacle.center_m).norm() - obstacle.semi_axes_m.x() - r;
  const Eigen::Array3d scaled = (p - obstacle.center_m).array() / obstacle.semi_axes_m.array();
  const double rho = std::sqrt(scaled.square().sum());
  if (rho > 1.0) return distance_to_ellipsoid_m(p, obstacle) - r;
  return -(1.0 - rho) * obstacle.semi_axes_m.minCoeff() - r;
}

BasePairSeparation agent_agent_separation(const Eigen::Vector3d& base_i, const AgentBound& bound_i,
                                          const Eigen::Vector3d& base_j, const AgentBound& bound_j) {
  check_bound(bound_i);
  check_bound(bound_j);
  std::array<Dual2, 6> v;
  for (int k = 0; k < 3; ++k) {
    v[k] = Dual2::variable(base_i(k), k, 6);
    v[3 + k] = Dual2::variable(base_j(k), 3 + k, 6);
  }
  Vec3<Dual2> ci, cj;
  Mat3<Dual2> qi, qj;
  agent_ellipsoid(v[0], v[1], v[2], bound_i, ci, qi);
  agent_ellipsoid(v[3], v[4], v[5], bound_j, cj, qj);
  const Dual2 h = separation_generic(ci, qi, cj, qj);
  BasePairSeparation out;
  out.value = h.value();
  out.gradient = h.gradient();
  out.hessian = h.hessian();
  return out;
}

SeparationValue agent_obstacle_separation(const Eigen::Vector3d& base, const AgentBound& bound,
                                          const Ellipsoid& obstacle) {
  check_bound(bound);
  std::array<Dual2, 3> v;
  for (int k = 0; k < 3; ++k) v[k] = Dual2::variable(base(k), k, 3);
  Vec3<Dual2> c;
  Mat3<Dual2> q;
  agent_ellipsoid(v[0], v[1], v[2], bound, c, q);
  const Dual2 h = separation_generic(c, q, constant_vec(obstacle.center_m, v[0]), constant_mat(obstacle.shape(), v[0]));
  SeparationValue out;
  out.value = h.value();
  out.gradient = h.gradient();
  out.hessian = h.hessian();
  return out;
}

}  // namespace coop::model
