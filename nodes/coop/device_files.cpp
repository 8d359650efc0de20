#include "device_files.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "coop/core/files.hpp"

namespace coop::device_files {
namespace {

std::string number(double v) {
  if (std::isinf(v)) return v > 0 ? "3.14159" : "-3.14159";  // the servo's range around its zero
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

}  // namespace

int arm_port(int id) { return 4000 + 10 * id + 1; }
int base_port(int id) { return 4000 + 10 * id + 2; }

std::string robot_config(const scenario::AgentSpec& a, double sampling_time_s, const std::string& arm_device,
                         const std::string& base_device, std::optional<double> reply_timeout_s) {
  std::ostringstream y;
  const std::string id = std::to_string(a.id);
  y << "# robot " << id << " of a run through simulated devices (written by coop)\n"
    << "robot: " << id << "\ndriver_period: 0.02\narm:\n  device: " << arm_device << "\n  baud: 1000000\n"
    << "  lead: 0.1\n  reply_timeout: " << number(reply_timeout_s.value_or(0.015)) << "\n  status_every: 2\n  joints:\n";
  for (int j = 0; j < a.dof() - 3; ++j)
    y << "    - {servo: " << 2 + j << ", model: mx-64, sign: " << (j % 2 ? -1 : 1) << ", zero_tick: 2048, min: "
      << number(std::max(a.state_min(3 + j), -3.14159)) << ", max: " << number(std::min(a.state_max(3 + j), 3.14159)) << "}\n";
  y << "  hold:\n    - {servo: 1, model: mx-28}\n"
    << "base:\n  device: " << base_device << "\n  baud: 115200\n  wheel_radius: 0.05\n"
    << "  half_wheelbase: 0.15\n  half_track: 0.15\n  wheel_sign: [1, -1, 1, -1]\n  ttl: 0.3\n"
    << "  reply_timeout: " << number(reply_timeout_s.value_or(0.02)) << "\n"
    // the capture's frames come once per period: one late or lost is no fault, two in a row are
    << "mocap:\n  body: base-" << id << "\n  timeout: " << number(2.5 * sampling_time_s) << "\n";
  return y.str();
}

std::string mocap_config(const scenario::Scenario& sc, const std::string& host, int port) {
  const double rate = 1.0 / sc.sampling_time_s;
  const long per_period = std::lround(100.0 * sc.sampling_time_s);
  const long hz = sc.simulation.clock == scenario::Clock::lockstep || std::abs(100.0 * sc.sampling_time_s - per_period) > 1e-9
                      ? std::lround(rate) : 100;
  std::string bodies = "object";
  for (const auto& a : sc.agents) bodies += ", base-" + std::to_string(a.id);
  return "qtm: {host: " + host + ", port: " + std::to_string(port) + ", frequency: " + std::to_string(hz) + "}\nbodies: [" + bodies + "]\n";
}

void write_robot_configs(const scenario::Scenario& sc, const std::string& dir, const std::string& tcp_host) {
  // lock-step: a reply may be late by a descheduled simulated device (seen on a loaded 2-core host), never by
  // the world moving on; the real-time clock keeps the lab's timeouts
  const auto timeout = sc.simulation.clock == scenario::Clock::lockstep ? std::optional<double>(0.1) : std::nullopt;
  for (const auto& a : sc.agents) {
    const std::string id = std::to_string(a.id);
    const std::string arm = tcp_host.empty() ? dir + "/robot-" + id + "-arm" : "tcp://" + tcp_host + ":" + std::to_string(arm_port(a.id));
    const std::string base = tcp_host.empty() ? dir + "/robot-" + id + "-base" : "tcp://" + tcp_host + ":" + std::to_string(base_port(a.id));
    write_text_file(dir + "/robot-" + id + ".yaml", robot_config(a, sc.sampling_time_s, arm, base, timeout));
  }
}

}  // namespace coop::device_files
