#pragma once
// A simulated QTM real-time server on 127.0.0.1 (an ephemeral port, port()), or on a given port on every
// interface (the simulated deployment across containers): the welcome, Version (a
// configurable supported set), GetParameters 6D, StreamFrames Frequency:n 6D / Stop, one client at a time,
// frames from a callback (called each period, also while stalled; gated: once per released frame) (the plant's bodies, or a script). Faults: stall(s) pauses the stream; a callback's
// untracked body goes out as NaN; close_client() drops the connection.
#include <atomic>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "coop/drivers/qtm.hpp"

namespace coop::drivers {

class SimQtmServer {
 public:
  /// `frame(number)`: the bodies of frame `number` (its timestamp and number are set by the server).
  /// `listen_port`: that port on every interface; none: an ephemeral port on 127.0.0.1. Throws coop::Error
  /// when the port cannot be had.
  SimQtmServer(std::vector<std::string> body_names, std::function<qtm::Frame(std::uint32_t)> frame,
               std::vector<std::string> versions = {"1.18"}, std::optional<std::uint16_t> listen_port = std::nullopt);
  ~SimQtmServer();
  SimQtmServer(const SimQtmServer&) = delete;
  SimQtmServer& operator=(const SimQtmServer&) = delete;

  std::uint16_t port() const { return port_; }
  /// The stream sends nothing until a frame is released (a lock-step world), and then each at once.
  void gate();
  void release(int frames);
  /// Pauses the stream (its frames are lost: the numbers jump, as when a network holds them back).
  void stall(double seconds);
  void close_client();
  std::uint32_t frames_sent() const { return sent_; }

 private:
  void run();
  void serve(int client);
  std::vector<std::string> bodies_, versions_;
  std::function<qtm::Frame(std::uint32_t)> frame_;
  int listener_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stop_{false}, drop_{false};
  std::atomic<double> stall_until_{0.0};
  std::atomic<std::uint32_t> sent_{0};
  std::atomic<long> released_{-1};  // -1: not gated
  std::thread thread_;
};

}  // namespace coop::drivers
