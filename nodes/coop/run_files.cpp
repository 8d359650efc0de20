#include "run_files.hpp"

#include <sys/resource.h>

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "coop/core/error.hpp"
#include "coop/core/files.hpp"
#include "coop/report/report.hpp"

namespace coop::run_files {

std::string timestamped_dir(const std::string& parent, const std::string& name) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  std::ostringstream s;
  s << parent << "/" << name << "-" << std::put_time(&tm, "%Y%m%d-%H%M%S");
  return s.str();
}

void write(const std::string& dir, const run::Summary& summary, const run::Recorder& recorder, const std::string& scenario_path,
           bool report) {
  run::Summary s = summary;
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) == 0) s.peak_memory_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;
  write_text_file(dir + "/summary.json", s.to_json());
  recorder.write_csv(dir + "/trajectory.csv");
  std::error_code ec;
  std::filesystem::copy_file(scenario_path, dir + "/scenario.yaml", std::filesystem::copy_options::overwrite_existing, ec);
  if (ec) throw Error("cannot copy the scenario to " + dir + "/scenario.yaml: " + ec.message());
  if (report) report::write_report(dir);
}

void print(const run::Summary& s, const std::string& dir, bool report) {
  const auto failures = s.failures();
  std::printf("%s (%s %s, %d agents, %s): %s\n", s.scenario.c_str(), s.model.c_str(), s.scheme.c_str(), s.agents, s.transport.c_str(),
              failures.empty() ? "converged" : "FAILED");
  if (s.converged) std::printf("  converged at %.1f s", s.converged_at_s);
  std::printf("  final object error %.2e m / %.2e rad, min clearance %.2e m (%.2e m between samples), max grasp error %.2e m\n",
              s.final_error_position_m, s.final_error_angle_rad, s.min_obstacle_clearance_m, s.min_obstacle_clearance_between_samples_m,
              s.max_grasp_error_position_m);
  for (const auto& [name, st] : s.solve_time_ms)
    std::printf("  %s solve: median %.2f ms, p90 %.2f ms, max %.2f ms\n", name.c_str(), st.median, st.p90, st.max);
  std::printf("  %d steps in %.2f s of wall time; fallbacks %d, solver failures %d%s\n", s.steps, s.wall_time_s, s.fallbacks,
              s.solver_failures, s.recoveries > 0 ? (", recoveries " + std::to_string(s.recoveries)).c_str() : "");
  for (const auto& f : failures) std::printf("  failed: %s\n", f.c_str());
  std::printf("  results in %s%s\n", dir.c_str(), report ? " (report.html)" : "");
  std::fflush(stdout);
}

}  // namespace coop::run_files
