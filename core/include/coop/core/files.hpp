#pragma once
// Writing a run's output files: every write is checked, to the close (a full disk shows at the flush), and a
// failure names the file.
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>

#include "coop/core/error.hpp"

namespace coop {

/// Opens `path`, lets `body` write to it, closes it; throws Error naming the file if any step failed.
template <class Body>
void write_file(const std::string& path, Body&& body) {
  std::ofstream out(path);
  if (!out) throw Error("cannot write " + path + ": " + std::strerror(errno));
  body(out);
  out.close();
  if (out.fail()) throw Error("writing " + path + " failed (" + std::strerror(errno) + ")");
}

/// Writes `text` to `path`, checked as write_file.
inline void write_text_file(const std::string& path, const std::string& text) {
  write_file(path, [&](std::ostream& out) { out << text; });
}

}  // namespace coop
