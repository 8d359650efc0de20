#pragma once
// A simulated serial device, answered and advanced on its own thread: on a pseudo-terminal (the driver opens
// path() as it would /dev/ttyUSB0), or behind a TCP port on every interface (the driver opens
// "tcp://HOST:PORT", as through a serial device server: the simulated deployment's devices across
// containers; one connection at a time, the next taken when it closes). A thread answers the driver's bytes
// through `answer` and advances the device's physics on the wall clock every tick.
// unplug() cuts the cable: the pty's master closes (the driver reads end of file, its writes fail with EIO,
// as when a USB adapter is pulled out), the TCP connection and the listener close; the device's physics goes
// on. with_device() runs code under the device's lock (the thread uses the device too).
#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "coop/drivers/bytes.hpp"

namespace coop::drivers {

class SimulatedSerialDevice {
 public:
  using Answer = std::function<Bytes(const Bytes&)>;
  using Advance = std::function<void(double)>;
  /// On a pty. `answer(bytes)` returns the device's reply; `advance(dt_s)` moves its physics on. Throws
  /// coop::Error if no pty can be had.
  SimulatedSerialDevice(Answer answer, Advance advance, double tick_s = 0.002);
  /// Behind TCP port `tcp_port` on every interface (0: an ephemeral port, tcp_port() tells). Throws
  /// coop::Error if the port cannot be had.
  SimulatedSerialDevice(std::uint16_t tcp_port, Answer answer, Advance advance, double tick_s = 0.002);
  ~SimulatedSerialDevice();
  SimulatedSerialDevice(const SimulatedSerialDevice&) = delete;
  SimulatedSerialDevice& operator=(const SimulatedSerialDevice&) = delete;

  /// The pty's path (empty behind TCP).
  const std::string& path() const { return path_; }
  /// The TCP port listened on (0 on a pty).
  std::uint16_t tcp_port() const { return tcp_port_; }
  void unplug();
  template <class F>
  auto with_device(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    return f();
  }

 private:
  void run();
  int wait_fd();  // under the lock: the fd to poll (the line, or the listener while nobody is connected), or -1
  Answer answer_;
  Advance advance_;
  double tick_s_;
  int line_ = -1;      // the pty's master or the accepted connection
  int listener_ = -1;  // TCP only
  std::string path_;
  std::uint16_t tcp_port_ = 0;
  std::mutex mutex_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace coop::drivers
