// The scenario loader on arbitrary text: a FileError naming the problems, or a scenario; nothing else (an
// exception of another type, a crash, a hang or a leak is a finding).
#include <cstddef>
#include <cstdint>
#include <string>

#include "coop/config/problem.hpp"
#include "coop/scenario/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    coop::scenario::parse_scenario(std::string(reinterpret_cast<const char*>(data), size), "fuzz.yaml");
  } catch (const coop::config::FileError&) {
  }
  return 0;
}
