#pragma once
// What the tests that run participants as processes share: a fresh folder per test, a run's summary, a file's
// text, and a participant started directly (no `coop` parent), pinned to loopback.
#include <spawn.h>
#include <unistd.h>

#include <fcntl.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../scratch_dir.hpp"

namespace coop_test {

/// An empty folder KIND-NAME in the test process's scratch folder.
inline std::string temp_dir(const std::string& kind, const std::string& name) { return scratch_dir(kind + "-" + name); }

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The warnings and errors in every participant log of a run (DIR/logs/*.log), each line after its log's
/// name: what a failed run's assertion prints, so a failure on a CI machine says what happened there.
inline std::string warnings_in_logs(const std::string& run_dir) {
  std::string out;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(run_dir + "/logs", ec)) {
    std::istringstream lines(read_file(entry.path().string()));
    for (std::string line; std::getline(lines, line);)
      if (line.find("[warning]") != std::string::npos || line.find("[error]") != std::string::npos)
        out += entry.path().filename().string() + ": " + line + "\n";
  }
  return out.empty() ? "(no warning or error in " + run_dir + "/logs)\n" : out;
}

inline nlohmann::json summary_of(const std::string& dir) {
  std::ifstream in(dir + "/summary.json");
  return nlohmann::json::parse(in);
}

/// The loopback profile every test's participants use.
inline std::string loopback_uri() { return "file://" + std::string(COOP_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml"; }

/// Starts a participant of the build (`program` beside `coop`), its output to `log`, its environment the
/// loopback profile alone.
inline pid_t spawn_participant(const std::string& program, const std::vector<std::string>& args, const std::string& log) {
  const std::string exe = (std::filesystem::path(COOP_BINARY).parent_path() / program).string();
  std::vector<std::string> argv_s{exe};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::string uri = "CYCLONEDDS_URI=" + loopback_uri();
  std::vector<char*> envp{uri.data(), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), envp.data()), 0) << exe;
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

}  // namespace coop_test
