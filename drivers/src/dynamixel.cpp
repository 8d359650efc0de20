#include "coop/drivers/dynamixel.hpp"

#include <algorithm>
#include <cmath>

#include "coop/core/error.hpp"

namespace coop::drivers::dynamixel {

std::string describe_errors(std::uint8_t e) {
  static const std::pair<std::uint8_t, const char*> names[] = {
      {kInputVoltage, "input voltage"}, {kAngleLimit, "angle limit"}, {kOverheating, "overheating"},
      {kRange, "range"},                {kChecksum, "checksum"},      {kOverload, "overload"},
      {kInstruction, "instruction"}};
  std::string out;
  for (const auto& [bit, name] : names)
    if (e & bit) out += (out.empty() ? "" : ", ") + std::string(name);
  if (e & 0x80) out += (out.empty() ? "" : ", ") + std::string("bit 7 (not a Protocol 1.0 error)");
  return out;
}

std::uint8_t checksum(std::uint8_t id, std::uint8_t length, std::uint8_t instruction, const std::uint8_t* params,
                      std::size_t count) {
  unsigned sum = id + length + instruction;
  for (std::size_t i = 0; i < count; ++i) sum += params[i];
  return static_cast<std::uint8_t>(~sum & 0xFF);
}

Bytes instruction_packet(std::uint8_t id, Instruction instruction, const Bytes& params) {
  if (params.size() > 253) throw Error("Dynamixel: " + std::to_string(params.size()) + " parameters do not fit one packet");
  const auto length = static_cast<std::uint8_t>(params.size() + 2);
  const auto inst = static_cast<std::uint8_t>(instruction);
  Bytes p;
  p.reserve(params.size() + 6);
  for (std::uint8_t v : {std::uint8_t{0xFF}, std::uint8_t{0xFF}, id, length, inst}) p.push_back(v);
  for (std::uint8_t v : params) p.push_back(v);
  p.push_back(checksum(id, length, inst, params.data(), params.size()));
  return p;
}

Bytes ping(std::uint8_t id) { return instruction_packet(id, Instruction::ping, {}); }

Bytes read(std::uint8_t id, std::uint8_t address, std::uint8_t count) {
  return instruction_packet(id, Instruction::read, {address, count});
}

Bytes write(std::uint8_t id, std::uint8_t address, const Bytes& data) {
  Bytes params = {address};
  params.insert(params.end(), data.begin(), data.end());
  return instruction_packet(id, Instruction::write, params);
}

Bytes sync_write(std::uint8_t address, std::uint8_t length, const std::vector<SyncWriteEntry>& entries) {
  Bytes params = {address, length};
  for (const auto& e : entries) {
    if (e.data.size() != length)
      throw Error("Dynamixel sync write: servo " + std::to_string(e.id) + " has " + std::to_string(e.data.size()) +
                  " bytes, expected " + std::to_string(length));
    params.push_back(e.id);
    params.insert(params.end(), e.data.begin(), e.data.end());
  }
  return instruction_packet(kBroadcastId, Instruction::sync_write, params);
}

Bytes sync_read(std::uint8_t address, std::uint8_t length, const Bytes& ids) {
  Bytes params = {address, length};
  params.insert(params.end(), ids.begin(), ids.end());
  return instruction_packet(kBroadcastId, Instruction::sync_read, params);
}

std::vector<std::optional<std::uint16_t>> sync_read_words(const Packet& reply, std::size_t servos,
                                                          std::uint8_t length, std::size_t word) {
  if (reply.params.size() != servos * length)
    throw Error("Dynamixel sync read: " + std::to_string(reply.params.size()) + " data bytes, expected " +
                std::to_string(servos * length));
  if (2 * (word + 1) > length) throw Error("Dynamixel sync read: word " + std::to_string(word) + " is past the length");
  std::vector<std::optional<std::uint16_t>> out;
  for (std::size_t s = 0; s < servos; ++s) {
    const std::uint8_t* p = reply.params.data() + s * length;
    const bool failed = std::all_of(p, p + length, [](std::uint8_t b) { return b == 0xFF; });
    if (failed) out.emplace_back(std::nullopt);
    else out.emplace_back(get_u16(p + 2 * word));
  }
  return out;
}

// ----------------------------------------------------------------------------------------------- parser

void PacketParser::feed(const std::uint8_t* data, std::size_t count) { buffer_.insert(buffer_.end(), data, data + count); }

void PacketParser::drop(std::size_t n) {
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(std::min(n, buffer_.size())));
}

void PacketParser::discard_partial() {
  if (!buffer_.empty()) ++counters_.truncated;
  buffer_.clear();
}

std::optional<Packet> PacketParser::next() {
  for (;;) {
    // hunt for FF FF followed by an ID that is not FF (a run of FF: the header is its last two)
    std::size_t start = 0;
    while (start + 2 < buffer_.size() &&
           !(buffer_[start] == 0xFF && buffer_[start + 1] == 0xFF && buffer_[start + 2] != 0xFF))
      ++start;
    if (start + 2 >= buffer_.size()) {  // no whole header yet: keep a trailing FF or FF FF
      std::size_t keep = 0;
      while (keep < 2 && keep < buffer_.size() && buffer_[buffer_.size() - 1 - keep] == 0xFF) ++keep;
      counters_.resync_bytes += buffer_.size() - keep;
      drop(buffer_.size() - keep);
      return std::nullopt;
    }
    counters_.resync_bytes += start;
    drop(start);
    if (buffer_.size() < 4) return std::nullopt;
    const std::uint8_t id = buffer_[2], length = buffer_[3];
    if (length < 2) {  // not a packet: drop the header's first byte and hunt again
      ++counters_.resync_bytes;
      drop(1);
      continue;
    }
    const std::size_t total = 4 + static_cast<std::size_t>(length);
    if (buffer_.size() < total) return std::nullopt;  // wait for the rest
    const std::uint8_t code = buffer_[4];
    const std::uint8_t* params = buffer_.data() + 5;
    const std::size_t n = length - 2;
    if (checksum(id, length, code, params, n) != buffer_[total - 1]) {
      ++counters_.bad_checksum;
      ++counters_.resync_bytes;
      drop(1);
      continue;
    }
    Packet p;
    p.id = id;
    p.code = code;
    p.params.assign(params, params + n);
    drop(total);
    ++counters_.ok;
    return p;
  }
}

// -------------------------------------------------------------------------------------------- registers

const ServoModel& mx_64() {
  static const ServoModel m{"MX-64", 4096, 2 * M_PI / 4096, 0.114 * 2 * M_PI / 60};
  return m;
}
const ServoModel& mx_28() {
  static const ServoModel m{"MX-28", 4096, 2 * M_PI / 4096, 0.114 * 2 * M_PI / 60};
  return m;
}
const ServoModel& ax_12a() {
  static const ServoModel m{"AX-12A", 1024, (300.0 / 1024) * M_PI / 180, 0.111 * 2 * M_PI / 60};
  return m;
}

double JointCalibration::angle(std::uint16_t t) const { return sign * (static_cast<int>(t) - zero_tick) * model.rad_per_tick; }

std::uint16_t JointCalibration::tick(double angle_rad) const {
  const long t = std::lround(zero_tick + sign * angle_rad / model.rad_per_tick);
  return static_cast<std::uint16_t>(std::clamp(t, 0L, static_cast<long>(model.ticks - 1)));
}

std::uint16_t moving_speed_units(const ServoModel& model, double rate_rad_s) {
  // rounded down (within a rounding of the unit): the servo never runs faster than commanded, so a rate at the
  // controller's bound stays within it
  const long u = static_cast<long>(std::floor(std::abs(rate_rad_s) / model.rad_s_per_speed_unit + 1e-9));
  return static_cast<std::uint16_t>(std::clamp(u, 1L, 1023L));
}

std::uint16_t moving_speed_units_reaching(const ServoModel& model, double rate_rad_s, double max_rate_rad_s) {
  const double up = std::ceil(std::min(std::abs(rate_rad_s) / model.rad_s_per_speed_unit, 1023.0) - 1e-9);
  return static_cast<std::uint16_t>(std::clamp(static_cast<long>(up), 1L, static_cast<long>(moving_speed_units(model, max_rate_rad_s))));
}

double present_speed_rad_s(const ServoModel& model, std::uint16_t raw) {
  const double magnitude = (raw & 0x3FF) * model.rad_s_per_speed_unit;
  return (raw & 0x400) ? -magnitude : magnitude;
}

}  // namespace coop::drivers::dynamixel
