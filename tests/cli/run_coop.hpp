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

inline CommandResult run_coop(const std::string& args) {
  const std::string cmd = std::string(COOP_BINARY) + " " + args + " 2>&1";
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

}  // namespace coop_test
