#include "coop/drivers/sim_arbotix.hpp"

#include <algorithm>
#include <cmath>

#include "coop/core/error.hpp"

namespace coop::drivers {

using namespace dynamixel;

namespace {

Bytes status(std::uint8_t id, std::uint8_t error, const Bytes& params) {
  const auto length = static_cast<std::uint8_t>(params.size() + 2);
  Bytes p;
  for (std::uint8_t v : {std::uint8_t{0xFF}, std::uint8_t{0xFF}, id, length, error}) p.push_back(v);
  for (std::uint8_t v : params) p.push_back(v);
  p.push_back(checksum(id, length, error, params.data(), params.size()));
  return p;
}

std::uint16_t model_number(const ServoModel& m) { return m.name == "MX-64" ? 310 : m.name == "MX-28" ? 29 : 12; }
// no-load speed in Moving Speed units, what Moving Speed 0 means (MX-64 63 rpm, MX-28 55 rpm, AX-12A 59 rpm)
double no_load_units(const ServoModel& m) { return (m.name == "MX-64" ? 63.0 : m.name == "MX-28" ? 55.0 : 59.0) / 0.114; }

void put_word(std::array<std::uint8_t, 74>& t, std::uint8_t a, std::uint16_t v) {
  t[a] = static_cast<std::uint8_t>(v & 0xFF);
  t[a + 1] = static_cast<std::uint8_t>(v >> 8);
}

}  // namespace

SimArbotix::SimArbotix(const std::vector<ServoSpec>& servos) {
  board_[0] = 0x2C;  // model 300
  board_[1] = 0x01;
  board_[2] = 0;     // version
  board_[3] = kBoardId;
  board_[4] = 1;
  for (const auto& spec : servos) {
    Servo s;
    s.model = spec.model;
    s.position = spec.position_tick;
    put_word(s.table, 0, model_number(spec.model));
    s.table[3] = spec.id;
    s.table[4] = 1;  // 1 Mbps behind the board
    put_word(s.table, 8, static_cast<std::uint16_t>(spec.model.ticks - 1));  // CCW angle limit
    s.table[16] = 2;
    put_word(s.table, reg::kGoalPosition, spec.position_tick);
    put_word(s.table, reg::kTorqueLimit, 1023);
    s.table[reg::kPresentVoltage] = 120;
    s.table[reg::kPresentTemperature] = 40;
    sync_present(s);
    servos_[spec.id] = s;
  }
}

void SimArbotix::sync_present(Servo& s) {
  put_word(s.table, reg::kPresentPosition, static_cast<std::uint16_t>(std::clamp(std::lround(s.position), 0L, static_cast<long>(s.model.ticks - 1))));
}

Bytes SimArbotix::receive(const Bytes& bytes) {
  parser_.feed(bytes);
  Bytes out;
  while (auto p = parser_.next()) {
    const Bytes reply = handle(*p);
    out.insert(out.end(), reply.begin(), reply.end());
  }
  return out;
}

Bytes SimArbotix::handle(const Packet& p) {
  const auto inst = p.instruction();
  if (p.id == kBoardId) {
    if (inst == Instruction::ping) return status(kBoardId, 0, {});
    if (inst == Instruction::read && p.params.size() == 2 && p.params[0] + p.params[1] <= static_cast<int>(board_.size()))
      return status(kBoardId, 0, Bytes(board_.begin() + p.params[0], board_.begin() + p.params[0] + p.params[1]));
    return status(kBoardId, kInstruction, {});
  }
  if (p.id == kBroadcastId && inst == Instruction::sync_write && p.params.size() >= 2) {
    const std::uint8_t address = p.params[0], length = p.params[1];
    for (std::size_t at = 2; length > 0 && at + 1 + length <= p.params.size(); at += 1 + length) {
      const auto it = servos_.find(p.params[at]);
      if (it == servos_.end() || !it->second.present || address + length > 74) continue;
      std::copy(p.params.begin() + static_cast<std::ptrdiff_t>(at + 1),
                p.params.begin() + static_cast<std::ptrdiff_t>(at + 1 + length), it->second.table.begin() + address);
    }
    return {};  // no reply
  }
  if (p.id == kBroadcastId && inst == Instruction::sync_read && p.params.size() >= 2) {
    const std::uint8_t address = p.params[0], length = p.params[1];
    Bytes data;
    for (std::size_t i = 2; i < p.params.size(); ++i) {
      const auto it = servos_.find(p.params[i]);
      const bool answers = it != servos_.end() && it->second.present && address + length <= 74;
      for (int b = 0; b < length; ++b) data.push_back(answers ? it->second.table[address + b] : 0xFF);
    }
    return status(kBroadcastId, 0, data);  // the board's sync read: always error 0
  }
  const auto it = servos_.find(p.id);
  const bool present = it != servos_.end() && it->second.present;
  switch (inst) {
    case Instruction::ping:
      return present ? status(p.id, it->second.error_bits, {}) : Bytes{};
    case Instruction::read:
      if (!present || p.params.size() != 2 || p.params[0] + p.params[1] > 74) return {};  // nothing on timeout
      return status(p.id, it->second.error_bits,
                    Bytes(it->second.table.begin() + p.params[0], it->second.table.begin() + p.params[0] + p.params[1]));
    case Instruction::write:
      // the firmware forwards 1 data byte when the packet has one, else exactly 2, and acknowledges at once
      if (present && p.params.size() >= 2) {
        const std::size_t n = p.params.size() == 2 ? 1 : 2;
        for (std::size_t b = 0; b < n && p.params[0] + b < 74; ++b) it->second.table[p.params[0] + b] = p.params[1 + b];
      }
      return status(p.id, 0, {});
    default:
      return present ? status(p.id, kInstruction, {}) : Bytes{};
  }
}

double SimArbotix::advance(double dt_s) {
  double moved_s = 0.0;
  for (auto& [id, s] : servos_) {
    if (!s.present || s.table[reg::kTorqueEnable] == 0) {
      put_word(s.table, reg::kPresentSpeed, 0);
      continue;
    }
    const double goal = get_u16(&s.table[reg::kGoalPosition]);
    const double units = get_u16(&s.table[reg::kMovingSpeed]) & 0x3FF;
    const double speed_ticks = (units == 0 ? no_load_units(s.model) : units) * s.model.rad_s_per_speed_unit / s.model.rad_per_tick;
    const double step = std::clamp(goal - s.position, -speed_ticks * dt_s, speed_ticks * dt_s);
    s.position += step;
    if (step != 0.0) moved_s = std::max(moved_s, std::min(dt_s, std::abs(step) / speed_ticks));
    const double speed = dt_s > 0 ? std::abs(step) / dt_s * s.model.rad_per_tick / s.model.rad_s_per_speed_unit : 0.0;
    const auto raw = static_cast<std::uint16_t>(std::min(1023L, std::lround(speed)) | (step < 0 ? 0x400 : 0));
    put_word(s.table, reg::kPresentSpeed, raw);
    s.table[46] = std::abs(goal - s.position) > 0.5 ? 1 : 0;  // Moving
    sync_present(s);
  }
  return moved_s;
}

void SimArbotix::set_present(std::uint8_t id, bool present) { servos_.at(id).present = present; }
void SimArbotix::set_error_bits(std::uint8_t id, std::uint8_t bits) { servos_.at(id).error_bits = bits; }
std::uint16_t SimArbotix::word(std::uint8_t id, std::uint8_t a) const { return get_u16(&servos_.at(id).table[a]); }
std::uint8_t SimArbotix::byte(std::uint8_t id, std::uint8_t a) const { return servos_.at(id).table[a]; }
double SimArbotix::position_tick(std::uint8_t id) const { return servos_.at(id).position; }

}  // namespace coop::drivers
