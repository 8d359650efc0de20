#pragma once
// The arm's driver: joint rates in, joint angles and rates out, through Dynamixel Protocol 1.0 and the
// ArbotiX-M. Rates are commanded in joint mode (angle limits and holding under gravity stay with the servos):
// each period T_d, goal = clamp(q_ref + rate T_lead) within the joint limits, Moving Speed = |goal - present|
// / T_lead (rounded up, at most max_rate: the servo's lag behind q_ref caught up over T_lead), in one SYNC
// WRITE of Goal Position + Moving Speed; then q_ref += clamp(rate) T_d (re-seeded from the measured angle on
// the first period and when it is more than `reseed_rad` off); then one SYNC READ of Present Position +
// Speed. If the commands stop, each servo halts at its last goal within T_lead (unless max_rate limits it).
// No safety policy here (the actuator participant's command hold and watchdog decide what rates to send).
#include <optional>
#include <string>
#include <vector>

#include "coop/drivers/byte_link.hpp"
#include "coop/drivers/dynamixel.hpp"

namespace coop::drivers {

struct ArmSettings {
  std::vector<dynamixel::JointCalibration> joints;  ///< the controlled joints, in the state's order
  std::vector<double> min_rad, max_rad;             ///< joint limits, one per joint
  double lead_s = 0.1;                              ///< T_lead
  double reseed_rad = 0.1;
  double max_rate_rad_s = 0.7;
  double reply_timeout_s = 0.015;                   ///< per transaction
  /// Every this many periods one servo's status is read through the board (its real error bits: the sync
  /// read's are always 0), round-robin over `status_ids` (the controlled joints and the held servos).
  int status_every = 10;
  std::vector<std::uint8_t> status_ids;             ///< empty: the controlled joints
};

struct JointReading {
  std::vector<std::optional<double>> angle_rad, rate_rad_s;  ///< none: the servo did not answer
  /// A servo status read this period: its ID and error bits (dynamixel::ErrorBit), temperature and voltage.
  struct ServoStatus {
    std::uint8_t id = 0, error = 0;
    double temperature_c = 0.0, voltage_v = 0.0;
  };
  std::optional<ServoStatus> status;
};

class ArmDriver {
 public:
  struct Counters {
    std::uint64_t tx = 0, rx_ok = 0, rx_timeout = 0, failed_reads = 0, failed_status_reads = 0;
  };
  /// Throws coop::Error when the settings do not agree (limits per joint, min < max, a sign of +-1).
  ArmDriver(ByteLink& link, ArmSettings settings);

  /// Torque on for every joint and held servo (a held servo keeps its position: its goal is where it is).
  bool enable(std::string* why);
  /// One driver period: read(), then command() (above). `rates` rad/s, one per joint.
  JointReading cycle(const std::vector<double>& rates_rad_s, double period_s);
  /// The read-back alone: positions and speeds of the joints, every status_every-th call one servo's status.
  JointReading read();
  /// A PING of the ArbotiX board, answered in order: every byte sent before it has been taken (a sync write
  /// has no reply of its own). True when the board answered.
  bool ping_board();
  /// Holds every joint where it is (goal := present position, torque on): a stop. False when a joint could not
  /// be read or the link failed (a servo not reached goes on to its last goal: at most max_rate x T_lead on).
  bool hold();
  /// The rate command alone, from the reading `r` of this period.
  void command(const JointReading& r, const std::vector<double>& rates_rad_s, double period_s);
  const Counters& counters() const { return counters_; }
  const dynamixel::PacketParser::Counters& parser_counters() const { return parser_.counters(); }
  /// The link was lost in the last period (unplugged): why; empty while it works.
  const std::string& link_lost() const { return link_lost_; }

 private:
  std::optional<dynamixel::Packet> transact(const Bytes& request, std::uint8_t id, std::size_t params);
  JointReading read_back();
  ByteLink& link_;
  ArmSettings s_;
  dynamixel::PacketParser parser_;
  std::vector<std::optional<double>> q_ref_;
  Counters counters_;
  long period_ = 0;
  std::size_t next_status_ = 0;
  std::string link_lost_;
};

}  // namespace coop::drivers
