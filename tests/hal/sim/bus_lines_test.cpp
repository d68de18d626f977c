// SimSpiBus timing and argument checks, SimDataReady, SimResetLine.
#include "sim_rig.hpp"

namespace simtest {
namespace {

TEST(SimSpiBus, RejectsBadArguments) {
  hal::sim::SimClock clock(0);
  hal::sim::SimSpiBus bus(clock);
  uint16_t mosi[2] = {0, 0};
  uint16_t miso[2] = {0, 0};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = 2;
  auto& dev = bus.device(0);
  EXPECT_EQ(dev.transfer(t), Status::kOk);
  hal::SpiTransfer bad = t;
  bad.mosi = nullptr;
  EXPECT_EQ(dev.transfer(bad), Status::kInvalidArgument);
  bad = t;
  bad.miso = nullptr;
  EXPECT_EQ(dev.transfer(bad), Status::kInvalidArgument);
  bad = t;
  bad.words = 0;
  EXPECT_EQ(dev.transfer(bad), Status::kInvalidArgument);
  bad = t;
  bad.clock_hz = 0;
  EXPECT_EQ(dev.transfer(bad), Status::kInvalidArgument);
  const int64_t before = clock.now_ns();
  EXPECT_EQ(bus.device(7).transfer(t), Status::kInvalidArgument);
  EXPECT_EQ(clock.now_ns(), before);  // a rejected transfer takes no time
}

TEST(SimSpiBus, EmptyChipSelectReadsZeroAndTakesBusTime) {
  hal::sim::SimClock clock(0);
  hal::sim::SimSpiBus bus(clock);
  uint16_t mosi[3] = {0x5600, 0, 0};
  uint16_t miso[3] = {0xAAAA, 0xAAAA, 0xAAAA};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = 3;
  t.clock_hz = 1'000'000;
  t.stall_us = 40;
  EXPECT_EQ(bus.device(2).transfer(t), Status::kOk);
  for (uint16_t w : miso) EXPECT_EQ(w, 0x0000);
  // Per-word assertions: 3 * (16 µs + 40 µs).
  EXPECT_EQ(clock.now_ns(), 3 * 56'000);
  t.hold_cs = true;
  t.clock_hz = 2'000'000;
  EXPECT_EQ(bus.device(2).transfer(t), Status::kOk);
  // One assertion of 48 bits at 2 MHz, then one stall.
  EXPECT_EQ(clock.now_ns(), 3 * 56'000 + 24'000 + 40'000);
  EXPECT_EQ(bus.device(0).chip_select(), 0);
  EXPECT_EQ(bus.device(1).chip_select(), 1);
  EXPECT_EQ(bus.device(3).chip_select(), 3);
}

TEST(SimSpiBus, RoutesByChipSelectAndDetaches) {
  hal::sim::SimClock clock(kPowerOnNs);
  ScriptSource src_a, src_b;
  Adis16448SimSettings sa, sb;
  sa.serial_num = 0x00AA;
  sb.serial_num = 0x00BB;
  Adis16448Sim a(src_a, sa), b(src_b, sb);
  hal::sim::SimSpiBus bus(clock);
  bus.attach(0, &a);
  bus.attach(1, &b);
  clock.advance_ns(205 * kMs);
  auto read_serial = [&](uint8_t cs) {
    uint16_t mosi[2] = {cmd::read(reg::SERIAL_NUM), 0};
    uint16_t miso[2] = {};
    hal::SpiTransfer t;
    t.mosi = mosi;
    t.miso = miso;
    t.words = 2;
    t.stall_us = 40;
    EXPECT_EQ(bus.device(cs).transfer(t), Status::kOk);
    return miso[1];
  };
  EXPECT_EQ(read_serial(0), 0x00AA);
  EXPECT_EQ(read_serial(1), 0x00BB);
  bus.attach(1, nullptr);
  EXPECT_EQ(read_serial(1), 0x0000);
  EXPECT_EQ(a.violations().total() + b.violations().total(), 0u);
}

TEST(SimSpiBus, InPlaceBuffersWork) {
  Rig rig;
  rig.boot();
  uint16_t buf[3] = {cmd::read(reg::PROD_ID), cmd::read(reg::SERIAL_NUM), 0};
  hal::SpiTransfer t;
  t.mosi = buf;
  t.miso = buf;
  t.words = 3;
  t.stall_us = 40;
  EXPECT_EQ(rig.dev().transfer(t), Status::kOk);
  EXPECT_EQ(buf[1], 0x4040);
  EXPECT_EQ(buf[2], 0x0001);
  uint16_t bur[14] = {cmd::kBurst};
  t.mosi = bur;
  t.miso = bur;
  t.words = 14;
  t.hold_cs = true;
  EXPECT_EQ(rig.dev().transfer(t), Status::kOk);
  EXPECT_EQ(bur[12], rig.chip.peek(reg::TEMP_OUT));
  EXPECT_EQ(rig.chip.violations().total(), 0u);
}

TEST(SimDataReady, NoEdgeSentinelIsNotANegativeTime) {
  // Edges before t = 0 are real (power-on at -1.25 s): the first one must be
  // reported, not mistaken for "no edge".
  Rig rig;
  const int64_t t = rig.edge();
  EXPECT_LT(t, 0);
  EXPECT_EQ(rig.chip.next_data_ready_after(rig.clock.now_ns()) > t, true);
  rig.chip.faults().no_data_ready = true;
  EXPECT_EQ(rig.chip.next_data_ready_after(rig.clock.now_ns()), Adis16448Sim::kNoEdge);
}

TEST(SimDataReady, DataReadyFollowsClockAcrossTwoChips) {
  // Two units with different phases on one bus: each line reports its own edges.
  hal::sim::SimClock clock(kPowerOnNs);
  ScriptSource src_a, src_b;
  Adis16448SimSettings sb;
  sb.phase_ns = 123'456;
  Adis16448Sim a(src_a), b(src_b, sb);
  hal::sim::SimDataReady dra(clock, a), drb(clock, b);
  int64_t ta = 0, tb = 0;
  ASSERT_EQ(dra.wait_edge(1'000'000, ta), Status::kOk);
  ASSERT_EQ(drb.wait_edge(1'000'000, tb), Status::kOk);
  EXPECT_EQ(tb - ta, 123'456);
  EXPECT_EQ(clock.now_ns(), tb);
}

}  // namespace
}  // namespace simtest
