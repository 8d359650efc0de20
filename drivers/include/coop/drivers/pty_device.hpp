#pragma once
// A simulated serial device on a pseudo-terminal: the driver opens path() as it would /dev/ttyUSB0, and a
// thread answers its bytes through `answer` and advances the device's physics on the wall clock every tick.
// unplug() closes the master side: the driver then reads end of file and its writes fail (EIO), as when a USB
// adapter is pulled out; the device's physics goes on. with_device() runs code under the device's lock (the thread uses the device too).
#include <atomic>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "coop/drivers/bytes.hpp"

namespace coop::drivers {

class PtyDevice {
 public:
  /// `answer(bytes)` returns the device's reply; `advance(dt_s)` moves its physics on. Throws coop::Error if
  /// no pty can be had.
  PtyDevice(std::function<Bytes(const Bytes&)> answer, std::function<void(double)> advance, double tick_s = 0.002);
  ~PtyDevice();
  PtyDevice(const PtyDevice&) = delete;
  PtyDevice& operator=(const PtyDevice&) = delete;

  const std::string& path() const { return path_; }
  void unplug();
  template <class F>
  auto with_device(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    return f();
  }

 private:
  void run();
  std::function<Bytes(const Bytes&)> answer_;
  std::function<void(double)> advance_;
  double tick_s_;
  int master_ = -1;
  std::string path_;
  std::mutex mutex_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace coop::drivers
