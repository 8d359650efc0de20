#pragma once
// Elementary rotations and the roll-pitch-yaw convention of ROS: R = Rz(yaw) Ry(pitch) Rx(roll).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace coop::model {

inline Eigen::Matrix3d rot_x(double angle_rad) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}

inline Eigen::Matrix3d rot_y(double angle_rad) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  Eigen::Matrix3d r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}

inline Eigen::Matrix3d rot_z(double angle_rad) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  Eigen::Matrix3d r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

/// R = Rz(yaw) Ry(pitch) Rx(roll), angles in rad.
inline Eigen::Matrix3d rpy_to_matrix(const Eigen::Vector3d& roll_pitch_yaw) {
  return rot_z(roll_pitch_yaw.z()) * rot_y(roll_pitch_yaw.y()) * rot_x(roll_pitch_yaw.x());
}

/// Inverse of rpy_to_matrix with pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi].
inline Eigen::Vector3d matrix_to_rpy(const Eigen::Matrix3d& r) {
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  return {std::atan2(r(2, 1), r(2, 2)), pitch, std::atan2(r(1, 0), r(0, 0))};
}

/// angle wrapped to (-pi, pi] (rad).
inline double wrap_angle(double angle_rad) {
  const double two_pi = 2.0 * M_PI;
  double a = std::fmod(angle_rad + M_PI, two_pi);
  if (a <= 0.0) a += two_pi;
  return a - M_PI;
}

}  // namespace coop::model
