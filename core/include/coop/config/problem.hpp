#pragma once
// What is wrong with a configuration file (a scenario, a robot's, the motion capture's): each problem with its
// key path; FileError carries them all ("FILE: agents[1].links: link length must be > 0, got -1").
#include <string>
#include <vector>

#include "coop/core/error.hpp"

namespace coop::config {

/// One thing wrong with a file.
struct Problem {
  std::string file;
  std::string key_path;  ///< e.g. agents[1].links; empty for the whole file
  std::string message;
  std::string to_string() const;
};

class FileError : public Error {
 public:
  explicit FileError(std::vector<Problem> problems);
  const std::vector<Problem>& problems() const { return problems_; }

 private:
  std::vector<Problem> problems_;
};

}  // namespace coop::config
