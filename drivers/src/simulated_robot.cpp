#include "coop/drivers/simulated_robot.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "coop/core/error.hpp"
#include "coop/drivers/mecanum.hpp"
#include "coop/drivers/serial_port.hpp"

namespace coop::drivers {
namespace {

std::vector<SimArbotix::ServoSpec> servos(const RobotConfig& c, const std::vector<double>& q0) {
  if (q0.size() != 3 + c.arm.joints.size())
    throw Error("SimulatedRobot: robot " + std::to_string(c.agent_id) + " has " + std::to_string(c.arm.joints.size()) +
                " joints, its initial state " + std::to_string(q0.size()) + " values");
  std::vector<SimArbotix::ServoSpec> out;
  for (std::size_t j = 0; j < c.arm.joints.size(); ++j) out.push_back({c.arm.joints[j].id, c.arm.joints[j].model, c.arm.joints[j].tick(q0[3 + j])});
  for (const auto& h : c.held) out.push_back({h.id, h.model, static_cast<std::uint16_t>(h.model.ticks / 2)});
  return out;
}

void link(const std::string& target, const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::remove(path, ec);
  fs::create_symlink(target, path, ec);
  if (ec) throw Error("SimulatedRobot: cannot link " + path + " to " + target + ": " + ec.message());
}

double steady_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

bool base_at_rest(double vx, double vy, double wz) { return std::hypot(vx, vy) < 1e-3 && std::abs(wz) < 0.01; }

}  // namespace

SimulatedRobot::SimulatedRobot(const RobotConfig& config, const std::vector<double>& q0, bool free_running)
    : config_(config),
      free_running_(free_running),
      arbotix_(servos(config, q0)),
      x_(q0[0]),
      y_(q0[1]),
      psi_(q0[2]) {
  constexpr double kTick = 0.001;
  // free-running, each device's thread moves it on by the steady clock's steps from (about) now
  base_clock_s_ = arm_clock_s_ = free_running ? steady_s() : 0.0;
  // on a pty linked at the configured path, or behind the configured TCP port
  auto device = [&](const std::string& where, SimulatedSerialDevice::Answer answer, SimulatedSerialDevice::Advance advance) {
    std::string why;
    const auto endpoint = tcp_endpoint(where, &why);
    if (!why.empty()) throw Error("SimulatedRobot: " + why);
    if (endpoint) return std::make_unique<SimulatedSerialDevice>(endpoint->port, std::move(answer), std::move(advance), kTick);
    auto d = std::make_unique<SimulatedSerialDevice>(std::move(answer), std::move(advance), kTick);
    link(d->path(), where);
    links_.push_back(where);
    return d;
  };
  arm_device_ = device(config.arm_serial.device, [this](const Bytes& b) { return arbotix_.receive(b); },
                       [this, free_running](double dt) {
                         if (free_running) move_arm(dt);
                       });
  base_device_ = device(
      config.base_serial.device,
      [this](const Bytes& b) {
        Bytes out = board_.take_unsolicited();
        const Bytes reply = board_.receive(b);
        out.insert(out.end(), reply.begin(), reply.end());
        return out;
      },
      [this, free_running](double dt) {
        if (free_running) move_base(dt);
      });
}

SimulatedRobot::~SimulatedRobot() {
  arm_device_.reset();
  base_device_.reset();
  std::error_code ec;
  for (const auto& l : links_) std::filesystem::remove(l, ec);
}

void SimulatedRobot::move_base(double dt) {
  for (double done = 0; done < dt - 1e-12;) {  // the board's wheels, then the pose, in steps of at most 1 ms
    const double step = std::min(0.001, dt - done);
    board_.advance(step);
    std::array<double, 4> wheel{};
    for (int w = 0; w < 4; ++w) wheel[w] = config_.base.wheel_sign[w] * board_.wheel_rad_s()[w];  // the physical wheel
    const auto twist = mecanum::body_twist(config_.base.geometry, wheel);
    const double c = std::cos(psi_), s = std::sin(psi_);
    x_ += (c * twist.vx_m_s - s * twist.vy_m_s) * step;
    y_ += (s * twist.vx_m_s + c * twist.vy_m_s) * step;
    psi_ += twist.wz_rad_s * step;
    done += step;
    if (!base_at_rest(c * twist.vx_m_s - s * twist.vy_m_s, s * twist.vx_m_s + c * twist.vy_m_s, twist.wz_rad_s)) base_moved_at_s_ = base_clock_s_ + done;
  }
  base_clock_s_ += dt;
}

void SimulatedRobot::move_arm(double dt) {
  const double moved = arbotix_.advance(dt);
  if (moved > 0) arm_moved_at_s_ = arm_clock_s_ + moved;
  arm_clock_s_ += dt;
}

void SimulatedRobot::advance(double dt) {
  arm_device_->with_device([&] { move_arm(dt); });
  base_device_->with_device([&] { move_base(dt); });
}

double SimulatedRobot::clock_s() {
  if (free_running_) return steady_s();
  double t = 0;
  base_device_->with_device([&] { t = base_clock_s_; });
  return t;
}

double SimulatedRobot::last_motion_s() {
  double base = 0, arm = 0;
  base_device_->with_device([&] { base = base_moved_at_s_; });
  arm_device_->with_device([&] { arm = arm_moved_at_s_; });
  return std::max(base, arm);
}

bool SimulatedRobot::at_rest(const std::vector<double>& r) {
  bool rest = r.size() >= 3 && base_at_rest(r[0], r[1], r[2]);
  for (std::size_t j = 3; j < r.size(); ++j) rest = rest && std::abs(r[j]) < 0.01;
  return rest;
}

std::vector<double> SimulatedRobot::state() {
  std::vector<double> q;
  base_device_->with_device([&] { q = {x_, y_, psi_}; });
  arm_device_->with_device([&] {
    for (const auto& j : config_.arm.joints) q.push_back(j.sign * (arbotix_.position_tick(j.id) - j.zero_tick) * j.model.rad_per_tick);
  });
  return q;
}

std::vector<double> SimulatedRobot::rates() {
  std::vector<double> r;
  base_device_->with_device([&] {
    std::array<double, 4> wheel{};
    for (int w = 0; w < 4; ++w) wheel[w] = config_.base.wheel_sign[w] * board_.wheel_rad_s()[w];
    const auto t = mecanum::body_twist(config_.base.geometry, wheel);
    const double c = std::cos(psi_), s = std::sin(psi_);
    r = {c * t.vx_m_s - s * t.vy_m_s, s * t.vx_m_s + c * t.vy_m_s, t.wz_rad_s};
  });
  arm_device_->with_device([&] {
    for (const auto& j : config_.arm.joints)
      r.push_back(j.sign * dynamixel::present_speed_rad_s(j.model, arbotix_.word(j.id, dynamixel::reg::kPresentSpeed)));
  });
  return r;
}

void SimulatedRobot::set_servo_error(std::uint8_t id, std::uint8_t bits) {
  arm_device_->with_device([&] { arbotix_.set_error_bits(id, bits); });
}
void SimulatedRobot::unplug_arm() { arm_device_->unplug(); }
void SimulatedRobot::reboot_base() {
  base_device_->with_device([&] { board_.reboot(); });
}

}  // namespace coop::drivers
