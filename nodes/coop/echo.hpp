#pragma once
// `coop echo`: print the samples of a coop domain as JSON lines, like `ros2 topic echo` (docs/dds.md): one line
// per sample, {"topic": ..., "sample": {the IDL's fields by their names}}; with a scenario, each sample is also
// checked as the participants check it ("valid": true, or "dropped": the reason). The interop tests compare its
// lines with a Fast DDS reader's (tests/interop).
#include <string>
#include <vector>

namespace coop::echo {

struct Options {
  int domain = 0;
  std::vector<std::string> topics;  ///< coop_AgentState ...; empty: every topic
  double seconds = 0.0;             ///< 0: until SIGINT / SIGTERM
  long count = 0;                   ///< end after this many samples (0: no limit)
  std::string scenario_path;        ///< check each sample against this mission (empty: print only)
  std::string security_dir;         ///< DDS Security (identity "coop"); empty: off
};

int echo(const Options& options);

}  // namespace coop::echo
