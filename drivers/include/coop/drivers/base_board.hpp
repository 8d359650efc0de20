#pragma once
// coop's framed protocol to the mecanum base's board (the Nexus publishes none): frames, CRC, the typed
// payloads, and a stream parser that resyncs. No control logic and no I/O here.
//
// Frame: A5 5A | LEN (<= 48) | SEQ | TYPE | PAYLOAD[LEN] | CRC16 (CRC-16/CCITT-FALSE over LEN..PAYLOAD, low
// byte first). Little-endian fields. The host increments SEQ; a reply echoes the SEQ it answers; unsolicited
// frames carry SEQ 0.
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "coop/drivers/bytes.hpp"

namespace coop::drivers::base_board {

constexpr std::size_t kMaxPayload = 48;

/// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, no final xor (check("123456789") = 0x29B1).
std::uint16_t crc16(const std::uint8_t* data, std::size_t count);

enum class Type : std::uint8_t {
  set_wheel_velocity = 0x01,  ///< host -> board: int16 wheel rates (mrad/s) FL, FR, RL, RR; uint16 ttl (ms)
  stop = 0x02,                ///< host -> board: uint8 reason; zero, brake, latch the e-stop
  arm = 0x03,                 ///< host -> board: clear the e-stop and ttl flags (refused on a fault)
  get_state = 0x04,
  hello_request = 0x05,
  set_pid = 0x06,  ///< host -> board: float32 kp, ki, kd
  state = 0x81,    ///< board -> host
  nack = 0x82,     ///< board -> host: uint8 code, uint8 type
  hello = 0x83,    ///< board -> host: at boot (SEQ 0) and on request
};
std::string to_string(Type t);
/// The payload length of each known type (none: unknown type).
std::optional<std::size_t> payload_length(std::uint8_t type);

struct Frame {
  std::uint8_t seq = 0;
  Type type = Type::get_state;
  Bytes payload;
};
/// The frame's bytes; throws coop::Error when the payload's length is not its type's.
Bytes encode(const Frame& frame);

/// SET_WHEEL_VEL: rad/s at the wheels (FL, FR, RL, RR; + drives the robot forward), held `ttl_s` by the board.
/// Throws coop::Error naming the wheel for a rate outside int16 mrad/s or not finite, and for a ttl outside 1-1000 ms.
Frame set_wheel_velocity(std::uint8_t seq, const std::array<double, 4>& rates_rad_s, double ttl_s);

struct State {
  std::uint32_t t_ms = 0;
  std::array<std::int32_t, 4> encoder{};   ///< cumulative counts (wrap)
  std::array<double, 4> wheel_rad_s{};     ///< measured
  double battery_v = 0.0;                  ///< 0: not measured
  std::uint8_t flags = 0;
  std::uint8_t rx_errors = 0;
  static constexpr std::uint8_t kEstop = 0x01, kTtlExpired = 0x02, kPwmSaturated = 0x04, kEncoderFault = 0x08,
                                kBoot = 0x10, kLowBattery = 0x20;
};
std::optional<State> decode_state(const Frame& frame);
Frame encode_state(std::uint8_t seq, const State& state);

struct Hello {
  std::uint8_t protocol = 1, fw_major = 0, fw_minor = 0;
  std::uint16_t counts_per_wheel_rev = 0;
  std::uint16_t pid_period_ms = 0;
};
std::optional<Hello> decode_hello(const Frame& frame);
Frame encode_hello(const Hello& hello);

/// Frames out of a byte stream: hunt for A5 5A, reject a length over 48 or not the type's, check the CRC; on
/// any failure drop one byte and hunt again.
class FrameParser {
 public:
  struct Counters {
    std::uint64_t ok = 0, bad_crc = 0, bad_length = 0, unknown_type = 0, resync_bytes = 0;
  };
  void feed(const std::uint8_t* data, std::size_t count);
  void feed(const Bytes& data) { feed(data.data(), data.size()); }
  std::optional<Frame> next();
  const Counters& counters() const { return counters_; }

 private:
  void drop(std::size_t n);
  Bytes buffer_;
  Counters counters_;
};

}  // namespace coop::drivers::base_board
