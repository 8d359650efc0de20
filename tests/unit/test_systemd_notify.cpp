// service::SystemdNotifier against a datagram socket of the test's own, as systemd's would receive them; the journal's line format.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>

#include "coop/core/error.hpp"
#include "coop/service/journal_log.hpp"
#include "coop/service/systemd_notify.hpp"

using coop::service::SystemdNotifier;

namespace {

class Listener {  // an AF_UNIX datagram socket (a path, or abstract when the name starts with '@')
 public:
  explicit Listener(const std::string& name) : name_(name) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, name.data(), name.size());
    if (name[0] == '@') a.sun_path[0] = '\0';
    else ::unlink(name.c_str());
    const socklen_t len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
    bound_ = ::bind(fd_, reinterpret_cast<sockaddr*>(&a), len) == 0;
    timeval tv{1, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~Listener() {
    ::close(fd_);
    if (name_[0] != '@') ::unlink(name_.c_str());
  }
  bool bound() const { return bound_; }
  std::string receive() {
    char buffer[512];
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    return n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : std::string();
  }

 private:
  std::string name_;
  int fd_ = -1;
  bool bound_ = false;
};

}  // namespace

TEST(SystemdNotifier, SendsReadyWatchdogStatusAndStoppingAsSystemdReadsThem) {
  for (const std::string& name : {"/tmp/coop-notify-test-" + std::to_string(getpid()), "@coop-notify-test-" + std::to_string(getpid())}) {
    SCOPED_TRACE(name);
    Listener l(name);
    ASSERT_TRUE(l.bound());
    SystemdNotifier n(name, 2.0);
    ASSERT_TRUE(n.ready("matched 3 peers\nrunning")) << n.last_error();
    EXPECT_EQ(l.receive(), "READY=1\nSTATUS=matched 3 peers running") << "STATUS is one line";
    ASSERT_TRUE(n.watchdog());
    EXPECT_EQ(l.receive(), "WATCHDOG=1");
    ASSERT_TRUE(n.status("cycle 12"));
    EXPECT_EQ(l.receive(), "STATUS=cycle 12");
    ASSERT_TRUE(n.extend_start_timeout(2.5));
    EXPECT_EQ(l.receive(), "EXTEND_TIMEOUT_USEC=2500000");
    ASSERT_TRUE(n.stopping("finished"));
    EXPECT_EQ(l.receive(), "STOPPING=1\nSTATUS=finished");
  }
}

TEST(SystemdNotifier, WithoutASocketEveryCallDoesNothing) {
  SystemdNotifier n;
  EXPECT_FALSE(n.enabled());
  EXPECT_TRUE(n.ready("x"));
  EXPECT_TRUE(n.watchdog());
}

TEST(SystemdNotifier, AManagerThatIsGoneIsAnErrorNamedNotACrash) {
  SystemdNotifier n("/tmp/coop-notify-nobody-" + std::to_string(getpid()), std::nullopt);
  EXPECT_FALSE(n.watchdog());
  EXPECT_NE(n.last_error().find("sendto"), std::string::npos) << n.last_error();
}

TEST(SystemdNotifier, ReadsTheEnvironmentAndRefusesMalformedValues) {
  ::setenv("NOTIFY_SOCKET", "@coop-env", 1);
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  SystemdNotifier n = SystemdNotifier::from_environment();
  EXPECT_TRUE(n.enabled());
  ASSERT_TRUE(n.watchdog_interval_s().has_value());
  EXPECT_DOUBLE_EQ(*n.watchdog_interval_s(), 2.0);
  ::setenv("WATCHDOG_PID", "1", 1);  // another process's watchdog
  EXPECT_FALSE(SystemdNotifier::from_environment().watchdog_interval_s().has_value());
  ::setenv("WATCHDOG_USEC", "2s", 1);
  EXPECT_THROW(SystemdNotifier::from_environment(), coop::Error);
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  ::setenv("NOTIFY_SOCKET", "relative/path", 1);
  EXPECT_THROW(SystemdNotifier::from_environment(), coop::Error);
  for (const char* v : {"NOTIFY_SOCKET", "WATCHDOG_USEC", "WATCHDOG_PID"}) ::unsetenv(v);
}

TEST(JournalLog, LinesCarryTheSyslogPriorityOnlyWhenStderrIsTheJournal) {
  using namespace coop::service;
  EXPECT_EQ(journal_priority_prefix(SPDLOG_LEVEL_DEBUG), "<7>");
  EXPECT_EQ(journal_priority_prefix(SPDLOG_LEVEL_INFO), "<6>");
  EXPECT_EQ(journal_priority_prefix(SPDLOG_LEVEL_WARN), "<4>");
  EXPECT_EQ(journal_priority_prefix(SPDLOG_LEVEL_ERROR), "<3>");
  EXPECT_EQ(journal_priority_prefix(SPDLOG_LEVEL_CRITICAL), "<2>");
  struct stat st {};
  ASSERT_EQ(fstat(STDERR_FILENO, &st), 0);
  const std::string ours = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  unsetenv("JOURNAL_STREAM");
  EXPECT_FALSE(stderr_is_journal());
  setenv("JOURNAL_STREAM", (std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino + 1)).c_str(), 1);
  EXPECT_FALSE(stderr_is_journal()) << "another stream (a child's stderr redirected elsewhere)";
  setenv("JOURNAL_STREAM", ours.c_str(), 1);
  EXPECT_TRUE(stderr_is_journal());
  use_journal_format_when_on_journal();
  std::ostringstream out;
  auto logger = std::make_shared<spdlog::logger>("journal-test", std::make_shared<spdlog::sinks::ostream_sink_mt>(out));
  spdlog::initialize_logger(logger);
  logger->warn("agent-1: Stop from sim: {}", "lost participant agent-2");
  logger->info("agent-1: started");
  EXPECT_EQ(out.str(), "<4>agent-1: Stop from sim: lost participant agent-2\n<6>agent-1: started\n");
  spdlog::drop("journal-test");
  spdlog::set_pattern("%+");
  unsetenv("JOURNAL_STREAM");
}
