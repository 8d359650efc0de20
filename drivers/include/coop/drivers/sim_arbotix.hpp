#pragma once
// A simulated ArbotiX-M (arbotix_ros firmware) with its Dynamixel chain, for tests and simulated deployments:
// host bytes in, the board's reply bytes out, servos that move toward their Goal Position at their Moving
// Speed in joint mode. Deterministic; the time is passed in (advance). Reproduces the firmware's quirks
// (drivers/README.md): a pass-through WRITE takes 1 or 2 data bytes and is acknowledged without asking the
// servo; SYNC READ replies come from ID 0xFE with error 0 and 0xFF bytes for a servo that did not answer; a
// pass-through READ forwards the servo's real status or nothing. Fault switches: a servo absent, error bits.
#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include "coop/drivers/dynamixel.hpp"

namespace coop::drivers {

class SimArbotix {
 public:
  struct ServoSpec {
    std::uint8_t id;
    dynamixel::ServoModel model;
    std::uint16_t position_tick;  ///< where it starts
  };
  explicit SimArbotix(const std::vector<ServoSpec>& servos);

  /// The host's bytes (any chunking); returns what the board sends back (possibly nothing).
  Bytes receive(const Bytes& bytes);
  /// Every servo with torque on moves toward its goal for dt_s at its Moving Speed (0: its no-load speed).
  /// Returns how long within dt_s a servo moved, the longest of them (dt_s: one still moves; 0: none moved).
  double advance(double dt_s);

  /// Fault switches.
  void set_present(std::uint8_t id, bool present);
  void set_error_bits(std::uint8_t id, std::uint8_t bits);

  std::uint16_t word(std::uint8_t id, std::uint8_t address) const;
  std::uint8_t byte(std::uint8_t id, std::uint8_t address) const;
  double position_tick(std::uint8_t id) const;
  const dynamixel::PacketParser& parser() const { return parser_; }

 private:
  struct Servo {
    dynamixel::ServoModel model;
    std::array<std::uint8_t, 74> table{};
    double position = 0.0;  // ticks, continuous
    bool present = true;
    std::uint8_t error_bits = 0;
  };
  Bytes handle(const dynamixel::Packet& p);
  void sync_present(Servo& s);
  dynamixel::PacketParser parser_;
  std::map<std::uint8_t, Servo> servos_;
  std::array<std::uint8_t, 32> board_{};
};

}  // namespace coop::drivers
