// Register-level ADIS16448 model, exercised with hand-written frame sequences.
#include <algorithm>

#include "sim_rig.hpp"

namespace simtest {
namespace {

namespace msc = adis16448::msc_ctrl;
namespace diag = adis16448::diag;
namespace burst = adis16448::burst;

// ---------------------------------------------------------------------------
// Register frames

TEST(Adis16448SimFrames, ProdIdIsAnsweredOneFrameLate) {
  Adis16448SimSettings s;
  s.serial_num = 0x1234;
  s.lot_id1 = 0x1824;
  Rig rig(s);
  rig.boot();
  const auto miso = rig.frames(
      {cmd::read(reg::PROD_ID), cmd::read(reg::SERIAL_NUM), cmd::read(reg::LOT_ID1), 0x0000});
  EXPECT_EQ(miso[0], 0x0000);  // nothing pending yet
  EXPECT_EQ(miso[1], 0x4040);  // PROD_ID, one frame late
  EXPECT_EQ(miso[2], 0x1234);
  EXPECT_EQ(miso[3], 0x1824);
  EXPECT_EQ(rig.chip.violations().total(), 0u);
}

TEST(Adis16448SimFrames, PowerOnDefaults) {
  Rig rig;
  rig.boot();
  EXPECT_EQ(rig.read(reg::MSC_CTRL), 0x0006);
  EXPECT_EQ(rig.read(reg::SMPL_PRD), 0x0001);
  EXPECT_EQ(rig.read(reg::SENS_AVG), 0x0402);
  EXPECT_EQ(rig.read(reg::LOT_ID2), 0x0000);
  EXPECT_EQ(rig.read(reg::SERIAL_NUM), 0x0001);
  EXPECT_EQ(rig.read(reg::XGYRO_OFF), 0x0000);
  EXPECT_EQ(rig.read(reg::GPIO_CTRL), 0x0000);
  EXPECT_EQ(rig.read(reg::ALM_CTRL), 0x0000);
}

TEST(Adis16448SimFrames, ByteWritesAndReadBack) {
  Rig rig;
  rig.boot();
  rig.write16(reg::XGYRO_OFF, 0xBEEF);
  EXPECT_EQ(rig.read(reg::XGYRO_OFF), 0xBEEF);
  // High byte first (VV's order) gives the same register.
  rig.frames({cmd::write(reg::ALM_MAG1 + 1, 0x12), cmd::write(reg::ALM_MAG1, 0x34)});
  EXPECT_EQ(rig.read(reg::ALM_MAG1), 0x1234);
  // A single byte write leaves the other byte alone.
  rig.frames({cmd::write(reg::XGYRO_OFF + 1, 0x01)});
  EXPECT_EQ(rig.read(reg::XGYRO_OFF), 0x01EF);
  rig.frames({cmd::write(reg::SENS_AVG, 0x04)});
  EXPECT_EQ(rig.read(reg::SENS_AVG), 0x0404);
  // An odd read address reads the register it belongs to.
  EXPECT_EQ(rig.read(reg::XGYRO_OFF + 1), 0x01EF);
  EXPECT_EQ(rig.chip.violations().total(), 0u);
}

TEST(Adis16448SimFrames, ReadOnlyRegistersIgnoreWrites) {
  Rig rig;
  rig.boot();
  const uint16_t seq = rig.chip.peek(reg::SEQ_CNT);
  const uint16_t gyro = rig.chip.peek(reg::XGYRO_OUT);
  rig.write16(reg::PROD_ID, 0x1111);
  rig.write16(reg::SERIAL_NUM, 0x2222);
  rig.write16(reg::LOT_ID1, 0x3333);
  rig.write16(reg::XGYRO_OUT, 0x4444);
  rig.write16(reg::TEMP_OUT, 0x5555);
  rig.write16(reg::SEQ_CNT, 0x6666);
  rig.write16(reg::FLASH_CNT, 0x7777);
  EXPECT_EQ(rig.read(reg::PROD_ID), 0x4040);
  EXPECT_EQ(rig.read(reg::SERIAL_NUM), 0x0001);
  EXPECT_EQ(rig.read(reg::LOT_ID1), 0x1824);
  EXPECT_EQ(rig.chip.peek(reg::XGYRO_OUT), gyro);
  EXPECT_NE(rig.chip.peek(reg::TEMP_OUT), 0x5555);
  EXPECT_NE(rig.chip.peek(reg::SEQ_CNT), 0x6666);
  EXPECT_GE(rig.chip.peek(reg::SEQ_CNT), seq);
  EXPECT_EQ(rig.read(reg::FLASH_CNT), 0x0000);
  EXPECT_EQ(rig.read(reg::GLOB_CMD), 0x0000);  // command register reads 0
}

// ---------------------------------------------------------------------------
// Sample clock and data-ready

class Adis16448SimDecimation : public ::testing::TestWithParam<unsigned> {};

TEST_P(Adis16448SimDecimation, DataReadyRateIs819_2Over2PowD) {
  const unsigned d = GetParam();
  const int64_t step = int64_t{1} << d;
  Rig rig;
  rig.boot();
  rig.write16(reg::SMPL_PRD, adis16448::smpl_prd::value(d));
  EXPECT_EQ(rig.read(reg::SMPL_PRD), adis16448::smpl_prd::value(d));
  int64_t prev_tick = -1;
  int64_t first = 0, last = 0;
  constexpr int kEdges = 33;
  for (int i = 0; i < kEdges; ++i) {
    const int64_t t = rig.edge();
    // Which internal tick is this? It must be exactly on the tick grid and a
    // multiple of 2^D, and consecutive edges 2^D ticks apart.
    const int64_t tick = (t - kPowerOnNs) * 8 / 9'765'625 + 1;
    const int64_t k = tick_ns(kPowerOnNs, tick) == t ? tick : tick - 1;
    ASSERT_EQ(tick_ns(kPowerOnNs, k), t) << "edge " << i << " off the 819.2 Hz grid";
    EXPECT_EQ(k % step, 0) << "edge " << i;
    if (prev_tick >= 0) {
      EXPECT_EQ(k - prev_tick, step) << "edge " << i;
    }
    prev_tick = k;
    if (i == 0) first = t;
    last = t;
  }
  // 32 periods of 2^D / 819.2 s = 2^D * 39.0625 ms, exact in ns.
  EXPECT_EQ(last - first, 32 * step * 1'220'703'125 / 1000);
  EXPECT_EQ(rig.chip.violations().total(), 0u);
}

INSTANTIATE_TEST_SUITE_P(D, Adis16448SimDecimation, ::testing::Values(0u, 2u, 4u));

TEST(Adis16448SimDataReady, EdgesLandOnMultiplesOf1Over204_8s) {
  Rig rig;
  rig.boot();
  rig.write16(reg::SMPL_PRD, adis16448::smpl_prd::value(2));
  rig.clock.advance_to(-20 * kMs);
  int64_t t = rig.edge();
  while (t < 0) t = rig.edge();
  EXPECT_EQ(t, 0);  // power-on at -1.25 s = -256/204.8 s
  for (int64_t k = 1; k <= 4096; ++k) {
    t = rig.edge();
    // k / 204.8 s = k * 10^10 / 2048 ns, floored.
    ASSERT_EQ(t, k * 10'000'000'000 / 2048) << "k = " << k;
  }
  EXPECT_EQ(rig.chip.violations().total(), 0u);
}

TEST(Adis16448SimDataReady, EdgeExactlyAtTheDeadlineIsReported) {
  Rig rig;
  rig.boot();
  rig.write16(reg::SMPL_PRD, adis16448::smpl_prd::value(2));
  rig.clock.advance_to(-1'000'000);  // the edge at t = 0 is 1000 µs away
  int64_t t = 1;
  EXPECT_EQ(rig.dr.wait_edge(999, t), Status::kTimeout);
  EXPECT_EQ(t, 1);  // untouched on timeout
  EXPECT_EQ(rig.clock.now_ns(), -1000);
  EXPECT_EQ(rig.dr.wait_edge(1, t), Status::kOk);  // 1 µs left: the edge is at the deadline
  EXPECT_EQ(t, 0);
  EXPECT_EQ(rig.clock.now_ns(), 0);
}

TEST(Adis16448SimDataReady, PhaseAndClockErrorMoveTheGrid) {
  Adis16448SimSettings s;
  s.phase_ns = 300'000;
  Rig shifted(s);
  shifted.boot();
  shifted.write16(reg::SMPL_PRD, adis16448::smpl_prd::value(2));
  shifted.clock.advance_to(-kMs);
  EXPECT_EQ(shifted.edge(), 300'000);

  Adis16448SimSettings f;
  f.clock_error_ppm = 1000;  // runs fast: 8192 ticks take 10 s / 1.001
  Rig fast(f);
  fast.boot();
  const int64_t t0 = fast.edge();
  int64_t t1 = t0;
  for (int i = 0; i < 8192; ++i) t1 = fast.edge();
  // 10^10 / 1.001 = 9990009990.0 ns; floors at both ends allow 1 ns.
  EXPECT_NEAR(static_cast<double>(t1 - t0), 9'990'009'990.0, 1.0);
}

TEST(Adis16448SimDataReady, NoEdgesBeforeStartUpAndWithDataReadyOff) {
  Rig rig;
  // The first edge comes after the 205 ms power-on start-up.
  const int64_t first = rig.edge();
  EXPECT_GE(first, kPowerOnNs + 205 * kMs);
  EXPECT_LT(first, kPowerOnNs + 205 * kMs + 1'300'000);
  rig.clock.advance_ns(100 * kUs);
  // DR enable (bit 2) cleared: no edges.
  rig.write16(reg::MSC_CTRL, 0x0002);
  int64_t t = 0;
  EXPECT_EQ(rig.dr.wait_edge(10'000, t), Status::kTimeout);
  // DIO2 selected: the wired DIO1 line stays quiet.
  rig.write16(reg::MSC_CTRL, 0x0007);
  EXPECT_EQ(rig.dr.wait_edge(10'000, t), Status::kTimeout);
  // External clock selected (SMPL_PRD[0] = 0): no samples at all.
  rig.write16(reg::MSC_CTRL, 0x0006);
  rig.write16(reg::SMPL_PRD, 0x0000);
  const uint32_t produced = rig.chip.samples_produced();
  EXPECT_EQ(rig.dr.wait_edge(10'000, t), Status::kTimeout);
  rig.clock.advance_ns(50 * kMs);
  (void)rig.read(reg::PROD_ID);
  EXPECT_EQ(rig.chip.samples_produced(), produced);
  rig.write16(reg::SMPL_PRD, 0x0001);
  EXPECT_EQ(rig.dr.wait_edge(10'000, t), Status::kOk);
}

TEST(Adis16448SimDataReady, TimeoutAdvancesClockAndDeadlineEdgeCounts) {
  Rig rig;
  rig.boot();
  const int64_t e1 = rig.edge();
  const int64_t period = 1'220'703;  // D = 0
  int64_t t = 0;
  // Deadline 1 µs before the next edge: timeout, the clock moves by the timeout.
  const uint32_t short_us = static_cast<uint32_t>(period / 1000 - 1);
  EXPECT_EQ(rig.dr.wait_edge(short_us, t), Status::kTimeout);
  EXPECT_EQ(rig.clock.now_ns(), e1 + static_cast<int64_t>(short_us) * 1000);
  // Then the edge itself, within a generous timeout.
  EXPECT_EQ(rig.dr.wait_edge(10'000, t), Status::kOk);
  EXPECT_GE(t - e1, period);
  EXPECT_LE(t - e1, period + 1);
  EXPECT_EQ(rig.clock.now_ns(), t);
}

// ---------------------------------------------------------------------------
// Burst and quantization

/// Wait for a sample carrying `v` and return its burst (CRC on).
std::vector<uint16_t> burst_of(Rig& rig, const PhysicalSample& v) {
  rig.source.value = v;
  rig.edge();
  return rig.burst();
}

TEST(Adis16448SimBurst, QuantizesKnownSampleWithCrc) {
  Rig rig;
  rig.boot();
  rig.write16(reg::MSC_CTRL, 0x0016);  // CRC on (WPI/ADI value)
  rig.write16(reg::SMPL_PRD, adis16448::smpl_prd::value(2));
  PhysicalSample v;
  v.gyro_dps[0] = 100.0f;    // 2500
  v.gyro_dps[1] = -0.6f;     // -15
  v.gyro_dps[2] = 0.13f;     // 3.25 -> 3
  v.accel_g[0] = 0.5f;       // 600
  v.accel_g[1] = -1.0f;      // -1200
  v.accel_g[2] = 2.0f;       // 2400
  v.mag_mgauss[0] = 161.15f; // 1127.7 -> 1128
  v.mag_mgauss[1] = 0.0f;
  v.mag_mgauss[2] = -537.6f; // -3762.07 -> -3762
  v.baro_mbar = 989.0f;      // 49450 = 0xC12A
  v.temp_c = 20.07f;         // -147.98 -> -148 = 0xFF6C (ADI's example word)
  const auto m = burst_of(rig, v);
  ASSERT_EQ(m.size(), burst::kWords);
  EXPECT_EQ(m[0], 0x0000);
  EXPECT_TRUE(m[burst::kDiag] & diag::kNewMagBaro);
  EXPECT_EQ(m[burst::kDiag] & diag::kErrorMask, 0);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kGyro + 0]), 2500);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kGyro + 1]), -15);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kGyro + 2]), 3);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kAccl + 0]), 600);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kAccl + 1]), -1200);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kAccl + 2]), 2400);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kMagn + 0]), 1128);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kMagn + 1]), 0);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kMagn + 2]), -3762);
  EXPECT_EQ(m[burst::kBaro], 0xC12A);
  EXPECT_EQ(m[burst::kTemp], 0xFF6C);
  EXPECT_EQ(m[burst::kCrc], adis16448::burst_crc(&m[burst::kGyro], burst::kDataWords));
  // The same words are in the registers, readable one by one.
  EXPECT_EQ(rig.read(reg::XGYRO_OUT), m[burst::kGyro]);
  EXPECT_EQ(rig.read(reg::TEMP_OUT), m[burst::kTemp]);
  EXPECT_EQ(rig.chip.violations().total(), 0u);
}

TEST(Adis16448SimBurst, CrcMatchesAdiVectorWhenFedAdiValues) {
  // Physical values that quantize to ADI's published example words; the
  // chip's CRC word must then be ADI's 0x9AF4.
  Rig rig;
  rig.boot();
  rig.write16(reg::MSC_CTRL, 0x0016);
  PhysicalSample v;
  const int16_t words[11] = {0x000F, -8, 0x000A, -447, -52, 0x0456, 0x0227, -605, -3054, 0, -148};
  for (int i = 0; i < 3; ++i) {
    v.gyro_dps[i] = words[i] * 0.04f;
    v.accel_g[i] = static_cast<float>(words[3 + i]) / 1200.0f;
    v.mag_mgauss[i] = static_cast<float>(words[6 + i]) * 0.1429f;
  }
  v.baro_mbar = 0xC13C * 0.02f;
  v.temp_c = 31.0f + static_cast<float>(words[10]) * 0.07386f;
  const auto m = burst_of(rig, v);
  const uint16_t adi[11] = {0x000F, 0xFFF8, 0x000A, 0xFE41, 0xFFCC, 0x0456,
                            0x0227, 0xFDA3, 0xF412, 0xC13C, 0xFF6C};
  for (size_t i = 0; i < 11; ++i) EXPECT_EQ(m[burst::kGyro + i], adi[i]) << "word " << i;
  EXPECT_EQ(m[burst::kCrc], 0x9AF4);
}

TEST(Adis16448SimBurst, SaturatesAtRangeLimits) {
  Rig rig;
  rig.boot();
  PhysicalSample hi;
  hi.gyro_dps[0] = 2000.0f;
  hi.gyro_dps[1] = -2000.0f;
  hi.gyro_dps[2] = 999.98f;  // 24999.5 -> 25000 (the limit itself)
  hi.accel_g[0] = 30.0f;
  hi.accel_g[1] = -30.0f;
  hi.accel_g[2] = 17.99f;    // 21588
  hi.mag_mgauss[0] = 5000.0f;
  hi.mag_mgauss[1] = -5000.0f;
  hi.mag_mgauss[2] = 1899.0f;  // 13289
  hi.baro_mbar = 1400.0f;      // 70000 -> 65535
  hi.temp_c = 250.0f;          // far above +2047 LSB
  auto m = burst_of(rig, hi);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kGyro + 0]), 25000);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kGyro + 1]), -25000);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kGyro + 2]), 25000);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kAccl + 0]), 21600);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kAccl + 1]), -21600);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kAccl + 2]), 21588);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kMagn + 0]), 13296);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kMagn + 1]), -13296);
  EXPECT_EQ(static_cast<int16_t>(m[burst::kMagn + 2]), 13289);
  EXPECT_EQ(m[burst::kBaro], 0xFFFF);
  EXPECT_EQ(m[burst::kTemp], 0x07FF);  // 12-bit maximum

  PhysicalSample lo;
  lo.baro_mbar = -5.0f;     // unsigned: clamps at 0
  lo.temp_c = -200.0f;      // 12-bit minimum, sign-extended
  lo.gyro_dps[0] = std::numeric_limits<float>::quiet_NaN();
  lo.accel_g[0] = -std::numeric_limits<float>::infinity();
  m = burst_of(rig, lo);
  EXPECT_EQ(m[burst::kBaro], 0x0000);
  EXPECT_EQ(m[burst::kTemp], 0xF800);
  EXPECT_EQ(m[burst::kGyro + 0], 0x0000);  // NaN -> 0
  EXPECT_EQ(static_cast<int16_t>(m[burst::kAccl + 0]), -21600);
}

TEST(Adis16448SimBurst, NegativeTemperatureSignExtendsAndBaroIsUnsigned) {
  Rig rig;
  rig.boot();
  PhysicalSample v;
  v.temp_c = -10.0f;        // -41 / 0.07386 = -555.1 -> -555 = 0xFDD5
  v.baro_mbar = 1000.0f;    // 50000 = 0xC350, above 0x7FFF
  auto m = burst_of(rig, v);
  EXPECT_EQ(m[burst::kTemp], 0xFDD5);
  EXPECT_EQ(m[burst::kBaro], 0xC350);
  v.temp_c = 31.0f;
  v.baro_mbar = 655.4f;     // 32770 = 0x8002
  m = burst_of(rig, v);
  EXPECT_EQ(m[burst::kTemp], 0x0000);
  EXPECT_EQ(m[burst::kBaro], 0x8002);
}

TEST(Adis16448SimBurst, PendingWordFirstCrcOffAndLengths) {
  Rig rig;
  rig.boot();
  rig.edge();
  // MISO[0] of a burst is what the previous frame's command left pending.
  rig.frames({cmd::read(reg::PROD_ID)});
  auto m = rig.burst();
  EXPECT_EQ(m[0], 0x4040);
  // Default MSC_CTRL has no CRC bit: the CRC slot is 0.
  EXPECT_EQ(m[burst::kCrc], 0x0000);
  // After a burst nothing is pending.
  EXPECT_EQ(rig.frames({0x0000})[0], 0x0000);
  // 13 words (no CRC slot) is a valid burst.
  m = rig.held(13);
  EXPECT_EQ(m.size(), 13u);
  EXPECT_EQ(m[burst::kTemp], rig.chip.peek(reg::TEMP_OUT));
  EXPECT_EQ(rig.chip.violations().total(), 0u);
  // Too short or too long: counted.
  rig.held(10);
  EXPECT_EQ(rig.chip.violations().bad_burst_length, 1u);
  m = rig.held(16);
  EXPECT_EQ(rig.chip.violations().bad_burst_length, 2u);
  EXPECT_EQ(m[14], 0x0000);
  EXPECT_EQ(m[15], 0x0000);
  // A held-CS transfer that is not a burst command: counted, nothing decoded.
  rig.frames({cmd::read(reg::SERIAL_NUM)});
  m = rig.held(3, cmd::write(reg::XGYRO_OFF, 0x55));
  EXPECT_EQ(rig.chip.violations().bad_burst_length, 3u);
  EXPECT_EQ(m[0], 0x0001);  // the pending SERIAL_NUM still comes out
  EXPECT_EQ(m[1], 0x0000);
  EXPECT_EQ(rig.read(reg::XGYRO_OFF), 0x0000);  // the write was not decoded
  EXPECT_EQ(rig.chip.violations().sclk_too_fast + rig.chip.violations().stall_too_short +
                rig.chip.violations().access_in_reset,
            0u);
}

// ---------------------------------------------------------------------------
// Reset, power-on, self-test

TEST(Adis16448SimReset, GlobCmdResetRestoresDefaultsAndRecoveryIsAViolation) {
  Rig rig;
  rig.boot();
  rig.write16(reg::MSC_CTRL, 0x0016);
  rig.write16(reg::SMPL_PRD, 0x0201);
  rig.write16(reg::XGYRO_OFF, 0x0123);
  ASSERT_EQ(rig.read(reg::SMPL_PRD), 0x0201);
  rig.edge();
  ASSERT_GT(rig.chip.peek(reg::SEQ_CNT), 0);
  // One byte write of GLOB_CMD bit 7 (as LNX does).
  rig.frames({cmd::write(reg::GLOB_CMD, 0x80)});
  const int64_t reset_at = rig.clock.now_ns();
  EXPECT_EQ(rig.chip.violations().total(), 0u);
  // Any frame in the 90 ms recovery is a violation and reads 0.
  rig.clock.advance_ns(10 * kMs);
  const auto m = rig.frames({cmd::read(reg::PROD_ID), 0x0000});
  EXPECT_EQ(m[0], 0x0000);
  EXPECT_EQ(m[1], 0x0000);
  EXPECT_EQ(rig.chip.violations().access_in_reset, 2u);
  // No data-ready during recovery.
  EXPECT_GE(rig.edge(), reset_at + 90 * kMs);
  EXPECT_EQ(rig.read(reg::MSC_CTRL), 0x0006);
  EXPECT_EQ(rig.read(reg::SMPL_PRD), 0x0001);
  EXPECT_EQ(rig.read(reg::XGYRO_OFF), 0x0000);
  EXPECT_EQ(rig.read(reg::PROD_ID), 0x4040);
  EXPECT_EQ(rig.chip.violations().access_in_reset, 2u);
}

TEST(Adis16448SimReset, ResetLineHeldThenRecovery) {
  Rig rig;
  rig.boot();
  rig.write16(reg::XGYRO_OFF, 0x0777);
  EXPECT_EQ(rig.rst.set(true), Status::kOk);
  rig.clock.advance_ns(10 * kMs);
  int64_t t = 0;
  EXPECT_EQ(rig.dr.wait_edge(50'000, t), Status::kTimeout);  // no data-ready in reset
  const uint32_t produced = rig.chip.samples_produced();
  rig.frames({cmd::read(reg::PROD_ID)});
  EXPECT_EQ(rig.chip.violations().access_in_reset, 1u);
  EXPECT_EQ(rig.rst.set(false), Status::kOk);
  const int64_t released = rig.clock.now_ns();
  rig.clock.advance_ns(89 * kMs);
  rig.frames({cmd::read(reg::PROD_ID)});
  EXPECT_EQ(rig.chip.violations().access_in_reset, 2u);
  EXPECT_EQ(rig.chip.samples_produced(), produced);
  rig.clock.advance_to(released + 90 * kMs);
  EXPECT_EQ(rig.read(reg::XGYRO_OFF), 0x0000);
  EXPECT_EQ(rig.chip.violations().access_in_reset, 2u);
  EXPECT_GE(rig.edge(), released + 90 * kMs);
}

TEST(Adis16448SimReset, AccessDuringPowerOnIsAViolation) {
  Rig rig;
  rig.clock.advance_ns(100 * kMs);
  EXPECT_EQ(rig.frames({cmd::read(reg::PROD_ID), 0x0000})[1], 0x0000);
  EXPECT_EQ(rig.chip.violations().access_in_reset, 2u);
  rig.boot();
  EXPECT_EQ(rig.read(reg::PROD_ID), 0x4040);
  EXPECT_EQ(rig.chip.violations().access_in_reset, 2u);
}

TEST(Adis16448SimSelfTest, PassRunsAndSelfClears) {
  Rig rig;
  rig.boot();
  rig.frames({0xB504});  // MSC_CTRL high byte, bit 10 (EZ thread 554126)
  const int64_t start = rig.clock.now_ns();
  rig.clock.advance_ns(20 * kMs);
  EXPECT_TRUE(rig.read(reg::MSC_CTRL) & msc::kSelfTest);  // running, access allowed
  rig.clock.advance_to(start + 45 * kMs);
  EXPECT_EQ(rig.read(reg::MSC_CTRL), 0x0006);
  EXPECT_EQ(rig.read(reg::DIAG_STAT) & diag::kErrorMask, 0);
  EXPECT_EQ(rig.chip.violations().total(), 0u);
}

// ---------------------------------------------------------------------------
// Protocol timing checks

TEST(Adis16448SimTiming, StallTooShortIsCounted) {
  Rig rig;
  rig.boot();
  rig.frames({cmd::read(reg::PROD_ID), 0, 0}, 1'000'000, 40);
  EXPECT_EQ(rig.chip.violations().stall_too_short, 0u);
  rig.frames({cmd::read(reg::PROD_ID), 0, 0}, 1'000'000, 39);
  // Words 2 and 3 follow 39 µs gaps; the first followed 40 µs.
  EXPECT_EQ(rig.chip.violations().stall_too_short, 2u);
  // The 39 µs after that transfer is too short for the next one too...
  rig.frames({0}, 1'000'000, 40);
  EXPECT_EQ(rig.chip.violations().stall_too_short, 3u);
  // ...unless the driver waits itself.
  rig.frames({0}, 1'000'000, 0);
  rig.clock.delay_us(40);
  rig.frames({0}, 1'000'000, 40);
  EXPECT_EQ(rig.chip.violations().stall_too_short, 3u);
  // A burst is one assertion: no stall inside, but one needed after it.
  rig.held(burst::kWords, cmd::kBurst, 1'000'000, 10);
  rig.frames({0});
  EXPECT_EQ(rig.chip.violations().stall_too_short, 4u);
}

TEST(Adis16448SimTiming, SclkTooFastIsCounted) {
  Rig rig;
  rig.boot();
  rig.frames({cmd::read(reg::PROD_ID), 0}, 2'000'000);
  EXPECT_EQ(rig.chip.violations().sclk_too_fast, 0u);
  rig.frames({cmd::read(reg::PROD_ID), 0}, 2'000'001);
  EXPECT_EQ(rig.chip.violations().sclk_too_fast, 2u);  // per frame
  rig.held(burst::kWords, cmd::kBurst, 1'000'000);
  EXPECT_EQ(rig.chip.violations().sclk_too_fast, 2u);
  rig.held(burst::kWords, cmd::kBurst, 2'000'000);  // fine for registers, not bursts
  EXPECT_EQ(rig.chip.violations().sclk_too_fast, 3u);
  EXPECT_EQ(rig.chip.violations().stall_too_short, 0u);
}

// ---------------------------------------------------------------------------
// Fault backdoor

size_t differing_bits(const std::vector<uint16_t>& a, const std::vector<uint16_t>& b, size_t from,
                      size_t n) {
  size_t bits = 0;
  for (size_t i = from; i < from + n; ++i) {
    bits += static_cast<size_t>(__builtin_popcount(static_cast<unsigned>(a[i] ^ b[i])));
  }
  return bits;
}

std::vector<uint16_t> clean_data(const Rig& rig) {
  std::vector<uint16_t> w(burst::kWords, 0);
  for (size_t i = 0; i < burst::kDataWords; ++i) {
    w[burst::kGyro + i] = rig.chip.peek(static_cast<uint8_t>(reg::XGYRO_OUT + 2 * i));
  }
  return w;
}

TEST(Adis16448SimFaults, CorruptNextBurstsFlipsOneDataBitAfterCrc) {
  Rig rig;
  rig.boot();
  rig.write16(reg::MSC_CTRL, 0x0016);
  PhysicalSample v;
  v.gyro_dps[0] = 1.0f;
  rig.source.value = v;
  rig.chip.faults().corrupt_next_bursts = 2;
  for (int i = 0; i < 3; ++i) {
    rig.edge();
    const auto m = rig.burst();
    const auto clean = clean_data(rig);
    const uint16_t crc_of_clean = adis16448::burst_crc(&clean[burst::kGyro], burst::kDataWords);
    EXPECT_EQ(m[burst::kCrc], crc_of_clean) << "burst " << i;  // CRC of the true data
    if (i < 2) {
      EXPECT_EQ(differing_bits(m, clean, burst::kGyro, burst::kDataWords), 1u) << "burst " << i;
      EXPECT_NE(adis16448::burst_crc(&m[burst::kGyro], burst::kDataWords), m[burst::kCrc]);
    } else {
      EXPECT_EQ(differing_bits(m, clean, burst::kGyro, burst::kDataWords), 0u);
    }
  }
  EXPECT_EQ(rig.chip.faults().corrupt_next_bursts, 0u);
}

TEST(Adis16448SimFaults, BadCrcNextBurstsSendsWrongCrcOnly) {
  Rig rig;
  rig.boot();
  rig.write16(reg::MSC_CTRL, 0x0016);
  rig.chip.faults().bad_crc_next_bursts = 1;
  rig.edge();
  auto m = rig.burst();
  EXPECT_EQ(differing_bits(m, clean_data(rig), burst::kGyro, burst::kDataWords), 0u);
  EXPECT_NE(m[burst::kCrc], adis16448::burst_crc(&m[burst::kGyro], burst::kDataWords));
  rig.edge();
  m = rig.burst();
  EXPECT_EQ(m[burst::kCrc], adis16448::burst_crc(&m[burst::kGyro], burst::kDataWords));
  EXPECT_EQ(rig.chip.faults().bad_crc_next_bursts, 0u);
}

TEST(Adis16448SimFaults, CorruptNextFramesFlipsOneMisoBit) {
  Rig rig;
  rig.boot();
  rig.chip.faults().corrupt_next_frames = 2;
  const auto m = rig.frames({cmd::read(reg::PROD_ID), cmd::read(reg::PROD_ID), 0});
  EXPECT_EQ(__builtin_popcount(static_cast<unsigned>(m[0] ^ 0x0000)), 1);
  EXPECT_EQ(__builtin_popcount(static_cast<unsigned>(m[1] ^ 0x4040)), 1);
  EXPECT_EQ(m[2], 0x4040);
  EXPECT_EQ(rig.chip.faults().corrupt_next_frames, 0u);
}

TEST(Adis16448SimFaults, StuckFreezesOutputsButDataReadyToggles) {
  Rig rig;
  rig.boot();
  PhysicalSample v;
  v.gyro_dps[2] = 10.0f;
  rig.source.value = v;
  rig.edge();
  const auto before = rig.burst();
  const uint16_t seq = rig.chip.peek(reg::SEQ_CNT);
  rig.chip.faults().stuck = true;
  v.gyro_dps[2] = -10.0f;
  v.temp_c = 40.0f;
  rig.source.value = v;
  const uint32_t produced = rig.chip.samples_produced();
  const int64_t e1 = rig.edge();
  const int64_t e2 = rig.edge();
  EXPECT_GT(e2, e1);
  const auto after = rig.burst();
  EXPECT_GE(rig.chip.samples_produced(), produced + 2);
  EXPECT_EQ(differing_bits(before, after, burst::kGyro, burst::kDataWords), 0u);
  EXPECT_EQ(rig.chip.peek(reg::SEQ_CNT), seq);
  EXPECT_FALSE(after[burst::kDiag] & diag::kNewMagBaro);
  rig.chip.faults().stuck = false;
  rig.edge();
  EXPECT_EQ(static_cast<int16_t>(rig.burst()[burst::kGyro + 2]), -250);
}

TEST(Adis16448SimFaults, DeadChipAnswersDeadMisoAndNoDataReady) {
  Rig rig;
  rig.boot();
  rig.chip.faults().dead = true;
  rig.chip.faults().dead_miso = 0xFFFF;
  auto m = rig.frames({cmd::read(reg::PROD_ID), 0, cmd::write(reg::XGYRO_OFF, 0x42)});
  EXPECT_EQ(m[0], 0xFFFF);
  EXPECT_EQ(m[1], 0xFFFF);
  EXPECT_EQ(m[2], 0xFFFF);
  for (uint16_t w : rig.burst()) EXPECT_EQ(w, 0xFFFF);
  int64_t t = 0;
  EXPECT_EQ(rig.dr.wait_edge(20'000, t), Status::kTimeout);
  rig.chip.faults().dead = false;
  EXPECT_EQ(rig.read(reg::XGYRO_OFF), 0x0000);  // the write was not taken
  EXPECT_EQ(rig.read(reg::PROD_ID), 0x4040);
  EXPECT_EQ(rig.dr.wait_edge(20'000, t), Status::kOk);
}

TEST(Adis16448SimFaults, NoDataReadyChipStillSamples) {
  Rig rig;
  rig.boot();
  rig.chip.faults().no_data_ready = true;
  int64_t t = 0;
  EXPECT_EQ(rig.dr.wait_edge(20'000, t), Status::kTimeout);
  const uint16_t seq = rig.read(reg::SEQ_CNT);
  rig.clock.advance_ns(10 * kMs);
  EXPECT_GE(rig.read(reg::SEQ_CNT), seq + 8);  // 819.2 Hz kept running
  rig.chip.faults().no_data_ready = false;
  EXPECT_EQ(rig.dr.wait_edge(20'000, t), Status::kOk);
}

TEST(Adis16448SimFaults, ForceDiagPersistsAcrossReads) {
  Rig rig;
  rig.boot();
  rig.chip.faults().force_diag = diag::kSpiFailure | diag::kMagTest;
  rig.edge();
  const uint16_t first = rig.read(reg::DIAG_STAT);
  EXPECT_EQ(first, diag::kSpiFailure | diag::kMagTest | diag::kNewMagBaro);
  EXPECT_EQ(rig.read(reg::DIAG_STAT), diag::kSpiFailure | diag::kMagTest);  // bit 7 cleared
  EXPECT_EQ(rig.burst()[burst::kDiag] & diag::kErrorMask, diag::kSpiFailure | diag::kMagTest);
  rig.chip.faults().force_diag = 0;
  EXPECT_EQ(rig.read(reg::DIAG_STAT), 0x0000);
}

TEST(Adis16448SimFaults, ProdIdOverride) {
  Rig rig;
  rig.boot();
  rig.chip.faults().prod_id = 0x4041;
  EXPECT_EQ(rig.read(reg::PROD_ID), 0x4041);
}

TEST(Adis16448SimFaults, SelfTestFailsOnceThenPasses) {
  Rig rig;
  rig.boot();
  rig.chip.faults().self_test_fails = true;
  rig.frames({0xB504});
  rig.clock.advance_ns(10 * kMs);
  EXPECT_EQ(rig.read(reg::DIAG_STAT) & diag::kSelfTestError, 0);  // not done yet
  rig.clock.advance_ns(36 * kMs);
  EXPECT_EQ(rig.read(reg::MSC_CTRL) & msc::kSelfTest, 0);
  const uint16_t d = rig.read(reg::DIAG_STAT);
  EXPECT_EQ(d & diag::kErrorMask, diag::kSelfTestError | diag::kGyroSelfTestMask |
                                      diag::kAcclSelfTestMask);
  EXPECT_FALSE(rig.chip.faults().self_test_fails);  // consumed
  EXPECT_EQ(rig.read(reg::DIAG_STAT) & diag::kErrorMask, 0);  // latched: cleared by the read
  rig.frames({0xB504});
  rig.clock.advance_ns(46 * kMs);
  EXPECT_EQ(rig.read(reg::DIAG_STAT) & diag::kErrorMask, 0);
  EXPECT_EQ(rig.chip.violations().total(), 0u);
}

// ---------------------------------------------------------------------------
// DIAG_STAT, SEQ_CNT, sources

TEST(Adis16448SimDiag, NewDataBitSetPerSampleAndClearedOnRead) {
  Rig rig;
  rig.boot();
  rig.edge();
  EXPECT_EQ(rig.read(reg::DIAG_STAT), diag::kNewMagBaro);
  EXPECT_EQ(rig.read(reg::DIAG_STAT), 0x0000);
  const uint16_t seq = rig.read(reg::SEQ_CNT);
  rig.edge();
  EXPECT_EQ(rig.chip.peek(reg::DIAG_STAT), diag::kNewMagBaro);
  EXPECT_EQ(rig.read(reg::SEQ_CNT), static_cast<uint16_t>(seq + 1));
}

TEST(Adis16448SimSource, ExhaustedSourceGivesEndOfStream) {
  Rig rig;
  rig.boot();
  rig.write16(reg::SMPL_PRD, adis16448::smpl_prd::value(2));
  rig.clock.advance_to(-kMs);
  rig.source.end_ns = 100 * 10'000'000'000 / 2048;  // rows k = 0..99 have data
  int64_t t = 0;
  int edges = 0;
  Status s = Status::kOk;
  while ((s = rig.dr.wait_edge(1'000'000, t)) == Status::kOk) {
    ++edges;
    rig.burst();
  }
  EXPECT_EQ(s, Status::kEndOfStream);
  EXPECT_EQ(edges, 100);
  EXPECT_EQ(t, 99 * 10'000'000'000 / 2048);
  EXPECT_TRUE(rig.chip.exhausted());
  EXPECT_EQ(rig.dr.wait_edge(1'000'000, t), Status::kEndOfStream);
  // The source was asked in strictly increasing order, and once more than
  // it had rows, never again after.
  EXPECT_TRUE(std::is_sorted(rig.source.times.begin(), rig.source.times.end()));
  EXPECT_EQ(std::adjacent_find(rig.source.times.begin(), rig.source.times.end()),
            rig.source.times.end());
  const size_t asked = rig.source.times.size();
  rig.clock.advance_ns(1'000 * kMs);
  (void)rig.read(reg::PROD_ID);
  EXPECT_EQ(rig.source.times.size(), asked);
}

TEST(Adis16448SimSource, LongIdleGapProcessesEveryOutputSampleOnce) {
  Rig rig;
  rig.boot();
  rig.edge();
  (void)rig.read(reg::PROD_ID);
  const size_t asked = rig.source.times.size();
  ASSERT_GT(asked, 0u);
  rig.clock.advance_ns(10'000 * kMs);  // 10 s idle at D = 0
  const int64_t to = rig.clock.now_ns();
  (void)rig.read(reg::PROD_ID);
  // Every internal tick after the last one asked before the gap, up to the
  // first frame after it, was asked for exactly once, in order.
  const int64_t last_before = rig.source.times[asked - 1];
  int64_t k = (last_before - kPowerOnNs) * 8 / 9'765'625;
  while (tick_ns(kPowerOnNs, k) <= last_before) ++k;
  size_t i = asked;
  for (; tick_ns(kPowerOnNs, k) <= to; ++k, ++i) {
    ASSERT_LT(i, rig.source.times.size());
    ASSERT_EQ(rig.source.times[i], tick_ns(kPowerOnNs, k)) << "tick " << k;
  }
  EXPECT_GE(i - asked, 8192u);
  EXPECT_EQ(rig.chip.samples_produced(), rig.source.times.size());
}

TEST(Adis16448SimSource, ResetAfterAnnouncedEdgeKeepsSourceMonotonic) {
  Rig rig;
  rig.boot();
  rig.write16(reg::SMPL_PRD, adis16448::smpl_prd::value(10));  // 0.8 Hz
  int64_t t = 0;
  // Ask for the edge (the chip fetches that sample) but give up early.
  EXPECT_EQ(rig.dr.wait_edge(1'000, t), Status::kTimeout);
  const int64_t announced = rig.source.times.back();
  rig.frames({cmd::write(reg::GLOB_CMD, 0x80)});
  rig.clock.advance_ns(90 * kMs);
  t = rig.edge();
  EXPECT_GT(t, announced);
  EXPECT_TRUE(std::is_sorted(rig.source.times.begin(), rig.source.times.end()));
}

}  // namespace
}  // namespace simtest
