#include "coop/drivers/arm.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "coop/core/error.hpp"

namespace coop::drivers {

using namespace dynamixel;

ArmDriver::ArmDriver(ByteLink& link, ArmSettings settings) : link_(link), s_(std::move(settings)) {
  const std::size_t n = s_.joints.size();
  if (n == 0) throw Error("arm: no joints");
  if (s_.min_rad.size() != n || s_.max_rad.size() != n)
    throw Error("arm: " + std::to_string(n) + " joints need " + std::to_string(n) + " limits each");
  for (std::size_t j = 0; j < n; ++j) {
    if (!(s_.min_rad[j] < s_.max_rad[j])) throw Error("arm: joint " + std::to_string(j) + ": min limit not below max");
    if (s_.joints[j].sign != 1 && s_.joints[j].sign != -1)
      throw Error("arm: joint " + std::to_string(j) + ": sign must be +1 or -1");
  }
  q_ref_.assign(n, std::nullopt);
  if (s_.status_ids.empty())
    for (const auto& j : s_.joints) s_.status_ids.push_back(j.id);
  if (s_.status_every < 1) throw Error("arm: status_every must be >= 1");
}

std::optional<Packet> ArmDriver::transact(const Bytes& request, std::uint8_t id, std::size_t params) {
  std::string why;
  ++counters_.tx;
  if (!link_.send(request, &why)) {
    if (link_lost_.empty()) link_lost_ = why;  // the first reason: what follows says only "not open"
    return std::nullopt;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(s_.reply_timeout_s);
  for (;;) {
    while (auto p = parser_.next())
      if (p->id == id && p->params.size() == params) {  // the reply its request expects (see the parser's test)
        ++counters_.rx_ok;
        return p;
      }
    const double left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) break;
    const auto bytes = link_.receive(left, &why);
    if (!bytes) {
      if (link_lost_.empty()) link_lost_ = why;
      break;
    }
    parser_.feed(*bytes);
  }
  parser_.discard_partial();
  ++counters_.rx_timeout;
  return std::nullopt;
}

bool ArmDriver::enable(std::string* why) {
  for (const std::uint8_t id : s_.status_ids) {  // the joints and the held servos
    std::optional<Packet> ack;
    for (int attempt = 0; attempt < 5 && !ack && link_lost_.empty(); ++attempt)  // a board still booting, a busy host
      ack = transact(write(id, reg::kTorqueEnable, {1}), id, 0);
    if (!ack) {
      if (why) *why = "arm: servo " + std::to_string(id) + " did not acknowledge torque on";
      return false;
    }
  }
  return true;
}

JointReading ArmDriver::read_back() {
  Bytes ids;
  for (const auto& j : s_.joints) ids.push_back(j.id);
  JointReading r;
  r.angle_rad.assign(ids.size(), std::nullopt);
  r.rate_rad_s.assign(ids.size(), std::nullopt);
  const auto reply = transact(sync_read(reg::kPresentPosition, 4, ids), kBroadcastId, 4 * ids.size());
  if (!reply) {
    counters_.failed_reads += ids.size();
    return r;
  }
  const auto positions = sync_read_words(*reply, ids.size(), 4, 0);
  const auto speeds = sync_read_words(*reply, ids.size(), 4, 1);
  for (std::size_t j = 0; j < ids.size(); ++j) {
    if (!positions[j] || *positions[j] >= s_.joints[j].model.ticks) {  // 0xFFFF or out of range: a failed read
      ++counters_.failed_reads;
      continue;
    }
    r.angle_rad[j] = s_.joints[j].angle(*positions[j]);
    r.rate_rad_s[j] = s_.joints[j].sign * present_speed_rad_s(s_.joints[j].model, *speeds[j]);
  }
  return r;
}

JointReading ArmDriver::cycle(const std::vector<double>& rates, double period_s) {
  JointReading r = read();
  command(r, rates, period_s);
  return r;
}

JointReading ArmDriver::read() {
  link_lost_.clear();
  JointReading r = read_back();
  if (period_++ % s_.status_every == 0) {  // one servo's real status: position .. temperature (8 bytes)
    const std::uint8_t id = s_.status_ids[next_status_++ % s_.status_ids.size()];
    if (const auto st = transact(dynamixel::read(id, reg::kPresentPosition, 8), id, 8)) {
      r.status = JointReading::ServoStatus{id, st->error(), static_cast<double>(st->params[7]), st->params[6] * 0.1};
    } else {
      ++counters_.failed_status_reads;
    }
  }
  return r;
}

bool ArmDriver::ping_board() { return transact(ping(kBoardId), kBoardId, 0).has_value(); }

bool ArmDriver::hold() {
  const JointReading r = read_back();
  std::vector<SyncWriteEntry> entries;
  for (std::size_t j = 0; j < s_.joints.size(); ++j) {
    if (!r.angle_rad[j]) continue;
    q_ref_[j] = r.angle_rad[j];
    Bytes data;
    put_u16(data, s_.joints[j].tick(*r.angle_rad[j]));
    put_u16(data, moving_speed_units(s_.joints[j].model, s_.max_rate_rad_s));
    entries.push_back({s_.joints[j].id, data});
  }
  if (entries.empty()) return false;
  std::string why;
  ++counters_.tx;
  if (!link_.send(sync_write(reg::kGoalPosition, 4, entries), &why)) {
    if (link_lost_.empty()) link_lost_ = why;
    return false;
  }
  return entries.size() == s_.joints.size();
}

void ArmDriver::command(const JointReading& r, const std::vector<double>& rates, double period_s) {
  if (rates.size() != s_.joints.size())
    throw Error("arm: " + std::to_string(rates.size()) + " rates for " + std::to_string(s_.joints.size()) + " joints");
  std::vector<SyncWriteEntry> entries;
  for (std::size_t j = 0; j < s_.joints.size(); ++j) {
    const double rate = std::isfinite(rates[j]) ? std::clamp(rates[j], -s_.max_rate_rad_s, s_.max_rate_rad_s) : 0.0;
    if (r.angle_rad[j] && (!q_ref_[j] || std::abs(*q_ref_[j] - *r.angle_rad[j]) > s_.reseed_rad)) q_ref_[j] = r.angle_rad[j];
    if (!q_ref_[j]) continue;  // never read: nothing to command from
    // the goal: the reference T_lead ahead; the speed: what reaches it in T_lead from where the servo is (the
    // lag behind the reference caught up over T_lead), so that when the commands stop it halts at its last
    // goal within T_lead (half a tick added: the reading is rounded to the tick)
    const auto& joint = s_.joints[j];
    const std::uint16_t goal_tick = joint.tick(std::clamp(*q_ref_[j] + rate * s_.lead_s, s_.min_rad[j], s_.max_rad[j]));
    const double present = r.angle_rad[j] ? *r.angle_rad[j] : *q_ref_[j];
    const double speed = (std::abs(joint.angle(goal_tick) - present) + 0.5 * joint.model.rad_per_tick) / s_.lead_s;
    q_ref_[j] = std::clamp(*q_ref_[j] + rate * period_s, s_.min_rad[j], s_.max_rad[j]);
    Bytes data;
    put_u16(data, goal_tick);
    put_u16(data, moving_speed_units_reaching(joint.model, speed, s_.max_rate_rad_s));
    entries.push_back({s_.joints[j].id, data});
  }
  if (!entries.empty()) {
    std::string why;
    ++counters_.tx;
    if (!link_.send(sync_write(reg::kGoalPosition, 4, entries), &why) && link_lost_.empty()) link_lost_ = why;
  }
}

}  // namespace coop::drivers
