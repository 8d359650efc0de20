// coop: the user's command (contracts.md). Exit status: 0 ok, 1 task failed, 2 bad input, 3 participant or
// middleware failure.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <string>
#include <vector>

#include "coop/scenario/scenario.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;

int validate(const std::vector<std::string>& files) {
  bool all_valid = true;
  for (const auto& file : files) {
    const auto problems = coop::scenario::validate_scenario_file(file);
    if (problems.empty()) {
      std::cout << "OK " << file << "\n";
      continue;
    }
    all_valid = false;
    for (const auto& p : problems) std::cerr << p.to_string() << "\n";
  }
  return all_valid ? kExitOk : kExitBadInput;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coop: a team of mobile manipulators carrying one rigidly grasped object under NMPC"};
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log debug messages");

  std::vector<std::string> files;
  CLI::App* validate_cmd = app.add_subcommand("validate", "check scenario files without running them: prints OK per "
                                                          "valid file, else every problem; exit 0 when all are valid, 2 otherwise");
  validate_cmd->add_option("SCENARIO", files, "scenario files (YAML)")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info);
  try {
    if (validate_cmd->parsed()) return validate(files);
  } catch (const std::exception& e) {
    spdlog::error("coop: {}", e.what());
    return kExitBadInput;
  }
  return kExitBadInput;
}
