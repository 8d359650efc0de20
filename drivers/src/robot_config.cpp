#include "coop/drivers/robot_config.hpp"

#include <cmath>
#include <limits>
#include <set>

#include "coop/config/yaml_file.hpp"
#include "coop/core/limits.hpp"
#include "coop/drivers/serial_port.hpp"

namespace coop::drivers {
namespace {

using config::Reader;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTwoPi = 6.283185307179586;

std::optional<dynamixel::ServoModel> servo_model(Reader& r, const YAML::Node& node, const std::string& path) {
  return r.choice<dynamixel::ServoModel>(node, path, {{"mx-64", dynamixel::mx_64()}, {"mx-28", dynamixel::mx_28()}, {"ax-12a", dynamixel::ax_12a()}});
}

template <class T>
void set(std::optional<T> v, T& out) {
  if (v) out = *v;
}

void read_serial(Reader& r, const YAML::Node& node, const std::string& path, SerialSettings& s) {
  if (node["device"])  // a missing key is named by check_map
    if (auto v = r.text(node["device"], Reader::join(path, "device"))) {
      std::string why;
      tcp_endpoint(*v, &why);
      if (!why.empty()) r.problem(Reader::join(path, "device"), why);
      else if (v->empty() || ((*v)[0] != '/' && v->compare(0, 6, "tcp://") != 0))
        r.problem(Reader::join(path, "device"), "expected an absolute device path or tcp://HOST:PORT, got '" + *v + "'");
      s.device = *v;
    }
  if (node["baud"])
    if (auto v = r.integer(node["baud"], Reader::join(path, "baud"), 1200, 4000000)) s.baud = static_cast<int>(*v);
}

void read_arm(Reader& r, const YAML::Node& arm, RobotConfig& c, std::set<int>& ids) {
  if (!r.check_map(arm, "arm", {"device", "baud", "lead", "reply_timeout", "status_every", "fault_temperature", "joints", "hold"},
                   {"device", "baud", "joints"}))
    return;
  read_serial(r, arm, "arm", c.arm_serial);
  if (arm["lead"]) set(r.positive(arm["lead"], "arm.lead"), c.arm.lead_s);
  if (arm["reply_timeout"]) set(r.positive(arm["reply_timeout"], "arm.reply_timeout"), c.arm.reply_timeout_s);
  if (arm["status_every"])
    if (auto v = r.integer(arm["status_every"], "arm.status_every", 1, 1000)) c.arm.status_every = static_cast<int>(*v);
  if (arm["fault_temperature"]) set(r.positive(arm["fault_temperature"], "arm.fault_temperature"), c.fault_temperature_c);
  auto servo_id = [&](const YAML::Node& node, const std::string& path) -> std::optional<std::uint8_t> {
    auto v = r.integer(node, path, 0, 252);  // 253 is the board, 254 broadcast
    if (!v) return std::nullopt;
    if (!ids.insert(static_cast<int>(*v)).second) {
      r.problem(path, "servo " + std::to_string(*v) + " is used twice");
      return std::nullopt;
    }
    return static_cast<std::uint8_t>(*v);
  };
  const YAML::Node joints = arm["joints"];
  if (!joints) {
    // named by check_map
  } else if (!joints.IsSequence() || joints.size() == 0 || joints.size() > static_cast<std::size_t>(limits::kMaxLinksDnmpc)) {
    r.problem("arm.joints", "expected a list of 1 to " + std::to_string(limits::kMaxLinksDnmpc) + " joints, got " + Reader::kind(joints));
  } else {
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const std::string path = Reader::index("arm.joints", j);
      if (!r.check_map(joints[j], path, {"servo", "model", "sign", "zero_tick", "min", "max"},
                       {"servo", "model", "sign", "zero_tick", "min", "max"}))
        continue;
      dynamixel::JointCalibration cal;
      set(servo_id(joints[j]["servo"], Reader::join(path, "servo")), cal.id);
      set(servo_model(r, joints[j]["model"], Reader::join(path, "model")), cal.model);
      if (auto v = r.integer(joints[j]["sign"], Reader::join(path, "sign"), -1, 1)) {
        if (*v == 0) r.problem(Reader::join(path, "sign"), "must be 1 or -1, got 0");
        cal.sign = static_cast<int>(*v);
      }
      if (auto v = r.integer(joints[j]["zero_tick"], Reader::join(path, "zero_tick"), 0, cal.model.ticks - 1)) cal.zero_tick = static_cast<int>(*v);
      auto lo = r.number(joints[j]["min"], Reader::join(path, "min"));
      auto hi = r.number(joints[j]["max"], Reader::join(path, "max"));
      if (lo && hi && !(*lo < *hi)) r.problem(path, "min must be below max, got " + config::format_number(*lo) + " >= " + config::format_number(*hi));
      if (lo && hi && (std::abs(*lo) > kTwoPi || std::abs(*hi) > kTwoPi)) r.problem(path, "a joint limit beyond 2 pi rad: not in radians?");
      c.arm.joints.push_back(cal);
      c.arm.min_rad.push_back(lo.value_or(-1));
      c.arm.max_rad.push_back(hi.value_or(1));
    }
  }
  if (arm["hold"]) {
    const YAML::Node& hold = arm["hold"];
    if (!hold.IsSequence()) {
      r.problem("arm.hold", "expected a list of servos, got " + Reader::kind(hold));
    } else {
      for (std::size_t i = 0; i < hold.size(); ++i) {
        const std::string path = Reader::index("arm.hold", i);
        if (!r.check_map(hold[i], path, {"servo", "model"}, {"servo", "model"})) continue;
        HeldServo h;
        set(servo_id(hold[i]["servo"], Reader::join(path, "servo")), h.id);
        set(servo_model(r, hold[i]["model"], Reader::join(path, "model")), h.model);
        c.held.push_back(h);
      }
    }
  }
  c.arm.status_ids.clear();
  for (const auto& j : c.arm.joints) c.arm.status_ids.push_back(j.id);
  for (const auto& h : c.held) c.arm.status_ids.push_back(h.id);
}

void read_base(Reader& r, const YAML::Node& base, RobotConfig& c) {
  if (!r.check_map(base, "base", {"device", "baud", "wheel_radius", "half_wheelbase", "half_track", "wheel_sign", "ttl", "reply_timeout",
                                  "missed_replies_for_fault"},
                   {"device", "baud", "wheel_radius", "half_wheelbase", "half_track", "wheel_sign"}))
    return;
  read_serial(r, base, "base", c.base_serial);
  if (base["wheel_radius"]) set(r.positive(base["wheel_radius"], "base.wheel_radius"), c.base.geometry.wheel_radius_m);
  if (base["half_wheelbase"]) set(r.positive(base["half_wheelbase"], "base.half_wheelbase"), c.base.geometry.half_wheelbase_m);
  if (base["half_track"]) set(r.positive(base["half_track"], "base.half_track"), c.base.geometry.half_track_m);
  if (base["wheel_sign"])
    if (auto v = r.vector(base["wheel_sign"], "base.wheel_sign", 4))
    for (int w = 0; w < 4; ++w) {
      if ((*v)(w) != 1 && (*v)(w) != -1) r.problem(Reader::index("base.wheel_sign", w), "must be 1 or -1 (wheels FL, FR, RL, RR)");
      c.base.wheel_sign[w] = static_cast<int>((*v)(w));
    }
  if (base["ttl"]) set(r.positive(base["ttl"], "base.ttl"), c.base.ttl_s);
  if (base["reply_timeout"]) set(r.positive(base["reply_timeout"], "base.reply_timeout"), c.base.reply_timeout_s);
  if (base["missed_replies_for_fault"])
    if (auto v = r.integer(base["missed_replies_for_fault"], "base.missed_replies_for_fault", 1, 100)) c.base.missed_replies_for_fault = static_cast<int>(*v);
  if (c.base.geometry.wheel_radius_m > 0.5) r.problem("base.wheel_radius", "over 0.5 m: not in metres?");
}

void read_limits(Reader& r, const YAML::Node& node, RobotConfig& c) {
  const int n = limits::kBaseJoints + static_cast<int>(c.arm.joints.size());
  double base_speed = 0.2, yaw_rate = 0.7, joint_rate = 0.7, base_accel = 1.0, yaw_accel = 3.5, joint_accel = 3.5;
  int watchdog = 3;
  if (node) {
    if (!r.check_map(node, "limits", {"base_speed", "base_yaw_rate", "joint_rate", "base_accel", "base_yaw_accel", "joint_accel", "watchdog_periods"}, {}))
      return;
    auto get = [&](const char* key, double& out) {
      if (node[key]) set(r.positive(node[key], std::string("limits.") + key), out);
    };
    get("base_speed", base_speed);
    get("base_yaw_rate", yaw_rate);
    get("joint_rate", joint_rate);
    get("base_accel", base_accel);
    get("base_yaw_accel", yaw_accel);
    get("joint_accel", joint_accel);
    if (node["watchdog_periods"])
      if (auto v = r.integer(node["watchdog_periods"], "limits.watchdog_periods", 2, 100)) watchdog = static_cast<int>(*v);
  }
  auto& l = c.limits;
  l.rate_max = Eigen::VectorXd::Constant(n, joint_rate);
  l.accel_max = Eigen::VectorXd::Constant(n, joint_accel);
  l.q_min = Eigen::VectorXd::Constant(n, -kInf);
  l.q_max = Eigen::VectorXd::Constant(n, kInf);
  l.rate_max.head(3) << base_speed, base_speed, yaw_rate;
  l.accel_max.head(3) << base_accel, base_accel, yaw_accel;
  l.q_min(2) = -2 * kTwoPi;  // psi_B within +-2 pi (the thesis' bound) with margin: the controllers keep the tight one
  l.q_max(2) = 2 * kTwoPi;
  for (std::size_t j = 0; j < c.arm.joints.size(); ++j) {
    l.q_min(3 + static_cast<Eigen::Index>(j)) = c.arm.min_rad[j];
    l.q_max(3 + static_cast<Eigen::Index>(j)) = c.arm.max_rad[j];
  }
  l.watchdog_periods = watchdog;
  c.arm.max_rate_rad_s = joint_rate;
}

}  // namespace

RobotConfig parse_robot_config(const std::string& text, const std::string& file) {
  const YAML::Node root = config::parse_document(text, file, "a robot configuration");
  Reader r(file);
  RobotConfig c;
  try {
    if (r.check_map(root, "", {"robot", "driver_period", "arm", "base", "mocap", "limits"}, {"robot", "arm", "base", "mocap"})) {
      if (root["robot"])
        if (auto v = r.integer(root["robot"], "robot", 0, std::numeric_limits<std::int32_t>::max())) c.agent_id = static_cast<int>(*v);
      if (root["driver_period"]) set(r.positive(root["driver_period"], "driver_period"), c.driver_period_s);
      std::set<int> ids;
      if (root["arm"]) read_arm(r, root["arm"], c, ids);
      if (root["base"]) read_base(r, root["base"], c);
      if (root["mocap"] && r.check_map(root["mocap"], "mocap", {"body", "timeout"}, {"body"})) {
        if (root["mocap"]["body"])
          if (auto v = r.text(root["mocap"]["body"], "mocap.body")) c.base_body = *v;
        if (root["mocap"]["timeout"]) set(r.positive(root["mocap"]["timeout"], "mocap.timeout"), c.mocap_timeout_s);
      }
      read_limits(r, root["limits"], c);
      if (c.driver_period_s > 0.5) r.problem("driver_period", "over 0.5 s: the drivers must run faster than the controllers");
      if (c.base.ttl_s <= c.driver_period_s) r.problem("base.ttl", "must be longer than driver_period (the board stops between two periods)");
    }
  } catch (const YAML::Exception& e) {
    r.problem("", std::string("malformed YAML: ") + e.what());
  }
  if (!r.ok()) throw config::FileError(std::move(r.problems()));
  return c;
}

RobotConfig load_robot_config(const std::string& path) { return parse_robot_config(config::read_text_file(path), path); }

MocapConfig parse_mocap_config(const std::string& text, const std::string& file) {
  const YAML::Node root = config::parse_document(text, file, "a motion-capture configuration");
  Reader r(file);
  MocapConfig c;
  try {
    if (r.check_map(root, "", {"qtm", "bodies"}, {"qtm", "bodies"})) {
      const YAML::Node q = root["qtm"];
      if (q && r.check_map(q, "qtm", {"host", "port", "versions", "frequency", "timeout", "rotation"}, {"host"})) {
        if (q["rotation"])
          if (auto v = r.choice<bool>(q["rotation"], "qtm.rotation", {{"column-major", false}, {"row-major", true}})) c.rotation_row_major = *v;
        if (q["host"])
          if (auto v = r.text(q["host"], "qtm.host")) c.qtm.host = *v;
        if (q["port"])
          if (auto v = r.integer(q["port"], "qtm.port", 1, 65535)) c.qtm.port = static_cast<std::uint16_t>(*v);
        if (q["frequency"])
          if (auto v = r.integer(q["frequency"], "qtm.frequency", 1, 1000)) c.qtm.frequency_hz = static_cast<int>(*v);
        if (q["timeout"]) set(r.positive(q["timeout"], "qtm.timeout"), c.qtm.timeout_s);
        if (q["versions"]) {
          if (!q["versions"].IsSequence() || q["versions"].size() == 0) {
            r.problem("qtm.versions", "expected a list of protocol versions (\"1.18\"), got " + Reader::kind(q["versions"]));
          } else {
            c.qtm.versions.clear();
            for (std::size_t i = 0; i < q["versions"].size(); ++i)
              if (auto v = r.text(q["versions"][i], Reader::index("qtm.versions", i))) {
                if (v->find_first_not_of("0123456789.") != std::string::npos || v->find('.') == std::string::npos)
                  r.problem(Reader::index("qtm.versions", i), "expected a version like 1.18, got '" + *v + "'");
                c.qtm.versions.push_back(*v);
              }
          }
        }
      }
      const YAML::Node b = root["bodies"];
      if (!b) {
        // named by check_map
      } else if (!b.IsSequence() || b.size() == 0 || b.size() > static_cast<std::size_t>(limits::kMaxAgents + 1)) {
        r.problem("bodies", "expected a list of 1 to " + std::to_string(limits::kMaxAgents + 1) + " body names, got " + Reader::kind(b));
      } else {
        std::set<std::string> seen;
        for (std::size_t i = 0; i < b.size(); ++i)
          if (auto v = r.text(b[i], Reader::index("bodies", i))) {
            if (!seen.insert(*v).second) r.problem(Reader::index("bodies", i), "body '" + *v + "' is listed twice");
            if (v->size() > 31) r.problem(Reader::index("bodies", i), "a body name has at most 31 characters");
            c.bodies.push_back(*v);
          }
      }
    }
  } catch (const YAML::Exception& e) {
    r.problem("", std::string("malformed YAML: ") + e.what());
  }
  if (!r.ok()) throw config::FileError(std::move(r.problems()));
  return c;
}

MocapConfig load_mocap_config(const std::string& path) { return parse_mocap_config(config::read_text_file(path), path); }

}  // namespace coop::drivers
