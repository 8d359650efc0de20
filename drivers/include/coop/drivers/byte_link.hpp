#pragma once
// Where a driver's bytes go: a serial port on a robot, a simulated device in a test.
#include <optional>
#include <string>

#include "coop/drivers/bytes.hpp"

namespace coop::drivers {

class ByteLink {
 public:
  virtual ~ByteLink() = default;
  /// False with the reason when the bytes could not be sent (the link is gone, or a timeout).
  virtual bool send(const Bytes& bytes, std::string* why) = 0;
  /// What arrives within timeout_s (empty: nothing); none when the link is gone.
  virtual std::optional<Bytes> receive(double timeout_s, std::string* why) = 0;
};

class SerialPort;

/// A driver's bytes through a serial port (its write timeout 50 ms).
class SerialLink : public ByteLink {
 public:
  explicit SerialLink(SerialPort& port) : port_(port) {}
  bool send(const Bytes& bytes, std::string* why) override;
  std::optional<Bytes> receive(double timeout_s, std::string* why) override;

 private:
  SerialPort& port_;
};

}  // namespace coop::drivers
