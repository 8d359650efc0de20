#include "coop/service/systemd_notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "coop/core/error.hpp"

namespace coop::service {

SystemdNotifier::SystemdNotifier(std::string socket_path, std::optional<double> watchdog_interval_s)
    : socket_(std::move(socket_path)), watchdog_s_(watchdog_interval_s) {
  if (socket_.size() >= sizeof(sockaddr_un::sun_path))
    throw Error("NOTIFY_SOCKET: the path has " + std::to_string(socket_.size()) + " bytes, at most " +
                std::to_string(sizeof(sockaddr_un::sun_path) - 1) + " fit");
  if (!socket_.empty() && socket_[0] != '/' && socket_[0] != '@')
    throw Error("NOTIFY_SOCKET: '" + socket_ + "' is neither an absolute path nor an abstract socket (@...)");
}

SystemdNotifier SystemdNotifier::from_environment() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  std::optional<double> interval;
  if (const char* usec = std::getenv("WATCHDOG_USEC")) {
    const char* pid = std::getenv("WATCHDOG_PID");
    char* end = nullptr;
    const long long us = std::strtoll(usec, &end, 10);
    if (end == usec || *end != '\0' || us <= 0) throw Error(std::string("WATCHDOG_USEC: '") + usec + "' is not a positive number of microseconds");
    const bool ours = pid == nullptr || std::strtoll(pid, nullptr, 10) == static_cast<long long>(getpid());
    if (ours) interval = static_cast<double>(us) * 1e-6;
  }
  return SystemdNotifier(socket ? socket : "", interval);
}

bool SystemdNotifier::send(const std::string& message) {
  if (!enabled()) return true;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, socket_.data(), socket_.size());
  if (socket_[0] == '@') address.sun_path[0] = '\0';  // the abstract namespace
  const socklen_t length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + socket_.size());
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    error_ = std::string("socket: ") + std::strerror(errno);
    return false;
  }
  const ssize_t sent = ::sendto(fd, message.data(), message.size(), MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&address), length);
  const int err = errno;
  ::close(fd);
  if (sent != static_cast<ssize_t>(message.size())) {
    error_ = "sendto " + socket_ + ": " + std::strerror(err);
    return false;
  }
  return true;
}

namespace {
std::string one_line(const std::string& s) {  // a STATUS= value is one line
  std::string out = s;
  for (char& c : out)
    if (c == '\n' || c == '\r') c = ' ';
  return out;
}
}  // namespace

bool SystemdNotifier::ready(const std::string& status) { return send("READY=1\nSTATUS=" + one_line(status)); }
bool SystemdNotifier::watchdog() { return send("WATCHDOG=1"); }
bool SystemdNotifier::extend_start_timeout(double seconds) {
  return send("EXTEND_TIMEOUT_USEC=" + std::to_string(static_cast<long long>(std::ceil(seconds * 1e6))));
}
bool SystemdNotifier::status(const std::string& status) { return send("STATUS=" + one_line(status)); }
bool SystemdNotifier::stopping(const std::string& status) { return send("STOPPING=1\nSTATUS=" + one_line(status)); }

}  // namespace coop::service
