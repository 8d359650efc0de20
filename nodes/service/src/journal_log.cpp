#include "coop/service/journal_log.hpp"

#include <spdlog/pattern_formatter.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <memory>
#include <string>

namespace coop::service {

bool stderr_is_journal() {
  const char* stream = std::getenv("JOURNAL_STREAM");
  if (stream == nullptr) return false;
  struct stat st {};
  if (fstat(STDERR_FILENO, &st) != 0) return false;
  return std::string(stream) == std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
}

std::string journal_priority_prefix(int level) {
  switch (level) {
    case SPDLOG_LEVEL_TRACE:
    case SPDLOG_LEVEL_DEBUG: return "<7>";
    case SPDLOG_LEVEL_INFO: return "<6>";
    case SPDLOG_LEVEL_WARN: return "<4>";
    case SPDLOG_LEVEL_ERROR: return "<3>";
    case SPDLOG_LEVEL_CRITICAL: return "<2>";
    default: return "<6>";
  }
}

namespace {
class PriorityFlag : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
    const std::string p = journal_priority_prefix(static_cast<int>(msg.level));
    dest.append(p.data(), p.data() + p.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override { return std::make_unique<PriorityFlag>(); }
};
}  // namespace

void use_journal_format_when_on_journal() {
  if (!stderr_is_journal()) return;
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  formatter->add_flag<PriorityFlag>('*').set_pattern("%*%v");
  spdlog::set_formatter(std::move(formatter));
}

}  // namespace coop::service
