#include "coop/drivers/qtm_client.hpp"
#include "coop/drivers/tcp.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace coop::drivers {

namespace {
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::string unescape(std::string s) {
  static const std::pair<const char*, const char*> entities[] = {
      {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&apos;", "'"}, {"&amp;", "&"}};
  for (const auto& [from, to] : entities)
    for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + 1)) s.replace(at, std::strlen(from), to);
  return s;
}
}  // namespace

std::vector<std::string> body_names_of(const std::string& xml) {
  std::vector<std::string> names;
  const std::size_t six_d = xml.find("<The_6D>");
  if (six_d == std::string::npos) return names;
  const std::size_t end = xml.find("</The_6D>", six_d);
  for (std::size_t at = xml.find("<Body>", six_d); at != std::string::npos && at < end; at = xml.find("<Body>", at + 1)) {
    const std::size_t n0 = xml.find("<Name>", at), n1 = xml.find("</Name>", at);
    if (n0 == std::string::npos || n1 == std::string::npos || n1 < n0) break;
    names.push_back(unescape(xml.substr(n0 + 6, n1 - n0 - 6)));
  }
  return names;
}

QtmClient::QtmClient(QtmSettings settings) : s_(std::move(settings)) {}
QtmClient::~QtmClient() { close(); }

void QtmClient::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool QtmClient::send(const Bytes& bytes, std::string* why) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
    if (n <= 0) {
      if (why) *why = std::string("QTM: send: ") + std::strerror(errno);
      close();
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

std::optional<qtm::Packet> QtmClient::next_packet(double timeout_s, std::string* why) {
  const double deadline = now_s() + timeout_s;
  for (;;) {
    try {
      if (auto p = parser_.next()) return p;
    } catch (const std::exception& e) {
      if (why) *why = e.what();
      close();
      return std::nullopt;
    }
    if (fd_ < 0) return std::nullopt;
    const double left = deadline - now_s();
    if (left <= 0) {
      if (why) *why = "QTM: nothing within " + std::to_string(timeout_s) + " s";
      return std::nullopt;
    }
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left * 1e3) + 1) <= 0) continue;
    std::uint8_t buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      if (why) *why = n == 0 ? "QTM: the server closed the connection" : std::string("QTM: recv: ") + std::strerror(errno);
      close();
      return std::nullopt;
    }
    parser_.feed(buf, static_cast<std::size_t>(n));
  }
}

bool QtmClient::connect(std::string* why) {
  close();
  parser_ = qtm::PacketParser();
  std::string failure;
  fd_ = tcp_connect(s_.host, s_.port, s_.timeout_s, &failure);
  if (fd_ < 0) {
    if (why) *why = "QTM: cannot connect to " + failure;
    return false;
  }
  fcntl(fd_, F_SETFL, fcntl(fd_, F_GETFL) & ~O_NONBLOCK);  // the reads below wait in poll()
  auto expect_command = [&](const std::string& what) -> std::optional<std::string> {
    const auto p = next_packet(s_.timeout_s, why);
    if (!p) return std::nullopt;
    if (p->type == qtm::PacketType::error) {
      if (why) *why = "QTM: " + what + ": error: " + p->text();
      return std::nullopt;
    }
    return p->text();
  };
  const auto welcome = expect_command("welcome");
  if (!welcome || welcome->rfind("QTM RT Interface connected", 0) != 0) {
    if (why && welcome) *why = "QTM: no welcome (got '" + *welcome + "')";
    close();
    return false;
  }
  version_.clear();
  for (const auto& v : s_.versions) {
    if (!send(qtm::command("Version " + v), why)) return false;
    const auto answer = expect_command("Version " + v);
    if (!answer) return close(), false;
    if (answer->rfind("Version set to", 0) == 0) {
      version_ = v;
      break;
    }
  }
  if (version_.empty()) {
    if (why) *why = "QTM: the server supports none of the versions tried";
    close();
    return false;
  }
  if (!send(qtm::command("GetParameters 6D"), why)) return false;
  const auto xml = next_packet(s_.timeout_s, why);
  if (!xml || xml->type != qtm::PacketType::xml) {
    if (why && xml) *why = "QTM: GetParameters 6D answered with " + xml->text();
    close();
    return false;
  }
  bodies_ = body_names_of(xml->text());
  if (bodies_.empty()) {
    if (why) *why = "QTM: no 6D bodies defined";
    close();
    return false;
  }
  return send(qtm::command("StreamFrames Frequency:" + std::to_string(s_.frequency_hz) + " 6D"), why);
}

std::optional<qtm::Frame> QtmClient::next_frame(double timeout_s, std::string* why) {
  const double deadline = now_s() + timeout_s;
  for (;;) {
    const double left = deadline - now_s();
    if (left <= 0) {
      if (why) *why = "QTM: no frame within " + std::to_string(timeout_s) + " s";
      return std::nullopt;
    }
    const auto p = next_packet(left, why);
    if (!p) {
      if (fd_ >= 0 && why) *why = "QTM: no frame within " + std::to_string(timeout_s) + " s";  // still connected
      return std::nullopt;
    }
    if (p->type == qtm::PacketType::error) {
      if (why) *why = "QTM: error: " + p->text();
      continue;
    }
    if (p->type == qtm::PacketType::event && !p->data.empty() && p->data[0] == 12) {
      if (why) *why = "QTM: the server is shutting down";
      close();
      return std::nullopt;
    }
    if (p->type != qtm::PacketType::data) continue;  // command replies, events, no more data
    std::string reason;
    auto f = qtm::parse_6d(*p, &reason);
    if (!f) {
      if (why) *why = "QTM: a data packet was dropped: " + reason;
      continue;
    }
    if (f->bodies.size() != bodies_.size()) {
      if (why) *why = "QTM: a frame of " + std::to_string(f->bodies.size()) + " bodies, " + std::to_string(bodies_.size()) + " defined";
      continue;
    }
    if (!tracker_.take(*f)) continue;  // older than the last: dropped, counted
    return f;
  }
}

}  // namespace coop::drivers
