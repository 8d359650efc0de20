#pragma once
// A serial device through the OS (termios: raw 8N1, no flow control), with timeouts on every read and the
// unplugged device told apart from a quiet one: a read that returns 0 bytes after poll() said readable, a
// hang-up, or EIO, is "gone" (a USB adapter pulled out; a pty whose master closed). The caller reopens with
// ReopenBackoff. No protocol here.
// A device path "tcp://HOST:PORT" is a serial line behind a TCP socket (a serial device server in raw mode,
// like ser2net or a Moxa NPort; the simulated deployment's devices across containers): the same reads and
// writes, the connection closed by the far end is the device gone, and open() connects (within 1 s).
#include <cstdint>
#include <optional>
#include <string>

#include "coop/drivers/bytes.hpp"

namespace coop::drivers {

/// A device path's TCP endpoint: none when the path is not "tcp://..." (a device file); a path that starts
/// so but is not "tcp://HOST:PORT" with PORT in 1..65535 sets *why.
struct TcpEndpoint {
  std::string host;
  std::uint16_t port = 0;
};
std::optional<TcpEndpoint> tcp_endpoint(const std::string& device_path, std::string* why);

class SerialPort {
 public:
  SerialPort(std::string path, int baud);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  const std::string& path() const { return path_; }
  /// Opens and configures the device; false with the reason (the path and the system's error) in *why.
  bool open(std::string* why);
  void close();
  bool is_open() const { return fd_ >= 0; }
  /// Writes every byte within timeout_s; false (the port closed when the device is gone) with the reason.
  bool write(const Bytes& bytes, double timeout_s, std::string* why);
  /// What arrives within timeout_s (empty: nothing came); none when the device is gone (the port is then
  /// closed) or not open, with the reason.
  std::optional<Bytes> read(double timeout_s, std::string* why);

 private:
  std::string path_;
  bool open_socket(const TcpEndpoint& endpoint, std::string* why);
  int baud_;
  int fd_ = -1;
  bool socket_ = false;
};

/// When to try to reopen a lost device: at once, then after 0.1 s, doubling up to `max_s`; reset on success.
/// The time is passed in (s, any monotonic origin).
class ReopenBackoff {
 public:
  explicit ReopenBackoff(double first_s = 0.1, double max_s = 2.0) : first_s_(first_s), max_s_(max_s) {}
  bool due(double now) const { return now >= next_; }
  /// An attempt at `now` failed: the next one is later.
  void failed(double now);
  void succeeded();
  double next_attempt() const { return next_; }

 private:
  double first_s_, max_s_, delay_s_ = 0.0, next_ = 0.0;
};

}  // namespace coop::drivers
