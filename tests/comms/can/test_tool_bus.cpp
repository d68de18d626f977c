// comms/can: the tool-bus message set. Byte layouts pinned (little-endian,
// documented ids), round trips, and every refusal of parse_command.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "comms/can/tool_bus.hpp"

using namespace canbus;

namespace {
hal::CanFrame cmd(std::initializer_list<uint8_t> bytes, uint32_t id = 0x601) {
  hal::CanFrame f;
  f.id = id;
  for (uint8_t b : bytes) f.data[f.len++] = b;
  return f;
}
void put_f32(hal::CanFrame& f, size_t at, float v) { std::memcpy(&f.data[at], &v, 4); }
}  // namespace

TEST(CanToolBus, IdsFollowTheDocumentedTable) {
  EXPECT_EQ(telemetry_id(1), 0x181u);
  EXPECT_EQ(status_id(1), 0x281u);
  EXPECT_EQ(reply_id(1), 0x581u);
  EXPECT_EQ(command_id(1), 0x601u);
  EXPECT_EQ(command_id(kMaxNode), 0x67Fu);
  EXPECT_LE(command_id(kMaxNode), 0x7FFu) << "every id is an 11-bit id";
}

TEST(CanToolBus, TelemetryLayoutIsLittleEndianCentidegrees) {
  Telemetry t;
  t.azimuth_cdeg = 12345;        // 0x3039
  t.inclination_cdeg = 9000;     // 0x2328
  t.gravity_toolface_cdeg = 1;
  t.magnetic_toolface_cdeg = kInvalidAngle;
  const hal::CanFrame f = encode(t, 3);
  EXPECT_EQ(f.id, 0x183u);
  EXPECT_FALSE(f.extended);
  EXPECT_FALSE(f.fd);
  ASSERT_EQ(f.len, 8);
  const uint8_t want[8] = {0x39, 0x30, 0x28, 0x23, 0x01, 0x00, 0xFF, 0xFF};
  EXPECT_EQ(0, std::memcmp(f.data.data(), want, 8));
  Telemetry back;
  ASSERT_TRUE(decode(f, back, 3));
  EXPECT_EQ(back, t);
  EXPECT_FALSE(decode(f, back, 1)) << "another node's telemetry";
  hal::CanFrame ext = f;
  ext.extended = true;
  EXPECT_FALSE(decode(ext, back, 3)) << "an extended id with the same number is another message";
  hal::CanFrame shortf = f;
  shortf.len = 7;
  EXPECT_FALSE(decode(shortf, back, 3));
}

TEST(CanToolBus, StatusAndReplyRoundTrip) {
  Status s;
  s.status = 0x801B;
  s.tick = 0xA1B2C3D4;
  s.sequence = 200;
  s.nacks = 3;
  hal::CanFrame f = encode(s);
  EXPECT_EQ(f.data[2], 0xD4);
  EXPECT_EQ(f.data[5], 0xA1);
  Status sb;
  ASSERT_TRUE(decode(f, sb));
  EXPECT_EQ(sb, s);
  Reply r;
  r.code = 0x05;
  r.sequence = 9;
  r.value = 1234.5f;
  f = encode(r);
  EXPECT_EQ(f.id, 0x581u);
  Reply rb;
  ASSERT_TRUE(decode(f, rb));
  EXPECT_EQ(rb.code, 0x05);
  EXPECT_EQ(rb.sequence, 9);
  EXPECT_EQ(rb.result, Result::kOk);
  EXPECT_FLOAT_EQ(rb.value, 1234.5f);
  r.value = std::numeric_limits<float>::quiet_NaN();
  ASSERT_TRUE(decode(encode(r), rb));
  EXPECT_EQ(rb.value, 0.0f) << "a NaN never crosses the bus";
}

TEST(CanToolBus, EveryCommandParsesAndEncodesBack) {
  Command c;
  c.code = CommandCode::kSetMeasuredDepth;
  c.sequence = 7;
  c.md_m = 1523.25f;
  hal::CanFrame f;
  ASSERT_TRUE(encode(c, f));
  EXPECT_EQ(f.len, 6);
  CommandParse p = parse_command(f);
  ASSERT_TRUE(p.for_us);
  ASSERT_EQ(p.result, Result::kOk);
  EXPECT_EQ(p.command.code, CommandCode::kSetMeasuredDepth);
  EXPECT_EQ(p.command.sequence, 7);
  EXPECT_FLOAT_EQ(p.command.md_m, 1523.25f);
  p = parse_command(cmd({0x02, 0x01, 0x10, 0x00}));
  ASSERT_EQ(p.result, Result::kOk);
  EXPECT_EQ(p.command.decimation, 16);
  for (int code : {0x01, 0x03, 0x04, 0x06, 0x07}) {
    p = parse_command(cmd({static_cast<uint8_t>(code), 0x22}));
    EXPECT_EQ(p.result, Result::kOk) << code;
    EXPECT_EQ(static_cast<uint8_t>(p.command.code), code);
  }
}

TEST(CanToolBus, BadCommandsGetANackEchoingCodeAndSequence) {
  struct Case {
    hal::CanFrame f;
    Result want;
  };
  hal::CanFrame md_nan = cmd({0x05, 0x31, 0, 0, 0, 0});
  put_f32(md_nan, 2, std::numeric_limits<float>::quiet_NaN());
  hal::CanFrame md_neg = cmd({0x05, 0x31, 0, 0, 0, 0});
  put_f32(md_neg, 2, -0.5f);
  hal::CanFrame md_big = cmd({0x05, 0x31, 0, 0, 0, 0});
  put_f32(md_big, 2, 20000.5f);
  hal::CanFrame fd = cmd({0x01, 0x31});
  fd.fd = true;
  const Case cases[] = {
      {cmd({0x09, 0x31}), Result::kUnknownCommand},
      {cmd({0x00, 0x31}), Result::kUnknownCommand},
      {cmd({0x01, 0x31, 0x00}), Result::kBadLength},  // ping with a stray byte
      {cmd({0x02, 0x31, 0x10}), Result::kBadLength},
      {cmd({0x02, 0x31, 0x00, 0x00}), Result::kOutOfRange},  // decimation 0
      {cmd({0x02, 0x31, 0x01, 0x04}), Result::kOutOfRange},  // 1025
      {md_nan, Result::kNotFinite},
      {md_neg, Result::kOutOfRange},
      {md_big, Result::kOutOfRange},
      {fd, Result::kBadFrame},
  };
  for (const Case& c : cases) {
    const CommandParse p = parse_command(c.f);
    ASSERT_TRUE(p.for_us);
    EXPECT_EQ(p.result, c.want) << int(c.f.data[0]) << " len " << int(c.f.len);
    EXPECT_EQ(p.nack.result, c.want);
    if (!c.f.fd) {
      EXPECT_EQ(p.nack.code, c.f.data[0]);
      EXPECT_EQ(p.nack.sequence, 0x31);
    }
    Reply back;
    ASSERT_TRUE(decode(encode(p.nack), back));
    EXPECT_EQ(back.result, c.want);
  }
  EXPECT_EQ(parse_command(cmd({0x01})).result, Result::kBadLength);
  EXPECT_EQ(parse_command(cmd({})).result, Result::kBadLength);
  // Not on our command id: not for us, nothing to answer.
  EXPECT_FALSE(parse_command(cmd({0x01, 0x01}, 0x602)).for_us);
  hal::CanFrame ext = cmd({0x01, 0x01});
  ext.extended = true;
  EXPECT_FALSE(parse_command(ext).for_us);
  // The encoder refuses what the parser would.
  Command c;
  c.code = CommandCode::kSetDecimation;
  c.decimation = 0;
  hal::CanFrame f;
  EXPECT_FALSE(encode(c, f));
  c.code = static_cast<CommandCode>(0x33);
  EXPECT_FALSE(encode(c, f));
}
