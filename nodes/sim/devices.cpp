#include "devices.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <memory>
#include <mutex>
#include <random>

#include <nlohmann/json.hpp>

#include "coop/core/files.hpp"
#include "coop/core/names.hpp"
#include "coop/drivers/sim_qtm_server.hpp"
#include "coop/drivers/simulated_robot.hpp"
#include "coop/model/rotation.hpp"

namespace coop::sim_devices {
namespace {

using namespace coop::dds;

struct Fault {
  std::string kind;
  double at_s = -1;
};

Fault parse_fault(const std::string& text) {
  if (text.empty()) return {};
  const auto at = text.find('@');
  static const std::vector<std::string> kinds = {"servo-overload", "arm-unplug", "base-reboot", "mocap-stall", "untracked"};
  Fault f{text.substr(0, at), at == std::string::npos ? -1.0 : std::atof(text.c_str() + at + 1)};
  if (std::find(kinds.begin(), kinds.end(), f.kind) == kinds.end() || !(f.at_s >= 0))
    throw Error("coop-sim: --inject-device-fault '" + text + "': expected KIND@SECONDS, KIND one of servo-overload, arm-unplug, "
                "base-reboot, mocap-stall, untracked");
  return f;
}

// The world's true states at each QTM frame (the frames of the last few seconds).
class FrameHistory {
 public:
  void put(std::uint32_t frame, std::vector<Eigen::VectorXd> q) {
    std::lock_guard<std::mutex> lock(m_);
    states_[frame] = std::move(q);
    while (states_.size() > 2000) states_.erase(states_.begin());
  }
  std::optional<std::vector<Eigen::VectorXd>> at(std::uint32_t frame) {
    std::lock_guard<std::mutex> lock(m_);
    const auto it = states_.find(frame);
    if (it == states_.end()) return std::nullopt;
    return it->second;
  }

 private:
  std::mutex m_;
  std::map<std::uint32_t, std::vector<Eigen::VectorXd>> states_;
};

Eigen::VectorXd to_eigen(const std::vector<double>& v) { return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())); }

}  // namespace

std::vector<std::string> controller_names(const scenario::Scenario& sc) {
  if (sc.scheme != scenario::Scheme::dnmpc) return {kCnmpcName};
  std::vector<std::string> names;
  for (const auto& a : sc.agents) names.push_back(participant_name(a.id));
  return names;
}

void StartStatuses::take(NodeContext& ctx, const Reader<coop_ParticipantStatus>& reader) {
  reader.take_each_with_info([&](const coop_ParticipantStatus& s, const dds_sample_info_t& info) {
    if (!ctx.checker.status(s, participant_of(reader.handle(), info.publication_handle))) return;
    lifecycle[text(s.name)] = s.state;
    if (text(s.detail) == kRecorderMatched) recorded.insert(text(s.name));
    if (text(s.name) == kRecorderName && text(s.detail) == kRecorderHeardFirstCycle) recorder_heard_first_cycle = true;
  });
}

ExitCode run(NodeContext& ctx, const Options& o) {
  const auto& sc = ctx.scenario;
  const bool realtime = sc.simulation.clock == scenario::Clock::realtime;
  const double h = sc.sampling_time_s;
  const Fault fault = parse_fault(o.inject);
  const auto models = sc.agent_models();

  // the robots' hardware, as their configuration files describe it
  std::vector<std::unique_ptr<drivers::SimulatedRobot>> robots;
  std::vector<std::string> bodies = {"object"};
  std::uint8_t first_servo = 0;  // the first robot's first joint: where a servo fault is injected
  for (const auto& a : sc.agents) {
    const std::string path = o.dir + "/robot-" + std::to_string(a.id) + ".yaml";
    const auto config = drivers::load_robot_config(path);
    if (config.agent_id != a.id) throw Error("coop-sim: " + path + " is robot " + std::to_string(config.agent_id) + ", not " + std::to_string(a.id));
    robots.push_back(std::make_unique<drivers::SimulatedRobot>(config, std::vector<double>(a.initial.data(), a.initial.data() + a.initial.size()), realtime));
    bodies.push_back(config.base_body);
    if (robots.size() == 1) first_servo = config.arm.joints.at(0).id;
  }
  auto true_states = [&] {
    std::vector<Eigen::VectorXd> q;
    for (auto& r : robots) q.push_back(to_eigen(r->state()));
    return q;
  };
  // the motion capture: the object (agent 1's grasp) and each base, with the scenario's capture noise
  FrameHistory history;
  std::mt19937_64 rng(sc.simulation.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  std::atomic<bool> untracked{false};
  drivers::SimQtmServer qtm(bodies, [&](std::uint32_t number) {
    auto q = true_states();
    drivers::qtm::Frame f;
    const model::Pose5 object = models[0].object_pose(q[0]);
    auto body = [&](double x, double y, double z, const Eigen::Matrix3d& r) {
      drivers::qtm::Body b;
      b.tracked = true;
      b.position_m[0] = x;
      b.position_m[1] = y;
      b.position_m[2] = z;
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) b.rotation[3 * c + k] = r(k, c);  // column-major, as QTM sends it
      return b;
    };
    f.bodies.push_back(body(object(0), object(1), object(2), model::rot_z(object(4)) * model::rot_x(object(3))));
    for (std::size_t i = 0; i < q.size(); ++i) {
      const double px = sc.simulation.position_noise_std_m, pa = sc.simulation.angle_noise_std_rad;
      auto b = body(q[i](0) + px * unit(rng), q[i](1) + px * unit(rng), 0.0, model::rot_z(q[i](2) + pa * unit(rng)));
      if (i == 0 && untracked) b.tracked = false;
      f.bodies.push_back(b);
    }
    history.put(number, std::move(q));
    return f;
  }, {"1.18"}, o.qtm_port > 0 ? std::optional<std::uint16_t>(static_cast<std::uint16_t>(o.qtm_port)) : std::nullopt);
  if (!realtime) qtm.gate();
  write_text_file(o.dir + "/qtm-port", std::to_string(qtm.port()) + "\n");

  auto state_writer = make_writer(ctx.participant, ctx.topics.true_state(), qos::state);
  const auto mission_writer = ctx.publish_mission();
  auto mocap_reader = make_reader(ctx.participant, ctx.topics.mocap(), qos::state);
  auto actuator_reader = make_reader(ctx.participant, ctx.topics.actuator_status(), qos::state);
  auto status_reader = make_reader(ctx.participant, ctx.topics.status(), qos::status);
  WaitSet waitset(ctx.participant);
  waitset.attach(mocap_reader);
  waitset.attach(actuator_reader);
  waitset.attach(ctx.stop_reader);

  const auto controllers = controller_names(sc);
  std::vector<std::string> awaited = {kMocapName};
  for (const auto& a : sc.agents) awaited.push_back(actuator_name(a.id));
  awaited.insert(awaited.end(), controllers.begin(), controllers.end());
  StartStatuses starting;
  auto& lifecycle = starting.lifecycle;
  try {
    ctx.wait_until_matched(
        [&] {
          starting.take(ctx, status_reader);
          for (const auto& a : awaited)
            if (!lifecycle.count(a) || lifecycle[a] < coop_LIFECYCLE_READY) return starting.waiting(a + " READY");
          for (const auto& c : controllers)  // the recorder's readers matched their writers
            if (!o.without_recorder && !starting.recorded.count(c)) return starting.waiting(c + "'s writers matched by the recorder");
          starting.waiting_for = "the endpoints of the recorder";
          // the capture counts cycles from its first frame after it started: a frame released before would be lost
          if (lifecycle[kMocapName] != coop_LIFECYCLE_RUNNING) return false;
          return o.without_recorder || (matched_subscriptions(state_writer.handle()) >= 1 && lifecycle[kRecorderName] == coop_LIFECYCLE_READY);
        },
        "the actuators, the motion capture and the controllers");
  } catch (const Error& e) {  // say which part of the start is missing
    throw Error(std::string(e.what()) + " (still waiting for " + starting.waiting_for + ")");
  }
  ctx.report(coop_LIFECYCLE_RUNNING, 0);
  spdlog::info("coop-sim: running {} through the simulated devices ({} robots, {} steps, {} clock)", sc.name, robots.size(), sc.steps(),
               realtime ? "real-time" : "lock-step");

  const int steps = sc.steps();
  std::map<std::uint32_t, std::size_t> index;
  for (std::size_t i = 0; i < sc.agents.size(); ++i) index[static_cast<std::uint32_t>(sc.agents[i].id)] = i;
  std::vector<std::uint32_t> applied_cycle(sc.agents.size(), 0);
  std::vector<bool> applied_any(sc.agents.size(), false);
  std::optional<std::vector<Eigen::VectorXd>> previous;  // the true states of the last cycle published
  int next_cycle = 0;
  std::optional<std::uint32_t> first_frame;
  const double start = monotonic_s();
  bool injected = false;
  double injected_at = -1;
  std::string stop_reason;
  double stop_at = -1;

  auto inject = [&](double run_t) {
    if (injected || fault.at_s < 0 || run_t < fault.at_s) return;
    injected = true;
    injected_at = monotonic_s();
    spdlog::warn("coop-sim: injecting {} at {:.2f} s", fault.kind, run_t);
    auto& r = *robots[0];
    if (fault.kind == "servo-overload") r.set_servo_error(first_servo, drivers::dynamixel::kOverload);
    if (fault.kind == "arm-unplug") r.unplug_arm();
    if (fault.kind == "base-reboot") r.reboot_base();
    if (fault.kind == "mocap-stall") qtm.stall(0.5);
    if (fault.kind == "untracked") untracked = true;
  };
  // The true state of cycle k is the world at k's frame (a cycle the capture skipped: at the frame it would
  // have had), published with the rates the actuators put on the wire over k - 1 (their ActuatorStatus; the
  // world's own rates differ by the wheels' lag and the servos' steps). It waits for those rates until the
  // frame of k + 1 is in (real time), then goes out with the world's rates over k - 1 and a warning.
  std::map<int, std::vector<Eigen::VectorXd>> frame_states;          // cycle -> the world at its frame
  std::map<std::pair<std::size_t, std::uint32_t>, Eigen::VectorXd> wire_rates;  // (robot, cycle) -> applied
  int newest_frame_cycle = -1;
  auto take_actuators = [&] {
    actuator_reader.take_each([&](const coop_ActuatorStatus& raw) {
      const auto a = ctx.checker.actuator_status(raw);
      if (!a || !index.count(a->agent_id)) return;
      const std::size_t i = index[a->agent_id];
      if (a->applied) {
        applied_cycle[i] = std::max(applied_cycle[i], a->command_cycle);
        applied_any[i] = true;
      }
      if (a->applied_rates.size() > 0) wire_rates[{i, a->rates_cycle}] = a->applied_rates;
    });
  };
  auto publish_ready = [&](bool final_flush) {
    while (frame_states.count(next_cycle) && next_cycle <= steps) {
      const auto& q = frame_states[next_cycle];
      std::vector<Eigen::VectorXd> rates(q.size());
      bool all = true;
      for (std::size_t i = 0; i < q.size() && next_cycle > 0; ++i) {
        const auto it = wire_rates.find({i, static_cast<std::uint32_t>(next_cycle - 1)});
        if (it != wire_rates.end()) {
          rates[i] = it->second;
        } else {
          all = false;
          rates[i] = previous ? Eigen::VectorXd(((q[i] - (*previous)[i]) / h)) : Eigen::VectorXd();
        }
      }
      if (!all && !final_flush && newest_frame_cycle <= next_cycle) return;  // wait for the actuators' rates
      if (!all) spdlog::warn("coop-sim: cycle {}: not every actuator's rates of cycle {} came; the world's are recorded", next_cycle, next_cycle - 1);
      for (std::size_t i = 0; i < q.size(); ++i)
        write_state(state_writer, static_cast<std::uint32_t>(sc.agents[i].id), static_cast<std::uint32_t>(next_cycle), q[i], rates[i]);
      ctx.last_cycle = static_cast<std::uint32_t>(next_cycle);
      previous = q;
      frame_states.erase(next_cycle);
      ++next_cycle;
    }
  };
  auto take_frames = [&] {
    take_actuators();
    mocap_reader.take_each_with_info([&](const coop_MocapFrame& raw, const dds_sample_info_t& info) {
      const auto m = ctx.checker.mocap(raw, info.publication_handle);
      if (!m) return;
      if (!first_frame) first_frame = m->first_frame;
      for (int k = std::max(next_cycle, newest_frame_cycle + 1); k <= static_cast<int>(m->cycle) && k <= steps; ++k) {
        const std::uint32_t frame = k == static_cast<int>(m->cycle) ? m->frame_number
                                                                    : m->first_frame + static_cast<std::uint32_t>(k) * m->frames_per_cycle;
        if (const auto q = history.at(frame)) {
          frame_states[k] = *q;
        } else {
          spdlog::warn("coop-sim: cycle {}: frame {} is not in the history", k, frame);
        }
      }
      newest_frame_cycle = std::max(newest_frame_cycle, static_cast<int>(m->cycle));
    });
    // lock-step: the world moved only once every actuator applied its command or the lock-step timeout passed,
    // so the rates that are not in now never come
    publish_ready(!realtime);
  };

  if (!realtime) {
    for (int k = 0; k <= steps; ++k) {
      inject(k * h);
      qtm.release(1);
      const double deadline = monotonic_s() + std::max(ctx.options.lockstep_timeout_s, k == 0 ? ctx.options.start_timeout_s : 0.0);
      while (next_cycle <= k) {  // the frame of k reached coop-mocap and came back
        if (ctx.stop_received(&stop_reason)) break;
        if (stop_requested()) return ExitCode::participant_failed;
        if (monotonic_s() > deadline) throw Error("coop-sim: the motion capture's frame of cycle " + std::to_string(k) + " did not come back");
        take_frames();
        if (next_cycle > k) break;
        waitset.wait(0.05);
      }
      if (!stop_reason.empty() || k == steps) break;
      // every actuator has put its command of k on the wire (or the lock-step timeout passed)
      const double cmd_deadline = monotonic_s() + (k == 0 ? std::max(ctx.options.start_timeout_s, ctx.options.lockstep_timeout_s) : ctx.options.lockstep_timeout_s);
      for (;;) {
        take_actuators();
        bool all = true;
        for (std::size_t i = 0; i < robots.size(); ++i) all = all && applied_any[i] && applied_cycle[i] >= static_cast<std::uint32_t>(k);
        if (all) break;
        if (ctx.stop_received(&stop_reason)) break;
        if (stop_requested()) return ExitCode::participant_failed;
        if (monotonic_s() > cmd_deadline) {
          ++ctx.deadline_misses;
          spdlog::warn("coop-sim: cycle {}: not every actuator applied its command within the lock-step timeout", k);
          break;
        }
        waitset.wait(0.05);
      }
      if (!stop_reason.empty()) break;
      for (auto& r : robots) r->advance(h);
    }
  } else {
    for (;;) {
      if (first_frame) inject(monotonic_s() - start);
      take_frames();
      if (next_cycle > steps || newest_frame_cycle >= steps) break;
      if (ctx.stop_received(&stop_reason)) break;
      if (stop_requested()) return ExitCode::participant_failed;
      waitset.wait(0.02);
    }
  }
  if (stop_reason.empty() || stop_reason == "finished") {
    const double flush_deadline = monotonic_s() + std::min(2.0, ctx.options.lockstep_timeout_s);  // the last cycle's rates
    while (next_cycle <= steps && monotonic_s() < flush_deadline) {
      take_actuators();
      publish_ready(false);
      waitset.wait(0.02);
    }
    publish_ready(true);
    write_stop(ctx.stop_writer, kSimName, static_cast<std::uint32_t>(steps), "finished");
    dds_wait_for_acks(ctx.stop_writer.handle(), DDS_SECS(2));
    dds_wait_for_acks(state_writer.handle(), DDS_SECS(2));
    return ExitCode::ok;
  }
  publish_ready(true);  // the cycles whose frames came before the Stop
  // a Stop: the world runs on until every robot is at rest (SimulatedRobot::at_rest), for at most 1 s; when
  // each came to rest is its own devices' record (last_motion_s), not when this loop looked: on a loaded host
  // (the sanitizers' build, the other participants' exits) the look came up to 70 ms late (measured)
  stop_at = monotonic_s();
  std::vector<double> robot_stop_at;
  for (auto& r : robots) robot_stop_at.push_back(r->clock_s());
  spdlog::warn("coop-sim: Stop: {}; watching the robots come to rest", stop_reason);
  std::vector<double> at_rest(robots.size(), -1.0);
  for (double t = 0; t <= 1.0 + 1e-9; t += 0.005) {
    if (realtime) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    } else {
      for (auto& r : robots) r->advance(0.005);
    }
    bool all = true;
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const bool rest = drivers::SimulatedRobot::at_rest(robots[i]->rates());
      at_rest[i] = rest ? std::max(0.0, robots[i]->last_motion_s() - robot_stop_at[i]) : -1.0;
      all = all && rest;
    }
    if (all && robots.front()->clock_s() - robot_stop_at.front() > 0.3) break;
  }
  nlohmann::json out;
  out["stop_reason"] = stop_reason;
  out["fault"] = fault.kind;
  out["fault_to_stop_s"] = injected ? stop_at - injected_at : -1.0;
  out["at_rest_after_stop_s"] = at_rest;
  out["sampling_time_s"] = h;
  write_text_file(o.dir + "/devices.json", out.dump(2) + "\n");
  for (std::size_t i = 0; i < robots.size(); ++i)
    spdlog::warn("coop-sim: robot {} at rest {:.3f} s after the Stop", sc.agents[i].id, at_rest[i]);
  return ExitCode::participant_failed;
}

}  // namespace coop::sim_devices
