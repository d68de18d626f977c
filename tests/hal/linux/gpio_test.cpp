// Data-ready and reset lines against the fake GPIO seam.
#include <gtest/gtest.h>

#include "fake_gpio.hpp"
#include "hal/linux/gpio.hpp"

using hal::linux_io::GpioEdgeEvent;
using hal::linux_io::LinuxDataReady;

namespace {

constexpr int64_t kP = LinuxDataReady::kDefaultPeriodNs;

struct Rig {
  fake::Clock clock;
  fake::Gpio gpio{clock};
  std::shared_ptr<hal::linux_io::GpioChip> chip = gpio.open_chip("gpiochip0");
  std::unique_ptr<LinuxDataReady> drdy;
  std::shared_ptr<fake::EventLineState> s;
  Rig() {
    std::string err;
    drdy = hal::linux_io::open_data_ready(*chip, "gpiochip0", 17, clock, err);
    s = gpio.events[17];
  }
  void edge_at(int64_t t, bool rising = true) { s->future.push_back({t, GpioEdgeEvent{t, rising}}); }
};

}  // namespace

TEST(LinuxDataReady, ReturnsTheKernelTimestampOfTheNextEdge) {
  Rig r;
  ASSERT_TRUE(r.drdy);
  const int64_t t0 = r.clock.t_ns;
  r.s->wake_latency_ns = 150'000;  // we wake 150 µs after the edge
  r.edge_at(t0 + 1'000'000);
  int64_t edge = 0;
  ASSERT_EQ(r.drdy->wait_edge(10'000, edge), hal::Status::kOk);
  EXPECT_EQ(edge, t0 + 1'000'000);  // the kernel's stamp, not the wake-up time
  EXPECT_EQ(r.clock.t_ns, t0 + 1'150'000);
  EXPECT_EQ(r.drdy->counters().edges, 1u);
  EXPECT_EQ(r.drdy->counters().stale_edges, 0u);
}

TEST(LinuxDataReady, TimesOutAfterTheTimeout) {
  Rig r;
  const int64_t t0 = r.clock.t_ns;
  int64_t edge = -1;
  EXPECT_EQ(r.drdy->wait_edge(9'766, edge), hal::Status::kTimeout);
  EXPECT_EQ(r.clock.t_ns - t0, 9'766'000);
  EXPECT_EQ(edge, -1);
  EXPECT_EQ(r.drdy->counters().timeouts, 1u);
  // The drain polls with 0, then the wait uses the whole timeout.
  ASSERT_EQ(r.s->wait_timeouts.size(), 2u);
  EXPECT_EQ(r.s->wait_timeouts[0], 0);
  EXPECT_EQ(r.s->wait_timeouts[1], 9'766'000);
}

TEST(LinuxDataReady, EdgesQueuedBeforeTheCallAreDrainedAndTheNextOneReturned) {
  Rig r;
  const int64_t t0 = r.clock.t_ns;
  for (int i = 0; i < 3; ++i) r.edge_at(t0 + i * kP);
  r.edge_at(t0 + 3 * kP);
  r.clock.t_ns = t0 + 2 * kP + 100'000;  // the loop comes late: 3 edges are queued
  int64_t edge = 0;
  ASSERT_EQ(r.drdy->wait_edge(10'000, edge), hal::Status::kOk);
  EXPECT_EQ(edge, t0 + 3 * kP);
  EXPECT_EQ(r.drdy->counters().stale_edges, 3u);
  EXPECT_EQ(r.drdy->counters().missed_edges, 0u);  // nothing lost, only late
}

TEST(LinuxDataReady, FallingEdgesAreIgnored) {
  Rig r;
  const int64_t t0 = r.clock.t_ns;
  r.edge_at(t0 + 100'000, false);
  r.edge_at(t0 + 200'000, true);
  int64_t edge = 0;
  ASSERT_EQ(r.drdy->wait_edge(10'000, edge), hal::Status::kOk);
  EXPECT_EQ(edge, t0 + 200'000);
}

TEST(LinuxDataReady, QueueOverflowIsCountedAndTheGapGivesTheMissedEdges) {
  Rig r;
  const int64_t t0 = r.clock.t_ns;
  for (int i = 0; i < 22; ++i) r.edge_at(t0 + i * kP);
  // 20 edges happen while the loop is stuck: the kernel keeps 16, drops 4.
  r.clock.t_ns = t0 + 19 * kP + 1000;
  int64_t edge = 0;
  ASSERT_EQ(r.drdy->wait_edge(10'000, edge), hal::Status::kOk);
  EXPECT_EQ(r.s->dropped, 4u);
  EXPECT_EQ(edge, t0 + 20 * kP);
  const auto& c = r.drdy->counters();
  EXPECT_EQ(c.stale_edges, 16u);
  EXPECT_EQ(c.queue_full, 1u);
  // Queued edges 0..15, then edge 20: edges 16..19 are missing.
  EXPECT_EQ(c.missed_edges, 4u);
}

TEST(LinuxDataReady, ATimestampNotOnTheMonotonicClockFallsBackToTheReadTime) {
  Rig r;
  const int64_t t0 = r.clock.t_ns;
  // A pre-5.7 kernel stamps CLOCK_REALTIME: ~1.7e18 ns.
  r.s->future.push_back({t0 + 500'000, GpioEdgeEvent{1'700'000'000'000'000'000, true}});
  int64_t edge = 0;
  ASSERT_EQ(r.drdy->wait_edge(10'000, edge), hal::Status::kOk);
  EXPECT_EQ(edge, t0 + 500'000);
  EXPECT_EQ(r.drdy->counters().timestamp_fallbacks, 1u);
}

TEST(LinuxDataReady, WaitErrorsAreIoErrorsButEintrIsRetried) {
  Rig r;
  int64_t edge = 0;
  r.s->fail_wait_errno = EIO;
  EXPECT_EQ(r.drdy->wait_edge(1'000, edge), hal::Status::kIoError);
  EXPECT_EQ(r.drdy->last_errno(), EIO);
  r.s->fail_wait_errno = EINTR;
  r.edge_at(r.clock.t_ns + 10'000);
  EXPECT_EQ(r.drdy->wait_edge(1'000, edge), hal::Status::kOk);
}

TEST(LinuxDataReady, RequestFailureNamesChipLineAndErrno) {
  fake::Clock clock;
  fake::Gpio gpio(clock);
  gpio.busy[17] = EBUSY;
  auto chip = gpio.open_chip("gpiochip0");
  std::string err;
  EXPECT_EQ(hal::linux_io::open_data_ready(*chip, "gpiochip0", 17, clock, err), nullptr);
  EXPECT_EQ(err, "gpiochip0 line 17: Device or resource busy");
}

TEST(LinuxOutputLine, ResetIsActiveLowAndRequestedInactive) {
  fake::Clock clock;
  fake::Gpio gpio(clock);
  auto chip = gpio.open_chip("gpiochip0");
  std::string err;
  auto rst = hal::linux_io::open_output_line(*chip, "gpiochip0", 27, "probe-imu-reset", true, err);
  ASSERT_TRUE(rst) << err;
  auto& levels = gpio.outputs[27]->values;
  ASSERT_EQ(levels.size(), 1u);
  EXPECT_EQ(levels[0], 1);  // requested high: opening never resets the IMU
  EXPECT_EQ(rst->set(true), hal::Status::kOk);   // assert reset → LOW
  EXPECT_EQ(rst->set(false), hal::Status::kOk);  // release → HIGH
  EXPECT_EQ(levels, (std::vector<int>{1, 0, 1}));
  gpio.outputs[27]->fail_errno = EIO;
  EXPECT_EQ(rst->set(true), hal::Status::kIoError);
  EXPECT_EQ(rst->last_errno(), EIO);
}

TEST(LinuxOutputLine, ActiveHighMapsStraight) {
  EXPECT_EQ(hal::linux_io::LinuxOutputLine::level(true, false), 1);
  EXPECT_EQ(hal::linux_io::LinuxOutputLine::level(false, false), 0);
  EXPECT_EQ(hal::linux_io::LinuxOutputLine::level(true, true), 0);
  EXPECT_EQ(hal::linux_io::LinuxOutputLine::level(false, true), 1);
}

TEST(GpiodV1, RealProviderReportsAMissingChipThroughErrno) {
  // No GPIO chips on this machine: the real libgpiod v1 path must fail
  // cleanly (nullptr + errno), not crash. On a board with gpiochip0 the
  // chip opens, and that is fine too.
  errno = 0;
  auto chip = hal::linux_io::gpiod_v1_provider().open_chip("gpiochip-that-does-not-exist");
  EXPECT_EQ(chip, nullptr);
  EXPECT_NE(errno, 0);
}
