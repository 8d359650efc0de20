#include "coop/drivers/base.hpp"

#include <chrono>
#include <cmath>

#include "coop/core/error.hpp"

namespace coop::drivers {

using namespace base_board;

BaseDriver::BaseDriver(ByteLink& link, BaseSettings settings) : link_(link), s_(settings) {
  for (int sign : s_.wheel_sign)
    if (sign != 1 && sign != -1) throw Error("base: a wheel sign must be +1 or -1");
  if (!(s_.geometry.wheel_radius_m > 0 && s_.geometry.half_wheelbase_m > 0 && s_.geometry.half_track_m > 0))
    throw Error("base: wheel radius, half wheelbase and half track must be > 0");
}

std::optional<Frame> BaseDriver::transact(const Frame& request, std::string* why) {
  ++counters_.transactions;
  std::string lost;
  if (!link_.send(encode(request), &lost)) {
    link_lost_ = lost;
    if (why) *why = lost;
    return std::nullopt;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(s_.reply_timeout_s);
  for (;;) {
    while (auto f = parser_.next()) {
      if (f->type == Type::hello && f->seq == 0) {  // unsolicited: the board (re)booted
        rebooted_ = true;
        encoder_zero_.reset();
        if (const auto h = decode_hello(*f)) cpr_ = h->counts_per_wheel_rev;
        continue;
      }
      if (f->seq == request.seq) return f;  // a reply to an older request is dropped
    }
    const double left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) break;
    const auto bytes = link_.receive(left, &lost);
    if (!bytes) {
      link_lost_ = lost;
      if (why) *why = lost;
      return std::nullopt;
    }
    parser_.feed(*bytes);
  }
  if (why) *why = "base board: no reply to " + to_string(request.type) + " within " + std::to_string(s_.reply_timeout_s) + " s";
  return std::nullopt;
}

bool BaseDriver::hello(std::string* why) {
  const auto reply = transact(Frame{++seq_ == 0 ? ++seq_ : seq_, Type::hello_request, {}}, why);
  const auto h = reply ? decode_hello(*reply) : std::nullopt;
  if (!h) {
    if (why && reply) *why = "base board: answered HELLO with " + to_string(reply->type);
    return false;
  }
  cpr_ = h->counts_per_wheel_rev;
  return cpr_ > 0;
}

bool BaseDriver::arm(std::string* why) {
  const auto reply = transact(Frame{++seq_ == 0 ? ++seq_ : seq_, Type::arm, {}}, why);
  if (!reply || reply->type != Type::state) return false;
  rebooted_ = false;  // a boot before the arming (the board's HELLO at power-on) is no reset mid-run
  return true;
}

bool BaseDriver::stop(std::uint8_t reason, std::string* why) {
  const auto reply = transact(Frame{++seq_ == 0 ? ++seq_ : seq_, Type::stop, {reason}}, why);
  return reply && reply->type == Type::state;
}

BaseReading BaseDriver::read(const Frame& reply) {
  BaseReading r;
  const auto st = decode_state(reply);
  if (!st) return r;
  const bool boot = st->flags & State::kBoot;
  if (boot && !last_boot_ && encoder_zero_) rebooted_ = true;  // the flag came back: the board reset
  last_boot_ = boot;
  if (!encoder_zero_ || rebooted_) encoder_zero_ = st->encoder;
  r.valid = cpr_ > 0;
  r.flags = st->flags;
  r.rebooted = rebooted_;
  rebooted_ = false;
  for (int w = 0; w < 4; ++w) {
    r.wheel_rad_s[w] = s_.wheel_sign[w] * st->wheel_rad_s[w];
    const auto counts = static_cast<std::int32_t>(static_cast<std::uint32_t>(st->encoder[w]) -
                                                  static_cast<std::uint32_t>((*encoder_zero_)[w]));  // wraps
    if (cpr_ > 0) r.wheel_angle_rad[w] = s_.wheel_sign[w] * counts * 2 * M_PI / cpr_;
  }
  r.twist = mecanum::body_twist(s_.geometry, r.wheel_rad_s);
  return r;
}

BaseReading BaseDriver::cycle(double psi, double xdot, double ydot, double psidot) {
  const auto body = mecanum::world_to_body(psi, xdot, ydot, psidot);
  auto rates = mecanum::wheel_rates(s_.geometry, body);
  for (int w = 0; w < 4; ++w) rates[w] *= s_.wheel_sign[w];
  std::string why;
  Frame request;
  try {
    request = set_wheel_velocity(++seq_ == 0 ? ++seq_ : seq_, rates, s_.ttl_s);
  } catch (const Error&) {  // not representable: stop the wheels rather than send a clipped command
    request = set_wheel_velocity(seq_, {0, 0, 0, 0}, s_.ttl_s);
  }
  link_lost_.clear();
  const auto reply = transact(request, &why);
  if (!reply) {
    ++missed_;
    ++counters_.missed_replies;
    return {};
  }
  missed_ = 0;
  return read(*reply);
}

}  // namespace coop::drivers
