#pragma once
// Dynamixel Protocol 1.0 as the arm speaks it through the ArbotiX-M (arbotix_ros firmware): instruction
// packets (ping, read, write, sync write, the board's sync read), status packets, a byte-stream parser that
// resyncs after garbage and counts what it dropped, the error bits, and the MX/AX register units in SI.
// No control logic and no I/O here: bytes in, bytes out.
//
// Packet: FF FF | ID | LEN = params + 2 | INST (or ERR) | params | CHK = ~(ID + LEN + INST + sum params) & 0xFF.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "coop/drivers/bytes.hpp"

namespace coop::drivers::dynamixel {

constexpr std::uint8_t kBroadcastId = 0xFE;  ///< every servo; also the ID of the ArbotiX's sync-read replies
constexpr std::uint8_t kBoardId = 0xFD;      ///< the ArbotiX board's own register table

enum class Instruction : std::uint8_t { ping = 0x01, read = 0x02, write = 0x03, sync_write = 0x83, sync_read = 0x84 };

/// The status packet's error bits (bit 7 is always 0).
enum ErrorBit : std::uint8_t {
  kInputVoltage = 0x01,
  kAngleLimit = 0x02,
  kOverheating = 0x04,
  kRange = 0x08,
  kChecksum = 0x10,
  kOverload = 0x20,
  kInstruction = 0x40,
};
/// "overload, overheating" (empty for 0).
std::string describe_errors(std::uint8_t error);

/// ~(ID + LEN + INST/ERR + sum params) & 0xFF.
std::uint8_t checksum(std::uint8_t id, std::uint8_t length, std::uint8_t instruction, const std::uint8_t* params,
                      std::size_t count);

/// An instruction packet; throws coop::Error when the parameters do not fit one packet.
Bytes instruction_packet(std::uint8_t id, Instruction instruction, const Bytes& params);
Bytes ping(std::uint8_t id);
Bytes read(std::uint8_t id, std::uint8_t address, std::uint8_t count);
Bytes write(std::uint8_t id, std::uint8_t address, const Bytes& data);
struct SyncWriteEntry {
  std::uint8_t id;
  Bytes data;  ///< exactly the sync write's length
};
/// SYNC WRITE to the broadcast ID (no reply): `length` bytes from `address` on each servo.
Bytes sync_write(std::uint8_t address, std::uint8_t length, const std::vector<SyncWriteEntry>& entries);
/// The ArbotiX's SYNC READ: `length` bytes from `address` of each of `ids`, in one reply from ID 0xFE.
Bytes sync_read(std::uint8_t address, std::uint8_t length, const Bytes& ids);

/// A packet either way: `code` is the instruction of a host's packet, the error bits of a status packet.
struct Packet {
  std::uint8_t id = 0;
  std::uint8_t code = 0;
  Bytes params;
  std::uint8_t error() const { return code; }
  Instruction instruction() const { return static_cast<Instruction>(code); }
};

/// Little-endian words of a sync-read reply, one per servo; a servo that did not answer filled its bytes with
/// 0xFF: none. `length` 2 (a word per servo) or 4 (two words, the first returned).
std::vector<std::optional<std::uint16_t>> sync_read_words(const Packet& reply, std::size_t servos,
                                                          std::uint8_t length, std::size_t word = 0);

/// Packets (status packets on the host's side, instruction packets on a device's) out of a byte stream that
/// may hold garbage, truncated and corrupt packets.
class PacketParser {
 public:
  struct Counters {
    std::uint64_t ok = 0;
    std::uint64_t bad_checksum = 0;
    std::uint64_t resync_bytes = 0;  ///< bytes dropped while hunting for a header
    std::uint64_t truncated = 0;     ///< partial packets discarded (discard_partial)
  };
  void feed(const std::uint8_t* data, std::size_t count);
  void feed(const Bytes& data) { feed(data.data(), data.size()); }
  /// The next whole valid packet, if the bytes so far hold one.
  std::optional<Packet> next();
  /// Drops what is buffered (a reply that stopped mid-packet: the transaction timed out); counts it.
  void discard_partial();
  const Counters& counters() const { return counters_; }
  std::size_t buffered() const { return buffer_.size(); }

 private:
  void drop(std::size_t n);
  Bytes buffer_;
  Counters counters_;
};

// ---------------------------------------------------------------------------------------------- registers

namespace reg {
constexpr std::uint8_t kTorqueEnable = 24;
constexpr std::uint8_t kGoalPosition = 30;
constexpr std::uint8_t kMovingSpeed = 32;
constexpr std::uint8_t kTorqueLimit = 34;
constexpr std::uint8_t kPresentPosition = 36;
constexpr std::uint8_t kPresentSpeed = 38;
constexpr std::uint8_t kPresentLoad = 40;
constexpr std::uint8_t kPresentVoltage = 42;
constexpr std::uint8_t kPresentTemperature = 43;
}  // namespace reg

/// A servo model's position and speed units.
struct ServoModel {
  std::string name;
  int ticks;                      ///< positions per range (MX 4096 over 2 pi, AX 1024 over 300 deg)
  double rad_per_tick;
  double rad_s_per_speed_unit;    ///< Moving Speed / Present Speed unit (MX 0.114 rpm)
};
const ServoModel& mx_64();
const ServoModel& mx_28();
const ServoModel& ax_12a();

/// One arm joint: which servo, its model, direction and zero (from the robot's configuration file).
struct JointCalibration {
  std::uint8_t id = 0;
  ServoModel model = mx_64();
  int sign = 1;       ///< +1 or -1
  int zero_tick = 0;  ///< the tick of angle 0 (measured with a jig)
  double angle(std::uint16_t tick) const;  ///< rad
  /// The tick of `angle_rad`, rounded and clamped into the model's range.
  std::uint16_t tick(double angle_rad) const;
};

/// Moving Speed for |rate| (rad/s), rounded down (never faster than asked): at least 1, since 0 means "no speed
/// limit"; clamped to 1023.
std::uint16_t moving_speed_units(const ServoModel& model, double rate_rad_s);
/// Moving Speed for |rate| rounded up (a goal commanded to be reached in a time is reached within it), but
/// never above moving_speed_units(max_rate): at least 1.
std::uint16_t moving_speed_units_reaching(const ServoModel& model, double rate_rad_s, double max_rate_rad_s);
/// Present Speed (bit 10: direction, CW negative) in rad/s.
double present_speed_rad_s(const ServoModel& model, std::uint16_t raw);

}  // namespace coop::drivers::dynamixel
