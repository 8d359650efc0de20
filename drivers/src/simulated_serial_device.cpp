#include "coop/drivers/simulated_serial_device.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pty.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

#include "coop/core/error.hpp"

namespace coop::drivers {

SimulatedSerialDevice::SimulatedSerialDevice(Answer answer, Advance advance, double tick_s)
    : answer_(std::move(answer)), advance_(std::move(advance)), tick_s_(tick_s) {
  int slave = -1;
  char name[256] = {};
  if (openpty(&line_, &slave, name, nullptr, nullptr) != 0)
    throw Error(std::string("SimulatedSerialDevice: openpty: ") + std::strerror(errno));
  termios t{};
  tcgetattr(slave, &t);
  cfmakeraw(&t);
  tcsetattr(slave, TCSANOW, &t);
  ::close(slave);  // the driver opens the path
  path_ = name;
  fcntl(line_, F_SETFL, fcntl(line_, F_GETFL) | O_NONBLOCK);
  thread_ = std::thread([this] { run(); });
}

SimulatedSerialDevice::SimulatedSerialDevice(std::uint16_t tcp_port, Answer answer, Advance advance, double tick_s)
    : answer_(std::move(answer)), advance_(std::move(advance)), tick_s_(tick_s) {
  listener_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  const int one = 1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(tcp_port);
  socklen_t len = sizeof addr;
  if (listener_ < 0 || ::setsockopt(listener_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0 ||
      ::bind(listener_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(listener_, 1) != 0 ||
      ::getsockname(listener_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    const std::string why = std::strerror(errno);
    if (listener_ >= 0) ::close(listener_);
    throw Error("SimulatedSerialDevice: cannot listen on TCP port " + std::to_string(tcp_port) + ": " + why);
  }
  tcp_port_ = ntohs(addr.sin_port);
  thread_ = std::thread([this] { run(); });
}

SimulatedSerialDevice::~SimulatedSerialDevice() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  unplug();
}

void SimulatedSerialDevice::unplug() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (line_ >= 0) ::close(line_);
  if (listener_ >= 0) ::close(listener_);
  line_ = listener_ = -1;
}

int SimulatedSerialDevice::wait_fd() { return line_ >= 0 ? line_ : listener_; }

void SimulatedSerialDevice::run() {
  using clock = std::chrono::steady_clock;
  auto last = clock::now();
  while (!stop_) {
    int fd;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fd = wait_fd();
    }
    if (fd >= 0) {
      pollfd p{fd, POLLIN, 0};
      ::poll(&p, 1, static_cast<int>(tick_s_ * 1e3) + 1);
    } else {  // unplugged: the cable is cut, the device's physics goes on
      std::this_thread::sleep_for(std::chrono::duration<double>(tick_s_));
    }
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = clock::now();
    advance_(std::chrono::duration<double>(now - last).count());
    last = now;
    if (line_ < 0 && listener_ >= 0) {  // TCP: take the next connection
      line_ = ::accept4(listener_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (line_ >= 0) {
        const int one = 1;
        ::setsockopt(line_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      }
      continue;
    }
    if (line_ < 0) continue;
    std::uint8_t buf[512];
    const ssize_t n = ::read(line_, buf, sizeof buf);
    if (n == 0 && listener_ >= 0) {  // the driver closed its connection: wait for the next
      ::close(line_);
      line_ = -1;
      continue;
    }
    if (n > 0) {
      const Bytes reply = answer_(Bytes(buf, buf + n));
      std::size_t done = 0;
      while (done < reply.size()) {
        const ssize_t w = listener_ >= 0 ? ::send(line_, reply.data() + done, reply.size() - done, MSG_NOSIGNAL)
                                         : ::write(line_, reply.data() + done, reply.size() - done);
        if (w <= 0) break;
        done += static_cast<std::size_t>(w);
      }
    }
  }
}

}  // namespace coop::drivers
