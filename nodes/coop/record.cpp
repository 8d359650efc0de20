#include "record.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>
#include <optional>

#include "coop/config/yaml_file.hpp"
#include "coop/core/names.hpp"
#include "coop/dds/messages.hpp"
#include "coop/policy/service_watchdog.hpp"
#include "coop/scenario/scenario.hpp"
#include "coop/service/journal_log.hpp"
#include "coop/service/systemd_notify.hpp"
#include "run_files.hpp"
#include "run_record.hpp"

namespace coop::record {

int record(const Options& o) {
  dds::install_stop_signals();
  service::use_journal_format_when_on_journal();
  scenario::Scenario sc;
  try {
    sc = scenario::load_scenario(o.scenario_path);
  } catch (const config::FileError& e) {
    for (const auto& p : e.problems()) std::cerr << p.to_string() << "\n";
    return code(ExitCode::bad_input);
  }
  service::SystemdNotifier notifier;
  try {
    notifier = service::SystemdNotifier::from_environment();
  } catch (const std::exception& e) {
    spdlog::error("coop record: {}", e.what());
    return code(ExitCode::bad_input);
  }
  policy::ServiceWatchdog watchdog(notifier.watchdog_interval_s());
  auto loop_turned = [&] {
    const double now = dds::monotonic_s();
    watchdog.progress(now);
    if (watchdog.ping_due(now) && !notifier.watchdog()) spdlog::warn("coop record: service watchdog: {}", notifier.last_error());
  };

  const double start = dds::monotonic_s();
  dds::Participant participant(static_cast<dds_domainid_t>(o.domain), dds::Security::in(o.security_dir, kRecorderName));
  dds::Topics topics(participant);
  run::Recorder recorder(sc);
  dds_run::RunRecord record(sc, dds::scenario_hash(o.scenario_path), participant, topics, recorder, nullptr, start);
  spdlog::info("coop record: waiting for {} on domain {} (scenario {})", sc.name, o.domain, o.scenario_path);
  if (!notifier.ready("recording " + sc.name + " on domain " + std::to_string(o.domain)))
    spdlog::warn("coop record: service manager: {}", notifier.last_error());

  std::string failure;
  const double first_sample_deadline = start + o.start_timeout_s;
  std::optional<double> run_deadline;  // from the first sample: every cycle within the lock-step timeout
  std::optional<double> finished_at;
  std::optional<double> done_at;
  for (;;) {
    loop_turned();
    if (dds::stop_requested()) {
      failure = "interrupted";
      break;
    }
    record.take();
    const double now = dds::monotonic_s();
    if (!record.failure().empty() && failure.empty()) failure = record.failure();
    // every cycle is in, or the team stopped; the sim's last status (its deadline misses, counted to the end)
    // follows by a few ms
    if ((record.done() || !failure.empty()) && !done_at) done_at = now;
    if (done_at && (record.sim_ended() || now > *done_at + 3.0)) break;
    if (record.heard() && !run_deadline) {
      spdlog::info("coop record: {} started", sc.name);
      notifier.status("recording " + sc.name);
      run_deadline = now + 60.0 + sc.steps() * o.lockstep_timeout_s;
    }
    if (!record.heard() && now > first_sample_deadline) {
      failure = "no run of " + sc.name + " came within " + coop::config::format_number(o.start_timeout_s) + " s";
      break;
    }
    if (run_deadline && now > *run_deadline) {
      failure = "the run did not finish in time (cycle " + std::to_string(record.next_cycle()) + " of " + std::to_string(sc.steps()) + ")";
      record.stop_team(failure);
      break;
    }
    // the last cycle's samples follow the "finished" by a few ms; after 3 s a missing one will not come
    if (record.finished() && !finished_at) finished_at = now;
    if (finished_at && now > *finished_at + 3.0) break;
    record.waitset().wait(0.05);
  }
  record.all_ended();
  record.take_final_counts();
  if (!record.heard()) {
    spdlog::error("coop record: {}", failure);
    notifier.stopping(failure);
    return code(ExitCode::participant_failed);
  }
  const run::Summary s = record.summary("dds", dds::monotonic_s() - start, false);
  const std::string dir = run_files::timestamped_dir(o.runs_dir, sc.name);
  try {
    std::filesystem::create_directories(dir);
    run_files::write(dir, s, recorder, o.scenario_path, o.report);
  } catch (const std::exception& e) {
    spdlog::error("coop record: {}", e.what());
    notifier.stopping("the run's files not written");
    return code(ExitCode::output_failed);
  }
  run_files::print(s, dir, o.report);
  const auto failures = s.failures();
  if (!failure.empty()) {
    spdlog::error("coop record: ended: {} (recorded {} of {} cycles in {})", failure, record.next_cycle(), sc.steps() + 1, dir);
    notifier.stopping(failure);
    return code(ExitCode::participant_failed);
  }
  spdlog::info("coop record: ended: {} in {}", failures.empty() ? "converged" : "task failed", dir);
  notifier.stopping(failures.empty() ? "converged" : "task failed");
  return code(failures.empty() ? ExitCode::ok : ExitCode::task_failed);
}

}  // namespace coop::record
