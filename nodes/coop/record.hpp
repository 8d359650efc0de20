#pragma once
// `coop record`: the recorder of a deployment (the coop-recorder unit). It joins the mission's domain, tells the
// service manager READY once its readers exist (the simulated plant waits for it before its first cycle), records
// the run the participants make to RUNS_DIR/<name>-<date>-<time>/ (the folder `coop run` writes) and ends with the
// run: exit 0 converged, 1 task failed, 2 bad input, 3 the team stopped or no run came, 4 its files not written.
#include <string>

namespace coop::record {

struct Options {
  std::string scenario_path;
  int domain = 0;
  std::string runs_dir = "runs";
  double start_timeout_s = 120.0;    ///< for the run's first sample
  double lockstep_timeout_s = 10.0;  ///< the longest a cycle may take (bounds the run)
  bool report = true;
  std::string security_dir;  ///< DDS Security (identity "coop"); empty: off
};

int record(const Options& options);

}  // namespace coop::record
