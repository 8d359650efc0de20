// coop_link_emulator: one network link with a delay and a loss, in user space, for the several-hosts tests
// (tests/deploy/netns_test.sh). This kernel has no netem, so the link is two TAP devices, one in each network
// namespace, and this process carries the Ethernet frames between them: each frame is dropped with the loss
// probability, or delivered `delay` later (per direction; the order is kept). The TAP devices exist while it
// runs. Usage:
//   coop_link_emulator NETNS_A TAP_A NETNS_B TAP_B DELAY_S LOSS [READY_FILE]
// NETNS_*: names under /var/run/netns (ip netns add); it writes READY_FILE once both devices exist.
// Ends on SIGTERM/SIGINT. Bad arguments: exit 2 with the reason.
#include <fcntl.h>
#include <linux/if.h>
#include <linux/if_tun.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

volatile sig_atomic_t stop = 0;
void on_signal(int) { stop = 1; }

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "coop_link_emulator: %s: %s\n", what.c_str(), std::strerror(errno));
  std::exit(3);
}

// A TAP device named `name` made in network namespace `netns` (this thread goes there and back).
int open_tap(const std::string& netns, const std::string& name) {
  const int here = open("/proc/self/ns/net", O_RDONLY | O_CLOEXEC);
  const int there = open(("/var/run/netns/" + netns).c_str(), O_RDONLY | O_CLOEXEC);
  if (here < 0 || there < 0) die("network namespace " + netns);
  if (setns(there, CLONE_NEWNET) != 0) die("setns " + netns);
  const int fd = open("/dev/net/tun", O_RDWR | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) die("/dev/net/tun");
  ifreq ifr{};
  ifr.ifr_flags = IFF_TAP | IFF_NO_PI;
  std::snprintf(ifr.ifr_name, IFNAMSIZ, "%s", name.c_str());
  if (ioctl(fd, TUNSETIFF, &ifr) != 0) die("TUNSETIFF " + name + " in " + netns);
  if (setns(here, CLONE_NEWNET) != 0) die("setns back");
  close(here);
  close(there);
  return fd;
}

struct Frame {
  double due_s;
  std::vector<unsigned char> bytes;
};

double number(const char* text, const char* what, double lo, double hi) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(v >= lo && v <= hi)) {
    std::fprintf(stderr, "coop_link_emulator: %s '%s' is not a number in [%g, %g]\n", what, text, lo, hi);
    std::exit(2);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 7 || argc > 8) {
    std::fprintf(stderr, "usage: coop_link_emulator NETNS_A TAP_A NETNS_B TAP_B DELAY_S LOSS [READY_FILE]\n");
    return 2;
  }
  const double delay_s = number(argv[5], "DELAY_S", 0.0, 10.0);
  const double loss = number(argv[6], "LOSS", 0.0, 1.0);
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  const int fd[2] = {open_tap(argv[1], argv[2]), open_tap(argv[3], argv[4])};
  if (argc == 8) std::ofstream(argv[7]) << "ready\n";
  std::mt19937_64 random(12345);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::deque<Frame> queue[2];  // queue[i]: frames read from side i, to be written to the other side
  unsigned long carried = 0, dropped = 0;
  std::vector<unsigned char> buffer(65536);
  while (!stop) {
    double next_due = 1e300;
    for (const auto& q : queue)
      if (!q.empty()) next_due = std::min(next_due, q.front().due_s);
    const double wait_s = next_due == 1e300 ? 0.1 : std::max(0.0, next_due - now_s());
    pollfd p[2] = {{fd[0], POLLIN, 0}, {fd[1], POLLIN, 0}};
    const int timeout_ms = static_cast<int>(std::ceil(std::min(wait_s, 0.1) * 1e3));
    if (poll(p, 2, timeout_ms) < 0 && errno != EINTR) die("poll");
    for (int side = 0; side < 2; ++side) {
      if (!(p[side].revents & POLLIN)) continue;
      for (;;) {
        const ssize_t n = read(fd[side], buffer.data(), buffer.size());
        if (n <= 0) break;
        if (uniform(random) < loss) {
          ++dropped;
          continue;
        }
        queue[side].push_back({now_s() + delay_s, std::vector<unsigned char>(buffer.begin(), buffer.begin() + n)});
      }
    }
    const double t = now_s();
    for (int side = 0; side < 2; ++side)
      while (!queue[side].empty() && queue[side].front().due_s <= t) {
        const auto& f = queue[side].front().bytes;
        if (write(fd[1 - side], f.data(), f.size()) == static_cast<ssize_t>(f.size())) ++carried;
        queue[side].pop_front();
      }
  }
  std::fprintf(stderr, "coop_link_emulator: %lu frames carried, %lu dropped\n", carried, dropped);
  return 0;
}
