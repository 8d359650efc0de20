// A robot's and the motion capture's configuration files on arbitrary text (the first byte picks which): a
// FileError naming the problems, or a configuration; nothing else.
#include <cstddef>
#include <cstdint>
#include <string>

#include "coop/config/problem.hpp"
#include "coop/drivers/robot_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    if (data[0] & 1) coop::drivers::parse_mocap_config(text, "mocap.yaml");
    else coop::drivers::parse_robot_config(text, "robot.yaml");
  } catch (const coop::config::FileError&) {
  }
  return 0;
}
