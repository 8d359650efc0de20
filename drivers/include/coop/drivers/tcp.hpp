#pragma once
// A TCP connection for the drivers whose device is on the network (the QTM server, a serial device server).
#include <cstdint>
#include <string>

namespace coop::drivers {

/// Connects to host:port (a name or an address, IPv4 or IPv6) within timeout_s, never longer (a host that is
/// off does not answer a SYN: an unbounded connect() would hang for minutes). The socket is non-blocking with
/// TCP_NODELAY (the protocols' requests are a few bytes). -1 with "HOST:PORT: reason" in *why.
int tcp_connect(const std::string& host, std::uint16_t port, double timeout_s, std::string* why);

}  // namespace coop::drivers
