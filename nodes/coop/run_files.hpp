#pragma once
// A recorded run's folder (docs/run-format.md): summary.json, trajectory.csv, scenario.yaml, and figures/ with
// report.html; and the summary's lines on stdout. Shared by `coop run` and `coop record`.
#include <string>

#include "coop/run/recorder.hpp"

namespace coop::run_files {

/// PARENT/<name>-<local date and time>.
std::string timestamped_dir(const std::string& parent, const std::string& name);
/// Writes the run's files into `dir` (which exists). Throws coop::Error naming the file that failed.
void write(const std::string& dir, const run::Summary& summary, const run::Recorder& recorder, const std::string& scenario_path,
           bool report);
/// The summary as lines for a terminal or the journal: the verdict, errors, solve times, failures, where it is.
void print(const run::Summary& summary, const std::string& dir, bool report);

}  // namespace coop::run_files
