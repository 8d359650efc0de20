// coop-mocap: the motion capture as a DDS participant, and the cycle clock of a run through the devices. It
// connects to QTM (drivers::QtmClient), checks the configured bodies are QTM's 6DOF bodies, reports READY,
// and once every controller and every actuator of the scenario is READY it publishes one MocapFrame per
// sampling period: the first frame after the start is cycle 0 (its number first_frame), cycle k the first
// frame numbered first_frame + k * frames_per_period or later (a lost frame moves the cycle to the next
// one; a stall skips cycles, never repeats one). An untracked body goes out as untracked, never as its last
// pose. A stall is waited out (the actuators judge their poses' age); a lost connection publishes a Stop.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include "coop/core/names.hpp"
#include "coop/dds/node.hpp"
#include "coop/drivers/robot_config.hpp"

using namespace coop;
using namespace coop::dds;

namespace {

BodySample body_sample(const std::string& name, const drivers::qtm::Body& b, bool row_major) {
  BodySample s;
  s.name = name;
  s.tracked = b.tracked;
  if (!b.tracked) return s;
  for (int k = 0; k < 3; ++k) s.position_m(k) = b.position_m[k];
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) s.rotation(r, c) = b.rotation[3 * c + r];  // column-major, as QTM is read by default
  if (row_major) s.rotation.transposeInPlace();  // qtm.rotation: row-major
  return s;
}

ExitCode run_mocap(NodeContext& ctx, const drivers::MocapConfig& config) {
  const auto& sc = ctx.scenario;
  const double frames_per_period_real = config.qtm.frequency_hz * sc.sampling_time_s;
  const long frames_per_period = std::lround(frames_per_period_real);
  if (frames_per_period < 1 || std::abs(frames_per_period_real - static_cast<double>(frames_per_period)) > 1e-6)
    throw Error("coop-mocap: qtm.frequency " + std::to_string(config.qtm.frequency_hz) +
                " Hz is not a whole multiple of the sampling rate (sampling time " + std::to_string(sc.sampling_time_s) + " s)");
  drivers::QtmClient qtm(config.qtm);
  std::string why;
  const double connect_deadline = monotonic_s() + ctx.options.start_timeout_s;
  while (!qtm.connect(&why)) {
    if (stop_requested() || monotonic_s() > connect_deadline) throw Error("coop-mocap: " + why);
    spdlog::warn("coop-mocap: {}; trying again", why);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  std::vector<int> index;  // configured body -> its place in QTM's frames
  for (const auto& name : config.bodies) {
    const auto& known = qtm.body_names();
    const auto at = std::find(known.begin(), known.end(), name);
    if (at == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw Error("coop-mocap: body '" + name + "' is not a 6DOF body of QTM (it has: " + list + ")");
    }
    index.push_back(static_cast<int>(at - known.begin()));
  }
  spdlog::info("coop-mocap: QTM {} at {}:{}, {} bodies, {} frames per sampling period", qtm.version(), config.qtm.host,
               config.qtm.port, config.bodies.size(), frames_per_period);
  auto writer = make_writer(ctx.participant, ctx.topics.mocap(), qos::state);
  auto status_reader = make_reader(ctx.participant, ctx.topics.status(), qos::status);
  std::vector<std::string> awaited;  // the run starts when each is READY
  for (const auto& a : sc.agents) {
    awaited.push_back(actuator_name(a.id));
    if (sc.scheme == scenario::Scheme::dnmpc) awaited.push_back(participant_name(a.id));
  }
  if (sc.scheme == scenario::Scheme::cnmpc) awaited.push_back(kCnmpcName);
  std::map<std::string, coop_Lifecycle> lifecycle;
  // while waiting, frames are read and dropped (the stream must not back up)
  ctx.wait_until_matched(
      [&] {
        std::string ignored;
        (void)qtm.next_frame(0.0, &ignored);
        return matched_subscriptions(writer.handle()) >= static_cast<int>(sc.agents.size());
      },
      "the actuators' readers");
  const double start_deadline = monotonic_s() + ctx.options.start_timeout_s;
  for (;;) {
    status_reader.take_each_with_info([&](const coop_ParticipantStatus& s, const dds_sample_info_t& info) {
      if (ctx.checker.status(s, participant_of(status_reader.handle(), info.publication_handle))) lifecycle[text(s.name)] = s.state;
    });
    bool all = true;
    for (const auto& a : awaited) all = all && lifecycle.count(a) && lifecycle[a] >= coop_LIFECYCLE_READY;
    if (all) break;
    if (stop_requested() || ctx.stop_received()) return ExitCode::participant_failed;
    if (monotonic_s() > start_deadline) throw Error("coop-mocap: not every controller and actuator became READY in time");
    std::string ignored;
    (void)qtm.next_frame(0.01, &ignored);
  }
  ctx.report(coop_LIFECYCLE_RUNNING, 0);
  std::optional<std::uint32_t> first;
  std::optional<std::uint32_t> last_cycle;
  for (;;) {
    std::string reason;
    if (ctx.stop_received(&reason)) return reason == "finished" ? ExitCode::ok : ExitCode::participant_failed;
    if (stop_requested()) return ExitCode::participant_failed;
    const auto frame = qtm.next_frame(0.02, &why);
    if (!frame) {
      if (qtm.failed()) {
        // a run that finished may close the capture first (a simulated one): its Stop says so
        if (ctx.stop_received(&reason)) return reason == "finished" ? ExitCode::ok : ExitCode::participant_failed;
        spdlog::error("coop-mocap: {}: stopping the team", why);
        write_stop(ctx.stop_writer, kMocapName, last_cycle.value_or(0), "mocap: " + why);
        dds_wait_for_acks(ctx.stop_writer.handle(), ctx.ack_timeout());
        return ExitCode::participant_failed;
      }
      continue;  // a stall: the actuators judge their poses' age
    }
    if (!first) first = frame->frame_number;
    if (frame->frame_number < *first) continue;
    const auto cycle = static_cast<std::uint32_t>((frame->frame_number - *first) / static_cast<std::uint32_t>(frames_per_period));
    if (last_cycle && cycle <= *last_cycle) continue;  // not the first frame of its period
    if (last_cycle && cycle > *last_cycle + 1)
      spdlog::warn("coop-mocap: cycles {} to {} had no frame (stream stalled or frames lost)", *last_cycle + 1, cycle - 1);
    MocapSample out;
    out.cycle = cycle;
    out.frame_number = frame->frame_number;
    out.first_frame = *first;
    out.frames_per_cycle = static_cast<std::uint32_t>(frames_per_period);
    out.stamp_s = monotonic_s();
    for (std::size_t b = 0; b < config.bodies.size(); ++b)
      out.bodies.push_back(body_sample(config.bodies[b], frame->bodies[static_cast<std::size_t>(index[b])], config.rotation_row_major));
    write_mocap(writer, out);
    last_cycle = cycle;
    ctx.last_cycle = cycle;
    if (cycle % 50 == 0) ctx.report(coop_LIFECYCLE_RUNNING, cycle, "dropped frames " + std::to_string(qtm.tracker().dropped_frames()));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coop-mocap: the motion capture (Qualisys QTM) as a DDS participant: one frame of bodies per sampling period"};
  NodeOptions options;
  add_common_options(app, options);
  std::string config_path;
  app.add_option("--config", config_path, "the motion-capture configuration file (QTM server, bodies)")->required();
  if (const int code = parse_command_line(app, argc, argv); code >= 0) return code;
  const auto config = load_configuration("coop-mocap", config_path, [](const std::string& f) { return drivers::load_mocap_config(f); });
  if (!config) return code(ExitCode::bad_input);
  return run_node(kMocapName, options, [&](NodeContext& ctx) { return run_mocap(ctx, *config); });
}
