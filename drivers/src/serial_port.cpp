#include "coop/drivers/serial_port.hpp"

#include "coop/drivers/byte_link.hpp"
#include "coop/drivers/tcp.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

namespace coop::drivers {

namespace {

speed_t speed_of(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 57600: return B57600;
    case 115200: return B115200;
    case 1000000: return B1000000;
    default: return B0;
  }
}

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

int poll_ms(double seconds) { return std::max(0, static_cast<int>(seconds * 1e3 + 0.5)); }

}  // namespace

std::optional<TcpEndpoint> tcp_endpoint(const std::string& path, std::string* why) {
  const std::string scheme = "tcp://";
  if (path.compare(0, scheme.size(), scheme) != 0) return std::nullopt;
  const std::string rest = path.substr(scheme.size());
  const auto colon = rest.rfind(':');
  const std::string host = colon == std::string::npos ? std::string() : rest.substr(0, colon);
  const std::string port = colon == std::string::npos ? std::string() : rest.substr(colon + 1);
  const bool digits = !port.empty() && port.size() <= 5 && std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; });
  const long number = digits ? std::stol(port) : 0;
  if (host.empty() || number < 1 || number > 65535) {
    if (why) *why = path + ": expected tcp://HOST:PORT with PORT 1..65535";
    return TcpEndpoint{};
  }
  return TcpEndpoint{host, static_cast<std::uint16_t>(number)};
}

SerialPort::SerialPort(std::string path, int baud) : path_(std::move(path)), baud_(baud) {}

SerialPort::~SerialPort() { close(); }

void SerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool SerialPort::open(std::string* why) {
  close();
  const speed_t speed = speed_of(baud_);
  if (speed == B0) {
    if (why) *why = path_ + ": baud " + std::to_string(baud_) + " is not one of 9600, 19200, 57600, 115200, 1000000";
    return false;
  }
  std::string bad;
  if (const auto endpoint = tcp_endpoint(path_, &bad)) {
    if (!bad.empty()) {
      if (why) *why = bad;
      return false;
    }
    return open_socket(*endpoint, why);
  }
  const int fd = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (why) *why = path_ + ": " + std::strerror(errno);
    return false;
  }
  termios t{};
  if (tcgetattr(fd, &t) != 0) {
    if (why) *why = path_ + ": not a serial device (" + std::strerror(errno) + ")";
    ::close(fd);
    return false;
  }
  cfmakeraw(&t);  // 8 data bits, no parity, no echo, no line discipline
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~(CSTOPB | CRTSCTS);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  cfsetispeed(&t, speed);
  cfsetospeed(&t, speed);
  if (tcsetattr(fd, TCSANOW, &t) != 0) {
    if (why) *why = path_ + ": cannot configure (" + std::strerror(errno) + ")";
    ::close(fd);
    return false;
  }
  tcflush(fd, TCIOFLUSH);
  fd_ = fd;
  socket_ = false;
  return true;
}

bool SerialPort::open_socket(const TcpEndpoint& endpoint, std::string* why) {
  std::string failure;
  fd_ = tcp_connect(endpoint.host, endpoint.port, 1.0, &failure);
  socket_ = fd_ >= 0;
  if (!socket_ && why) *why = path_ + ": " + failure;
  return socket_;
}

bool SerialPort::write(const Bytes& bytes, double timeout_s, std::string* why) {
  if (fd_ < 0) {
    if (why) *why = path_ + ": not open";
    return false;
  }
  const double deadline = now_s() + timeout_s;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = socket_ ? ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL)  // no SIGPIPE
                              : ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      if (why) *why = path_ + ": the device is gone (write: " + std::strerror(errno) + ")";
      close();
      return false;
    }
    const double left = deadline - now_s();
    if (left <= 0) {
      if (why) *why = path_ + ": " + std::to_string(bytes.size() - done) + " bytes not written within the timeout";
      return false;
    }
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, poll_ms(left));
  }
  return true;
}

std::optional<Bytes> SerialPort::read(double timeout_s, std::string* why) {
  if (fd_ < 0) {
    if (why) *why = path_ + ": not open";
    return std::nullopt;
  }
  pollfd p{fd_, POLLIN, 0};
  const int ready = ::poll(&p, 1, poll_ms(timeout_s));
  if (ready == 0) return Bytes{};  // quiet
  if (ready < 0 && errno == EINTR) return Bytes{};
  Bytes out(512);
  const ssize_t n = ::read(fd_, out.data(), out.size());
  if (n > 0) {
    out.resize(static_cast<std::size_t>(n));
    return out;
  }
  if (n < 0 && (errno == EAGAIN || errno == EINTR) && !(p.revents & (POLLHUP | POLLERR))) return Bytes{};
  // readable (or hung up) and nothing to read, or an error: the device is gone
  if (why) *why = path_ + ": the device is gone (" + (n == 0 ? std::string("end of file") : std::string(std::strerror(errno))) + ")";
  close();
  return std::nullopt;
}

bool SerialLink::send(const Bytes& bytes, std::string* why) { return port_.write(bytes, 0.05, why); }

std::optional<Bytes> SerialLink::receive(double timeout_s, std::string* why) { return port_.read(timeout_s, why); }

void ReopenBackoff::failed(double now) {
  delay_s_ = delay_s_ == 0.0 ? first_s_ : std::min(max_s_, 2 * delay_s_);
  next_ = now + delay_s_;
}

void ReopenBackoff::succeeded() {
  delay_s_ = 0.0;
  next_ = 0.0;
}

}  // namespace coop::drivers
