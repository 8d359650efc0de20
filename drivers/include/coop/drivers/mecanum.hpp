#pragma once
// Mecanum base kinematics (body frame: x forward, y left; the ros2_controllers mecanum_drive_controller form)
// and the world-to-body rotation of the thesis' inputs (xB', yB' in the world frame). Wheel order FL, FR, RL, RR.
#include <array>

namespace coop::drivers::mecanum {

struct Geometry {
  double wheel_radius_m = 0.05;
  double half_wheelbase_m = 0.15;  ///< l_x
  double half_track_m = 0.15;      ///< l_y
};

struct BodyTwist {
  double vx_m_s = 0.0, vy_m_s = 0.0, wz_rad_s = 0.0;
};

/// The wheel rates (rad/s) of a body twist.
std::array<double, 4> wheel_rates(const Geometry& g, const BodyTwist& twist);
/// The body twist of wheel rates (least squares: the inverse of wheel_rates on its range).
BodyTwist body_twist(const Geometry& g, const std::array<double, 4>& wheel_rad_s);
/// What wheel rates have that no body twist explains (0 without slip), m/s.
double slip_residual(const Geometry& g, const std::array<double, 4>& wheel_rad_s);
/// The body twist of world-frame base rates at yaw psi (the thesis' u_1..3 = xB', yB', psiB').
BodyTwist world_to_body(double psi_rad, double xdot_m_s, double ydot_m_s, double psidot_rad_s);

}  // namespace coop::drivers::mecanum
