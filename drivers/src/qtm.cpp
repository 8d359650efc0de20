#include "coop/drivers/qtm.hpp"

#include <algorithm>
#include <cmath>

#include "coop/core/error.hpp"

namespace coop::drivers::qtm {

namespace {
constexpr std::uint32_t kComponent6d = 5;
constexpr std::size_t kBodyBytes6d = 48;  // x, y, z, 9 rotation floats
}  // namespace

std::string Packet::text() const {
  const auto end = std::find(data.begin(), data.end(), 0);
  return std::string(data.begin(), end);
}

Bytes packet(PacketType type, const Bytes& data) {
  Bytes b;
  b.reserve(data.size() + 8);
  put_u32(b, static_cast<std::uint32_t>(data.size() + 8));
  put_u32(b, static_cast<std::uint32_t>(type));
  for (std::uint8_t v : data) b.push_back(v);
  return b;
}

Bytes command(const std::string& text) {
  Bytes data(text.begin(), text.end());
  data.push_back(0);
  return packet(PacketType::command, data);
}

double Body::yaw_rad() const { return std::atan2(rotation[1], rotation[0]); }

std::optional<Frame> parse_6d(const Packet& p, std::string* why) {
  auto fail = [&](const std::string& reason) -> std::optional<Frame> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (p.type != PacketType::data) return fail("not a data packet");
  const Bytes& d = p.data;
  if (d.size() < 16) return fail("data header of " + std::to_string(d.size()) + " bytes, expected 16");
  Frame f;
  f.timestamp_us = static_cast<std::int64_t>(static_cast<std::uint64_t>(get_u32(d.data())) |
                                             (static_cast<std::uint64_t>(get_u32(d.data() + 4)) << 32));
  f.frame_number = get_u32(d.data() + 8);
  const std::uint32_t components = get_u32(d.data() + 12);
  std::size_t at = 16;
  bool found = false;
  for (std::uint32_t c = 0; c < components; ++c) {
    if (at + 8 > d.size()) return fail("component " + std::to_string(c) + " runs past the packet");
    const std::uint32_t size = get_u32(d.data() + at), type = get_u32(d.data() + at + 4);
    if (size < 8 || at + size > d.size()) return fail("component " + std::to_string(c) + " has size " + std::to_string(size));
    if (type == kComponent6d && !found) {
      if (size < 16) return fail("6D component of " + std::to_string(size) + " bytes");
      const std::uint32_t bodies = get_u32(d.data() + at + 8);
      if (16 + static_cast<std::uint64_t>(bodies) * kBodyBytes6d != size)
        return fail("6D component of " + std::to_string(size) + " bytes for " + std::to_string(bodies) + " bodies");
      for (std::uint32_t b = 0; b < bodies; ++b) {
        const std::uint8_t* q = d.data() + at + 16 + b * kBodyBytes6d;
        Body body;
        bool finite = true;
        for (int i = 0; i < 3; ++i) {
          body.position_m[i] = get_f32(q + 4 * i) * 1e-3;
          finite = finite && std::isfinite(body.position_m[i]);
        }
        for (int i = 0; i < 9; ++i) {
          body.rotation[i] = get_f32(q + 12 + 4 * i);
          finite = finite && std::isfinite(body.rotation[i]);
        }
        body.tracked = finite;  // QTM sends NaN for a body it does not see
        f.bodies.push_back(body);
      }
      found = true;
    }
    at += size;
  }
  if (!found) return fail("no 6D component");
  return f;
}

Bytes data_6d(const Frame& f) {
  Bytes d;
  put_u32(d, static_cast<std::uint32_t>(f.timestamp_us & 0xFFFFFFFF));
  put_u32(d, static_cast<std::uint32_t>(static_cast<std::uint64_t>(f.timestamp_us) >> 32));
  put_u32(d, f.frame_number);
  put_u32(d, 1);  // one component
  put_u32(d, static_cast<std::uint32_t>(16 + kBodyBytes6d * f.bodies.size()));
  put_u32(d, kComponent6d);
  put_u32(d, static_cast<std::uint32_t>(f.bodies.size()));
  put_u32(d, 0);  // 2D drop rate, out-of-sync rate
  for (const Body& b : f.bodies) {
    for (int i = 0; i < 3; ++i) put_f32(d, b.tracked ? static_cast<float>(b.position_m[i] * 1e3) : NAN);
    for (int i = 0; i < 9; ++i) put_f32(d, b.tracked ? static_cast<float>(b.rotation[i]) : NAN);
  }
  return packet(PacketType::data, d);
}

void PacketParser::feed(const std::uint8_t* data, std::size_t count) { buffer_.insert(buffer_.end(), data, data + count); }

std::optional<Packet> PacketParser::next() {
  if (buffer_.size() < 8) return std::nullopt;
  const std::uint32_t size = get_u32(buffer_.data()), type = get_u32(buffer_.data() + 4);
  if (size < 8 || size > kMaxPacketBytes)
    throw Error("QTM: a packet of " + std::to_string(size) + " bytes (8 to " + std::to_string(kMaxPacketBytes) +
                " expected): the stream is lost");
  if (type > static_cast<std::uint32_t>(PacketType::qtm_file)) throw Error("QTM: unknown packet type " + std::to_string(type));
  if (buffer_.size() < size) return std::nullopt;
  Packet p;
  p.type = static_cast<PacketType>(type);
  p.data.assign(buffer_.begin() + 8, buffer_.begin() + size);
  buffer_.erase(buffer_.begin(), buffer_.begin() + size);
  return p;
}

bool FrameTracker::take(const Frame& f) {
  if (started_ && (f.frame_number <= last_number_ || f.timestamp_us <= last_timestamp_)) {
    ++stale_;
    return false;
  }
  if (started_) dropped_ += f.frame_number - last_number_ - 1;
  started_ = true;
  last_number_ = f.frame_number;
  last_timestamp_ = f.timestamp_us;
  return true;
}

}  // namespace coop::drivers::qtm
