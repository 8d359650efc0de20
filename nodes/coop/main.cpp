// coop: the user's command (README, docs/architecture.md). Exit status (coop::ExitCode): 0 ok, 1 task failed, 2 bad input, 3 participant or
// middleware failure.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <string>
#include <vector>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "coop/core/files.hpp"
#include "coop/core/limits.hpp"
#include "coop/core/names.hpp"
#include "coop/report/report.hpp"
#include "coop/dds/node.hpp"
#include "device_files.hpp"
#include "echo.hpp"
#include "dds_run.hpp"
#include "record.hpp"
#include "run_files.hpp"
#include "coop/run/recorder.hpp"
#include "coop/scenario/scenario.hpp"
#include "coop/service/cpu_variant.hpp"
#include "coop/sim/inproc_run.hpp"

namespace {

using coop::ExitCode;
constexpr int kExitOk = coop::code(ExitCode::ok);
constexpr int kExitTaskFailed = coop::code(ExitCode::task_failed);
constexpr int kExitBadInput = coop::code(ExitCode::bad_input);
constexpr int kExitParticipantFailed = coop::code(ExitCode::participant_failed);
constexpr int kExitOutputFailed = coop::code(ExitCode::output_failed);

struct RunOptions {
  std::string scenario;
  std::string out_dir;
  std::string transport = "dds";
  int domain = -1;  // -1: chosen from the process id
  double plan_wait_s = -1.0;
  double lockstep_timeout_s = 10.0;
  double inject_leader_plan_delay_s = 0.0;
  double inject_recorder_stall_s = 0.0;
  bool quiet = false;
  bool report = true;
  int horizon = 0;  // 0: the scenario's
  std::string devices;  // empty: the scenario's simulation.devices
  std::string inject_device_fault;
  int inject_controller_silence = -1;
  std::string security_dir;  // DDS Security's PKI (deploy/security/make-pki.sh); empty: off
  bool secure = false;       // make a fresh PKI in OUT/security for this run
};

std::string default_out_dir(const std::string& name) { return coop::run_files::timestamped_dir("runs", name); }

// deploy/security/make-pki.sh: installed in share/coop/security beside bin/, or in the source tree of this build
std::string make_pki_script() {
  namespace fs = std::filesystem;
  const fs::path bin = coop::service::program_dir();
  for (const fs::path& p : {bin / "../share/coop/security/make-pki.sh", fs::path(COOP_SOURCE_DIR "/deploy/security/make-pki.sh")})
    if (fs::exists(p)) return fs::canonical(p).string();
  return "";
}

// One updating line on a terminal, a plain line per simulated second otherwise, nothing when quiet.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) == 1) {}
  void operator()(const coop::sim::Progress& p) {
    if (quiet_) return;
    const double eta = p.sim_time_s > 0 ? p.wall_time_s * (p.duration_s - p.sim_time_s) / p.sim_time_s : 0.0;
    char line[160];
    std::snprintf(line, sizeof line, "t = %6.2f / %.2f s   object error %.4f m   last solve %6.2f ms   ETA %.1f s",
                  p.sim_time_s, p.duration_s, p.object_error_m, p.last_solve_ms, eta);
    if (tty_) {
      std::fprintf(stderr, "\r%s", line);
    } else if (std::floor(p.sim_time_s + 1e-9) > last_whole_second_) {
      last_whole_second_ = std::floor(p.sim_time_s + 1e-9);
      std::fprintf(stderr, "%s\n", line);
    }
  }
  void finish() {
    if (!quiet_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_, tty_;
  double last_whole_second_ = 0.0;
};

int run(const RunOptions& options) {
  coop::scenario::Scenario sc;
  try {
    sc = coop::scenario::load_scenario(options.scenario);
  } catch (const coop::config::FileError& e) {
    for (const auto& p : e.problems()) std::cerr << p.to_string() << "\n";
    return kExitBadInput;
  }
  if (options.horizon > 0) sc.horizon = options.horizon;
  const bool devices = options.devices.empty() ? sc.simulation.devices == coop::scenario::Devices::simulated : options.devices == "simulated";
  if (devices && options.transport == "inproc") {
    std::cerr << "coop run: " << options.scenario << ": simulated devices run over DDS only (--transport dds): each robot's "
              << "coop-actuator and the motion capture are processes\n";
    return kExitBadInput;
  }
  if (sc.simulation.clock == coop::scenario::Clock::realtime && options.transport == "inproc") {
    std::cerr << "coop run: " << options.scenario << ": simulation.clock: realtime runs over DDS only "
              << "(--transport dds); the in-process loop is lock-step\n";
    return kExitBadInput;
  }
  if (sc.model == coop::scenario::Model::dynamic && devices) {
    std::cerr << "coop run: " << options.scenario << ": the dynamic model runs in one process or over DDS with the simulated "
              << "plant; through the devices it is not built yet (the robots drive joint rates: the torque loop on the "
              << "actuators is not there)\n";
    return kExitBadInput;
  }
  const std::string out = options.out_dir.empty() ? default_out_dir(sc.name) : options.out_dir;
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::cerr << "coop run: cannot create " << out << ": " << ec.message() << "\n";
    return kExitBadInput;
  }
  std::string security_dir = options.security_dir;
  if ((options.secure || !security_dir.empty()) && options.transport == "inproc") {
    std::cerr << "coop run: DDS Security is for the participants over DDS (--transport dds)\n";
    return kExitBadInput;
  }
  if (options.secure) {  // a PKI of this run's own: its CAs, an identity for each participant, their grants
    security_dir = out + "/security";
    std::string robots;
    for (const auto& a : sc.agents) robots += " " + std::to_string(a.id);
    const std::string script = make_pki_script();
    if (script.empty()) {
      std::cerr << "coop run --secure: make-pki.sh is neither in " COOP_SOURCE_DIR "/deploy/security nor next to coop's share/\n";
      return kExitBadInput;
    }
    const std::string command = "'" + script + "' '" + security_dir + "'" + robots + " > '" + out + "/security.log' 2>&1";
    if (out.find('\'') != std::string::npos || std::system(command.c_str()) != 0) {
      std::cerr << "coop run --secure: making the PKI failed (" << out << "/security.log)\n";
      return kExitBadInput;
    }
  }
  coop::run::Recorder recorder(sc);
  ProgressPrinter printer(options.quiet);
  coop::sim::InprocResult result;
  std::string participant_failure, failure_log_tail;
  try {
    if (options.transport == "dds") {
      coop::dds_run::Options o;
      o.scenario_path = options.scenario;
      o.out_dir = out;
      o.bin_dir = coop::service::program_dir();
      o.domain = static_cast<std::uint32_t>(options.domain >= 0 ? options.domain : 1 + getpid() % 200);
      o.plan_wait_s = options.plan_wait_s;
      o.lockstep_timeout_s = options.lockstep_timeout_s;
      o.inject_leader_plan_delay_s = options.inject_leader_plan_delay_s;
      o.inject_recorder_stall_s = options.inject_recorder_stall_s;
      o.devices = options.devices.empty() ? sc.simulation.devices == coop::scenario::Devices::simulated : options.devices == "simulated";
      o.inject_device_fault = options.inject_device_fault;
      o.inject_controller_silence = options.inject_controller_silence;
      o.security_dir = security_dir;
      const auto r = coop::dds_run::run(sc, o, recorder, [&](const coop::sim::Progress& p) { printer(p); });
      result.summary = r.summary;
      participant_failure = r.failure;
      failure_log_tail = r.failure_log_tail;
      if (r.exit_code != 0 && participant_failure.empty()) participant_failure = "a participant failed";
    } else {
      result = coop::sim::run_inproc(sc, recorder, [&](const coop::sim::Progress& p) { printer(p); });
    }
  } catch (const std::exception& e) {
    printer.finish();
    std::cerr << "coop run: " << e.what() << "\n";
    return kExitParticipantFailed;
  }
  printer.finish();
  const coop::run::Summary& s = result.summary;
  try {  // a run whose record cannot be written has not produced what it was run for
    coop::run_files::write(out, s, recorder, options.scenario, options.report);
  } catch (const std::exception& e) {
    std::cerr << "coop run: " << e.what() << "\n";
    return kExitOutputFailed;
  }
  const auto failures = s.failures();
  if (!options.quiet) {
    coop::run_files::print(s, out, options.report);
  } else if (!failures.empty()) {  // quiet prints nothing while running, but a failed task still says why
    for (const auto& f : failures) std::cerr << "coop run: " << sc.name << ": failed: " << f << " (" << out << "/summary.json)\n";
  }
  if (!participant_failure.empty()) {
    std::cerr << "coop run: " << participant_failure << "\n";
    if (!failure_log_tail.empty()) std::cerr << "  the end of its log:\n" << failure_log_tail;
    return kExitParticipantFailed;
  }
  return failures.empty() ? kExitOk : kExitTaskFailed;
}

int validate(const std::vector<std::string>& files) {
  bool all_valid = true;
  for (const auto& file : files) {
    const auto problems = coop::scenario::validate_scenario_file(file);
    if (problems.empty()) {
      std::cout << "OK " << file << "\n";
      continue;
    }
    all_valid = false;
    for (const auto& p : problems) std::cerr << p.to_string() << "\n";
  }
  return all_valid ? kExitOk : kExitBadInput;
}

/// An operator's one sample (a re-arm, an e-stop) on `domain` as the identity coop: sent once the readers there
/// have matched (at least one within 3 s, then none new for 0.25 s: every participant hears it at once) and
/// acknowledged (within 2 s); false, saying so, when no `reader_kind` is there.
template <class T>
bool publish_once(int domain, const std::string& security_dir, const coop::dds::Topic<T>& (coop::dds::Topics::*topic)() const,
                  void (*qos)(const coop::dds::Qos&), const T& sample, const std::string& command, const std::string& reader_kind) {
  coop::dds::Participant participant(static_cast<dds_domainid_t>(domain), coop::dds::Security::in(security_dir, coop::kRecorderName));
  const coop::dds::Topics topics(participant);
  auto writer = coop::dds::make_writer(participant, (topics.*topic)(), qos);
  const double deadline = coop::dds::monotonic_s() + 3.0;
  int matched = 0;
  double settled_at = 0.0;  // when the count last changed
  while (coop::dds::monotonic_s() < deadline) {
    const int now = coop::dds::matched_subscriptions(writer.handle());
    if (now != matched) matched = now, settled_at = coop::dds::monotonic_s();
    if (matched > 0 && coop::dds::monotonic_s() > settled_at + 0.25) break;
    usleep(10000);
  }
  if (matched < 1) {
    std::cerr << command << ": no " << reader_kind << " on domain " << domain << " within 3 s\n";
    return false;
  }
  writer.write(sample);
  dds_wait_for_acks(writer.handle(), DDS_SECS(2));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  coop::service::exec_cpu_variant(argv);
  CLI::App app{"coop: a team of mobile manipulators carrying one rigidly grasped object under NMPC"};
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log debug messages");
  app.set_version_flag("--version", std::string("coop " COOP_VERSION " (") + coop::service::cpu_variant() + " build)",
                       "print the version and the CPU build that runs (baseline, or the variant this CPU runs)");

  std::vector<std::string> files;
  CLI::App* validate_cmd = app.add_subcommand("validate", "check scenario files without running them: prints OK per "
                                                          "valid file, else every problem; exit 0 when all are valid, 2 otherwise");
  validate_cmd->add_option("SCENARIO", files, "scenario files (YAML)")->required();

  RunOptions run_options;
  CLI::App* run_cmd = app.add_subcommand("run", "run a scenario with simulated participants and write DIR/summary.json "
                                                "and DIR/trajectory.csv; exit 0 converged with no collision and no bound "
                                                "violation, 1 task failed, 2 bad input, 3 participant failure");
  run_cmd->add_option("SCENARIO", run_options.scenario, "scenario file (YAML)")->required();
  run_cmd->add_option("--out", run_options.out_dir, "output folder (default runs/<name>-<timestamp>)");
  run_cmd->add_option("--transport", run_options.transport,
                      "dds (default): every participant its own DDS process on a private domain, on the loopback "
                      "interface; inproc: controllers and plant in this process")
      ->check(CLI::IsMember({"inproc", "dds"}));
  run_cmd->add_flag("-q,--quiet", run_options.quiet, "print nothing while running (a failed task still names its failures)");
  run_cmd->add_option("--domain", run_options.domain, "DDS domain id (default: chosen from the process id)")
      ->check(CLI::Range(0, 232));
  run_cmd->add_option("--plan-wait", run_options.plan_wait_s,
                      "dds: s a follower waits for the plans of a cycle before it falls back to the newest one shifted");
  run_cmd->add_option("--lockstep-timeout", run_options.lockstep_timeout_s,
                      "dds: s the sim waits for a cycle's commands (a missing one holds the robot still: a deadline miss)")
      ->check(CLI::PositiveNumber);
  run_cmd->add_option("--inject-leader-plan-delay", run_options.inject_leader_plan_delay_s,
                      "dds, fault injection: the leader publishes its plan this many s late every 10th cycle");
  run_cmd->add_option("--inject-recorder-stall", run_options.inject_recorder_stall_s,
                      "dds, fault injection: coop stops taking samples for this many s at cycle 10 (a starved recorder)")
      ->check(CLI::Range(0.0, 60.0));
  run_cmd->add_option("--devices", run_options.devices,
                      "simulated: through the robots' real drivers and simulated hardware (coop-actuator per robot over "
                      "ptys, coop-mocap from a QTM server); none: the plant alone (default: the scenario's simulation.devices)")
      ->check(CLI::IsMember({"none", "simulated"}));
  run_cmd->add_option("--inject-device-fault", run_options.inject_device_fault,
                      "--devices simulated, fault injection: KIND@SECONDS on the first robot (servo-overload, arm-unplug, "
                      "base-reboot, mocap-stall, untracked)");
  run_cmd->add_option("--inject-controller-silence", run_options.inject_controller_silence,
                      "dds, fault injection: the controllers send no command from this cycle on (they stay alive)")
      ->check(CLI::NonNegativeNumber);
  run_cmd->add_flag("!--no-report", run_options.report, "do not write figures/ and report.html");
  run_cmd->add_option("--security-dir", run_options.security_dir,
                      "dds: DDS Security for every participant with the PKI deploy/security/make-pki.sh made there "
                      "(default $COOP_SECURITY_DIR; docs/security.md)")
      ->envname("COOP_SECURITY_DIR");
  run_cmd->add_flag("--secure", run_options.secure,
                    "dds: DDS Security with a fresh PKI made for this run in OUT/security (its CAs, an identity per "
                    "participant, each granted its topics)");
  run_cmd->add_option("--horizon", run_options.horizon, "override the scenario's horizon (steps)")->check(CLI::Range(1, coop::limits::kMaxHorizon));

  coop::record::Options record_options;
  CLI::App* record_cmd = app.add_subcommand(
      "record", "record a run that a deployment's participants make (the coop-recorder unit) into RUNS_DIR/<name>-<time>/, "
                "as coop run writes it; exit 0 converged, 1 task failed, 2 bad input, 3 the team stopped or no run came");
  record_cmd->add_option("--scenario", record_options.scenario_path, "the mission's scenario file (YAML)")->required();
  record_cmd->add_option("--domain", record_options.domain, "the mission's DDS domain id (the profile from CYCLONEDDS_URI)")
      ->required()->check(CLI::Range(0, 232));
  record_cmd->add_option("--runs-dir", record_options.runs_dir, "where the run's folder goes (default runs)");
  record_cmd->add_option("--start-timeout", record_options.start_timeout_s, "s to wait for the run's first sample")->check(CLI::PositiveNumber);
  record_cmd->add_option("--lockstep-timeout", record_options.lockstep_timeout_s, "s a cycle may take at most")->check(CLI::PositiveNumber);
  record_cmd->add_flag("!--no-report", record_options.report, "do not write figures/ and report.html");
  record_cmd->add_option("--security-dir", record_options.security_dir,
                         "DDS Security with the deployment's PKI (identity coop; default $COOP_SECURITY_DIR)")
      ->envname("COOP_SECURITY_DIR");

  std::string devices_scenario, devices_dir, devices_host;
  CLI::App* devices_cmd = app.add_subcommand(
      "simulated-devices", "write the configuration files of a deployment through simulated devices on another host "
                           "(docs/deploy.md): DIR/robot-<id>.yaml for each robot's coop-actuator, its arm and base board "
                           "behind tcp://HOST:4<id>1 and 4<id>2, and DIR/mocap.yaml (the QTM server at HOST:22223) for "
                           "coop-mocap; the host runs coop-sim --devices-dir DIR --qtm-port 22223");
  devices_cmd->add_option("--scenario", devices_scenario, "the mission's scenario file (YAML)")->required();
  devices_cmd->add_option("--dir", devices_dir, "where the files go")->required();
  devices_cmd->add_option("--host", devices_host, "the host of coop-sim (a name or an address)")->required();

  std::string report_dir;
  CLI::App* report_cmd = app.add_subcommand("report", "write RUN_DIR/figures/*.svg and RUN_DIR/report.html for a recorded run");
  report_cmd->add_option("RUN_DIR", report_dir, "a folder written by coop run")->required()->check(CLI::ExistingDirectory);
  std::vector<std::string> compare_dirs;
  std::string compare_out;
  CLI::App* compare_cmd = app.add_subcommand("compare", "put runs side by side: OUT/compare.html with a table of their "
                                                        "summaries and overlaid plots");
  compare_cmd->add_option("RUN_DIR", compare_dirs, "folders written by coop run")->required()->check(CLI::ExistingDirectory);
  compare_cmd->add_option("--out", compare_out, "output folder (default runs/compare-<timestamp>)");

  int rearm_domain = -1;
  long rearm_robot = -1;
  std::string rearm_operator;
  CLI::App* rearm_cmd = app.add_subcommand(
      "rearm", "clear a latched e-stop: publish an operator's Rearm to one robot's actuator (or every robot's) on a "
               "domain (the DDS profile from CYCLONEDDS_URI); exit 0 once an actuator has it, 3 if none is there");
  rearm_cmd->add_option("--domain", rearm_domain, "the run's DDS domain id")->required()->check(CLI::Range(0, 232));
  rearm_cmd->add_option("--robot", rearm_robot, "the robot's agent id (default: every robot)")->check(CLI::NonNegativeNumber);
  rearm_cmd->add_option("--operator", rearm_operator, "who re-arms (recorded by the actuators)")->required();
  std::string rearm_security_dir;
  rearm_cmd->add_option("--security-dir", rearm_security_dir, "DDS Security with the deployment's PKI (identity coop; default "
                                                              "$COOP_SECURITY_DIR)")
      ->envname("COOP_SECURITY_DIR");

  coop::echo::Options echo_options;
  CLI::App* echo_cmd = app.add_subcommand(
      "echo", "print a domain's samples as JSON lines, one per sample: {topic, sample: the IDL's fields}; with --scenario "
              "each is also checked as the participants check it (valid, or dropped: why); the DDS profile from CYCLONEDDS_URI");
  echo_cmd->add_option("--domain", echo_options.domain, "the DDS domain id")->required()->check(CLI::Range(0, 232));
  echo_cmd->add_option("TOPIC", echo_options.topics, "coop_AgentState, coop_TrueState, coop_AgentCommand, ... (default: every topic)");
  echo_cmd->add_option("--seconds", echo_options.seconds, "end after this long (default: at SIGINT / SIGTERM)")->check(CLI::PositiveNumber);
  echo_cmd->add_option("--count", echo_options.count, "end after this many samples")->check(CLI::PositiveNumber);
  echo_cmd->add_option("--scenario", echo_options.scenario_path, "check each sample against this mission's scenario file");
  echo_cmd->add_option("--security-dir", echo_options.security_dir, "DDS Security with the deployment's PKI (identity coop; default "
                                                                    "$COOP_SECURITY_DIR)")
      ->envname("COOP_SECURITY_DIR");

  int stop_domain = -1;
  std::string stop_operator, stop_reason = "operator e-stop", stop_security_dir;
  CLI::App* stop_cmd = app.add_subcommand(
      "stop", "an operator's e-stop: publish a Stop (source operator:NAME) that stops the whole team on a domain (the DDS "
              "profile from CYCLONEDDS_URI); exit 0 once a participant has it, 3 if none is there");
  stop_cmd->add_option("--domain", stop_domain, "the run's DDS domain id")->required()->check(CLI::Range(0, 232));
  stop_cmd->add_option("--operator", stop_operator, "who stops the team (in the Stop's source)")->required();
  stop_cmd->add_option("--reason", stop_reason, "why (default: operator e-stop)");
  stop_cmd->add_option("--security-dir", stop_security_dir, "DDS Security with the deployment's PKI (identity coop; default "
                                                            "$COOP_SECURITY_DIR)")
      ->envname("COOP_SECURITY_DIR");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info);
  try {
    if (validate_cmd->parsed()) return validate(files);
    if (run_cmd->parsed()) return run(run_options);
    if (record_cmd->parsed()) return coop::record::record(record_options);
    if (devices_cmd->parsed()) {
      const auto sc = coop::scenario::load_scenario(devices_scenario);
      std::filesystem::create_directories(devices_dir);
      coop::device_files::write_robot_configs(sc, devices_dir, devices_host);
      coop::write_text_file(devices_dir + "/mocap.yaml", coop::device_files::mocap_config(sc, devices_host, coop::device_files::kQtmPort));
      std::printf("%s: robot-<id>.yaml for %zu robots and mocap.yaml (devices on %s)\n", devices_dir.c_str(), sc.agents.size(),
                  devices_host.c_str());
      return kExitOk;
    }
    if (report_cmd->parsed()) {
      const auto r = coop::report::write_report(report_dir);
      std::printf("%s (%zu figures)\n", r.html_path.c_str(), r.figure_paths.size());
      return kExitOk;
    }
    if (rearm_cmd->parsed()) {
      coop_Rearm r{};
      r.agent_id = rearm_robot < 0 ? coop::dds::kEveryRobot : static_cast<std::uint32_t>(rearm_robot);
      coop::dds::copy_string(r.operator_name, rearm_operator);
      const bool sent = publish_once(rearm_domain, rearm_security_dir, &coop::dds::Topics::rearm, coop::dds::qos::rearm, r,
                                     "coop rearm", "actuator");
      if (sent)
        std::printf("re-arm sent to %s by %s\n", rearm_robot < 0 ? "every robot" : ("robot " + std::to_string(rearm_robot)).c_str(),
                    rearm_operator.c_str());
      return sent ? kExitOk : kExitParticipantFailed;
    }
    if (echo_cmd->parsed()) return coop::echo::echo(echo_options);
    if (stop_cmd->parsed()) {
      const std::string source = coop::operator_stop_source(stop_operator);
      if (stop_operator.empty() || source.size() >= sizeof(coop_Stop::source) || stop_reason.empty() ||
          stop_reason.size() >= sizeof(coop_Stop::reason)) {
        std::cerr << "coop stop: --operator must be 1.." << sizeof(coop_Stop::source) - 1 - coop::kOperatorSourcePrefix.size()
                  << " characters and --reason 1.." << sizeof(coop_Stop::reason) - 1 << "\n";
        return kExitBadInput;
      }
      coop_Stop stop{};
      coop::dds::copy_string(stop.source, source);
      coop::dds::copy_string(stop.reason, stop_reason);
      const bool sent = publish_once(stop_domain, stop_security_dir, &coop::dds::Topics::stop, coop::dds::qos::stop, stop, "coop stop",
                                     "participant");
      if (sent) std::printf("Stop sent by %s: %s\n", source.c_str(), stop_reason.c_str());
      return sent ? kExitOk : kExitParticipantFailed;
    }
    if (compare_cmd->parsed()) {
      const auto r = coop::report::write_comparison(compare_dirs, compare_out.empty() ? default_out_dir("compare") : compare_out);
      std::printf("%s (%zu figures)\n", r.html_path.c_str(), r.figure_paths.size());
      return kExitOk;
    }
  } catch (const std::exception& e) {
    spdlog::error("coop: {}", e.what());
    return kExitBadInput;
  }
  return kExitBadInput;
}
