#pragma once
// Runs the built `coop` binary with arguments, as a user's shell would, capturing stdout and stderr.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace coop_test {

struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr
};

/// Runs a shell command line as it is.
inline CommandResult run_coop_raw(const std::string& command_line) {
  const std::string cmd = command_line + " 2>&1";
  CommandResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

inline CommandResult run_coop(const std::string& args) { return run_coop_raw(std::string(COOP_BINARY) + " " + args); }

/// Writes `destination`: the scenario file `source` with its first `from` replaced by `to` (throws when the
/// file has no `from`, so a test cannot silently run the unedited scenario).
inline void write_scenario_variant(const std::string& source, const std::string& from, const std::string& to,
                                   const std::string& destination) {
  std::ifstream in(source);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const auto at = s.find(from);
  if (at == std::string::npos) throw std::runtime_error(source + " has no '" + from + "'");
  s.replace(at, from.size(), to);
  std::ofstream(destination) << s;
}

}  // namespace coop_test
