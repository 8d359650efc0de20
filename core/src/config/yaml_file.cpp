#include "coop/config/yaml_file.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <future>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>

namespace coop::config {
namespace {

constexpr int kMaxFlowDepth = 32;
constexpr int kMaxLineIndent = 256;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Checks done on the raw bytes before the YAML parser sees them: the parser recurses per nesting level
// and has no depth limit of its own, so absurd nesting must be refused here.
constexpr double kParseTimeoutS = 5.0;  // a configuration file parses in milliseconds (under 1 MB)

std::optional<std::string> raw_text_problem(const std::string& text) {
  if (text.size() > kMaxFileBytes)
    return "file is " + std::to_string(text.size()) + " bytes; a configuration file must be under " + std::to_string(kMaxFileBytes);
  // UTF-8 and control characters
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      if (c < 0x20 && c != '\n' && c != '\r' && c != '\t')
        return "not a text file: control byte 0x" + [&] {
          std::ostringstream s;
          s << std::hex << static_cast<int>(c);
          return s.str();
        }() + " at offset " + std::to_string(i);
      if (c == 0x7f) return "not a text file: DEL byte at offset " + std::to_string(i);
      ++i;
      continue;
    }
    const int extra = (c >> 5) == 0x6 ? 1 : (c >> 4) == 0xe ? 2 : (c >> 3) == 0x1e ? 3 : -1;
    if (extra < 0 || i + static_cast<std::size_t>(extra) >= text.size())
      return "not a text file: invalid UTF-8 at offset " + std::to_string(i);
    for (int k = 1; k <= extra; ++k)
      if ((static_cast<unsigned char>(text[i + k]) >> 6) != 0x2)
        return "not a text file: invalid UTF-8 at offset " + std::to_string(i);
    i += extra + 1;
  }
  // flow nesting ([ {) outside quotes and comments, and block nesting (indentation and "- " runs)
  int depth = 0, line = 1;
  char quote = 0;
  bool comment = false, line_start = true;
  int lead = 0;
  char previous = 0;  // the last character outside quotes, comments and blanks
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      comment = false;
      line_start = true;
      lead = 0;
      continue;
    }
    bool first_on_line = false;
    if (line_start) {
      if (c == ' ' || c == '-' || c == '?' || c == '\t') {
        if (++lead > kMaxLineIndent)
          return "nesting too deep: line " + std::to_string(line) + " is indented more than " +
                 std::to_string(kMaxLineIndent) + " columns";
      } else {
        line_start = false;
        first_on_line = true;
      }
    }
    // a ',' outside [ ] and { } where a node starts (a line's first, or after a closed [ ] or { }) is not
    // YAML, and yaml-cpp 0.7's parser never returns from it (found by tests/fuzz: "- a\n,", "[1],")
    if (c == ',' && depth == 0 && !quote && !comment && (first_on_line || previous == ']' || previous == '}'))
      return "malformed YAML at line " + std::to_string(line) + ": a ',' outside [ ] or { }";
    // tags, anchors, aliases and directives are no part of coop's formats, and after a tag yaml-cpp 0.7 hung
    // on a ',' too ("!1, 1]": tests/fuzz)
    const char before = i > 0 ? text[i - 1] : '\n';
    const bool node_start = first_on_line || ((before == ' ' || before == '\t' || before == '[' || before == '{' || before == ',') &&
                                              std::string(":-[{,?").find(previous) != std::string::npos);
    if ((c == '!' || c == '&' || c == '*' || c == '%') && !quote && !comment && node_start)
      return "line " + std::to_string(line) + ": '" + std::string(1, c) + "': YAML tags, anchors, aliases and directives are not used in this file";
    if (!quote && !comment && c != ' ' && c != '\t' && c != '\r') previous = c;
    if (comment) continue;
    if (quote) {
      if (c == '\\' && quote == '"') {
        ++i;
      } else if (c == quote) {
        quote = 0;
      }
      continue;
    }
    if (c == '#' && (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t' || text[i - 1] == '\n')) {
      comment = true;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxFlowDepth)
        return "nesting too deep: more than " + std::to_string(kMaxFlowDepth) + " levels of [ or { at line " +
               std::to_string(line);
    } else if (c == ']' || c == '}') {
      depth = std::max(0, depth - 1);
    }
  }
  return std::nullopt;
}

std::string join_problems(const std::vector<Problem>& problems) {
  std::string s;
  for (const auto& p : problems) s += (s.empty() ? "" : "\n") + p.to_string();
  return s;
}

std::string allowed_list(const std::set<std::string>& allowed) {
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  return " (allowed here: " + list + ")";
}

}  // namespace

std::string format_number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

std::string Problem::to_string() const {
  return file + ": " + (key_path.empty() ? "" : key_path + ": ") + message;
}

FileError::FileError(std::vector<Problem> problems) : Error(join_problems(problems)), problems_(std::move(problems)) {}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError({{path, "", "cannot open the file"}});
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxFileBytes) break;  // parse_document names it
  }
  if (in.bad()) throw FileError({{path, "", "read error"}});
  return text;
}

YAML::Node parse_document(const std::string& text, const std::string& file, const std::string& what) {
  if (auto bad = raw_text_problem(text)) throw FileError({{file, "", *bad}});
  // yaml-cpp 0.7 loops for ever on some malformed input (tests/fuzz found several: ',' where a node starts,
  // in and out of [ ]; raw_text_problem names the ones known). The parse runs on a thread of its own and a
  // file it does not finish within kParseTimeoutS is refused: the process then ends (exit 2) with the thread.
  auto parse = std::make_shared<std::packaged_task<std::vector<YAML::Node>()>>([copy = text] { return YAML::LoadAll(copy); });
  auto result = parse->get_future();
  std::thread([parse] { (*parse)(); }).detach();
  if (result.wait_for(std::chrono::duration<double>(kParseTimeoutS)) != std::future_status::ready)
    throw FileError({{file, "", "malformed YAML: the parser did not finish within " + format_number(kParseTimeoutS) +
                                    " s (yaml-cpp 0.7 loops on some malformed input: look at the file's [ ], { } and commas)"}});
  std::vector<YAML::Node> docs;
  try {
    docs = result.get();
  } catch (const YAML::Exception& e) {
    throw FileError({{file, "", "malformed YAML at line " + std::to_string(e.mark.line + 1) + ", column " +
                                    std::to_string(e.mark.column + 1) + ": " + e.msg}});
  }
  if (docs.empty() || docs[0].IsNull()) throw FileError({{file, "", "empty file: " + what + " is a YAML mapping"}});
  if (docs.size() > 1) throw FileError({{file, "", "more than one YAML document; " + what + " file holds one"}});
  return docs[0];
}

std::string Reader::kind(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null: return "nothing (null)";
    case YAML::NodeType::Scalar: return "the scalar '" + node.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
    default: return "an undefined node";
  }
}

// A map with only the allowed keys; `required` must be present. Returns false when `node` is no map.
bool Reader::check_map(const YAML::Node& node, const std::string& path, const std::set<std::string>& allowed,
               const std::set<std::string>& required) {
  if (!node.IsMap()) {
    problem(path, "expected a mapping, got " + kind(node));
    return false;
  }
  std::set<std::string> seen;
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) {
      problem(path, "keys must be plain names");
      continue;
    }
    const std::string key = kv.first.Scalar();
    if (!seen.insert(key).second) problem(join(path, key), "duplicate key");
    if (!allowed.count(key)) problem(join(path, key), "unknown key" + allowed_list(allowed));
  }
  for (const auto& key : required)
    if (!seen.count(key)) problem(join(path, key), "missing required key");
  return true;
}

std::optional<double> Reader::number(const YAML::Node& node, const std::string& path, bool allow_infinite) {
  if (!node.IsScalar() || node.Tag() == "!") {
    problem(path, "expected a number, got " + (node.IsScalar() ? "the quoted string '" + node.Scalar() + "'" : kind(node)));
    return std::nullopt;
  }
  const std::string& s = node.Scalar();
  double v = 0.0;
  static const std::set<std::string> pos_inf = {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"};
  static const std::set<std::string> neg_inf = {"-.inf", "-.Inf", "-.INF"};
  static const std::set<std::string> nan = {".nan", ".NaN", ".NAN"};
  if (pos_inf.count(s)) {
    v = kInf;
  } else if (neg_inf.count(s)) {
    v = -kInf;
  } else if (nan.count(s)) {
    problem(path, "NaN is not a value");
    return std::nullopt;
  } else {
    const bool plain_decimal = !s.empty() && s.find_first_not_of("0123456789+-.eE") == std::string::npos;
    char* end = nullptr;
    errno = 0;
    v = std::strtod(s.c_str(), &end);
    if (!plain_decimal || end != s.c_str() + s.size()) {
      problem(path, "expected a number, got '" + s + "'");
      return std::nullopt;
    }
    if (errno == ERANGE && std::isinf(v)) {
      problem(path, "number '" + s + "' is out of range");
      return std::nullopt;
    }
  }
  if (std::isinf(v) && !allow_infinite) {
    problem(path, "must be finite, got " + s);
    return std::nullopt;
  }
  return v;
}

std::optional<double> Reader::positive(const YAML::Node& node, const std::string& path) {
  auto v = number(node, path);
  if (v && !(*v > 0.0)) {
    problem(path, "must be > 0, got " + format_number(*v));
    return std::nullopt;
  }
  return v;
}

std::optional<double> Reader::non_negative(const YAML::Node& node, const std::string& path) {
  auto v = number(node, path);
  if (v && *v < 0.0) {
    problem(path, "must be >= 0, got " + format_number(*v));
    return std::nullopt;
  }
  return v;
}

std::optional<long long> Reader::integer(const YAML::Node& node, const std::string& path, long long lo, long long hi) {
  if (!node.IsScalar() || node.Tag() == "!") {
    problem(path, "expected an integer, got " + kind(node));
    return std::nullopt;
  }
  const std::string& s = node.Scalar();
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || s.find_first_not_of("0123456789+-") != std::string::npos) {
    problem(path, "expected an integer, got '" + s + "'");
    return std::nullopt;
  }
  if (v < lo || v > hi) {
    problem(path, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + s);
    return std::nullopt;
  }
  return v;
}

std::optional<std::string> Reader::text(const YAML::Node& node, const std::string& path) {
  if (!node.IsScalar() || node.Scalar().empty()) {
    problem(path, "expected a non-empty string, got " + kind(node));
    return std::nullopt;
  }
  return node.Scalar();
}

/// A list of numbers, of exactly `length` entries when length >= 0 (else 1 .. max_length).
std::optional<Eigen::VectorXd> Reader::vector(const YAML::Node& node, const std::string& path, int length,
                                      bool allow_infinite, int max_length) {
  if (!node.IsSequence()) {
    problem(path, "expected a list of numbers, got " + kind(node));
    return std::nullopt;
  }
  const int size = static_cast<int>(node.size());
  if (length >= 0 && size != length) {
    problem(path, "expected " + std::to_string(length) + " entries, got " + std::to_string(size));
    return std::nullopt;
  }
  if (length < 0 && (size < 1 || size > max_length)) {
    problem(path, "expected 1 to " + std::to_string(max_length) + " entries, got " + std::to_string(size));
    return std::nullopt;
  }
  Eigen::VectorXd out(size);
  bool good = true;
  for (int i = 0; i < size; ++i) {
    auto v = number(node[i], index(path, i), allow_infinite);
    if (v) {
      out(i) = *v;
    } else {
      good = false;
    }
  }
  if (!good) return std::nullopt;
  return out;
}


}  // namespace coop::config
