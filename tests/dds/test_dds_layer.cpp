// The DDS layer's own decisions, in one process: a burst of Stops loses none, and a peer that ends is "lost"
// only if it had not finished. Pinned to loopback (deploy/cyclonedds/loopback.xml); domains 111-112.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "coop/dds/messages.hpp"
#include "coop/dds/node.hpp"

namespace {

using namespace coop::dds;

void pin_to_loopback() {
  const std::string uri = "file://" + std::string(COOP_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml";
  setenv("CYCLONEDDS_URI", uri.c_str(), 1);
}

// Calls `poll` every 10 ms until it returns true or `seconds` have passed; returns its last answer.
template <class F>
bool poll_for(double seconds, F&& poll) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (poll()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

TEST(DdsLayer, StopsWrittenInABurstAreAllKeptUntilTaken) {
  pin_to_loopback();
  Participant p(111);
  Topics t(p);
  auto reader = make_reader(p, t.stop(), qos::stop);
  auto writer = make_writer(p, t.stop(), qos::stop);
  ASSERT_TRUE(poll_for(10.0, [&] { return matched_subscriptions(writer.handle()) >= 1; })) << "discovery";
  // the one that matters, then forged ones: with depth 1 (Stop has no key) only the last would be left
  write_stop(writer, "sim", 200, "finished");
  const int forged = qos::kStopDepth / 2;
  for (int i = 0; i < forged; ++i) write_stop(writer, "intruder", static_cast<std::uint32_t>(i), "halt everything");
  dds_wait_for_acks(writer.handle(), DDS_SECS(2));
  std::vector<std::string> reasons;
  reader.take_each([&](const coop_Stop& s) { reasons.emplace_back(s.reason); });
  ASSERT_EQ(reasons.size(), static_cast<std::size_t>(forged + 1));
  EXPECT_EQ(reasons.front(), "finished");
}

TEST(DdsLayer, APeerThatEndsAfterFinishingIsNotLostOneThatEndsRunningIs) {
  pin_to_loopback();
  NodeOptions o;
  o.scenario_path = std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml";
  o.domain = 112;
  NodeContext agent("agent-1", o);
  std::string reason;
  // a peer that reports FINISHED and ends: not a loss
  {
    Participant peer(112);
    Topics t(peer);
    auto status = make_writer(peer, t.status(), qos::status);
    ASSERT_TRUE(poll_for(10.0, [&] { return matched_subscriptions(status.handle()) >= 1; })) << "discovery";
    write_status(status, "agent-2", coop_LIFECYCLE_RUNNING, 5, 0.0, 0, 0, "");
    EXPECT_FALSE(poll_for(0.5, [&] { return agent.stop_received(&reason); })) << reason;
    write_status(status, "agent-2", coop_LIFECYCLE_FINISHED, 0, 0.0, 0, 0, "");
    dds_wait_for_acks(status.handle(), DDS_SECS(2));
  }
  EXPECT_FALSE(poll_for(1.0, [&] { return agent.stop_received(&reason); })) << reason;
  // one that ends while running: the team stops, naming it
  {
    Participant peer(112);
    Topics t(peer);
    auto status = make_writer(peer, t.status(), qos::status);
    ASSERT_TRUE(poll_for(10.0, [&] { return matched_subscriptions(status.handle()) >= 1; })) << "discovery";
    write_status(status, "sim", coop_LIFECYCLE_RUNNING, 7, 0.0, 0, 0, "");
    dds_wait_for_acks(status.handle(), DDS_SECS(2));
    EXPECT_FALSE(poll_for(0.5, [&] { return agent.stop_received(&reason); })) << reason;
  }
  ASSERT_TRUE(poll_for(2.0, [&] { return agent.stop_received(&reason); }));
  EXPECT_EQ(reason, "lost participant sim (it ended before the run finished)");
}

}  // namespace
