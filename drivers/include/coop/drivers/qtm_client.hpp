#pragma once
// Motion capture behind one interface (PoseSource), and its Qualisys backend: a QTM real-time client over TCP
// (TCP_NODELAY; little-endian port 22223 on the QTM PC): the welcome, version negotiation (each configured
// version in turn, newest first), the 6D bodies' names (GetParameters 6D), then 6D frames streamed at a
// frequency. A VRPN or another backend implements PoseSource the same way.
#include <optional>
#include <string>
#include <vector>

#include "coop/drivers/qtm.hpp"

namespace coop::drivers {

class PoseSource {
 public:
  virtual ~PoseSource() = default;
  /// The rigid bodies, in the order of Frame::bodies.
  virtual const std::vector<std::string>& body_names() const = 0;
  /// The next frame within timeout_s (none: nothing came, or the source failed: *why says which, and
  /// failed() tells).
  virtual std::optional<qtm::Frame> next_frame(double timeout_s, std::string* why) = 0;
  virtual bool failed() const = 0;
};

struct QtmSettings {
  std::string host = "127.0.0.1";
  std::uint16_t port = qtm::kLittleEndianPort;
  std::vector<std::string> versions = {"1.18", "1.17"};  ///< tried in this order
  int frequency_hz = 100;
  double timeout_s = 2.0;  ///< of each step of the session
};

class QtmClient : public PoseSource {
 public:
  explicit QtmClient(QtmSettings settings);
  ~QtmClient() override;
  QtmClient(const QtmClient&) = delete;
  QtmClient& operator=(const QtmClient&) = delete;

  /// Connects and runs the session up to streaming; false with the reason (refused, no welcome, no version
  /// the server supports, no 6D bodies, an error packet's text).
  bool connect(std::string* why);
  const std::string& version() const { return version_; }
  const std::vector<std::string>& body_names() const override { return bodies_; }
  std::optional<qtm::Frame> next_frame(double timeout_s, std::string* why) override;
  bool failed() const override { return fd_ < 0; }
  const qtm::FrameTracker& tracker() const { return tracker_; }

 private:
  std::optional<qtm::Packet> next_packet(double timeout_s, std::string* why);
  bool send(const Bytes& bytes, std::string* why);
  void close();
  QtmSettings s_;
  int fd_ = -1;
  qtm::PacketParser parser_;
  qtm::FrameTracker tracker_;
  std::string version_;
  std::vector<std::string> bodies_;
};

/// The 6D bodies' names of a GetParameters 6D reply (<The_6D><Body><Name>...</Name>); a name is unescaped of
/// the five XML entities.
std::vector<std::string> body_names_of(const std::string& xml);

}  // namespace coop::drivers
