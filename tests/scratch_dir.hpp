#pragma once
// The one folder a test process writes its files under, <tmp>/coop-test-<pid>: removed when the process ends
// if every test in it passed, kept (its path printed) if one failed, so a failure's runs and logs stay to read.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include <gtest/gtest.h>

namespace coop_test {

class ScratchRoot {
 public:
  ScratchRoot() : owner_(getpid()), path_(std::filesystem::temp_directory_path() / ("coop-test-" + std::to_string(owner_))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ScratchRoot(const ScratchRoot&) = delete;
  ScratchRoot& operator=(const ScratchRoot&) = delete;
  ~ScratchRoot() {
    if (getpid() != owner_) return;  // a forked child (a death test) leaves the folder to its parent
    if (::testing::UnitTest::GetInstance()->Failed()) {
      std::fprintf(stderr, "the failed test's files are kept in %s\n", path_.c_str());
      return;
    }
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  pid_t owner_;
  std::filesystem::path path_;
};

/// <tmp>/coop-test-<pid>/NAME with nothing there (what a test before left under the name removed).
inline std::string scratch_path(const std::string& name) {
  static const ScratchRoot root;
  const auto path = root.path() / name;
  std::filesystem::remove_all(path);
  return path.string();
}

/// An empty folder <tmp>/coop-test-<pid>/NAME.
inline std::string scratch_dir(const std::string& name) {
  const std::string dir = scratch_path(name);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace coop_test
