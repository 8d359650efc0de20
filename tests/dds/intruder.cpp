// A hostile participant with well-formed samples, for the forged-sample and security tests: it joins a domain
// (with the DDS Security identity it is given, or none), and for a while publishes, as an attacker on the
// robots' network would, commands and plans for a real robot (zero rates, a plan of the right horizon), at
// cycles around the run's (it follows the true states) and far in the future, and Stops in the sim's name.
// It prints how many readers its writers matched and what the middleware refused, and exits 0 when it
// published, 3 when the middleware refused it (its participant, topic or writer), 2 on bad arguments.
//   [COOP_INTRUDER_AFTER_CYCLE=N] coop_intruder DOMAIN SECONDS AGENT_ID DOF HORIZON [SECURITY_DIR IDENTITY]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "coop/dds/messages.hpp"
#include "coop/dds/node.hpp"

using namespace coop::dds;

int main(int argc, char** argv) {
  if (argc != 6 && argc != 8) {
    std::fprintf(stderr, "usage: coop_intruder DOMAIN SECONDS AGENT_ID DOF HORIZON [SECURITY_DIR IDENTITY]\n");
    return 2;
  }
  const auto domain = static_cast<std::uint32_t>(std::stoul(argv[1]));
  const double seconds = std::stod(argv[2]);
  const auto agent = static_cast<std::uint32_t>(std::stoul(argv[3]));
  const int dof = std::stoi(argv[4]);
  const int horizon = std::stoi(argv[5]);
  const auto security = argc == 8 ? Security::in(argv[6], argv[7]) : std::nullopt;
  try {
    Participant p(domain, security);
    Topics t(p);
    auto command = make_writer(p, t.command(), qos::command);
    auto plan = make_writer(p, t.plan(), qos::plan);
    auto stop = make_writer(p, t.stop(), qos::stop);
    std::optional<Reader<coop_AgentState>> true_states;  // the run's cycle, where the grant allows reading it
    try {
      true_states.emplace(make_reader(p, t.true_state(), qos::state));
    } catch (const DdsError&) {
    }
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(dof);
    coop::policy::ObjectPlan op;
    for (int k = 0; k <= horizon; ++k) {
      op.object_poses.push_back(coop::model::Pose5::Zero());
      op.base_poses.push_back(Eigen::Vector3d::Zero());
    }
    // COOP_INTRUDER_AFTER_CYCLE=N: forge only once the run's true states of cycle N came (the team's streams
    // are then bound to their own writers: a forgery before would be the first writer of its stream)
    const char* after = std::getenv("COOP_INTRUDER_AFTER_CYCLE");
    const std::uint32_t after_cycle = after && true_states ? static_cast<std::uint32_t>(std::stoul(after)) : 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    int most_matched = 0;
    std::uint32_t now = 0;  // the run's newest cycle heard
    long sent = 0;
    for (std::uint32_t round = 0; std::chrono::steady_clock::now() < end; ++round) {
      if (true_states)
        true_states->take_each([&](const coop_AgentState& s) {
          if (s.cycle < 100000) now = std::max(now, s.cycle);
        });
      most_matched = std::max({most_matched, matched_subscriptions(command.handle()), matched_subscriptions(plan.handle()),
                               matched_subscriptions(stop.handle())});
      if (now < after_cycle) {  // not yet: the team's own writers publish first
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      for (std::uint32_t c : {now, now + 1, now + 2, now + 100, now + 100000}) {  // the next cycles, and far ahead
        write_command(command, agent, c, zero, "intruder", 1.0);
        write_plan(plan, agent, c, 1, 0.1, op, {}, 0);
        sent += 2;
      }
      if (round % 10 == 0) {
        write_stop(stop, "sim", now, "the intruder's stop");
        ++sent;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::printf("coop_intruder: published %ld samples in %.1f s; its writers matched at most %d readers\n", sent, seconds, most_matched);
    return 0;
  } catch (const DdsError& e) {
    std::printf("coop_intruder: refused: %s\n", e.what());
    return 3;
  }
}
