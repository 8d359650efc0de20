#pragma once
// Runs the built `coop` binary with arguments, as a user's shell would, capturing stdout and stderr.
#include <sys/wait.h>

#include <array>
#include <cstdio>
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

}  // namespace coop_test
