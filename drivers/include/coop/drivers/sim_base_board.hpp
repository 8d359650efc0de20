#pragma once
// A simulated base board speaking coop's framed protocol (base_board.hpp): HELLO at boot with the BOOT flag
// until ARM, wheel speeds that follow their setpoints as a first-order lag, encoders counting, the
// command's time-to-live, the e-stop latch, NACKs. The time is passed in (advance). Faults: reboot().
#include <array>
#include <cstdint>

#include "coop/drivers/base_board.hpp"

namespace coop::drivers {

class SimBaseBoard {
 public:
  struct Settings {
    std::uint16_t counts_per_wheel_rev = 768;  ///< 12 CPR x 64:1 (UNVERIFIED on the lab's cars: configuration)
    double lag_s = 0.05;                       ///< the on-board PID's closed loop, first order
    double brake_lag_s = 0.02;                 ///< the e-stop's braking, first order (UNVERIFIED: configuration)
  };
  explicit SimBaseBoard(Settings settings);
  SimBaseBoard() : SimBaseBoard(Settings{}) {}

  /// The host's bytes (any chunking); the board's frames back.
  Bytes receive(const Bytes& bytes);
  void advance(double dt_s);
  /// The board resets: counters and setpoints to zero, the e-stop cleared, BOOT set, a HELLO sent.
  void reboot();
  /// Frames the board sends unasked (HELLO at boot), taken once.
  Bytes take_unsolicited();

  const std::array<double, 4>& wheel_rad_s() const { return wheel_; }
  bool estop() const { return flags_ & board_state_flag_estop(); }
  std::uint8_t flags() const { return flags_; }

 private:
  static constexpr std::uint8_t board_state_flag_estop() { return base_board::State::kEstop; }
  Bytes state_frame(std::uint8_t seq) const;
  Settings s_;
  base_board::FrameParser parser_;
  std::array<double, 4> setpoint_{}, wheel_{}, angle_{};
  double t_s_ = 0.0, ttl_left_s_ = 0.0;
  std::uint8_t flags_ = 0;
  Bytes unsolicited_;
};

}  // namespace coop::drivers
