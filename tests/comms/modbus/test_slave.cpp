// The slave's request handling against the probe's register map: every
// function code, every exception path (MODBUS Application Protocol §6, §7),
// broadcast and addressing (Serial Line §2.2), all-or-nothing writes.
#include <gtest/gtest.h>

#include "comms/modbus/probe_registers.hpp"
#include "comms/modbus/slave.hpp"
#include "modbus_test_util.hpp"

using namespace modbus;
using modbus_test::adu;
using modbus_test::be16;
using modbus_test::Bytes;

namespace {

class SlaveTest : public ::testing::Test {
 protected:
  SlaveTest() : slave(regs, rtu_timing(115200, 10)) {}

  // Handle a request ADU; returns the response bytes (empty: no response).
  Bytes req(const Bytes& a) {
    Response r;
    const bool sent = slave.handle(a.data(), a.size(), r);
    EXPECT_EQ(sent, r.size > 0);
    if (sent) {
      EXPECT_TRUE(crc_ok(r.bytes, r.size)) << "every response carries a valid CRC";
    }
    return modbus_test::bytes(r);
  }

  void expect_exception(const Bytes& resp, uint8_t addr, uint8_t fc, Exception e) {
    ASSERT_EQ(resp.size(), 5u);
    EXPECT_EQ(resp[0], addr);
    EXPECT_EQ(resp[1], fc | 0x80);
    EXPECT_EQ(resp[2], static_cast<uint8_t>(e));
  }

  ProbeRegisters regs;
  Slave slave;
};

ProbeValues sample_values() {
  ProbeValues v;
  v.tick = 0x0001'0203;
  v.t_ms = 123456;
  v.azimuth_deg = 123.456f;
  v.azimuth_valid = true;
  v.inclination_deg = 45.678f;
  v.inclination_valid = true;
  v.gravity_toolface_deg = -10.0f;  // wraps to 350
  v.gravity_toolface_valid = true;
  v.magnetic_toolface_deg = 720.5f;  // wraps to 0.5
  v.magnetic_toolface_valid = true;
  v.rate_dps[0] = -12.34f;
  v.rate_dps[1] = 0.05f;
  v.rate_dps[2] = 5000.0f;  // saturates
  v.rate_valid = true;
  v.gtotal_g = 1.0023f;
  v.btotal_mgauss = 561.27f;
  v.dip_deg = -73.31f;
  v.field_valid = true;
  v.temp_c[0] = 21.9152f;
  v.temp_valid[0] = true;
  v.temp_c[1] = -5.5f;
  v.temp_valid[1] = true;
  v.status = status::kImuAValid | status::kImuBValid;
  v.imu_crc_errors[0] = 70000;
  v.overruns = 3;
  return v;
}

}  // namespace

TEST_F(SlaveTest, ReadInputRegistersGivesTheDocumentedMap) {
  regs.refresh(sample_values(), slave.framer().counters(), slave.counters());
  const Bytes r = req(adu({0x01, 0x04, 0x00, 0x00, 0x00, input::kCount}));
  ASSERT_EQ(r.size(), 3u + 2u * input::kCount + 2u);
  EXPECT_EQ(r[1], 0x04);
  EXPECT_EQ(r[2], 2 * input::kCount);
  auto reg = [&](uint16_t a) { return be16(r, 3 + 2 * a); };
  EXPECT_EQ(reg(input::kAzimuth), 12346);
  EXPECT_EQ(reg(input::kInclination), 4568);
  EXPECT_EQ(reg(input::kGravityToolface), 35000);
  EXPECT_EQ(reg(input::kMagneticToolface), 50);
  EXPECT_EQ(static_cast<int16_t>(reg(input::kRateX)), -123);
  EXPECT_EQ(static_cast<int16_t>(reg(input::kRateY)), 1);  // 0.5 rounds away from zero
  EXPECT_EQ(static_cast<int16_t>(reg(input::kRateZ)), 32767);
  EXPECT_EQ(reg(input::kGtotal), 1002);
  EXPECT_EQ(reg(input::kBtotal), 5613);
  EXPECT_EQ(static_cast<int16_t>(reg(input::kDip)), -7331);
  EXPECT_EQ(static_cast<int16_t>(reg(input::kTempA)), 2192);
  EXPECT_EQ(static_cast<int16_t>(reg(input::kTempB)), -550);
  const uint16_t st = reg(input::kStatus);
  EXPECT_EQ(st & (status::kImuAValid | status::kImuBValid), status::kImuAValid | status::kImuBValid);
  EXPECT_NE(st & status::kAzimuthValid, 0);
  EXPECT_NE(st & status::kInclinationValid, 0);
  EXPECT_NE(st & status::kToolfaceValid, 0);
  EXPECT_NE(st & status::kFieldValid, 0);
  EXPECT_EQ(st & status::kNonFiniteGuarded, 0);
  // 32-bit values: high word first.
  EXPECT_EQ(reg(input::kTick), 0x0001);
  EXPECT_EQ(reg(input::kTick + 1), 0x0203);
  EXPECT_EQ((uint32_t{reg(input::kTimeMs)} << 16) | reg(input::kTimeMs + 1), 123456u);
  EXPECT_EQ((uint32_t{reg(input::kImuACrcErrors)} << 16) | reg(input::kImuACrcErrors + 1), 70000u);
  EXPECT_EQ(reg(input::kOverruns + 1), 3);
  EXPECT_EQ(reg(input::kMapVersion), kRegisterMapVersion);
}

TEST_F(SlaveTest, InvalidAndNonFiniteValuesReadAsNotValid) {
  ProbeValues v = sample_values();
  v.azimuth_deg = std::numeric_limits<float>::quiet_NaN();  // claimed valid: guarded and flagged
  v.inclination_valid = false;
  v.dip_deg = std::numeric_limits<float>::infinity();
  regs.refresh(v, slave.framer().counters(), slave.counters());
  EXPECT_EQ(regs.input(input::kAzimuth), kInvalidU16);
  EXPECT_EQ(regs.input(input::kInclination), kInvalidU16);
  EXPECT_EQ(regs.input(input::kDip), 0x8000);
  const uint16_t st = regs.input(input::kStatus);
  EXPECT_EQ(st & status::kAzimuthValid, 0);
  EXPECT_EQ(st & status::kInclinationValid, 0);
  EXPECT_EQ(st & status::kFieldValid, 0) << "one field value not valid clears the field bit";
  EXPECT_NE(st & status::kNonFiniteGuarded, 0);
  // Angle edges: 359.996 rounds to 36000, which is 0; inclination clamps.
  v = sample_values();
  v.azimuth_deg = 359.996f;
  v.inclination_deg = 180.7f;
  regs.refresh(v, slave.framer().counters(), slave.counters());
  EXPECT_EQ(regs.input(input::kAzimuth), 0);
  EXPECT_EQ(regs.input(input::kInclination), 18000);
  v.azimuth_deg = -0.004f;
  regs.refresh(v, slave.framer().counters(), slave.counters());
  EXPECT_EQ(regs.input(input::kAzimuth), 0);
}

TEST_F(SlaveTest, ReadHoldingRegistersGivesTheDefaults) {
  const Bytes r = req(adu({0x01, 0x03, 0x00, 0x00, 0x00, holding::kCount}));
  ASSERT_EQ(r.size(), 3u + 2u * holding::kCount + 2u);
  EXPECT_EQ(be16(r, 3 + 2 * holding::kSlaveAddress), 1);
  EXPECT_EQ(be16(r, 3 + 2 * holding::kBaudCode), 4);  // 115200
  EXPECT_EQ(be16(r, 3 + 2 * holding::kDMm), 600);
  EXPECT_EQ(be16(r, 3 + 2 * holding::kBtotalRef), 5613);
  EXPECT_EQ(be16(r, 3 + 2 * holding::kDipRef), 7331);
  EXPECT_EQ(be16(r, 3 + 2 * holding::kDecimation), 1);
}

TEST_F(SlaveTest, ReadQuantityAndAddressExceptionsInTheSpecOrder) {
  for (uint8_t fc : {uint8_t{0x03}, uint8_t{0x04}}) {
    expect_exception(req(adu({0x01, fc, 0x00, 0x00, 0x00, 0x00})), 1, fc, Exception::kIllegalDataValue);  // qty 0
    expect_exception(req(adu({0x01, fc, 0x00, 0x00, 0x00, 126})), 1, fc, Exception::kIllegalDataValue);   // > 125
    // Quantity is checked before the address (§6.3/§6.4 state diagrams):
    // qty 126 at an unmapped address is still 03.
    expect_exception(req(adu({0x01, fc, 0x40, 0x00, 0x00, 126})), 1, fc, Exception::kIllegalDataValue);
    expect_exception(req(adu({0x01, fc, 0xFF, 0xFF, 0x00, 0x02})), 1, fc, Exception::kIllegalDataAddress);
    // Wrong PDU length (a stray byte) is a bad data value, not a crash.
    expect_exception(req(adu({0x01, fc, 0x00, 0x00, 0x00, 0x01, 0x00})), 1, fc, Exception::kIllegalDataValue);
  }
  // One past the end of each map.
  expect_exception(req(adu({0x01, 0x04, 0x00, input::kCount - 1, 0x00, 0x02})), 1, 0x04,
                   Exception::kIllegalDataAddress);
  expect_exception(req(adu({0x01, 0x03, 0x00, holding::kCount, 0x00, 0x01})), 1, 0x03,
                   Exception::kIllegalDataAddress);
  // The last register of each map is readable.
  EXPECT_EQ(req(adu({0x01, 0x04, 0x00, input::kCount - 1, 0x00, 0x01})).size(), 7u);
  EXPECT_EQ(req(adu({0x01, 0x03, 0x00, holding::kCount - 1, 0x00, 0x01})).size(), 7u);
  EXPECT_EQ(slave.counters().exceptions, 12u);
}

TEST_F(SlaveTest, WriteSingleRegisterEchoesAndIsValidated) {
  const Bytes w = adu({0x01, 0x06, 0x00, holding::kDMm, 0x02, 0xBC});  // D = 700 mm
  EXPECT_EQ(req(w), w) << "§6.6: the normal response is an echo of the request";
  EXPECT_EQ(regs.holding(holding::kDMm), 700);
  EXPECT_FLOAT_EQ(regs.settings().d_m, 0.7f);
  EXPECT_EQ(regs.take_changes(), 1u << holding::kDMm);
  // Out of range: 03 and nothing changes.
  expect_exception(req(adu({0x01, 0x06, 0x00, holding::kDMm, 0x00, 0x00})), 1, 0x06, Exception::kIllegalDataValue);
  expect_exception(req(adu({0x01, 0x06, 0x00, holding::kDMm, 0x27, 0x11})), 1, 0x06,
                   Exception::kIllegalDataValue);  // 10001 mm
  EXPECT_EQ(regs.holding(holding::kDMm), 700);
  EXPECT_EQ(regs.take_changes(), 0u);
  // Signed registers: −90.00° is allowed, −90.01° is not.
  EXPECT_EQ(req(adu({0x01, 0x06, 0x00, holding::kDipRef, 0xDC, 0xD8})).size(), 8u);  // −9000
  EXPECT_FLOAT_EQ(regs.settings().dip_deg, -90.0f);
  expect_exception(req(adu({0x01, 0x06, 0x00, holding::kDipRef, 0xDC, 0xD7})), 1, 0x06,
                   Exception::kIllegalDataValue);
  // Unmapped register: 02.
  expect_exception(req(adu({0x01, 0x06, 0x00, holding::kCount, 0x00, 0x01})), 1, 0x06,
                   Exception::kIllegalDataAddress);
  // Input registers are not writable through the holding space.
  expect_exception(req(adu({0x01, 0x06, 0x00, 0x20, 0x00, 0x01})), 1, 0x06, Exception::kIllegalDataAddress);
}

TEST_F(SlaveTest, WriteMultipleRegistersIsAllOrNothing) {
  // B = 500.0 mgauss (5000), dip = 60.00 (6000), declination = −12.34 (−1234).
  const Bytes good = adu({0x01, 0x10, 0x00, holding::kBtotalRef, 0x00, 0x03, 0x06, 0x13, 0x88, 0x17, 0x70, 0xFB,
                          0x2E});
  const Bytes r = req(good);
  ASSERT_EQ(r.size(), 8u);
  EXPECT_EQ(be16(r, 2), holding::kBtotalRef);
  EXPECT_EQ(be16(r, 4), 3);
  const ProbeSettings s = regs.settings();
  EXPECT_FLOAT_EQ(s.btotal_mgauss, 500.0f);
  EXPECT_FLOAT_EQ(s.dip_deg, 60.0f);
  EXPECT_FLOAT_EQ(s.declination_deg, -12.34f);
  regs.take_changes();
  // The last of three values is out of range: 03, and the first two are not written either.
  const Bytes bad = adu({0x01, 0x10, 0x00, holding::kBtotalRef, 0x00, 0x03, 0x06, 0x0F, 0xA0, 0x0F, 0xA0, 0x50,
                         0x00});  // declination 20480 > 18000
  expect_exception(req(bad), 1, 0x10, Exception::kIllegalDataValue);
  EXPECT_FLOAT_EQ(regs.settings().btotal_mgauss, 500.0f);
  EXPECT_FLOAT_EQ(regs.settings().dip_deg, 60.0f);
  EXPECT_EQ(regs.take_changes(), 0u);
  // Byte count ≠ 2 × quantity, quantity 0 or > 123: 03.
  expect_exception(req(adu({0x01, 0x10, 0x00, 0x02, 0x00, 0x01, 0x04, 0x02, 0xBC, 0x00, 0x00})), 1, 0x10,
                   Exception::kIllegalDataValue);
  expect_exception(req(adu({0x01, 0x10, 0x00, 0x02, 0x00, 0x00, 0x00})), 1, 0x10, Exception::kIllegalDataValue);
  expect_exception(req(adu({0x01, 0x10, 0x00, 0x02, 0x00, 124, 248})), 1, 0x10, Exception::kIllegalDataValue);
  // Running off the end of the map: 02, nothing written.
  expect_exception(req(adu({0x01, 0x10, 0x00, 0x06, 0x00, 0x02, 0x04, 0x00, 0x02, 0x00, 0x02})), 1, 0x10,
                   Exception::kIllegalDataAddress);
  EXPECT_EQ(regs.holding(holding::kDecimation), 1);
}

TEST_F(SlaveTest, DiagnosticsEchoAndCounters) {
  const Bytes echo = adu({0x01, 0x08, 0x00, 0x00, 0xA5, 0x37});
  EXPECT_EQ(req(echo), echo) << "§6.8 sub-function 0: Return Query Data";
  expect_exception(req(adu({0x01, 0x03, 0x00, 0x00, 0x00, 0x00})), 1, 0x03, Exception::kIllegalDataValue);
  const Bytes r = req(adu({0x01, 0x08, 0x00, 0x0D, 0x00, 0x00}));  // exception count
  ASSERT_EQ(r.size(), 8u);
  EXPECT_EQ(be16(r, 2), 0x000D);
  EXPECT_EQ(be16(r, 4), 1);
  const Bytes m = req(adu({0x01, 0x08, 0x00, 0x0E, 0x00, 0x00}));  // slave message count, this one included
  EXPECT_EQ(be16(m, 4), 4);
  expect_exception(req(adu({0x01, 0x08, 0x00, 0x01, 0x00, 0x00})), 1, 0x08, Exception::kIllegalFunction);
  expect_exception(req(adu({0x01, 0x08, 0x00, 0x0B, 0x00, 0x01})), 1, 0x08, Exception::kIllegalDataValue);
}

TEST_F(SlaveTest, UnknownFunctionCodesGetIllegalFunction) {
  for (uint8_t fc : {uint8_t{0x01}, uint8_t{0x02}, uint8_t{0x05}, uint8_t{0x0F}, uint8_t{0x17}, uint8_t{0x2B},
                     uint8_t{0x83}, uint8_t{0xFF}}) {
    expect_exception(req(adu({0x01, fc, 0x00, 0x00, 0x00, 0x01})), 1, static_cast<uint8_t>(fc | 0x80),
                     Exception::kIllegalFunction);
  }
}

TEST_F(SlaveTest, BroadcastWritesApplyWithoutAReplyAndOtherAddressesAreIgnored) {
  EXPECT_TRUE(req(adu({0x00, 0x06, 0x00, holding::kDecimation, 0x00, 0x08})).empty());
  EXPECT_EQ(regs.holding(holding::kDecimation), 8) << "a broadcast write is carried out";
  EXPECT_TRUE(req(adu({0x00, 0x06, 0x00, holding::kDecimation, 0x00, 0x00})).empty()) << "no exception either";
  EXPECT_EQ(regs.holding(holding::kDecimation), 8);
  EXPECT_TRUE(req(adu({0x00, 0x10, 0x00, holding::kDMm, 0x00, 0x01, 0x02, 0x01, 0x2C})).empty());
  EXPECT_EQ(regs.holding(holding::kDMm), 300);
  EXPECT_TRUE(req(adu({0x00, 0x04, 0x00, 0x00, 0x00, 0x01})).empty()) << "a broadcast read has no one to answer";
  EXPECT_TRUE(req(adu({0x00, 0x08, 0x00, 0x00, 0x12, 0x34})).empty());
  EXPECT_EQ(slave.counters().broadcast_writes, 2u);
  EXPECT_EQ(slave.counters().no_response, 5u);
  EXPECT_EQ(slave.counters().exceptions, 0u);
  // Another slave's request: ignored, even a write.
  EXPECT_TRUE(req(adu({0x02, 0x06, 0x00, holding::kDMm, 0x01, 0xF4})).empty());
  EXPECT_EQ(regs.holding(holding::kDMm), 300);
  EXPECT_EQ(slave.counters().other_address, 1u);
}

TEST_F(SlaveTest, AddressChangeTakesEffectAfterTheReply) {
  const Bytes w = adu({0x01, 0x06, 0x00, holding::kSlaveAddress, 0x00, 0x07});
  EXPECT_EQ(req(w), w) << "answered from the old address";
  EXPECT_TRUE(req(adu({0x01, 0x03, 0x00, 0x00, 0x00, 0x01})).empty());
  const Bytes r = req(adu({0x07, 0x03, 0x00, 0x00, 0x00, 0x01}));
  ASSERT_EQ(r.size(), 7u);
  EXPECT_EQ(r[0], 7);
  EXPECT_EQ(be16(r, 3), 7);
  expect_exception(req(adu({0x07, 0x06, 0x00, holding::kSlaveAddress, 0x00, 248})), 7, 0x06,
                   Exception::kIllegalDataValue);
  expect_exception(req(adu({0x07, 0x06, 0x00, holding::kSlaveAddress, 0x00, 0x00})), 7, 0x06,
                   Exception::kIllegalDataValue);
  EXPECT_FALSE(regs.set_slave_address(0));
  EXPECT_FALSE(regs.set_slave_address(248));
  EXPECT_EQ(regs.slave_address(), 7);
}

TEST_F(SlaveTest, ThroughTheFramerAtNineThousandSixHundredBaud) {
  // Byte by byte with realistic character times: the response is ready at
  // t3.5 after the last byte, not before.
  Slave s(regs, rtu_timing(9600));
  const RtuTiming& t = s.framer().timing();
  Response resp;
  uint32_t now = 10'000;
  s.reset(now);
  now += t.t3_5_us;
  EXPECT_FALSE(s.poll(now, resp));
  const Bytes r = adu({0x01, 0x03, 0x00, holding::kDMm, 0x00, 0x01});
  for (uint8_t b : r) {
    now += t.char_us;
    EXPECT_FALSE(s.feed(b, now, resp));
  }
  EXPECT_FALSE(s.poll(now + t.t3_5_us - 1, resp));
  ASSERT_TRUE(s.poll(now + t.t3_5_us, resp));
  const Bytes got = modbus_test::bytes(resp);
  ASSERT_EQ(got.size(), 7u);
  EXPECT_EQ(be16(got, 3), 600);
}

TEST(ModbusBaud, CodesRoundTrip) {
  for (uint16_t c = 0; c < 8; ++c) EXPECT_EQ(baud_code(baud_from_code(c)), c);
  EXPECT_EQ(baud_from_code(4), 115200u);
  EXPECT_EQ(baud_from_code(8), 0u);
  EXPECT_EQ(baud_code(14400), 0xFFFF);
}
