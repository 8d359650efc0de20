#include "coop/drivers/base_board.hpp"

#include <algorithm>
#include <cmath>

#include "coop/core/error.hpp"

namespace coop::drivers::base_board {

std::uint16_t crc16(const std::uint8_t* data, std::size_t count) {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < count; ++i) {
    crc ^= static_cast<std::uint16_t>(data[i] << 8);
    for (int b = 0; b < 8; ++b) crc = (crc & 0x8000) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021) : static_cast<std::uint16_t>(crc << 1);
  }
  return crc;
}

std::string to_string(Type t) {
  switch (t) {
    case Type::set_wheel_velocity: return "SET_WHEEL_VEL";
    case Type::stop: return "STOP";
    case Type::arm: return "ARM";
    case Type::get_state: return "GET_STATE";
    case Type::hello_request: return "HELLO_REQ";
    case Type::set_pid: return "SET_PID";
    case Type::state: return "STATE";
    case Type::nack: return "NACK";
    case Type::hello: return "HELLO";
  }
  return "?";
}

std::optional<std::size_t> payload_length(std::uint8_t type) {
  switch (static_cast<Type>(type)) {
    case Type::set_wheel_velocity: return 10;
    case Type::stop: return 1;
    case Type::arm:
    case Type::get_state:
    case Type::hello_request: return 0;
    case Type::set_pid: return 12;
    case Type::state: return 32;
    case Type::nack: return 2;
    case Type::hello: return 8;
  }
  return std::nullopt;
}

Bytes encode(const Frame& f) {
  const auto expected = payload_length(static_cast<std::uint8_t>(f.type));
  if (!expected || *expected != f.payload.size())
    throw Error("base board: a " + to_string(f.type) + " frame carries " + std::to_string(expected.value_or(0)) +
                " payload bytes, not " + std::to_string(f.payload.size()));
  Bytes b;
  b.reserve(f.payload.size() + 7);
  for (std::uint8_t v : {std::uint8_t{0xA5}, std::uint8_t{0x5A}, static_cast<std::uint8_t>(f.payload.size()), f.seq,
                         static_cast<std::uint8_t>(f.type)})
    b.push_back(v);
  for (std::uint8_t v : f.payload) b.push_back(v);
  put_u16(b, crc16(b.data() + 2, b.size() - 2));
  return b;
}

Frame set_wheel_velocity(std::uint8_t seq, const std::array<double, 4>& rates, double ttl_s) {
  static const char* wheels[] = {"FL", "FR", "RL", "RR"};
  Frame f{seq, Type::set_wheel_velocity, {}};
  for (int w = 0; w < 4; ++w) {
    const double mrad = rates[w] * 1e3;
    if (!std::isfinite(mrad) || std::abs(mrad) > 32767.0)
      throw Error(std::string("base board: wheel ") + wheels[w] + " rate " + std::to_string(rates[w]) +
                  " rad/s is outside +-32.767 rad/s");
    put_i16(f.payload, static_cast<std::int16_t>(std::lround(mrad)));
  }
  const long ttl_ms = std::lround(ttl_s * 1e3);
  if (!(ttl_ms >= 1 && ttl_ms <= 1000)) throw Error("base board: ttl " + std::to_string(ttl_s) + " s is outside 1-1000 ms");
  put_u16(f.payload, static_cast<std::uint16_t>(ttl_ms));
  return f;
}

std::optional<State> decode_state(const Frame& f) {
  if (f.type != Type::state || f.payload.size() != 32) return std::nullopt;
  const std::uint8_t* p = f.payload.data();
  State s;
  s.t_ms = get_u32(p);
  for (int w = 0; w < 4; ++w) s.encoder[w] = get_i32(p + 4 + 4 * w);
  for (int w = 0; w < 4; ++w) s.wheel_rad_s[w] = get_i16(p + 20 + 2 * w) * 1e-3;
  s.battery_v = get_u16(p + 28) * 1e-3;
  s.flags = p[30];
  s.rx_errors = p[31];
  return s;
}

Frame encode_state(std::uint8_t seq, const State& s) {
  Frame f{seq, Type::state, {}};
  put_u32(f.payload, s.t_ms);
  for (int w = 0; w < 4; ++w) put_u32(f.payload, static_cast<std::uint32_t>(s.encoder[w]));
  for (int w = 0; w < 4; ++w) put_i16(f.payload, static_cast<std::int16_t>(std::lround(std::clamp(s.wheel_rad_s[w] * 1e3, -32767.0, 32767.0))));
  put_u16(f.payload, static_cast<std::uint16_t>(std::lround(std::clamp(s.battery_v * 1e3, 0.0, 65535.0))));
  f.payload.push_back(s.flags);
  f.payload.push_back(s.rx_errors);
  return f;
}

std::optional<Hello> decode_hello(const Frame& f) {
  if (f.type != Type::hello || f.payload.size() != 8) return std::nullopt;
  const std::uint8_t* p = f.payload.data();
  return Hello{p[0], p[1], p[2], get_u16(p + 4), get_u16(p + 6)};
}

Frame encode_hello(const Hello& h) {
  Frame f{0, Type::hello, {h.protocol, h.fw_major, h.fw_minor, 0}};
  put_u16(f.payload, h.counts_per_wheel_rev);
  put_u16(f.payload, h.pid_period_ms);
  return f;
}

void FrameParser::feed(const std::uint8_t* data, std::size_t count) { buffer_.insert(buffer_.end(), data, data + count); }

void FrameParser::drop(std::size_t n) {
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(std::min(n, buffer_.size())));
}

std::optional<Frame> FrameParser::next() {
  for (;;) {
    std::size_t start = 0;
    while (start + 1 < buffer_.size() && !(buffer_[start] == 0xA5 && buffer_[start + 1] == 0x5A)) ++start;
    if (start + 1 >= buffer_.size()) {  // no header: keep a trailing A5
      const std::size_t keep = !buffer_.empty() && buffer_.back() == 0xA5 ? 1 : 0;
      counters_.resync_bytes += buffer_.size() - keep;
      drop(buffer_.size() - keep);
      return std::nullopt;
    }
    counters_.resync_bytes += start;
    drop(start);
    if (buffer_.size() < 5) return std::nullopt;
    const std::size_t length = buffer_[2];
    const std::uint8_t type = buffer_[4];
    const auto expected = payload_length(type);
    if (length > kMaxPayload || !expected || *expected != length) {
      if (!expected) ++counters_.unknown_type;
      else ++counters_.bad_length;
      ++counters_.resync_bytes;
      drop(1);
      continue;
    }
    const std::size_t total = length + 7;
    if (buffer_.size() < total) return std::nullopt;
    if (crc16(buffer_.data() + 2, length + 3) != get_u16(buffer_.data() + 5 + length)) {
      ++counters_.bad_crc;
      ++counters_.resync_bytes;
      drop(1);
      continue;
    }
    Frame f;
    f.seq = buffer_[3];
    f.type = static_cast<Type>(type);
    f.payload.assign(buffer_.begin() + 5, buffer_.begin() + 5 + static_cast<std::ptrdiff_t>(length));
    drop(total);
    ++counters_.ok;
    return f;
  }
}

}  // namespace coop::drivers::base_board
