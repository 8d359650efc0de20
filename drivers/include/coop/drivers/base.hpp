#pragma once
// The mecanum base's driver: world-frame base rates in (the thesis' xB', yB', psiB', at the yaw the motion
// capture measured), wheel setpoints out in one SET_WHEEL_VEL per period with the board's time-to-live, the
// STATE reply read back: wheel rates, encoder counts as wheel angles, the body twist (forward kinematics) and
// the board's flags. A reply is matched to its request by SEQ. A board that rebooted (HELLO or the BOOT flag
// mid-run) is reported, its encoder offsets re-zeroed. No safety policy here.
#include <array>
#include <optional>
#include <string>

#include "coop/drivers/base_board.hpp"
#include "coop/drivers/byte_link.hpp"
#include "coop/drivers/mecanum.hpp"

namespace coop::drivers {

struct BaseSettings {
  mecanum::Geometry geometry;
  std::array<int, 4> wheel_sign{1, 1, 1, 1};  ///< per wheel: +1, or -1 where the motor is mirrored
  double ttl_s = 0.3;                          ///< above the actuator's watchdog: the Pi decides first
  double reply_timeout_s = 0.02;
  int missed_replies_for_fault = 3;
};

struct BaseReading {
  bool valid = false;
  std::array<double, 4> wheel_rad_s{};
  std::array<double, 4> wheel_angle_rad{};  ///< since the driver started (or the board's last reboot)
  mecanum::BodyTwist twist;
  std::uint8_t flags = 0;
  bool rebooted = false;  ///< the board reset since the last period
};

class BaseDriver {
 public:
  BaseDriver(ByteLink& link, BaseSettings settings);
  /// HELLO: the board's encoder resolution; false with the reason when it does not answer.
  bool hello(std::string* why);
  /// Clears the board's e-stop and boot flags (an explicit re-arm).
  bool arm(std::string* why);
  /// Zero and brake, latching the board's e-stop.
  bool stop(std::uint8_t reason, std::string* why);
  /// One period: world-frame rates at yaw psi_rad -> wheel setpoints; the board's STATE back.
  BaseReading cycle(double psi_rad, double xdot_m_s, double ydot_m_s, double psidot_rad_s);
  /// Consecutive periods without a reply reached the configured count.
  bool link_fault() const { return missed_ >= s_.missed_replies_for_fault; }
  std::uint16_t counts_per_wheel_rev() const { return cpr_; }
  struct Counters {
    std::uint64_t transactions = 0, missed_replies = 0;
  };
  const Counters& counters() const { return counters_; }
  /// The link was lost in the last period (unplugged): why; empty while it works.
  const std::string& link_lost() const { return link_lost_; }

 private:
  std::optional<base_board::Frame> transact(const base_board::Frame& request, std::string* why);
  BaseReading read(const base_board::Frame& reply);
  ByteLink& link_;
  BaseSettings s_;
  base_board::FrameParser parser_;
  std::uint8_t seq_ = 0;
  std::uint16_t cpr_ = 0;
  int missed_ = 0;
  Counters counters_;
  std::string link_lost_;
  bool rebooted_ = false;
  bool last_boot_ = true;  // the board boots with BOOT set: not a reset
  std::optional<std::array<std::int32_t, 4>> encoder_zero_;
};

}  // namespace coop::drivers
