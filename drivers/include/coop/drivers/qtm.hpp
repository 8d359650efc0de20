#pragma once
// The Qualisys Track Manager real-time protocol (TCP, little-endian port 22223) as coop's motion-capture
// client speaks it: packets (u32 size incl. the 8-byte header | u32 type | data), the session's command
// strings, and 6DOF data frames (component 5: position in mm and a 3x3 rotation). No I/O here: a stream
// parser takes bytes in any chunking and bounds-checks every size.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "coop/drivers/bytes.hpp"

namespace coop::drivers::qtm {

constexpr std::uint16_t kLittleEndianPort = 22223;
constexpr std::uint32_t kMaxPacketBytes = 1u << 20;  ///< a larger size is a corrupt stream, not a packet

enum class PacketType : std::uint32_t {
  error = 0, command = 1, xml = 2, data = 3, no_more_data = 4, c3d = 5, event = 6, discover = 7, qtm_file = 8,
};

struct Packet {
  PacketType type = PacketType::error;
  Bytes data;  ///< after the 8-byte header
  /// The NUL-terminated text of an error, command or XML packet.
  std::string text() const;
};

/// A command packet: the text, NUL-terminated ("Version 1.18", "GetParameters 6D", "StreamFrames Frequency:100 6D").
Bytes command(const std::string& text);
/// Any packet (the simulated server's side).
Bytes packet(PacketType type, const Bytes& data);

/// One rigid body of a 6D frame: position (m) and rotation (column-major as QTM sends it; UNVERIFIED against a
/// live QTM, check with a known yaw at commissioning), or not tracked (QTM sends NaN).
struct Body {
  bool tracked = false;
  double position_m[3] = {0, 0, 0};
  double rotation[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< R11 R21 R31 R12 R22 R32 R13 R23 R33
  double yaw_rad() const;                           ///< atan2(R21, R11)
};

struct Frame {
  std::int64_t timestamp_us = 0;
  std::uint32_t frame_number = 0;
  std::vector<Body> bodies;  ///< in the order of GetParameters 6D's bodies
};

/// The 6D bodies of a data packet (component 5; other components are skipped); none when the packet is not
/// a data packet or a size in it is inconsistent (the reason in *why).
std::optional<Frame> parse_6d(const Packet& packet, std::string* why = nullptr);
/// A data packet with one 6D component (the simulated server's side); a body not tracked is sent as NaN.
Bytes data_6d(const Frame& frame);

/// Packets out of a TCP byte stream.
class PacketParser {
 public:
  void feed(const std::uint8_t* data, std::size_t count);
  void feed(const Bytes& data) { feed(data.data(), data.size()); }
  /// The next whole packet. Throws coop::Error on a size below 8 or above kMaxPacketBytes: the stream is lost
  /// (TCP has no resync; the client reconnects).
  std::optional<Packet> next();

 private:
  Bytes buffer_;
};

/// Frame-number gaps and timestamps that do not increase, over a stream of frames.
class FrameTracker {
 public:
  /// Takes a frame; false when it is older than (or as old as) the last one taken, which it ignores.
  bool take(const Frame& frame);
  std::uint64_t dropped_frames() const { return dropped_; }  ///< frame numbers skipped
  std::uint64_t stale_frames() const { return stale_; }      ///< frames not newer than the last
 private:
  bool started_ = false;
  std::uint32_t last_number_ = 0;
  std::int64_t last_timestamp_ = 0;
  std::uint64_t dropped_ = 0, stale_ = 0;
};

}  // namespace coop::drivers::qtm
