// The drivers' codecs against the worked packets of the protocol notes (golden vectors, each re-checked by
// hand from its fields), byte by byte, in random chunks, with garbage and with every single-bit corruption.
#include <gtest/gtest.h>
#include <pty.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <chrono>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <thread>

#include "coop/core/error.hpp"
#include "coop/drivers/arm.hpp"
#include "coop/drivers/base.hpp"
#include "coop/drivers/base_board.hpp"
#include "coop/drivers/dynamixel.hpp"
#include "coop/drivers/mecanum.hpp"
#include "coop/drivers/qtm.hpp"
#include "coop/drivers/qtm_client.hpp"
#include "coop/drivers/serial_port.hpp"
#include "coop/drivers/simulated_serial_device.hpp"
#include "coop/drivers/sim_arbotix.hpp"
#include "coop/drivers/sim_base_board.hpp"
#include "coop/drivers/sim_qtm_server.hpp"
#include "coop/drivers/simulated_robot.hpp"
#include "coop/drivers/robot_config.hpp"
#include "../scratch_dir.hpp"

using coop::drivers::Bytes;
namespace dxl = coop::drivers::dynamixel;
namespace board = coop::drivers::base_board;
namespace mec = coop::drivers::mecanum;

namespace {

// SYNC READ reply for IDs 2, 3, 4 at Present Position, ID 4 absent: 2048, 3100, failed
const Bytes kSyncReadReply = {0xFF, 0xFF, 0xFE, 0x08, 0x00, 0x00, 0x08, 0x1C, 0x0C, 0xFF, 0xFF, 0xCB};
// the board's model (300) and version from a READ of ID 253
const Bytes kBoardProbeReply = {0xFF, 0xFF, 0xFD, 0x06, 0x00, 0x2C, 0x01, 0x00, 0xFD, 0xD2};
// ID 1 status with overload + overheating (ROBOTIS' example)
const Bytes kOverloadStatus = {0xFF, 0xFF, 0x01, 0x02, 0x24, 0xD8};
// ID 3 temperature 70 C with the same bits
const Bytes kTemperatureStatus = {0xFF, 0xFF, 0x03, 0x03, 0x24, 0x46, 0x8F};
// SET_WHEEL_VEL (-0.2, 8.2, -0.2, 8.2) rad/s, ttl 250 ms, SEQ 7 (CRC 0xE53D)
const Bytes kWheelFrame = {0xA5, 0x5A, 0x0A, 0x07, 0x01, 0x38, 0xFF, 0x08, 0x20, 0x38, 0xFF, 0x08, 0x20, 0xFA, 0x00, 0x3D, 0xE5};

std::vector<dxl::Packet> parse_all(dxl::PacketParser& p) {
  std::vector<dxl::Packet> out;
  while (auto s = p.next()) out.push_back(*s);
  return out;
}

}  // namespace

TEST(Dynamixel, InstructionPacketsAreTheWorkedExamples) {
  EXPECT_EQ(dxl::sync_write(dxl::reg::kGoalPosition, 4,
                            {{2, {0x00, 0x08, 0x32, 0x00}}, {3, {0x00, 0x0C, 0x32, 0x00}}, {4, {0x00, 0x04, 0x64, 0x00}}}),
            (Bytes{0xFF, 0xFF, 0xFE, 0x13, 0x83, 0x1E, 0x04, 0x02, 0x00, 0x08, 0x32, 0x00, 0x03, 0x00, 0x0C, 0x32,
                   0x00, 0x04, 0x00, 0x04, 0x64, 0x00, 0x60}));
  EXPECT_EQ(dxl::sync_read(dxl::reg::kPresentPosition, 2, {2, 3, 4}),
            (Bytes{0xFF, 0xFF, 0xFE, 0x07, 0x84, 0x24, 0x02, 0x02, 0x03, 0x04, 0x47}));
  EXPECT_EQ(dxl::read(dxl::kBoardId, 0, 4), (Bytes{0xFF, 0xFF, 0xFD, 0x04, 0x02, 0x00, 0x04, 0xF8}));
  EXPECT_EQ(dxl::write(2, dxl::reg::kTorqueEnable, {1}), (Bytes{0xFF, 0xFF, 0x02, 0x04, 0x03, 0x18, 0x01, 0xDD}));
  EXPECT_THROW(dxl::sync_write(30, 4, {{2, {0x00, 0x08}}}), coop::Error);  // 2 bytes where 4 are due
}

TEST(Dynamixel, PacketsOfTheWorkedExamplesParse) {
  dxl::PacketParser p;
  p.feed(kSyncReadReply);
  p.feed(kBoardProbeReply);
  p.feed(kOverloadStatus);
  p.feed(kTemperatureStatus);
  const auto all = parse_all(p);
  ASSERT_EQ(all.size(), 4u);
  const auto words = dxl::sync_read_words(all[0], 3, 2);
  ASSERT_EQ(words.size(), 3u);
  EXPECT_EQ(words[0], std::optional<std::uint16_t>(2048));
  EXPECT_EQ(words[1], std::optional<std::uint16_t>(3100));
  EXPECT_FALSE(words[2]) << "a servo that did not answer";
  EXPECT_EQ(all[1].id, dxl::kBoardId);
  EXPECT_EQ(coop::drivers::get_u16(all[1].params.data()), 300);  // the ArbotiX's model number
  EXPECT_EQ(all[2].error(), dxl::kOverload | dxl::kOverheating);
  EXPECT_EQ(dxl::describe_errors(all[2].error()), "overheating, overload");
  EXPECT_EQ(all[3].params, Bytes{70});
  EXPECT_EQ(p.counters().ok, 4u);
  EXPECT_EQ(p.counters().bad_checksum + p.counters().resync_bytes, 0u);
}

TEST(Dynamixel, TheParserTakesBytesOneByOneAndInRandomChunks) {
  Bytes stream;
  for (int i = 0; i < 50; ++i)
    for (const Bytes* b : {&kSyncReadReply, &kOverloadStatus, &kBoardProbeReply}) stream.insert(stream.end(), b->begin(), b->end());
  for (int mode = 0; mode < 2; ++mode) {
    dxl::PacketParser p;
    std::mt19937 rng(mode);
    std::size_t at = 0, packets = 0;
    while (at < stream.size()) {
      const std::size_t n = mode == 0 ? 1 : std::min<std::size_t>(stream.size() - at, 1 + rng() % 17);
      p.feed(stream.data() + at, n);
      at += n;
      while (p.next()) ++packets;
    }
    EXPECT_EQ(packets, 150u) << (mode == 0 ? "byte by byte" : "random chunks");
    EXPECT_EQ(p.counters().resync_bytes, 0u);
  }
}

TEST(Dynamixel, GarbageAndFfRunsBeforeAHeaderAreSkippedAndCounted) {
  dxl::PacketParser p;
  p.feed(Bytes{0x12, 0x00, 0xFF, 0x33, 0xFF, 0xFF, 0xFF, 0xFF});  // noise, a lone FF, then a run of FF
  p.feed(kOverloadStatus);
  const auto all = parse_all(p);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].id, 1);
  EXPECT_EQ(p.counters().resync_bytes, 8u);  // the 8 bytes before the packet's own FF FF
}

// Protocol 1.0's one-byte checksum cannot catch everything: a length one too long that takes the next
// packet's first 0xFF as its checksum always sums right. A reply is therefore taken only with the ID and the
// length its request expects (the driver's transaction does); this test asserts that no corrupted packet
// passes the parser with the golden's ID and length and other content.
TEST(Dynamixel, EverySingleBitCorruptionOfAGoldenPacketIsRejected) {
  for (const Bytes* golden : {&kSyncReadReply, &kBoardProbeReply, &kOverloadStatus, &kTemperatureStatus}) {
    dxl::PacketParser reference;
    reference.feed(*golden);
    const auto expected = reference.next();
    ASSERT_TRUE(expected);
    for (std::size_t byte = 2; byte < golden->size(); ++byte)  // the header's corruptions are "no header"
      for (int bit = 0; bit < 8; ++bit) {
        Bytes bad = *golden;
        bad[byte] ^= static_cast<std::uint8_t>(1 << bit);
        dxl::PacketParser p;
        p.feed(bad);
        p.feed(kOverloadStatus);  // what follows still parses (unless the corrupted length swallowed it)
        for (const auto& s : parse_all(p)) {
          const bool as_requested = s.id == expected->id && s.params.size() == expected->params.size();
          if (as_requested) {
            EXPECT_EQ(s.params, expected->params) << "byte " << byte << " bit " << bit;
            EXPECT_EQ(s.error(), expected->error()) << "byte " << byte << " bit " << bit;
            EXPECT_EQ(golden, &kOverloadStatus) << "byte " << byte << " bit " << bit << ": only the intact packet after it";
          }
        }
      }
  }
}

TEST(Dynamixel, ATruncatedReplyIsHeldUntilDiscardedAndCounted) {
  dxl::PacketParser p;
  p.feed(kSyncReadReply.data(), 7);
  EXPECT_FALSE(p.next());
  EXPECT_EQ(p.buffered(), 7u);
  p.discard_partial();
  EXPECT_EQ(p.counters().truncated, 1u);
  p.feed(kOverloadStatus);
  EXPECT_TRUE(p.next());
}

TEST(Dynamixel, UnitsRoundTrip) {
  dxl::JointCalibration j;
  j.model = dxl::mx_64();
  j.zero_tick = 3072;
  j.sign = -1;
  EXPECT_NEAR(j.angle(3072), 0.0, 1e-15);
  EXPECT_NEAR(j.angle(2048), M_PI / 2, 1e-12);  // 1024 ticks the other way: a quarter turn
  for (int t = 0; t < 4096; t += 7) EXPECT_EQ(j.tick(j.angle(static_cast<std::uint16_t>(t))), t);
  EXPECT_EQ(j.tick(100.0), 0) << "clamped into the range";
  EXPECT_NEAR(dxl::mx_64().rad_per_tick, 0.0015340, 1e-7);
  EXPECT_NEAR(dxl::ax_12a().rad_per_tick, 0.0051133, 1e-7);
  EXPECT_NEAR(dxl::mx_64().rad_s_per_speed_unit, 0.011938, 1e-6);
  EXPECT_EQ(dxl::moving_speed_units(dxl::mx_64(), 0.0), 1) << "0 would mean no speed limit";
  EXPECT_EQ(dxl::moving_speed_units(dxl::mx_64(), -0.7), 58);  // 0.7 / 0.01194 = 58.6: down, never above the rate
  EXPECT_LE(58 * dxl::mx_64().rad_s_per_speed_unit, 0.7);
  EXPECT_EQ(dxl::moving_speed_units(dxl::mx_64(), 1e3), 1023);
  EXPECT_NEAR(dxl::present_speed_rad_s(dxl::mx_64(), 100), 100 * 0.011938, 1e-5);
  EXPECT_NEAR(dxl::present_speed_rad_s(dxl::mx_64(), 1024 + 100), -100 * 0.011938, 1e-5);
}

TEST(BaseBoard, CrcIsCcittFalse) {
  const std::string check = "123456789";
  EXPECT_EQ(board::crc16(reinterpret_cast<const std::uint8_t*>(check.data()), check.size()), 0x29B1);
}

TEST(BaseBoard, WheelCommandIsTheWorkedExample) {
  const auto twist = mec::BodyTwist{0.2, 0.0, 0.7};
  const auto rates = mec::wheel_rates(mec::Geometry{}, twist);
  EXPECT_NEAR(rates[0], -0.2, 1e-12);
  EXPECT_NEAR(rates[1], 8.2, 1e-12);
  EXPECT_NEAR(rates[2], -0.2, 1e-12);
  EXPECT_NEAR(rates[3], 8.2, 1e-12);
  EXPECT_EQ(board::encode(board::set_wheel_velocity(7, rates, 0.25)), kWheelFrame);
  EXPECT_THROW(board::set_wheel_velocity(1, {40.0, 0, 0, 0}, 0.25), coop::Error);
  EXPECT_THROW(board::set_wheel_velocity(1, {NAN, 0, 0, 0}, 0.25), coop::Error);
  EXPECT_THROW(board::set_wheel_velocity(1, {0, 0, 0, 0}, 2.0), coop::Error);
}

TEST(BaseBoard, FramesRoundTripThroughTheParserInAnyChunking) {
  board::State s;
  s.t_ms = 123456;
  s.encoder = {-5, 70000, -2147483647, 42};
  s.wheel_rad_s = {-0.2, 8.2, -0.2, 8.2};
  s.battery_v = 14.8;
  s.flags = board::State::kBoot | board::State::kEstop;
  s.rx_errors = 3;
  Bytes stream;
  for (int i = 0; i < 40; ++i) {
    const Bytes state = board::encode(board::encode_state(static_cast<std::uint8_t>(i), s));
    EXPECT_EQ(state.size(), 39u);
    stream.insert(stream.end(), state.begin(), state.end());
    stream.insert(stream.end(), kWheelFrame.begin(), kWheelFrame.end());
  }
  std::mt19937 rng(11);
  board::FrameParser p;
  std::size_t at = 0, states = 0, commands = 0;
  while (at < stream.size()) {
    const std::size_t n = std::min<std::size_t>(stream.size() - at, 1 + rng() % 23);
    p.feed(stream.data() + at, n);
    at += n;
    while (auto f = p.next()) {
      if (const auto st = board::decode_state(*f)) {
        EXPECT_EQ(st->t_ms, s.t_ms);
        EXPECT_EQ(st->encoder, s.encoder);
        for (int w = 0; w < 4; ++w) EXPECT_NEAR(st->wheel_rad_s[w], s.wheel_rad_s[w], 1e-12);
        EXPECT_NEAR(st->battery_v, 14.8, 1e-12);
        EXPECT_EQ(st->flags, s.flags);
        EXPECT_EQ(f->seq, states);
        ++states;
      } else {
        EXPECT_EQ(f->type, board::Type::set_wheel_velocity);
        ++commands;
      }
    }
  }
  EXPECT_EQ(states, 40u);
  EXPECT_EQ(commands, 40u);
  EXPECT_EQ(p.counters().resync_bytes, 0u);
  const board::Hello h{1, 2, 3, 768, 5};
  board::FrameParser q;
  q.feed(board::encode(board::encode_hello(h)));
  const auto f = q.next();
  ASSERT_TRUE(f);
  const auto back = board::decode_hello(*f);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->counts_per_wheel_rev, 768);
  EXPECT_EQ(f->seq, 0) << "unsolicited";
}

TEST(BaseBoard, CorruptionsGarbageAndBadLengthsAreDroppedAndCounted) {
  for (std::size_t byte = 2; byte < kWheelFrame.size(); ++byte)
    for (int bit = 0; bit < 8; ++bit) {
      Bytes bad = kWheelFrame;
      bad[byte] ^= static_cast<std::uint8_t>(1 << bit);
      board::FrameParser p;
      p.feed(bad);
      p.feed(kWheelFrame);
      std::vector<board::Frame> got;
      while (auto f = p.next()) got.push_back(*f);
      ASSERT_EQ(got.size(), 1u) << "byte " << byte << " bit " << bit << ": only the intact frame";
      EXPECT_EQ(board::encode(got[0]), kWheelFrame);
      EXPECT_GT(p.counters().resync_bytes, 0u);
    }
  board::FrameParser p;
  p.feed(Bytes{0x00, 0xA5, 0x11, 0xA5, 0x5A, 60, 0, 0x01});  // noise, a false start, a length over 48
  p.feed(kWheelFrame);
  ASSERT_TRUE(p.next());
  EXPECT_EQ(p.counters().bad_length, 1u);
}

TEST(Mecanum, ForwardKinematicsInvertsTheInverseAndSlipIsTheRest) {
  const mec::Geometry g{0.05, 0.17, 0.13};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const mec::BodyTwist t{u(rng) * 0.2, u(rng) * 0.2, u(rng) * 0.7};
    const auto w = mec::wheel_rates(g, t);
    const auto back = mec::body_twist(g, w);
    EXPECT_NEAR(back.vx_m_s, t.vx_m_s, 1e-12);
    EXPECT_NEAR(back.vy_m_s, t.vy_m_s, 1e-12);
    EXPECT_NEAR(back.wz_rad_s, t.wz_rad_s, 1e-12);
    EXPECT_NEAR(mec::slip_residual(g, w), 0.0, 1e-12);
  }
  // one wheel slipping: a residual
  auto w = mec::wheel_rates(g, {0.1, 0, 0});
  w[0] += 1.0;
  EXPECT_NEAR(mec::slip_residual(g, w), g.wheel_radius_m / 4, 1e-12);
}

TEST(Mecanum, WorldRatesRotateIntoTheBody) {
  const auto t = mec::world_to_body(M_PI / 2, 0.2, 0.0, 0.3);  // facing +y, moving +x: to its right
  EXPECT_NEAR(t.vx_m_s, 0.0, 1e-12);
  EXPECT_NEAR(t.vy_m_s, -0.2, 1e-12);
  EXPECT_NEAR(t.wz_rad_s, 0.3, 1e-12);
}

namespace qtm = coop::drivers::qtm;

namespace {
// a 6D frame: one body at (1250, -480.5, 95) mm, yaw +90 deg; timestamp 123456789 us, frame 4711
const Bytes kQtmFrame = {
    0x58, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x15, 0xCD, 0x5B, 0x07, 0x00, 0x00, 0x00, 0x00, 0x67, 0x12, 0x00, 0x00,
    0x01, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x40, 0x9C, 0x44, 0x00, 0x40, 0xF0, 0xC3, 0x00, 0x00, 0xBE, 0x42, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x3F,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0xBF, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x3F};
}  // namespace

TEST(Qtm, TheVersionCommandIsTheWorkedExample) {
  Bytes expected = {0x15, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00};
  for (char c : std::string("Version 1.18")) expected.push_back(static_cast<std::uint8_t>(c));
  expected.push_back(0);
  EXPECT_EQ(qtm::command("Version 1.18"), expected);
}

TEST(Qtm, TheWorkedDataFrameParsesInAnyChunkingAndEncodesBack) {
  ASSERT_EQ(kQtmFrame.size(), 88u);
  Bytes stream;
  for (int i = 0; i < 20; ++i) stream.insert(stream.end(), kQtmFrame.begin(), kQtmFrame.end());
  std::mt19937 rng(5);
  qtm::PacketParser p;
  std::size_t at = 0, frames = 0;
  while (at < stream.size()) {
    const std::size_t n = std::min<std::size_t>(stream.size() - at, 1 + rng() % 30);
    p.feed(stream.data() + at, n);
    at += n;
    while (auto packet = p.next()) {
      std::string why;
      const auto f = qtm::parse_6d(*packet, &why);
      ASSERT_TRUE(f) << why;
      EXPECT_EQ(f->timestamp_us, 123456789);
      EXPECT_EQ(f->frame_number, 4711u);
      ASSERT_EQ(f->bodies.size(), 1u);
      const auto& b = f->bodies[0];
      EXPECT_TRUE(b.tracked);
      EXPECT_NEAR(b.position_m[0], 1.25, 1e-9);
      EXPECT_NEAR(b.position_m[1], -0.4805, 1e-9);
      EXPECT_NEAR(b.position_m[2], 0.095, 1e-9);
      EXPECT_NEAR(b.yaw_rad(), M_PI / 2, 1e-12);
      EXPECT_EQ(qtm::data_6d(*f), kQtmFrame);
      ++frames;
    }
  }
  EXPECT_EQ(frames, 20u);
}

TEST(Qtm, ABodyQtmDoesNotSeeIsNotTracked) {
  qtm::Frame f;
  f.frame_number = 1;
  f.bodies.resize(2);
  f.bodies[0].tracked = true;
  f.bodies[1].tracked = false;  // sent as NaN
  qtm::PacketParser p;
  p.feed(qtm::data_6d(f));
  const auto back = qtm::parse_6d(*p.next());
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->bodies[0].tracked);
  EXPECT_FALSE(back->bodies[1].tracked);
}

TEST(Qtm, InconsistentSizesAreRefusedWithTheReason) {
  qtm::PacketParser p;
  Bytes bad = kQtmFrame;
  bad[24] = 0x50;  // the 6D component claims 80 bytes: past the packet
  p.feed(bad);
  std::string why;
  EXPECT_FALSE(qtm::parse_6d(*p.next(), &why));
  EXPECT_NE(why.find("component 0"), std::string::npos) << why;
  bad = kQtmFrame;
  bad[32] = 2;  // two bodies in a component sized for one
  p.feed(bad);
  EXPECT_FALSE(qtm::parse_6d(*p.next(), &why));
  EXPECT_NE(why.find("2 bodies"), std::string::npos) << why;
  qtm::PacketParser lost;
  lost.feed(Bytes{0x04, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00});  // a size below its own header
  EXPECT_THROW(lost.next(), coop::Error);
  qtm::PacketParser huge;
  huge.feed(Bytes{0xFF, 0xFF, 0xFF, 0x7F, 0x03, 0x00, 0x00, 0x00});
  EXPECT_THROW(huge.next(), coop::Error);
}

TEST(Qtm, FrameGapsAndStaleFramesAreCounted) {
  qtm::FrameTracker t;
  auto frame = [](std::uint32_t n, std::int64_t us) {
    qtm::Frame f;
    f.frame_number = n;
    f.timestamp_us = us;
    return f;
  };
  EXPECT_TRUE(t.take(frame(10, 1000)));
  EXPECT_TRUE(t.take(frame(11, 11000)));
  EXPECT_TRUE(t.take(frame(14, 41000)));  // 12 and 13 dropped
  EXPECT_FALSE(t.take(frame(13, 31000)));  // late
  EXPECT_FALSE(t.take(frame(15, 41000)));  // timestamp not newer
  EXPECT_EQ(t.dropped_frames(), 2u);
  EXPECT_EQ(t.stale_frames(), 2u);
}

// The serial port against a pty (the simulated devices' transport): bytes both ways, a quiet line, and an
// unplugged device (the master side closed) told apart from a quiet one.
namespace {
struct Pty {
  int master = -1, slave = -1;
  std::string path;
  Pty() {
    char name[256] = {};
    if (openpty(&master, &slave, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty failed");
    path = name;
    ::close(slave);  // the driver opens the path, as it would /dev/ttyUSB0
    slave = -1;
  }
  ~Pty() {
    if (master >= 0) ::close(master);
  }
  Bytes read_master(std::size_t n, double timeout_s) {
    Bytes out;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (out.size() < n && std::chrono::steady_clock::now() < deadline) {
      std::uint8_t buf[256];
      const ssize_t got = ::read(master, buf, std::min(sizeof buf, n - out.size()));
      if (got > 0) out.insert(out.end(), buf, buf + got);
      else usleep(1000);
    }
    return out;
  }
};
}  // namespace

TEST(SerialPort, BytesGoBothWaysAndAQuietLineIsNotAnUnpluggedOne) {
  Pty pty;
  coop::drivers::SerialPort port(pty.path, 115200);
  std::string why;
  ASSERT_TRUE(port.open(&why)) << why;
  const Bytes sync_read = dxl::sync_read(dxl::reg::kPresentPosition, 2, {2, 3, 4});
  ASSERT_TRUE(port.write(sync_read, 1.0, &why)) << why;
  EXPECT_EQ(pty.read_master(sync_read.size(), 2.0), sync_read) << "raw mode: every byte as written";
  ASSERT_EQ(::write(pty.master, kSyncReadReply.data(), kSyncReadReply.size()), static_cast<ssize_t>(kSyncReadReply.size()));
  Bytes got;
  for (int i = 0; i < 50 && got.size() < kSyncReadReply.size(); ++i) {
    const auto r = port.read(0.1, &why);
    ASSERT_TRUE(r) << why;
    got.insert(got.end(), r->begin(), r->end());
  }
  EXPECT_EQ(got, kSyncReadReply);
  const auto quiet = port.read(0.02, &why);
  ASSERT_TRUE(quiet) << "a quiet line is not a lost device";
  EXPECT_TRUE(quiet->empty());
  EXPECT_TRUE(port.is_open());
}

TEST(SerialPort, AnUnpluggedDeviceIsReportedAndThePortClosed) {
  auto pty = std::make_unique<Pty>();
  coop::drivers::SerialPort port(pty->path, 115200);
  std::string why;
  ASSERT_TRUE(port.open(&why)) << why;
  pty.reset();  // the master side closes: the USB adapter pulled out
  const auto r = port.read(0.5, &why);
  EXPECT_FALSE(r);
  EXPECT_NE(why.find("gone"), std::string::npos) << why;
  EXPECT_FALSE(port.is_open());
  EXPECT_FALSE(port.write({0x01}, 0.1, &why));
}

TEST(SerialPort, OpeningAMissingDeviceNamesItAndTheReopenBacksOff) {
  coop::drivers::SerialPort port("/dev/coop-no-such-device", 115200);
  std::string why;
  EXPECT_FALSE(port.open(&why));
  EXPECT_NE(why.find("/dev/coop-no-such-device"), std::string::npos) << why;
  coop::drivers::SerialPort odd_baud("/dev/null", 12345);
  EXPECT_FALSE(odd_baud.open(&why));
  EXPECT_NE(why.find("12345"), std::string::npos) << why;
  coop::drivers::ReopenBackoff b(0.1, 1.0);
  EXPECT_TRUE(b.due(0.0));
  b.failed(10.0);
  EXPECT_FALSE(b.due(10.05));
  EXPECT_TRUE(b.due(10.1));
  b.failed(10.1);
  EXPECT_DOUBLE_EQ(b.next_attempt(), 10.3);
  for (int i = 0; i < 10; ++i) b.failed(20.0);
  EXPECT_DOUBLE_EQ(b.next_attempt(), 21.0) << "at most the maximum";
  b.succeeded();
  EXPECT_TRUE(b.due(20.0));
}

// The simulated ArbotiX answers as the firmware does, and the arm driver commands rates through it.

namespace {

// the WidowX's joints alpha_1..3 on IDs 2, 3 (MX-64) and 4 (MX-28), zeros 2048, ID 3 inverted
coop::drivers::SimArbotix widowx() {
  return coop::drivers::SimArbotix({{1, dxl::mx_28(), 2048}, {2, dxl::mx_64(), 2048}, {3, dxl::mx_64(), 2048},
                                    {4, dxl::mx_28(), 2048}, {5, dxl::ax_12a(), 512}, {6, dxl::ax_12a(), 512}});
}

// the link to a simulated device in the same process: what the host sends is answered at once
class InMemoryLink : public coop::drivers::ByteLink {
 public:
  explicit InMemoryLink(std::function<Bytes(const Bytes&)> answer) : answer_(std::move(answer)) {}
  bool send(const Bytes& b, std::string*) override {
    if (mute) return true;
    const Bytes reply = answer_(b);
    pending_.insert(pending_.end(), reply.begin(), reply.end());
    return true;
  }
  std::optional<Bytes> receive(double, std::string*) override {
    Bytes out;
    out.swap(pending_);
    return out;
  }
  bool mute = false;  ///< the device stops answering

 private:
  std::function<Bytes(const Bytes&)> answer_;
  Bytes pending_;
};

struct SimLink : InMemoryLink {
  explicit SimLink(coop::drivers::SimArbotix& sim) : InMemoryLink([&sim](const Bytes& b) { return sim.receive(b); }) {}
};

coop::drivers::ArmSettings arm_settings() {
  coop::drivers::ArmSettings s;
  for (std::uint8_t id : {2, 3, 4}) {
    dxl::JointCalibration j;
    j.id = id;
    j.model = id == 4 ? dxl::mx_28() : dxl::mx_64();
    j.zero_tick = 2048;
    j.sign = id == 3 ? -1 : 1;
    s.joints.push_back(j);
  }
  s.min_rad = {-M_PI / 2, -M_PI / 2, -M_PI / 2};
  s.max_rad = {M_PI / 2, M_PI / 2, M_PI / 2};
  return s;
}

}  // namespace

TEST(SimArbotix, AnswersTheWorkedExamplesAsTheFirmwareDoes) {
  auto sim = widowx();
  EXPECT_EQ(sim.receive(dxl::read(dxl::kBoardId, 0, 4)), kBoardProbeReply);
  // a sync read of IDs 2, 3, 4 with ID 4 absent: its two bytes are 0xFF
  sim.set_present(4, false);
  const Bytes reply = sim.receive(dxl::sync_read(dxl::reg::kPresentPosition, 2, {2, 3, 4}));
  dxl::PacketParser p;
  p.feed(reply);
  const auto packet = p.next();
  ASSERT_TRUE(packet);
  EXPECT_EQ(packet->id, dxl::kBroadcastId);
  EXPECT_EQ(packet->error(), 0);
  const auto words = dxl::sync_read_words(*packet, 3, 2);
  EXPECT_EQ(words[0], std::optional<std::uint16_t>(2048));
  EXPECT_FALSE(words[2]);
  // a pass-through write is acknowledged without the servo (even an absent one); a read of it gets nothing
  EXPECT_EQ(sim.receive(dxl::write(4, dxl::reg::kTorqueEnable, {1})), (Bytes{0xFF, 0xFF, 0x04, 0x02, 0x00, 0xF9}));
  EXPECT_TRUE(sim.receive(dxl::read(4, dxl::reg::kPresentPosition, 2)).empty());
  // a 4-byte pass-through write is cut to 2 bytes: goal and speed need a sync write
  sim.receive(dxl::write(2, dxl::reg::kGoalPosition, {0x00, 0x09, 0x20, 0x00}));
  EXPECT_EQ(sim.word(2, dxl::reg::kGoalPosition), 0x0900);
  EXPECT_EQ(sim.word(2, dxl::reg::kMovingSpeed), 0) << "the speed bytes were dropped";
  // a pass-through read forwards the servo's real error bits
  sim.set_error_bits(3, dxl::kOverload);
  p.feed(sim.receive(dxl::read(3, dxl::reg::kPresentPosition, 2)));
  const auto status = p.next();
  ASSERT_TRUE(status);
  EXPECT_EQ(status->error(), dxl::kOverload);
}

TEST(ArmDriver, CommandedRatesMoveTheJointsAndTheReadbackFollows) {
  auto sim = widowx();
  SimLink link(sim);
  coop::drivers::ArmDriver arm(link, arm_settings());
  std::string why;
  ASSERT_TRUE(arm.enable(&why)) << why;
  const double period = 0.02;
  coop::drivers::JointReading r;
  for (int k = 0; k < 100; ++k) {  // 2 s: +0.3 rad/s on alpha_2, -2 rad/s (clamped to 0.7) on alpha_3
    r = arm.cycle({0.0, 0.3, -2.0}, period);
    sim.advance(period);
  }
  r = arm.cycle({0.0, 0.0, 0.0}, period);
  ASSERT_TRUE(r.angle_rad[0] && r.angle_rad[1] && r.angle_rad[2]);
  EXPECT_NEAR(*r.angle_rad[0], 0.0, 2 * dxl::mx_64().rad_per_tick) << "held";
  EXPECT_NEAR(*r.angle_rad[1], 0.3 * 2.0, 0.03) << "0.3 rad/s for 2 s";
  EXPECT_NEAR(*r.angle_rad[2], -0.7 * 2.0, 0.05) << "clamped to 0.7 rad/s";
  EXPECT_LT(sim.position_tick(3), 2048) << "ID 3 is inverted: a positive angle is fewer ticks";
  ASSERT_TRUE(r.rate_rad_s[1]);
  EXPECT_NEAR(*r.rate_rad_s[1], 0.3, 0.05);
  EXPECT_EQ(arm.counters().rx_timeout, 0u);
  // the commands stop: each servo halts at its last goal, at most max rate x T_lead further
  const double before = *r.angle_rad[2];
  for (int k = 0; k < 50; ++k) sim.advance(period);
  r = arm.cycle({0.0, 0.0, 0.0}, period);
  EXPECT_LE(std::abs(*r.angle_rad[2] - before), 0.7 * 0.1 + 1e-3);
}

// When the commands stop (the link cut, the controller gone), every servo is at rest within T_lead of the
// last write, at any rate and with the driver's periods late or early: its speed is what reaches its goal in
// T_lead. (Before, the goal was a period further than the speed covered in T_lead: 0.12 s at a steady rate,
// more when the servo led its reference.)
TEST(ArmDriver, WhenTheCommandsStopEveryServoIsAtRestWithinTheLead) {
  for (const double rate : {0.02, 0.05, 0.13, 0.3, 0.69}) {
    auto sim = widowx();
    SimLink link(sim);
    const auto settings = arm_settings();
    coop::drivers::ArmDriver arm(link, settings);
    std::string why;
    ASSERT_TRUE(arm.enable(&why)) << why;
    for (int k = 0; k < 60; ++k) {  // nominal periods of 20 ms, run 10 ms early or late in turn
      arm.cycle({rate, -rate, 0.5 * rate}, 0.02);
      sim.advance(k % 2 ? 0.03 : 0.01);
    }
    arm.cycle({rate, -rate, 0.5 * rate}, 0.02);  // the last write
    auto looked_at_late = sim;                     // the same servos, moved on in one step
    double last_move_s = 0.0;
    std::vector<double> before = {sim.position_tick(2), sim.position_tick(3), sim.position_tick(4)};
    for (int i = 1; i <= 400; ++i) {  // 0.4 s in steps of 1 ms
      sim.advance(0.001);
      const std::vector<double> now = {sim.position_tick(2), sim.position_tick(3), sim.position_tick(4)};
      if (now != before) last_move_s = i * 0.001;
      before = now;
    }
    EXPECT_GT(last_move_s, 0.01) << rate << " rad/s: it was moving";
    EXPECT_LE(last_move_s, settings.lead_s + 1e-3) << rate << " rad/s";
    // what one step of 0.4 s says of how long a servo moved is what 400 steps of 1 ms saw
    EXPECT_NEAR(looked_at_late.advance(0.4), last_move_s, 1e-3) << rate << " rad/s";
  }
}

TEST(ArmDriver, MovingSpeedThatReachesItsGoalRoundsUpButNeverAboveTheBound) {
  const double unit = dxl::mx_64().rad_s_per_speed_unit;
  EXPECT_EQ(dxl::moving_speed_units_reaching(dxl::mx_64(), 0.0, 0.7), 1) << "0 would mean no speed limit";
  EXPECT_EQ(dxl::moving_speed_units_reaching(dxl::mx_64(), 1.2 * unit, 0.7), 2);
  EXPECT_EQ(dxl::moving_speed_units_reaching(dxl::mx_64(), -3.0 * unit, 0.7), 3) << "an exact unit stays";
  EXPECT_EQ(dxl::moving_speed_units_reaching(dxl::mx_64(), 0.695, 0.7), 58) << "58.2 up is 59, above 0.7's 58";
  EXPECT_EQ(dxl::moving_speed_units_reaching(dxl::mx_64(), 1e3, 1e3), 1023);
}

TEST(ArmDriver, AServoThatDoesNotAnswerIsAFailedReadNotAnAngle) {
  auto sim = widowx();
  SimLink link(sim);
  coop::drivers::ArmDriver arm(link, arm_settings());
  sim.set_present(3, false);
  const auto r = arm.cycle({0.0, 0.0, 0.0}, 0.02);
  EXPECT_TRUE(r.angle_rad[0]);
  EXPECT_FALSE(r.angle_rad[1]);
  EXPECT_EQ(arm.counters().failed_reads, 1u);
  std::string why;
  EXPECT_TRUE(arm.enable(&why)) << "the board acknowledges a write for an absent servo: the ack proves nothing";
}

TEST(ArmDriver, RefusesSettingsThatDoNotAgree) {
  auto sim = widowx();
  SimLink link(sim);
  auto s = arm_settings();
  s.max_rad.pop_back();
  EXPECT_THROW(coop::drivers::ArmDriver(link, s), coop::Error);
  s = arm_settings();
  s.joints[0].sign = 2;
  EXPECT_THROW(coop::drivers::ArmDriver(link, s), coop::Error);
}

// The whole arm path as on a robot, the serial line a pty: the driver on its period, the simulated board
// answering on its own thread and moving the servos on the wall clock; then the cable pulled out.
namespace {
// The arm driver through a serial port to the simulated board (on a pty, or behind a TCP port): a joint moves
// 0.3 rad in 50 periods of 0.3 rad/s, and the pulled cable is reported.
void arm_moves_and_reports_the_pulled_cable(coop::drivers::SimulatedSerialDevice& device, coop::drivers::SerialPort& port) {
  std::string why;
  ASSERT_TRUE(port.open(&why)) << why;
  coop::drivers::SerialLink link(port);
  auto settings = arm_settings();
  settings.reply_timeout_s = 0.2;  // a loaded test machine (the real board answers within 15 ms)
  coop::drivers::ArmDriver arm(link, settings);
  ASSERT_TRUE(arm.enable(&why)) << why;
  const auto t0 = std::chrono::steady_clock::now();
  coop::drivers::JointReading r;
  for (int k = 0; k < 50; ++k) {
    r = arm.cycle({0.0, 0.3, 0.0}, 0.02);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r = arm.cycle({0.0, 0.0, 0.0}, 0.02);
  ASSERT_TRUE(r.angle_rad[1]) << arm.link_lost();
  // the reference runs 0.3 rad/s x 0.02 s per period: 0.3 rad after 50 periods, whatever the wall clock did,
  // and the servo (at 0.3 rad/s) is at most the look-ahead (0.03 rad) ahead of it or a slow host's lag behind
  EXPECT_NEAR(*r.angle_rad[1], 0.3, 0.04) << "after " << elapsed << " s";
  EXPECT_NEAR(*r.angle_rad[0], 0.0, 0.01);
  EXPECT_TRUE(arm.link_lost().empty());
  device.unplug();
  for (int k = 0; k < 3 && arm.link_lost().empty(); ++k) arm.cycle({0.0, 0.0, 0.0}, 0.02);  // TCP: a write may still go out
  EXPECT_FALSE(arm.link_lost().empty());
  EXPECT_NE(arm.link_lost().find("gone"), std::string::npos) << "link lost: " << arm.link_lost();
  EXPECT_FALSE(port.is_open());
}
}  // namespace

TEST(ArmOverSerial, RatesMoveTheJointsAndAnUnpluggedLineIsReported) {
  auto sim = widowx();
  coop::drivers::SimulatedSerialDevice device([&](const Bytes& b) { return sim.receive(b); }, [&](double dt) { sim.advance(dt); });
  coop::drivers::SerialPort port(device.path(), 115200);
  arm_moves_and_reports_the_pulled_cable(device, port);
}

// A serial device server's line (tcp://HOST:PORT): the same driver, the same behaviour.
TEST(ArmOverSerial, ThroughATcpSerialLineTheSameAndTheCutCableIsReported) {
  auto sim = widowx();
  coop::drivers::SimulatedSerialDevice device(0, [&](const Bytes& b) { return sim.receive(b); }, [&](double dt) { sim.advance(dt); });
  ASSERT_GT(device.tcp_port(), 0);
  coop::drivers::SerialPort port("tcp://127.0.0.1:" + std::to_string(device.tcp_port()), 1000000);
  arm_moves_and_reports_the_pulled_cable(device, port);
  std::string why;
  EXPECT_FALSE(port.open(&why));  // the cable is cut: nobody answers
  EXPECT_NE(why.find("refused"), std::string::npos) << why;
}

// An actuator that restarts connects again: the device takes the next connection when one closes.
TEST(SerialPort, ATcpDeviceTakesTheNextConnectionWhenOneCloses) {
  std::vector<Bytes> heard;
  coop::drivers::SimulatedSerialDevice device(0, [&](const Bytes& b) { heard.push_back(b); return Bytes{0x55, b.at(0)}; }, [](double) {});
  const std::string path = "tcp://localhost:" + std::to_string(device.tcp_port());
  for (std::uint8_t round = 1; round <= 2; ++round) {
    coop::drivers::SerialPort port(path, 115200);
    std::string why;
    ASSERT_TRUE(port.open(&why)) << why;
    ASSERT_TRUE(port.write({round}, 0.5, &why)) << why;
    Bytes got;
    for (int k = 0; k < 50 && got.size() < 2; ++k) {
      const auto r = port.read(0.1, &why);
      ASSERT_TRUE(r) << why;
      got.insert(got.end(), r->begin(), r->end());
    }
    EXPECT_EQ(got, (Bytes{0x55, round})) << "connection " << int(round);
  }
  device.with_device([&] { EXPECT_EQ(heard.size(), 2u); });
}

TEST(SerialPort, ATcpDevicePathIsHostAndPortOrItsErrorSaysSo) {
  std::string why;
  EXPECT_FALSE(coop::drivers::tcp_endpoint("/dev/ttyUSB0", &why));
  EXPECT_TRUE(why.empty());
  const auto ok = coop::drivers::tcp_endpoint("tcp://sim:4011", &why);
  ASSERT_TRUE(ok);
  EXPECT_TRUE(why.empty());
  EXPECT_EQ(ok->host, "sim");
  EXPECT_EQ(ok->port, 4011);
  for (const std::string bad : {"tcp://sim", "tcp://:4011", "tcp://sim:0", "tcp://sim:65536", "tcp://sim:40x1", "tcp://sim:"}) {
    why.clear();
    coop::drivers::tcp_endpoint(bad, &why);
    EXPECT_EQ(why, bad + ": expected tcp://HOST:PORT with PORT 1..65535");
    coop::drivers::SerialPort port(bad, 115200);
    EXPECT_FALSE(port.open(&why));
    EXPECT_EQ(why, bad + ": expected tcp://HOST:PORT with PORT 1..65535");
  }
}

// The base driver against the simulated base board, in one process (the board answers at once).
namespace {
// the board's unsolicited frames (HELLO at boot) come before its replies
struct SimBaseLink : InMemoryLink {
  explicit SimBaseLink(coop::drivers::SimBaseBoard& sim)
      : InMemoryLink([&sim](const Bytes& b) {
          Bytes out = sim.take_unsolicited();
          const Bytes reply = sim.receive(b);
          out.insert(out.end(), reply.begin(), reply.end());
          return out;
        }) {}
};

// a driver that said HELLO and armed its board
struct ArmedBase {
  coop::drivers::SimBaseBoard sim;
  SimBaseLink link{sim};
  coop::drivers::BaseDriver base{link, {}};
  ArmedBase() {
    std::string why;
    if (!base.hello(&why) || !base.arm(&why)) throw std::runtime_error(why);
  }
  /// `periods` of 20 ms at world x-rate `xdot`, the board's time moving on.
  coop::drivers::BaseReading drive(int periods, double xdot) {
    coop::drivers::BaseReading r;
    for (int k = 0; k < periods; ++k) {
      r = base.cycle(0.0, xdot, 0.0, 0.0);
      sim.advance(0.02);
    }
    return r;
  }
};
}  // namespace

TEST(BaseDriver, WorldRatesDriveTheWheelsAndTheReadingFollows) {
  coop::drivers::SimBaseBoard sim;
  SimBaseLink link(sim);
  coop::drivers::BaseDriver base(link, {});
  std::string why;
  ASSERT_TRUE(base.hello(&why)) << why;
  EXPECT_EQ(base.counts_per_wheel_rev(), 768);
  ASSERT_TRUE(base.arm(&why)) << why;
  coop::drivers::BaseReading r;
  for (int k = 0; k < 50; ++k) {  // 1 s at 50 Hz, 0.1 m/s forward
    r = base.cycle(0.0, 0.1, 0.0, 0.0);
    sim.advance(0.02);
  }
  r = base.cycle(0.0, 0.1, 0.0, 0.0);
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.twist.vx_m_s, 0.1, 1e-3);
  EXPECT_NEAR(r.twist.vy_m_s, 0.0, 1e-3);
  // 0.1 m/s / 0.05 m = 2 rad/s for 1 s, less the 50 ms lag; counts of 2 pi / 768
  for (int w = 0; w < 4; ++w) EXPECT_NEAR(r.wheel_angle_rad[w], 2.0 - 0.1, 0.03) << "wheel " << w;
  EXPECT_EQ(r.flags & coop::drivers::base_board::State::kBoot, 0) << "armed";
  // facing +y, a world +x rate is the body's -y
  for (int k = 0; k < 50; ++k) {
    r = base.cycle(M_PI / 2, 0.1, 0.0, 0.0);
    sim.advance(0.02);
  }
  EXPECT_NEAR(r.twist.vx_m_s, 0.0, 1e-3);
  EXPECT_NEAR(r.twist.vy_m_s, -0.1, 1e-3);
}

TEST(BaseDriver, TheBoardsTtlStopsTheWheelsWhenTheCommandsStop) {
  ArmedBase b;
  auto& sim = b.sim;
  b.drive(10, 0.2);
  EXPECT_GT(sim.wheel_rad_s()[0], 1.0);
  for (int k = 0; k < 25; ++k) sim.advance(0.02);  // 0.5 s without a command: past the 0.3 s ttl
  EXPECT_NEAR(sim.wheel_rad_s()[0], 0.0, 0.05);
  EXPECT_TRUE(sim.flags() & coop::drivers::base_board::State::kTtlExpired);
}

TEST(BaseDriver, TheEStopLatchesUntilAnExplicitArm) {
  ArmedBase b;
  auto& sim = b.sim;
  auto& base = b.base;
  std::string why;
  ASSERT_TRUE(base.stop(1, &why)) << why;
  for (int k = 0; k < 20; ++k) {
    const auto r = base.cycle(0.0, 0.2, 0.0, 0.0);
    EXPECT_TRUE(r.flags & coop::drivers::base_board::State::kEstop);
    sim.advance(0.02);
  }
  EXPECT_NEAR(sim.wheel_rad_s()[1], 0.0, 1e-12) << "commands are ignored while latched";
  ASSERT_TRUE(base.arm(&why));
  b.drive(20, 0.2);
  EXPECT_GT(sim.wheel_rad_s()[1], 1.0);
}

// A robot's simulated devices record when it last moved in their own time: a watcher that looks 0.5 s late
// (a loaded host) learns when the e-stop's braking (first order, 20 ms) brought the base under 1 mm/s.
TEST(SimulatedRobot, KnowsWhenItCameToRestHoweverLateItIsAsked) {
  auto config = coop::drivers::load_robot_config(std::string(COOP_SOURCE_DIR) + "/config/robots/lab-robot-1.yaml");
  const std::filesystem::path dir = coop_test::scratch_dir("simulated-robot");
  config.arm_serial.device = (dir / "arm").string();
  config.base_serial.device = (dir / "base").string();
  coop::drivers::SimulatedRobot world(config, {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, false);  // stepped
  EXPECT_TRUE(coop::drivers::SimulatedRobot::at_rest(world.rates()));
  EXPECT_EQ(world.last_motion_s(), -std::numeric_limits<double>::infinity()) << "it never moved";
  coop::drivers::SerialPort port(config.base_serial.device, config.base_serial.baud);
  std::string why;
  ASSERT_TRUE(port.open(&why)) << why;
  coop::drivers::SerialLink link(port);
  coop::drivers::BaseDriver base(link, {});
  ASSERT_TRUE(base.hello(&why) && base.arm(&why)) << why;
  for (int k = 0; k < 50; ++k) {  // 1 s at 0.2 m/s along x
    base.cycle(0.0, 0.2, 0.0, 0.0);
    world.advance(0.02);
  }
  const auto v = world.rates();
  const double v0 = std::hypot(v[0], v[1]);
  ASSERT_NEAR(v0, 0.2, 1e-3);
  EXPECT_FALSE(coop::drivers::SimulatedRobot::at_rest(v));
  EXPECT_NEAR(world.last_motion_s(), 1.0, 1e-9) << "moving in its last millisecond";
  ASSERT_TRUE(base.stop(1, &why)) << why;
  const double stopped_at = world.clock_s();
  EXPECT_DOUBLE_EQ(stopped_at, 1.0);
  world.advance(0.5);
  EXPECT_TRUE(coop::drivers::SimulatedRobot::at_rest(world.rates()));
  // |v| = v0 exp(-t / 0.02 s) (each 1 ms step exact): above 1 mm/s until 0.02 ln(v0 / 1e-3) = 0.106 s
  const double analytic = 0.02 * std::log(v0 / 1e-3);
  EXPECT_GE(world.last_motion_s() - stopped_at, analytic - 1e-3 - 1e-9);
  EXPECT_LE(world.last_motion_s() - stopped_at, analytic + 1e-9);
  std::filesystem::remove_all(dir);
}

TEST(BaseDriver, ABoardThatRebootsIsReportedAndItsEncodersReZeroed) {
  ArmedBase b;
  auto& sim = b.sim;
  auto& base = b.base;
  b.drive(20, 0.2);
  sim.reboot();
  const auto r = base.cycle(0.0, 0.2, 0.0, 0.0);
  EXPECT_TRUE(r.rebooted);
  EXPECT_TRUE(r.flags & coop::drivers::base_board::State::kBoot);
  for (int w = 0; w < 4; ++w) EXPECT_NEAR(r.wheel_angle_rad[w], 0.0, 1e-12);
  const auto after = base.cycle(0.0, 0.2, 0.0, 0.0);
  EXPECT_FALSE(after.rebooted) << "reported once";
}

TEST(BaseDriver, ThreeMissedRepliesAreALinkFault) {
  coop::drivers::SimBaseBoard sim;
  SimBaseLink link(sim);
  coop::drivers::BaseDriver base(link, {});
  std::string why;
  ASSERT_TRUE(base.hello(&why)) << why;
  link.mute = true;
  for (int k = 0; k < 2; ++k) EXPECT_FALSE(base.cycle(0.0, 0.1, 0.0, 0.0).valid);
  EXPECT_FALSE(base.link_fault());
  base.cycle(0.0, 0.1, 0.0, 0.0);
  EXPECT_TRUE(base.link_fault());
  link.mute = false;
  EXPECT_TRUE(base.cycle(0.0, 0.1, 0.0, 0.0).valid);
  EXPECT_FALSE(base.link_fault());
}

// The QTM client against the simulated QTM server on 127.0.0.1 (an ephemeral port).
namespace {
qtm::Frame scripted(std::uint32_t n) {  // body 0 moves 1 mm per frame in x; body 1 is never seen
  qtm::Frame f;
  f.bodies.resize(2);
  f.bodies[0].tracked = true;
  f.bodies[0].position_m[0] = 1e-3 * n;
  f.bodies[0].rotation[0] = 0;  // yaw +90 deg: R11 = 0, R21 = 1, R12 = -1
  f.bodies[0].rotation[1] = 1;
  f.bodies[0].rotation[3] = -1;
  f.bodies[0].rotation[4] = 0;
  return f;
}
}  // namespace

TEST(QtmClient, NegotiatesTheVersionNamesTheBodiesAndStreamsFrames) {
  coop::drivers::SimQtmServer server({"robot1", "object"}, scripted, {"1.17"});
  coop::drivers::QtmSettings s;
  s.port = server.port();
  coop::drivers::QtmClient client(s);
  std::string why;
  ASSERT_TRUE(client.connect(&why)) << why;
  EXPECT_EQ(client.version(), "1.17") << "1.18 refused, the next one taken";
  EXPECT_EQ(client.body_names(), (std::vector<std::string>{"robot1", "object"}));
  std::uint32_t last = 0;
  for (int i = 0; i < 20; ++i) {
    const auto f = client.next_frame(2.0, &why);
    ASSERT_TRUE(f) << why;
    ASSERT_EQ(f->bodies.size(), 2u);
    EXPECT_TRUE(f->bodies[0].tracked);
    EXPECT_NEAR(f->bodies[0].position_m[0], 1e-3 * f->frame_number, 1e-6);
    EXPECT_NEAR(f->bodies[0].yaw_rad(), M_PI / 2, 1e-6);
    EXPECT_FALSE(f->bodies[1].tracked) << "NaN on the wire: not tracked, never a stale pose";
    if (i > 0) {
      EXPECT_GT(f->frame_number, last);
    }
    last = f->frame_number;
  }
  EXPECT_FALSE(client.failed());
}

TEST(QtmClient, AStallIsATimeoutAndADroppedConnectionAFailure) {
  coop::drivers::SimQtmServer server({"robot1", "object"}, scripted);
  coop::drivers::QtmSettings s;
  s.port = server.port();
  coop::drivers::QtmClient client(s);
  std::string why;
  ASSERT_TRUE(client.connect(&why)) << why;
  ASSERT_TRUE(client.next_frame(2.0, &why)) << why;
  server.stall(0.5);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  while (client.next_frame(0.0001, &why)) {}  // what was already on its way
  EXPECT_FALSE(client.next_frame(0.1, &why));
  EXPECT_NE(why.find("no frame within"), std::string::npos) << why;
  EXPECT_FALSE(client.failed()) << "a stall is not a lost server";
  ASSERT_TRUE(client.next_frame(2.0, &why)) << "the stream resumes: " << why;
  server.close_client();
  for (int i = 0; i < 200 && !client.failed(); ++i) client.next_frame(0.05, &why);
  EXPECT_TRUE(client.failed());
  EXPECT_NE(why.find("closed"), std::string::npos) << why;
}

TEST(QtmClient, NoCommonVersionOrNoServerIsAClearError) {
  coop::drivers::SimQtmServer server({"robot1"}, scripted, {"1.25"});
  coop::drivers::QtmSettings s;
  s.port = server.port();
  coop::drivers::QtmClient client(s);
  std::string why;
  EXPECT_FALSE(client.connect(&why));
  EXPECT_NE(why.find("none of the versions"), std::string::npos) << why;
  coop::drivers::QtmSettings nobody;
  nobody.port = 1;  // nothing listens there
  coop::drivers::QtmClient lonely(nobody);
  EXPECT_FALSE(lonely.connect(&why));
  EXPECT_NE(why.find("127.0.0.1:1"), std::string::npos) << why;
  EXPECT_EQ(coop::drivers::body_names_of("<The_6D><Body><Name>a&amp;b</Name></Body><Body><Name>c</Name></Body></The_6D>"),
            (std::vector<std::string>{"a&b", "c"}));
}

TEST(ArmDriver, EveryTenthPeriodOneServosRealErrorBitsAreRead) {
  auto sim = widowx();
  SimLink link(sim);
  auto settings = arm_settings();
  settings.status_ids = {2, 3, 4, 1, 5, 6};  // the held servos too
  coop::drivers::ArmDriver arm(link, settings);
  sim.set_error_bits(5, dxl::kOverload | dxl::kOverheating);
  std::vector<std::uint8_t> seen;
  std::optional<coop::drivers::JointReading::ServoStatus> overloaded;
  for (int k = 0; k < 60; ++k) {
    const auto r = arm.cycle({0.0, 0.0, 0.0}, 0.02);
    EXPECT_EQ(r.status.has_value(), k % 10 == 0) << k;
    if (!r.status) continue;
    seen.push_back(r.status->id);
    EXPECT_NEAR(r.status->temperature_c, 40.0, 1e-12);
    EXPECT_NEAR(r.status->voltage_v, 12.0, 1e-12);
    if (r.status->error) overloaded = r.status;
  }
  EXPECT_EQ(seen, (std::vector<std::uint8_t>{2, 3, 4, 1, 5, 6}));
  ASSERT_TRUE(overloaded);
  EXPECT_EQ(overloaded->id, 5);
  EXPECT_EQ(overloaded->error, dxl::kOverload | dxl::kOverheating);
  sim.set_present(6, false);
  for (int k = 0; k < 60; ++k) arm.cycle({0.0, 0.0, 0.0}, 0.02);
  EXPECT_EQ(arm.counters().failed_status_reads, 1u) << "servo 6's turn, once in 60 periods";
}
