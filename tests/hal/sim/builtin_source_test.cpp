// BuiltinSource: the deterministic rotation used without a sample CSV.
#include <cmath>

#include "sim_rig.hpp"

namespace simtest {
namespace {

using hal::sim::BuiltinSource;

constexpr float kBh = 161.15f;
constexpr float kBv = 537.617f;  // sqrt(561.25^2 - 161.15^2)

TEST(BuiltinSource, LevelSensorFacingNorthAtZero) {
  BuiltinSource src(10.0f, 10.0f, 25.0f);
  PhysicalSample s;
  ASSERT_TRUE(src.sample_at(0, s));
  EXPECT_FLOAT_EQ(s.gyro_dps[0], 0.0f);
  EXPECT_FLOAT_EQ(s.gyro_dps[2], 10.0f);
  EXPECT_FLOAT_EQ(s.accel_g[0], 0.0f);
  EXPECT_FLOAT_EQ(s.accel_g[1], 0.0f);
  EXPECT_FLOAT_EQ(s.accel_g[2], 1.0f);  // specific force up, z_s up (DESIGN §4)
  EXPECT_NEAR(s.mag_mgauss[0], kBh, 1e-3f);
  EXPECT_NEAR(s.mag_mgauss[1], 0.0f, 1e-3f);
  EXPECT_NEAR(s.mag_mgauss[2], -kBv, 1e-2f);  // field down, z_s up
  const float total = std::sqrt(s.mag_mgauss[0] * s.mag_mgauss[0] +
                                s.mag_mgauss[1] * s.mag_mgauss[1] +
                                s.mag_mgauss[2] * s.mag_mgauss[2]);
  EXPECT_NEAR(total, 561.25f, 1e-2f);
  EXPECT_FLOAT_EQ(s.temp_c, 25.0f);
  EXPECT_FLOAT_EQ(s.baro_mbar, 1013.25f);
}

TEST(BuiltinSource, HeadingTurnsWithRate) {
  BuiltinSource src(10.0f, 100.0f, 25.0f);
  PhysicalSample s;
  // After 9 s at +10 °/s about the upward z, x_s has turned 90° anticlockwise
  // seen from above: heading 270° (west), so the field's horizontal part lies
  // along -y_s... y_s = (sin psi, -cos psi, 0) = (-1, 0, 0) = south.
  ASSERT_TRUE(src.sample_at(9'000'000'000, s));
  EXPECT_NEAR(s.mag_mgauss[0], 0.0f, 1e-2f);
  EXPECT_NEAR(s.mag_mgauss[1], -kBh, 1e-2f);
  // The heading of x_s: with z_s up, y_s = z_s × x_s points left of x_s, so
  // the heading is atan2(By, Bx) (not the z-down atan2(-By, Bx)).
  ASSERT_TRUE(src.sample_at(4'500'000'000, s));
  const float heading = std::atan2(s.mag_mgauss[1], s.mag_mgauss[0]) * 180.0f / 3.14159265f;
  EXPECT_NEAR(heading, -45.0f, 1e-3f);
  // Many turns later (1 h at 10 °/s = 100 turns) it is still exact.
  BuiltinSource long_run(10.0f, 4000.0f, 25.0f);
  ASSERT_TRUE(long_run.sample_at(3'600'000'000'000 + 4'500'000'000, s));
  EXPECT_NEAR(std::atan2(s.mag_mgauss[1], s.mag_mgauss[0]) * 180.0f / 3.14159265f, -45.0f, 1e-2f);
}

TEST(BuiltinSource, HoldsBeforeZeroAndEndsAfterDuration) {
  BuiltinSource src(10.0f, 2.5f, -5.0f);
  PhysicalSample s0, s;
  ASSERT_TRUE(src.sample_at(0, s0));
  ASSERT_TRUE(src.sample_at(-1'000'000'000, s));
  EXPECT_FLOAT_EQ(s.mag_mgauss[0], s0.mag_mgauss[0]);
  EXPECT_FLOAT_EQ(s.mag_mgauss[1], s0.mag_mgauss[1]);
  EXPECT_FLOAT_EQ(s.temp_c, -5.0f);
  EXPECT_TRUE(src.sample_at(2'499'999'999, s));
  EXPECT_FALSE(src.sample_at(2'500'000'000, s));
  EXPECT_FALSE(src.sample_at(3'000'000'000, s));
}

TEST(BuiltinSource, DrivesTheChipTo2048SamplesAt204_8Hz) {
  BuiltinSource src(10.0f, 10.0f, 25.0f);
  hal::sim::SimClock clock(kPowerOnNs);
  Adis16448Sim chip(src);
  hal::sim::SimSpiBus bus(clock);
  bus.attach(0, &chip);
  hal::sim::SimDataReady dr(clock, chip);
  clock.advance_ns(205 * kMs);
  uint16_t mosi[2] = {cmd::write(reg::SMPL_PRD, 0x01), cmd::write(reg::SMPL_PRD + 1, 0x02)};
  uint16_t miso[2] = {};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = 2;
  t.stall_us = 40;
  ASSERT_EQ(bus.device(0).transfer(t), Status::kOk);
  int64_t edge = 0;
  int from_zero = 0;
  Status s = Status::kOk;
  while ((s = dr.wait_edge(1'000'000, edge)) == Status::kOk) {
    if (edge >= 0) ++from_zero;
  }
  EXPECT_EQ(s, Status::kEndOfStream);
  EXPECT_EQ(from_zero, 2048);  // 10 s at 204.8 Hz
  EXPECT_EQ(edge, 2047 * 10'000'000'000 / 2048);
  // Last sample: gyro z 10 dps = 250 LSB, accel z +1 g = 1200 LSB.
  EXPECT_EQ(static_cast<int16_t>(chip.peek(reg::ZGYRO_OUT)), 250);
  EXPECT_EQ(static_cast<int16_t>(chip.peek(reg::ZACCL_OUT)), 1200);
}

}  // namespace
}  // namespace simtest
