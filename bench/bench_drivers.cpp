// The drivers' period, as a robot's Pi runs it: one arm period (SYNC READ of the joints + SYNC WRITE of
// goals and speeds) and one base period (SET_WHEEL_VEL with its STATE back), each over a pseudo-terminal to
// the simulated board (the bytes through the kernel's tty layer, the board answering on its own thread), and
// the decoding alone (no I/O). The period's budget is the driver loop's 20 ms; on a robot the serial line's
// bytes (1 Mbaud arm, 115200 baud base) add their time on the wire.
#include <benchmark/benchmark.h>

#include "coop/drivers/arm.hpp"
#include "coop/drivers/base.hpp"
#include "coop/drivers/simulated_serial_device.hpp"
#include "coop/drivers/qtm.hpp"
#include "coop/drivers/serial_port.hpp"
#include "coop/drivers/sim_arbotix.hpp"
#include "coop/drivers/sim_base_board.hpp"

using namespace coop::drivers;

namespace {

ArmSettings three_joints() {
  ArmSettings s;
  for (std::uint8_t id : {2, 3, 4}) s.joints.push_back({id, id == 4 ? dynamixel::mx_28() : dynamixel::mx_64(), 1, 2048});
  s.min_rad = {-1.5, -1.5, -1.5};
  s.max_rad = {1.5, 1.5, 1.5};
  s.status_every = 10;
  return s;
}

void BM_ArmPeriodOverPty(benchmark::State& state) {
  SimArbotix board({{2, dynamixel::mx_64(), 2048}, {3, dynamixel::mx_64(), 2048}, {4, dynamixel::mx_28(), 2048}});
  SimulatedSerialDevice pty([&](const Bytes& b) { return board.receive(b); }, [&](double dt) { board.advance(dt); }, 0.0005);
  SerialPort port(pty.path(), 1000000);
  std::string why;
  if (!port.open(&why)) state.SkipWithError(why.c_str());
  SerialLink link(port);
  ArmDriver arm(link, three_joints());
  if (!arm.enable(&why)) state.SkipWithError(why.c_str());
  const std::vector<double> rates = {0.1, -0.1, 0.05};
  for (auto _ : state) benchmark::DoNotOptimize(arm.cycle(rates, 0.02));
  state.counters["timeouts"] = static_cast<double>(arm.counters().rx_timeout);
}
BENCHMARK(BM_ArmPeriodOverPty)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_BasePeriodOverPty(benchmark::State& state) {
  SimBaseBoard board;
  SimulatedSerialDevice pty(
      [&](const Bytes& b) {
        Bytes out = board.take_unsolicited();
        const Bytes reply = board.receive(b);
        out.insert(out.end(), reply.begin(), reply.end());
        return out;
      },
      [&](double dt) { board.advance(dt); }, 0.0005);
  SerialPort port(pty.path(), 115200);
  std::string why;
  if (!port.open(&why)) state.SkipWithError(why.c_str());
  SerialLink link(port);
  BaseDriver base(link, BaseSettings{});
  if (!base.hello(&why) || !base.arm(&why)) state.SkipWithError(why.c_str());
  for (auto _ : state) benchmark::DoNotOptimize(base.cycle(0.3, 0.1, -0.05, 0.2));
  state.counters["missed"] = static_cast<double>(base.counters().missed_replies);
}
BENCHMARK(BM_BasePeriodOverPty)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_DecodeSyncReadReply(benchmark::State& state) {
  SimArbotix board({{2, dynamixel::mx_64(), 2048}, {3, dynamixel::mx_64(), 2048}, {4, dynamixel::mx_28(), 2048}});
  const Bytes reply = board.receive(dynamixel::sync_read(dynamixel::reg::kPresentPosition, 4, {2, 3, 4}));
  for (auto _ : state) {
    dynamixel::PacketParser parser;
    parser.feed(reply);
    auto p = parser.next();
    benchmark::DoNotOptimize(dynamixel::sync_read_words(*p, 3, 4, 0));
  }
}
BENCHMARK(BM_DecodeSyncReadReply);

void BM_DecodeQtm6dFrame(benchmark::State& state) {
  qtm::Frame f;
  f.bodies.resize(3);
  for (auto& b : f.bodies) b.tracked = true;
  const Bytes bytes = qtm::data_6d(f);
  for (auto _ : state) {
    qtm::PacketParser parser;
    parser.feed(bytes);
    benchmark::DoNotOptimize(qtm::parse_6d(*parser.next()));
  }
}
BENCHMARK(BM_DecodeQtm6dFrame);

}  // namespace

BENCHMARK_MAIN();
