#pragma once
// The validated YAML files of coop (scenarios, robot and motion-capture configurations): the raw-text checks
// done before the YAML parser sees the bytes (size, UTF-8, nesting depth), one document per file, and a
// reader that records every problem with its key path instead of stopping at the first. A file with problems
// throws FileError naming each ("FILE: agents[1].links: link length must be > 0, got -1").
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "coop/config/problem.hpp"

namespace coop::config {

constexpr std::size_t kMaxFileBytes = 1 << 20;  ///< a configuration is a few kB; past 1 MiB it is not one

/// The bytes of `path` (at most kMaxFileBytes + 1). Throws FileError when it cannot be read.
std::string read_text_file(const std::string& path);
/// The one YAML document of `text`, a mapping; `what` names the kind of file in the messages ("a scenario").
/// Throws FileError (not text, too deep, malformed YAML, empty, several documents).
YAML::Node parse_document(const std::string& text, const std::string& file, const std::string& what);

/// Reads a YAML tree, recording every problem (the caller throws FileError(problems()) when !ok()).
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  void problem(const std::string& path, const std::string& message) { problems_.push_back({file_, path, message}); }
  std::vector<Problem>& problems() { return problems_; }
  bool ok() const { return problems_.empty(); }

  static std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }
  static std::string index(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }
  static std::string kind(const YAML::Node& node);

  /// A map with only the allowed keys; `required` must be present. Returns false when `node` is no map.
  bool check_map(const YAML::Node& node, const std::string& path, const std::set<std::string>& allowed,
                 const std::set<std::string>& required);
  std::optional<double> number(const YAML::Node& node, const std::string& path, bool allow_infinite = false);
  std::optional<double> positive(const YAML::Node& node, const std::string& path);
  std::optional<double> non_negative(const YAML::Node& node, const std::string& path);
  std::optional<long long> integer(const YAML::Node& node, const std::string& path, long long lo, long long hi);
  std::optional<std::string> text(const YAML::Node& node, const std::string& path);
  template <class Enum>
  std::optional<Enum> choice(const YAML::Node& node, const std::string& path,
                             const std::vector<std::pair<std::string, Enum>>& options) {
    auto s = text(node, path);
    if (!s) return std::nullopt;
    std::string names;
    for (const auto& [name, value] : options) {
      if (*s == name) return value;
      names += (names.empty() ? "" : " | ") + name;
    }
    problem(path, "must be one of " + names + ", got '" + *s + "'");
    return std::nullopt;
  }
  /// A list of numbers, of exactly `length` entries when length >= 0 (else 1 .. max_length).
  std::optional<Eigen::VectorXd> vector(const YAML::Node& node, const std::string& path, int length,
                                        bool allow_infinite = false, int max_length = 64);

 private:
  std::string file_;
  std::vector<Problem> problems_;
};

/// A number as the messages print it (10 significant digits).
std::string format_number(double v);

}  // namespace coop::config
