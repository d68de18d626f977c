// The one Tick → register values mapping (fw_host::to_probe_values): which
// source feeds which register, and that invalid sources stay invalid.
#include <gtest/gtest.h>

#include "comms/modbus/probe_registers.hpp"
#include "fw_host/modbus_link.hpp"

namespace {

firmware::Tick tick_with_slkf() {
  firmware::Tick t;
  t.t_ns = 12'345'678'901;
  t.valid[0] = t.valid[1] = true;
  t.primary = 0;
  t.sample[0].gyro_dps[0] = 1.5f;
  t.sample[0].gyro_dps[2] = -2.25f;
  t.sample[0].temp_c = 25.0f;
  t.sample[1].temp_c = 26.5f;
  t.fused = true;
  t.slkf.azimuth.angle_deg = 211.5f;  // the SL-KF is what is reported
  t.slkf.inclination.angle_deg = 33.25f;
  t.slkf.azimuth.valid = t.slkf.inclination.valid = true;
  t.orientation.kf_a.azimuth_deg = 100.0f;  // before the SL-KF starts only
  t.orientation.kf_a.valid = true;
  t.orientation.kf_b.azimuth_deg = 10.0f;  // must not be used
  t.orientation.kf_b.valid = true;
  auto& u = t.orientation.unit[0];
  u.present = true;
  u.gravity_toolface_deg = 90.0f;
  u.gravity_toolface_valid = true;
  u.magnetic_toolface_deg = 180.0f;
  u.magnetic_toolface_valid = true;
  u.field_mgauss = 561.0f;
  u.gravity_g = 1.0f;
  u.dip_deg = 73.0f;
  t.orientation.unit[1] = u;
  t.orientation.unit[1].gravity_toolface_deg = 45.0f;
  return t;
}

}  // namespace

TEST(ProbeValues, AzimuthAndInclinationComeFromTheSlkf) {
  const modbus::ProbeValues v = fw_host::to_probe_values(tick_with_slkf(), 41, {});
  EXPECT_EQ(v.tick, 41u);
  EXPECT_EQ(v.t_ms, 12345u);
  EXPECT_FLOAT_EQ(v.azimuth_deg, 211.5f);
  EXPECT_FLOAT_EQ(v.inclination_deg, 33.25f);
  EXPECT_TRUE(v.azimuth_valid && v.inclination_valid);
  EXPECT_FLOAT_EQ(v.gravity_toolface_deg, 90.0f) << "the primary unit (A)";
  EXPECT_FLOAT_EQ(v.rate_dps[2], -2.25f);
  EXPECT_FLOAT_EQ(v.temp_c[1], 26.5f);
  EXPECT_NE(v.status & modbus::status::kImuAValid, 0);
  EXPECT_NE(v.status & modbus::status::kImuBValid, 0);
}

TEST(ProbeValues, InvalidKfAndMissingUnitStayInvalid) {
  firmware::Tick t = tick_with_slkf();
  t.slkf.azimuth.valid = false;
  t.orientation.kf_a.valid = false;
  t.valid[1] = false;
  t.single_imu = true;
  fw_host::LoopHealth h;
  h.imu_crc_errors[1] = 2;
  h.overruns = 1;
  const modbus::ProbeValues v = fw_host::to_probe_values(t, 0, h);
  EXPECT_FALSE(v.azimuth_valid);
  EXPECT_FALSE(v.inclination_valid);
  EXPECT_FALSE(v.temp_valid[1]);
  EXPECT_NE(v.status & modbus::status::kSingleImu, 0);
  EXPECT_NE(v.status & modbus::status::kCrcErrors, 0);
  EXPECT_NE(v.status & modbus::status::kOverrun, 0);
  EXPECT_EQ(v.imu_crc_errors[1], 2u);
  modbus::ProbeRegisters regs;
  regs.refresh(v, {}, {});
  EXPECT_EQ(regs.input(modbus::input::kAzimuth), modbus::kInvalidU16);
  EXPECT_EQ(regs.input(modbus::input::kTempB), 0x8000);
  EXPECT_EQ(regs.input(modbus::input::kStatus) & modbus::status::kAzimuthValid, 0);
}

TEST(ProbeValues, UnitBPacesTheTickWhenAIsDown) {
  firmware::Tick t = tick_with_slkf();
  t.primary = 1;
  t.valid[0] = false;
  const modbus::ProbeValues v = fw_host::to_probe_values(t, 0, {});
  EXPECT_FLOAT_EQ(v.gravity_toolface_deg, 45.0f);
  EXPECT_TRUE(v.rate_valid) << "unit B's gyro sample";
}
