// A hostile participant with well-formed samples, for the security tests: it joins a domain (with the DDS
// Security identity it is given, or none), and for a while publishes commands for a real robot (zero rates,
// cycles near the sim's) and Stops in the sim's name, as an attacker on the robots' network would. It prints
// how many readers its writers matched and what the middleware refused, and exits 0 when it published,
// 3 when the middleware refused it (its participant, topic or writer), 2 on bad arguments.
//   coop_intruder DOMAIN SECONDS AGENT_ID DOF [SECURITY_DIR IDENTITY]
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "coop/dds/messages.hpp"
#include "coop/dds/node.hpp"

using namespace coop::dds;

int main(int argc, char** argv) {
  if (argc != 5 && argc != 7) {
    std::fprintf(stderr, "usage: coop_intruder DOMAIN SECONDS AGENT_ID DOF [SECURITY_DIR IDENTITY]\n");
    return 2;
  }
  const auto domain = static_cast<std::uint32_t>(std::stoul(argv[1]));
  const double seconds = std::stod(argv[2]);
  const auto agent = static_cast<std::uint32_t>(std::stoul(argv[3]));
  const int dof = std::stoi(argv[4]);
  const auto security = argc == 7 ? Security::in(argv[5], argv[6]) : std::nullopt;
  try {
    Participant p(domain, security);
    Topics t(p);
    auto command = make_writer(p, t.command(), qos::command);
    auto stop = make_writer(p, t.stop(), qos::stop);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(dof);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    int most_matched = 0;
    for (std::uint32_t round = 0; std::chrono::steady_clock::now() < end; ++round) {
      most_matched = std::max({most_matched, matched_subscriptions(command.handle()), matched_subscriptions(stop.handle())});
      for (std::uint32_t c = 0; c < 300; c += 10) write_command(command, agent, round + c, zero, "intruder", 1.0);
      if (round % 10 == 0) write_stop(stop, "sim", round, "the intruder's stop");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::printf("coop_intruder: published for %.1f s; its writers matched at most %d readers\n", seconds, most_matched);
    return 0;
  } catch (const DdsError& e) {
    std::printf("coop_intruder: refused: %s\n", e.what());
    return 3;
  }
}
