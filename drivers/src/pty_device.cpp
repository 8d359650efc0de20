#include "coop/drivers/pty_device.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

#include "coop/core/error.hpp"

namespace coop::drivers {

PtyDevice::PtyDevice(std::function<Bytes(const Bytes&)> answer, std::function<void(double)> advance, double tick_s)
    : answer_(std::move(answer)), advance_(std::move(advance)), tick_s_(tick_s) {
  int slave = -1;
  char name[256] = {};
  if (openpty(&master_, &slave, name, nullptr, nullptr) != 0) throw Error(std::string("PtyDevice: openpty: ") + std::strerror(errno));
  termios t{};
  tcgetattr(slave, &t);
  cfmakeraw(&t);
  tcsetattr(slave, TCSANOW, &t);
  ::close(slave);  // the driver opens the path
  path_ = name;
  fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  thread_ = std::thread([this] { run(); });
}

PtyDevice::~PtyDevice() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  unplug();
}

void PtyDevice::unplug() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (master_ >= 0) ::close(master_);
  master_ = -1;
}

void PtyDevice::run() {
  using clock = std::chrono::steady_clock;
  auto last = clock::now();
  while (!stop_) {
    int fd;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fd = master_;
    }
    if (fd < 0) {  // unplugged: the cable is cut, the device's physics goes on
      std::this_thread::sleep_for(std::chrono::duration<double>(tick_s_));
      std::lock_guard<std::mutex> lock(mutex_);
      const auto now = clock::now();
      advance_(std::chrono::duration<double>(now - last).count());
      last = now;
      continue;
    }
    pollfd p{fd, POLLIN, 0};
    ::poll(&p, 1, static_cast<int>(tick_s_ * 1e3) + 1);
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = clock::now();
    advance_(std::chrono::duration<double>(now - last).count());
    last = now;
    if (master_ < 0) continue;
    std::uint8_t buf[512];
    const ssize_t n = ::read(master_, buf, sizeof buf);
    if (n > 0) {
      const Bytes reply = answer_(Bytes(buf, buf + n));
      std::size_t done = 0;
      while (done < reply.size()) {
        const ssize_t w = ::write(master_, reply.data() + done, reply.size() - done);
        if (w <= 0) break;
        done += static_cast<std::size_t>(w);
      }
    }
  }
}

}  // namespace coop::drivers
