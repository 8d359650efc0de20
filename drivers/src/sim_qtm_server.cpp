#include "coop/drivers/sim_qtm_server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstring>

#include "coop/core/error.hpp"

namespace coop::drivers {

namespace {
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

bool send_all(int fd, const Bytes& b) {
  std::size_t done = 0;
  while (done < b.size()) {
    const ssize_t n = ::send(fd, b.data() + done, b.size() - done, MSG_NOSIGNAL);
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

Bytes text_packet(qtm::PacketType type, const std::string& text) {
  Bytes d(text.begin(), text.end());
  d.push_back(0);
  return qtm::packet(type, d);
}
}  // namespace

SimQtmServer::SimQtmServer(std::vector<std::string> body_names, std::function<qtm::Frame(std::uint32_t)> frame,
                           std::vector<std::string> versions, std::optional<std::uint16_t> listen_port)
    : bodies_(std::move(body_names)), versions_(std::move(versions)), frame_(std::move(frame)) {
  listener_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int one = 1;
  if (listener_ >= 0 && listen_port) ::setsockopt(listener_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(listen_port ? INADDR_ANY : INADDR_LOOPBACK);  // every interface, or this machine only
  addr.sin_port = htons(listen_port.value_or(0));                             // 0: an ephemeral port
  socklen_t len = sizeof addr;
  if (listener_ < 0 || ::bind(listener_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(listener_, 1) != 0 ||
      ::getsockname(listener_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    const std::string why = std::strerror(errno);
    if (listener_ >= 0) ::close(listener_);
    throw Error("SimQtmServer: cannot listen on " + (listen_port ? "port " + std::to_string(*listen_port) : std::string("127.0.0.1")) + ": " + why);
  }
  port_ = ntohs(addr.sin_port);
  thread_ = std::thread([this] { run(); });
}

SimQtmServer::~SimQtmServer() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (listener_ >= 0) ::close(listener_);
}

void SimQtmServer::stall(double seconds) { stall_until_ = now_s() + seconds; }
void SimQtmServer::close_client() { drop_ = true; }
void SimQtmServer::gate() { released_ = static_cast<long>(sent_); }
void SimQtmServer::release(int frames) {
  if (released_ >= 0) released_ += frames;
}

void SimQtmServer::run() {
  while (!stop_) {
    pollfd p{listener_, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    const int client = ::accept4(listener_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    drop_ = false;
    serve(client);
    ::close(client);
  }
}

void SimQtmServer::serve(int client) {
  if (!send_all(client, text_packet(qtm::PacketType::command, "QTM RT Interface connected"))) return;
  qtm::PacketParser parser;
  double period = 0.0, next_frame = 0.0;
  std::uint32_t number = 0;
  const double start = now_s();
  while (!stop_ && !drop_) {
    pollfd p{client, POLLIN, 0};
    ::poll(&p, 1, 1);
    if (p.revents & POLLIN) {
      std::uint8_t buf[1024];
      const ssize_t n = ::recv(client, buf, sizeof buf, 0);
      if (n <= 0) return;
      parser.feed(buf, static_cast<std::size_t>(n));
      try {
        while (auto packet = parser.next()) {
          const std::string cmd = lower(packet->text());
          Bytes reply;
          if (cmd.rfind("version ", 0) == 0) {
            const std::string v = packet->text().substr(8);
            const bool ok = std::find(versions_.begin(), versions_.end(), v) != versions_.end();
            reply = text_packet(qtm::PacketType::command, ok ? "Version set to " + v : "Version NOT supported");
          } else if (cmd == "getparameters 6d") {
            std::string xml = "<QTM_Parameters_Ver_1.18><The_6D><Bodies>" + std::to_string(bodies_.size()) + "</Bodies>";
            for (const auto& b : bodies_) xml += "<Body><Name>" + b + "</Name></Body>";
            xml += "</The_6D></QTM_Parameters_Ver_1.18>";
            reply = text_packet(qtm::PacketType::xml, xml);
          } else if (cmd.rfind("streamframes frequency:", 0) == 0) {
            const int hz = std::max(1, std::atoi(cmd.c_str() + 23));
            period = 1.0 / hz;
            next_frame = now_s();
          } else if (cmd == "streamframes stop") {
            period = 0.0;
          } else {
            reply = text_packet(qtm::PacketType::error, "Parse error");
          }
          if (!reply.empty() && !send_all(client, reply)) return;
        }
      } catch (const std::exception&) {
        return;  // a client that sends garbage sizes is dropped
      }
    }
    if (period > 0 && released_ >= 0) {  // gated: each released frame at once, numbered in order
      while (static_cast<long>(sent_) < released_) {
        qtm::Frame f = frame_(number);
        f.frame_number = number++;
        f.timestamp_us = static_cast<std::int64_t>((now_s() - start) * 1e6);
        if (!send_all(client, qtm::data_6d(f))) return;
        ++sent_;
      }
    } else if (period > 0 && now_s() >= next_frame) {
      // a frame per period, numbered by the capture's clock: a stalled stream loses its frames (the numbers
      // jump), as a real capture's do when the network holds them back past the client's buffer
      qtm::Frame f = frame_(number);
      f.frame_number = number++;
      f.timestamp_us = static_cast<std::int64_t>((now_s() - start) * 1e6);
      if (now_s() >= stall_until_) {
        if (!send_all(client, qtm::data_6d(f))) return;
        ++sent_;
      }
      next_frame += period;
      if (next_frame < now_s()) next_frame = now_s() + period;  // a late loop: on from now
    }
  }
}

}  // namespace coop::drivers
