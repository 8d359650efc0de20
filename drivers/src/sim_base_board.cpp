#include "coop/drivers/sim_base_board.hpp"

#include <cmath>

namespace coop::drivers {

using namespace base_board;

SimBaseBoard::SimBaseBoard(Settings settings) : s_(settings) { reboot(); }

void SimBaseBoard::reboot() {
  setpoint_ = {};
  wheel_ = {};
  angle_ = {};
  ttl_left_s_ = 0.0;
  flags_ = State::kBoot;
  const Bytes hello = encode(encode_hello({1, 1, 0, s_.counts_per_wheel_rev, 5}));
  unsolicited_.insert(unsolicited_.end(), hello.begin(), hello.end());
}

Bytes SimBaseBoard::take_unsolicited() {
  Bytes out;
  out.swap(unsolicited_);
  return out;
}

Bytes SimBaseBoard::state_frame(std::uint8_t seq) const {
  State st;
  st.t_ms = static_cast<std::uint32_t>(t_s_ * 1e3);
  for (int w = 0; w < 4; ++w) {
    st.encoder[w] = static_cast<std::int32_t>(std::lround(angle_[w] / (2 * M_PI) * s_.counts_per_wheel_rev));
    st.wheel_rad_s[w] = wheel_[w];
  }
  st.battery_v = 14.8;
  st.flags = flags_;
  return encode(encode_state(seq, st));
}

Bytes SimBaseBoard::receive(const Bytes& bytes) {
  parser_.feed(bytes);
  Bytes out;
  while (auto f = parser_.next()) {
    Bytes reply;
    switch (f->type) {
      case Type::set_wheel_velocity:
        if (!(flags_ & State::kEstop)) {
          for (int w = 0; w < 4; ++w) setpoint_[w] = get_i16(f->payload.data() + 2 * w) * 1e-3;
          ttl_left_s_ = get_u16(f->payload.data() + 8) * 1e-3;
          flags_ &= static_cast<std::uint8_t>(~State::kTtlExpired);
        }
        reply = state_frame(f->seq);
        break;
      case Type::stop:
        setpoint_ = {};
        flags_ |= State::kEstop;
        reply = state_frame(f->seq);
        break;
      case Type::arm:
        flags_ &= static_cast<std::uint8_t>(~(State::kEstop | State::kTtlExpired | State::kBoot));
        reply = state_frame(f->seq);
        break;
      case Type::get_state:
      case Type::set_pid:
        reply = state_frame(f->seq);
        break;
      case Type::hello_request: {
        Frame h = encode_hello({1, 1, 0, s_.counts_per_wheel_rev, 5});
        h.seq = f->seq;
        reply = encode(h);
        break;
      }
      default:  // a board-to-host type from the host
        reply = encode(Frame{f->seq, Type::nack, {3, static_cast<std::uint8_t>(f->type)}});
    }
    out.insert(out.end(), reply.begin(), reply.end());
  }
  return out;
}

void SimBaseBoard::advance(double dt) {
  t_s_ += dt;
  if (ttl_left_s_ > 0) {
    ttl_left_s_ -= dt;
    if (ttl_left_s_ <= 0) {
      setpoint_ = {};
      flags_ |= State::kTtlExpired;
    }
  }
  // latched: the motors brake (the windings shorted), faster than the speed loop follows a setpoint
  const double a = 1.0 - std::exp(-dt / ((flags_ & State::kEstop) ? s_.brake_lag_s : s_.lag_s));
  for (int w = 0; w < 4; ++w) {
    const double before = wheel_[w];
    wheel_[w] += a * (setpoint_[w] - wheel_[w]);
    angle_[w] += 0.5 * (before + wheel_[w]) * dt;
  }
}

}  // namespace coop::drivers
