// The robot side's configuration files: the lab's example files load with the numbers they hold, and every
// bad file of the table is refused with a message naming its key.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "coop/drivers/robot_config.hpp"

using namespace coop::drivers;

namespace {

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string kRobot = read(std::string(COOP_SOURCE_DIR) + "/config/robots/lab-robot-1.yaml");
const std::string kMocap = read(std::string(COOP_SOURCE_DIR) + "/config/mocap-lab.yaml");

// The message of the robot file `text`'s refusal ("" when it loads).
template <class Parse>
std::string refusal(Parse parse, const std::string& text) {
  try {
    parse(text, "robot.yaml");
    return "";
  } catch (const coop::config::FileError& e) {
    return e.what();
  }
}

std::string replace(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  std::string out = text;
  return at == std::string::npos ? out : out.replace(at, from.size(), to);
}

}  // namespace

// A serial device server's line instead of a USB adapter (and the simulated deployment's devices).
TEST(RobotConfig, ADeviceMayBeASerialLineBehindTcp) {
  const auto text = replace(kRobot, "/dev/serial/by-id/usb-Arduino_Nexus_BASE1-if00", "tcp://moxa-1:4001");
  const RobotConfig c = parse_robot_config(text, "robot.yaml");
  EXPECT_EQ(c.base_serial.device, "tcp://moxa-1:4001");
  EXPECT_EQ(c.arm_serial.device, "/dev/serial/by-id/usb-FTDI_FT232R_USB_UART_ARBOTIX1-if00-port0");
}

TEST(RobotConfig, TheLabRobotsLoadWithTheirNumbers) {
  const RobotConfig c = load_robot_config(std::string(COOP_SOURCE_DIR) + "/config/robots/lab-robot-1.yaml");
  EXPECT_EQ(c.agent_id, 1);
  ASSERT_EQ(c.arm.joints.size(), 3u);
  EXPECT_EQ(c.arm.joints[0].id, 2);
  EXPECT_EQ(c.arm.joints[2].model.name, dynamixel::mx_28().name);
  EXPECT_DOUBLE_EQ(c.arm.min_rad[1], 0.05);
  ASSERT_EQ(c.held.size(), 3u);
  EXPECT_EQ(c.arm.status_ids, (std::vector<std::uint8_t>{2, 3, 4, 1, 5, 6}));
  EXPECT_EQ(c.arm_serial.baud, 1000000);
  EXPECT_DOUBLE_EQ(c.base.geometry.wheel_radius_m, 0.05);
  EXPECT_EQ(c.base_body, "base-1");
  ASSERT_EQ(c.limits.rate_max.size(), 6);
  EXPECT_DOUBLE_EQ(c.limits.rate_max(0), 0.2);
  EXPECT_DOUBLE_EQ(c.limits.rate_max(5), 0.7);
  EXPECT_DOUBLE_EQ(c.limits.accel_max(0), 1.0);
  EXPECT_DOUBLE_EQ(c.limits.q_max(4), 1.5707963268);
  const RobotConfig c2 = load_robot_config(std::string(COOP_SOURCE_DIR) + "/config/robots/lab-robot-2.yaml");
  EXPECT_DOUBLE_EQ(c2.arm.max_rad[1], -0.05);
  const MocapConfig m = load_mocap_config(std::string(COOP_SOURCE_DIR) + "/config/mocap-lab.yaml");
  EXPECT_EQ(m.bodies, (std::vector<std::string>{"object", "base-1", "base-2"}));
  EXPECT_EQ(m.qtm.frequency_hz, 100);
  EXPECT_EQ(m.qtm.versions, (std::vector<std::string>{"1.18", "1.17"}));
  EXPECT_FALSE(m.rotation_row_major);
}

struct BadFile {
  const char* name;
  const char* from;
  const char* to;
  const char* message;  // a regex the refusal must match
};

void PrintTo(const BadFile& b, std::ostream* os) { *os << b.name; }

class BadRobotFile : public ::testing::TestWithParam<BadFile> {};

// The example file with the row's edit (an empty `from`: the row's text is the whole file) is refused with
// a message matching the row's.
template <class Parse>
void expect_refused(Parse parse, const std::string& example, const BadFile& b) {
  const std::string text = std::string(b.from).empty() ? std::string(b.to) : replace(example, b.from, b.to);
  const std::string why = refusal(parse, text);
  EXPECT_TRUE(std::regex_search(why, std::regex(b.message))) << "got: " << why;
}

TEST_P(BadRobotFile, IsRefusedNamingTheKey) { expect_refused(parse_robot_config, kRobot, GetParam()); }

INSTANTIATE_TEST_SUITE_P(
    Table, BadRobotFile,
    ::testing::Values(
        BadFile{"Empty", "", "", "robot.yaml: empty file: a robot configuration is a YAML mapping"},
        BadFile{"NotYaml", "", "robot: [1", "robot.yaml: malformed YAML at line"},
        // found by tests/fuzz: yaml-cpp 0.7 never returned from these
        BadFile{"CommaAfterAnItem", "", "- robot\n,\n", "robot.yaml: malformed YAML at line 2: a ',' outside \\[ \\] or \\{ \\}"},
        BadFile{"CommaAfterAList", "", "[1],\n", "robot.yaml: malformed YAML at line 1: a ',' outside"},
        BadFile{"Tag", "", "robot: 1\n!1, 1]\n", "robot.yaml: line 2: '!': YAML tags, anchors, aliases and directives are not used"},
        BadFile{"Alias", "robot: 1", "robot: *one", "line 5: '\\*': YAML tags"},
        // every missing key named, and nothing else (no "malformed YAML" for the keys that are not there)
        BadFile{"SectionsEmpty", "", "robot: 1\narm: {}\nbase: {}\nmocap: {}\n",
                "^robot.yaml: arm.baud: missing required key\nrobot.yaml: arm.device: missing required key\nrobot.yaml: arm.joints: "
                "missing required key\nrobot.yaml: base.baud: missing required key\n(robot.yaml: base.[a-z_]+: missing required key\n){5}"
                "robot.yaml: mocap.body: missing required key$"},
        BadFile{"UnknownKey", "driver_period: 0.02", "driver_perod: 0.02", "robot.yaml: driver_perod: unknown key"},
        BadFile{"MissingBase", "base:", "bass:", "robot.yaml: base: missing required key"},
        BadFile{"RobotNotANumber", "robot: 1 ", "robot: one ", "robot: expected an integer, got 'one'"},
        BadFile{"ServoTwice", "{servo: 3, model: mx-64", "{servo: 2, model: mx-64", "arm.joints\\[1\\].servo: servo 2 is used twice"},
        BadFile{"HeldServoIsAJoint", "{servo: 1, model: mx-28}", "{servo: 4, model: mx-28}", "arm.hold\\[0\\].servo: servo 4 is used twice"},
        BadFile{"BoardId", "{servo: 2, model", "{servo: 253, model", "arm.joints\\[0\\].servo: must be in \\[0, 252\\]"},
        BadFile{"UnknownModel", "model: mx-64, sign: 1, zero_tick: 2048, min: -1.57", "model: xm-430, sign: 1, zero_tick: 2048, min: -1.57",
                "arm.joints\\[0\\].model: must be one of mx-64 \\| mx-28 \\| ax-12a, got 'xm-430'"},
        BadFile{"SignZero", "{servo: 2, model: mx-64, sign: 1", "{servo: 2, model: mx-64, sign: 0", "arm.joints\\[0\\].sign: must be 1 or -1"},
        BadFile{"ZeroTickOutOfRange", "zero_tick: 2048, min: -1.5707963268, max: 1.5707963268}\n    - {servo: 3",
                "zero_tick: 4096, min: -1.5707963268, max: 1.5707963268}\n    - {servo: 3", "arm.joints\\[0\\].zero_tick: must be in \\[0, 4095\\]"},
        BadFile{"LimitsSwapped", "min: 0.05, max: 1.5707963268", "min: 1.5707963268, max: 0.05", "arm.joints\\[1\\]: min must be below max"},
        BadFile{"LimitInDegrees", "min: 0.05, max: 1.5707963268", "min: 3, max: 90", "arm.joints\\[1\\]: a joint limit beyond 2 pi rad"},
        BadFile{"NoJoints", "  joints:", "  joints: []\n  old_joints:", "arm.joints: expected a list of 1 to 9 joints"},
        BadFile{"BaudString", "baud: 1000000", "baud: fast", "arm.baud: expected an integer, got 'fast'"},
        BadFile{"WheelSign", "wheel_sign: [1, 1, 1, 1]", "wheel_sign: [1, 1, 2, 1]", "base.wheel_sign\\[2\\]: must be 1 or -1"},
        BadFile{"ThreeWheels", "wheel_sign: [1, 1, 1, 1]", "wheel_sign: [1, 1, 1]", "base.wheel_sign: expected 4 entries, got 3"},
        BadFile{"WheelInMm", "wheel_radius: 0.05", "wheel_radius: 50", "base.wheel_radius: over 0.5 m"},
        BadFile{"NegativeSpeed", "base_speed: 0.2", "base_speed: -0.2", "limits.base_speed: must be > 0, got -0.2"},
        BadFile{"NanAccel", "joint_accel: 3.5", "joint_accel: .nan", "limits.joint_accel: NaN is not a value"},
        BadFile{"WatchdogOne", "watchdog_periods: 3", "watchdog_periods: 1", "limits.watchdog_periods: must be in \\[2, 100\\]"},
        BadFile{"TtlBelowPeriod", "ttl: 0.3", "ttl: 0.01", "base.ttl: must be longer than driver_period"},
        BadFile{"NoBody", "body: base-1", "body: \"\"", "mocap.body: expected a non-empty string"},
        BadFile{"DeviceRelative", "  device: /dev/serial/by-id/usb-Arduino_Nexus_BASE1-if00", "  device: ttyUSB0",
                "base.device: expected an absolute device path or tcp://HOST:PORT, got 'ttyUSB0'"},
        BadFile{"DeviceServerWithoutPort", "  device: /dev/serial/by-id/usb-Arduino_Nexus_BASE1-if00", "  device: tcp://moxa-1",
                "base.device: tcp://moxa-1: expected tcp://HOST:PORT with PORT 1..65535"},
        BadFile{"DeviceMissing", "  device: /dev/serial/by-id/usb-Arduino", "  devic: /dev/serial/by-id/usb-Arduino",
                "base.devic: unknown key"}),
    [](const ::testing::TestParamInfo<BadFile>& info) { return std::string(info.param.name); });

class BadMocapFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(BadMocapFile, IsRefusedNamingTheKey) { expect_refused(parse_mocap_config, kMocap, GetParam()); }

INSTANTIATE_TEST_SUITE_P(
    Table, BadMocapFile,
    ::testing::Values(BadFile{"PortOutOfRange", "port: 22223", "port: 70000", "qtm.port: must be in \\[1, 65535\\]"},
                      BadFile{"VersionNotAVersion", "\"1.17\"]", "\"latest\"]", "qtm.versions\\[1\\]: expected a version like 1.18"},
                      BadFile{"BodyTwice", "[object, base-1, base-2]", "[object, base-1, base-1]", "bodies\\[2\\]: body 'base-1' is listed twice"},
                      BadFile{"NoBodies", "[object, base-1, base-2]", "[]", "bodies: expected a list of 1 to"},
                      BadFile{"NoHost", "host: 192.168.1.10", "hots: 192.168.1.10", "qtm.hots: unknown key"},
                      BadFile{"FrequencyZero", "frequency: 100", "frequency: 0", "qtm.frequency: must be in \\[1, 1000\\]"},
                      BadFile{"RotationOrder", "rotation: column-major", "rotation: euler", "qtm.rotation: must be one of column-major \\| row-major"}),
    [](const ::testing::TestParamInfo<BadFile>& info) { return std::string(info.param.name); });
