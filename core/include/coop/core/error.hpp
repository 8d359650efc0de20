#pragma once
// The one exception type of coop's libraries: its message names the value and the reason.
#include <stdexcept>
#include <string>

namespace coop {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace coop
