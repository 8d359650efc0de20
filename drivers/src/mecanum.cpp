#include "coop/drivers/mecanum.hpp"

#include <cmath>

namespace coop::drivers::mecanum {

std::array<double, 4> wheel_rates(const Geometry& g, const BodyTwist& t) {
  const double k = g.half_wheelbase_m + g.half_track_m, r = g.wheel_radius_m;
  return {(t.vx_m_s - t.vy_m_s - k * t.wz_rad_s) / r, (t.vx_m_s + t.vy_m_s + k * t.wz_rad_s) / r,
          (t.vx_m_s + t.vy_m_s - k * t.wz_rad_s) / r, (t.vx_m_s - t.vy_m_s + k * t.wz_rad_s) / r};
}

BodyTwist body_twist(const Geometry& g, const std::array<double, 4>& w) {
  const double k = g.half_wheelbase_m + g.half_track_m, r = g.wheel_radius_m;
  return {r / 4 * (w[0] + w[1] + w[2] + w[3]), r / 4 * (-w[0] + w[1] + w[2] - w[3]),
          r / (4 * k) * (-w[0] + w[1] - w[2] + w[3])};
}

double slip_residual(const Geometry& g, const std::array<double, 4>& w) {
  return g.wheel_radius_m / 4 * (w[0] + w[1] - w[2] - w[3]);  // the wheel rates' component outside the range of wheel_rates
}

BodyTwist world_to_body(double psi, double xdot, double ydot, double psidot) {
  const double c = std::cos(psi), s = std::sin(psi);
  return {c * xdot + s * ydot, -s * xdot + c * ydot, psidot};
}

}  // namespace coop::drivers::mecanum
