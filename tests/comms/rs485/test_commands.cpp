#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "comms/commands.hpp"
#include "test_util.hpp"

using namespace comms;
using comms_test::Bytes;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

float above(float v) { return std::nextafter(v, kInf); }
float below(float v) { return std::nextafter(v, -kInf); }

// Raw little-endian payload builders (independent of the library's Writer,
// and able to carry NaN).
void put_f32(Bytes& b, float v) {
  uint32_t u = 0;
  static_assert(sizeof u == sizeof v);
  __builtin_memcpy(&u, &v, 4);
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(u >> (8 * i)));
}
void put_u16(Bytes& b, uint16_t v) {
  b.push_back(static_cast<uint8_t>(v));
  b.push_back(static_cast<uint8_t>(v >> 8));
}

ParseResult parse(MessageId id, const Bytes& p, uint16_t seq = 77) {
  return parse_command(static_cast<uint8_t>(id), seq, p.data(), p.size());
}
ParseResult one_float(MessageId id, float v) {
  Bytes p;
  put_f32(p, v);
  return parse(id, p);
}
ParseResult reference(float b, float dip, float decl) {
  Bytes p;
  put_f32(p, b);
  put_f32(p, dip);
  put_f32(p, decl);
  return parse(MessageId::kSetGeomagneticReference, p);
}
ParseResult decimation(uint16_t d) {
  Bytes p;
  put_u16(p, d);
  return parse(MessageId::kSetDecimation, p);
}
ParseResult calibration(uint8_t kind, uint16_t duration) {
  Bytes p{kind};
  put_u16(p, duration);
  return parse(MessageId::kStartCalibration, p);
}
ParseResult write_config(uint8_t key, float v) {
  Bytes p{key};
  put_f32(p, v);
  return parse(MessageId::kWriteConfig, p);
}

void expect_nack(const ParseResult& r, NackReason why, int detail = -1) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.nack.reason, why) << to_string(r.nack.reason);
  if (detail >= 0) {
    EXPECT_EQ(r.nack.detail, detail);
  }
  EXPECT_EQ(r.nack.command_seq, 77);
}

}  // namespace

TEST(Commands, SetMeasuredDepthRange) {
  for (float ok : {0.0f, 1234.5f, 20000.0f}) {
    const auto r = one_float(MessageId::kSetMeasuredDepth, ok);
    ASSERT_TRUE(r.ok()) << ok;
    EXPECT_EQ(r.command.id, MessageId::kSetMeasuredDepth);
    EXPECT_EQ(r.command.set_md.md_m, ok);
    EXPECT_EQ(r.command.seq, 77);
  }
  for (float bad : {below(0.0f), above(20000.0f), -1.0f, 1e9f})
    expect_nack(one_float(MessageId::kSetMeasuredDepth, bad), NackReason::kOutOfRange, 0);
  for (float nf : {kNaN, kInf, -kInf})
    expect_nack(one_float(MessageId::kSetMeasuredDepth, nf), NackReason::kNotFinite, 0);
}

TEST(Commands, SetDRange) {
  for (float ok : {above(0.0f), 0.6f, 10.0f}) EXPECT_TRUE(one_float(MessageId::kSetD, ok).ok()) << ok;
  for (float bad : {0.0f, -0.0f, -0.6f, above(10.0f)})
    expect_nack(one_float(MessageId::kSetD, bad), NackReason::kOutOfRange);
  for (float nf : {kNaN, kInf, -kInf}) expect_nack(one_float(MessageId::kSetD, nf), NackReason::kNotFinite);
}

TEST(Commands, SetGeomagneticReferenceRanges) {
  const auto r = reference(561.25f, 73.31f, -14.5f);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.command.set_reference.btotal_mgauss, 561.25f);
  EXPECT_EQ(r.command.set_reference.dip_deg, 73.31f);
  EXPECT_EQ(r.command.set_reference.declination_deg, -14.5f);
  EXPECT_TRUE(reference(200.0f, -90.0f, -180.0f).ok());
  EXPECT_TRUE(reference(700.0f, 90.0f, 180.0f).ok());
  expect_nack(reference(below(200.0f), 0, 0), NackReason::kOutOfRange, 0);
  expect_nack(reference(above(700.0f), 0, 0), NackReason::kOutOfRange, 0);
  expect_nack(reference(500, above(90.0f), 0), NackReason::kOutOfRange, 4);
  expect_nack(reference(500, below(-90.0f), 0), NackReason::kOutOfRange, 4);
  expect_nack(reference(500, 0, above(180.0f)), NackReason::kOutOfRange, 8);
  expect_nack(reference(500, 0, below(-180.0f)), NackReason::kOutOfRange, 8);
  expect_nack(reference(kNaN, 0, 0), NackReason::kNotFinite, 0);
  expect_nack(reference(500, kInf, 0), NackReason::kNotFinite, 4);
  expect_nack(reference(500, 0, -kInf), NackReason::kNotFinite, 8);
}

TEST(Commands, SetDecimationRange) {
  for (uint16_t ok : {uint16_t{1}, uint16_t{8}, uint16_t{1024}}) {
    const auto r = decimation(ok);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.command.set_decimation.decimation, ok);
  }
  for (uint16_t bad : {uint16_t{0}, uint16_t{1025}, uint16_t{65535}})
    expect_nack(decimation(bad), NackReason::kOutOfRange, 0);
}

TEST(Commands, StartCalibrationKindAndDuration) {
  for (uint8_t kind : {uint8_t{1}, uint8_t{2}, uint8_t{3}}) {
    const auto r = calibration(kind, 60);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(static_cast<uint8_t>(r.command.start_calibration.kind), kind);
  }
  EXPECT_TRUE(calibration(1, 1).ok());
  EXPECT_TRUE(calibration(1, 3600).ok());
  expect_nack(calibration(0, 60), NackReason::kBadValue, 0);
  expect_nack(calibration(4, 60), NackReason::kBadValue, 0);
  expect_nack(calibration(1, 0), NackReason::kOutOfRange, 1);
  expect_nack(calibration(1, 3601), NackReason::kOutOfRange, 1);
}

TEST(Commands, SetMountingWireRoundTrip) {
  // One byte, 0 rig, 1 tool: parsed, serialised back to the same byte, and
  // framed and received whole.
  for (const Mounting m : {Mounting::kRig, Mounting::kTool}) {
    SCOPED_TRACE(to_string(m));
    const auto r = parse(MessageId::kSetMounting, Bytes{static_cast<uint8_t>(m)});
    ASSERT_TRUE(r.ok()) << to_string(r.nack.reason);
    EXPECT_EQ(r.command.id, MessageId::kSetMounting);
    EXPECT_EQ(r.command.set_mounting.mounting, m);
    EXPECT_EQ(r.command.seq, 77);
    const CommandPayload p = serialise_command(r.command);
    ASSERT_TRUE(p.ok);
    ASSERT_EQ(p.size, 1u);
    EXPECT_EQ(p.bytes[0], static_cast<uint8_t>(m));

    FrameSender tx(4321);
    uint8_t out[kMaxWireFrame];
    const auto e = encode_command(tx, r.command, out, sizeof out);
    ASSERT_TRUE(e.ok());
    EXPECT_EQ(e.size, 1u + 9u);  // payload + 9 (README "Frame format")
    FrameReceiver rx;
    int got = 0;
    rx.feed(out, e.size, [&](const FrameView& f) {
      ++got;
      EXPECT_EQ(f.message_id, 0x4D);
      const ParseResult back = parse_command(f);
      ASSERT_TRUE(back.ok());
      EXPECT_EQ(back.command.set_mounting.mounting, m);
      EXPECT_EQ(back.command.seq, 4321);
    });
    EXPECT_EQ(got, 1);
  }
  EXPECT_STREQ(to_string(MessageId::kSetMounting), "set-mounting");
  EXPECT_STREQ(to_string(Mounting::kTool), "tool");
  EXPECT_STREQ(to_string(static_cast<Mounting>(7)), "?");
}

TEST(Commands, SetMountingBadValueIsNacked) {
  // Not a mounting: bad-value at byte 0, as a bad calibration kind.
  for (uint8_t bad : {uint8_t{2}, uint8_t{3}, uint8_t{0x80}, uint8_t{0xFF}})
    expect_nack(parse(MessageId::kSetMounting, Bytes{bad}), NackReason::kBadValue, 0);
  expect_nack(parse(MessageId::kSetMounting, Bytes{}), NackReason::kBadLength);
  expect_nack(parse(MessageId::kSetMounting, Bytes{1, 0}), NackReason::kBadLength);
  // The surface cannot send one either.
  Command c;
  c.id = MessageId::kSetMounting;
  c.set_mounting.mounting = static_cast<Mounting>(2);
  EXPECT_FALSE(serialise_command(c).ok);
}

TEST(Commands, SetMountingWritesTheMountingKey) {
  ConfigStore store;
  EXPECT_EQ(store.get(ConfigKey::kMounting), 1.0f);  // the tool until the firmware says
  const ConfigKeySpec* spec = config_key_spec(static_cast<uint8_t>(ConfigKey::kMounting));
  ASSERT_NE(spec, nullptr);
  EXPECT_STREQ(spec->name, "mounting");
  EXPECT_TRUE(spec->integer);
  EXPECT_FALSE(spec->read_only);
  Ack ack;
  Nack nack;
  auto r = parse(MessageId::kSetMounting, Bytes{0});
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(store.apply(r.command, ack, nack), ConfigStore::Applied::kAck);
  EXPECT_EQ(store.get(ConfigKey::kMounting), 0.0f);
  EXPECT_EQ(ack.command_id, 0x4D);
  EXPECT_EQ(ack.command_seq, 77);
  EXPECT_EQ(ack.key, static_cast<uint8_t>(ConfigKey::kMounting));
  EXPECT_EQ(ack.value, 0.0f);
  // write-config of the key is the same request; 2 is out of its range.
  r = write_config(static_cast<uint8_t>(ConfigKey::kMounting), 1.0f);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(store.apply(r.command, ack, nack), ConfigStore::Applied::kAck);
  EXPECT_EQ(store.get(ConfigKey::kMounting), 1.0f);
  expect_nack(write_config(static_cast<uint8_t>(ConfigKey::kMounting), 2.0f), NackReason::kOutOfRange, 15);
  expect_nack(write_config(static_cast<uint8_t>(ConfigKey::kMounting), 0.5f), NackReason::kNotInteger, 15);
}

TEST(Commands, ReadConfigKeys) {
  for (uint8_t k = 1; k <= kConfigKeyCount; ++k) {
    const auto r = parse(MessageId::kReadConfig, Bytes{k});
    ASSERT_TRUE(r.ok()) << int(k);
    EXPECT_EQ(r.command.read_config.key, k);
  }
  expect_nack(parse(MessageId::kReadConfig, Bytes{0}), NackReason::kUnknownKey, 0);
  expect_nack(parse(MessageId::kReadConfig, Bytes{kConfigKeyCount + 1}), NackReason::kUnknownKey,
              kConfigKeyCount + 1);
}

TEST(Commands, WriteConfigEveryKeyRange) {
  for (uint8_t k = 1; k <= kConfigKeyCount; ++k) {
    SCOPED_TRACE(to_string(static_cast<ConfigKey>(k)));
    const ConfigKeySpec* s = config_key_spec(k);
    ASSERT_NE(s, nullptr);
    if (s->read_only) {
      expect_nack(write_config(k, s->default_value), NackReason::kReadOnlyKey, k);
      continue;
    }
    EXPECT_TRUE(write_config(k, s->default_value).ok());
    EXPECT_TRUE(write_config(k, s->max).ok());
    if (s->key == ConfigKey::kBaud) {
      EXPECT_TRUE(write_config(k, s->min).ok());
      expect_nack(write_config(k, 115201.0f), NackReason::kBadValue, k);
    }
    if (s->min_exclusive) {
      expect_nack(write_config(k, s->min), NackReason::kOutOfRange, k);
      EXPECT_TRUE(write_config(k, s->integer ? s->min + 1.0f : above(s->min)).ok());
    } else {
      EXPECT_TRUE(write_config(k, s->min).ok());
      expect_nack(write_config(k, s->integer ? s->min - 1.0f : below(s->min)), NackReason::kOutOfRange, k);
    }
    expect_nack(write_config(k, s->integer ? s->max + 1.0f : above(s->max)), NackReason::kOutOfRange, k);
    if (s->integer) expect_nack(write_config(k, s->min + 0.5f), NackReason::kNotInteger, k);
    expect_nack(write_config(k, kNaN), NackReason::kNotFinite, k);
    expect_nack(write_config(k, kInf), NackReason::kNotFinite, k);
  }
  expect_nack(write_config(0, 1.0f), NackReason::kUnknownKey, 0);
  expect_nack(write_config(200, 1.0f), NackReason::kUnknownKey, 200);
}

TEST(Commands, PayloadlessCommands) {
  for (MessageId id : {MessageId::kStartStreaming, MessageId::kStopStreaming, MessageId::kTakeSurvey,
                       MessageId::kStopCalibration, MessageId::kResetCounters, MessageId::kPing}) {
    const auto r = parse(id, Bytes{});
    ASSERT_TRUE(r.ok()) << to_string(id);
    EXPECT_EQ(r.command.id, id);
    expect_nack(parse(id, Bytes{0}), NackReason::kBadLength);
  }
}

TEST(Commands, WrongLengthIsNacked) {
  const std::pair<MessageId, size_t> sizes[] = {
      {MessageId::kSetMeasuredDepth, 4}, {MessageId::kSetD, 4},       {MessageId::kSetGeomagneticReference, 12},
      {MessageId::kSetDecimation, 2},    {MessageId::kStartCalibration, 3},
      {MessageId::kReadConfig, 1},       {MessageId::kWriteConfig, 5},
      {MessageId::kSetMounting, 1},
  };
  for (const auto& [id, n] : sizes) {
    expect_nack(parse(id, Bytes(n - 1, 1)), NackReason::kBadLength);
    expect_nack(parse(id, Bytes(n + 1, 1)), NackReason::kBadLength);
    expect_nack(parse(id, Bytes{}), NackReason::kBadLength);
  }
}

TEST(Commands, UnknownIdsAreNacked) {
  for (int id : {0x00, 0x01, 0x05, 0x06, 0x3F, 0x50, 0x7F, 0xFF}) {
    const auto r = parse_command(static_cast<uint8_t>(id), 77, nullptr, 0);
    expect_nack(r, NackReason::kUnknownCommand);
    EXPECT_EQ(r.nack.command_id, id);
  }
}

TEST(Commands, CalibrationPiecesLieOnThePieceGridInsideTheBlob) {
  uint8_t payload[2 + kCalibrationChunkBytes] = {};
  auto at = [&](uint16_t offset) {
    payload[0] = static_cast<uint8_t>(offset & 0xFF);
    payload[1] = static_cast<uint8_t>(offset >> 8);
    return parse_command(static_cast<uint8_t>(MessageId::kCalibrationData), 77, payload, sizeof payload);
  };
  EXPECT_TRUE(at(0).ok());
  EXPECT_TRUE(at(6 * kCalibrationChunkBytes).ok());  // the last piece, 20 bytes of it in the blob
  expect_nack(at(7 * kCalibrationChunkBytes), NackReason::kOutOfRange, 0);
  expect_nack(at(1), NackReason::kOutOfRange, 0);
  expect_nack(parse_command(static_cast<uint8_t>(MessageId::kCalibrationData), 77, payload, 10), NackReason::kBadLength);
  expect_nack(parse_command(static_cast<uint8_t>(MessageId::kCalibrationCommit), 77, payload, 3), NackReason::kBadLength);
}

TEST(Commands, EveryCommandRoundTripsThroughAFrame) {
  std::vector<Command> cmds;
  auto add = [&](MessageId id) -> Command& {
    Command c;
    c.id = id;
    cmds.push_back(c);
    return cmds.back();
  };
  add(MessageId::kSetMeasuredDepth).set_md.md_m = 1234.5f;
  add(MessageId::kSetD).set_d.d_m = 0.6f;
  add(MessageId::kSetGeomagneticReference).set_reference = {561.25f, 73.3f, 14.0f};
  add(MessageId::kSetDecimation).set_decimation.decimation = 16;
  add(MessageId::kStartStreaming);
  add(MessageId::kStopStreaming);
  add(MessageId::kTakeSurvey);
  add(MessageId::kStartCalibration).start_calibration = {CalibrationKind::kGyroBias, 120};
  add(MessageId::kStopCalibration);
  add(MessageId::kReadConfig).read_config.key = static_cast<uint8_t>(ConfigKey::kBaud);
  add(MessageId::kWriteConfig).write_config = {static_cast<uint8_t>(ConfigKey::kDipTolDeg), 0.5f};
  add(MessageId::kResetCounters);
  add(MessageId::kPing);
  add(MessageId::kSetMounting).set_mounting.mounting = Mounting::kRig;
  Command& piece = add(MessageId::kCalibrationData);
  piece.calibration_data.offset = 6 * kCalibrationChunkBytes;
  for (uint16_t i = 0; i < kCalibrationChunkBytes; ++i) piece.calibration_data.bytes[i] = static_cast<uint8_t>(i * 7);
  add(MessageId::kCalibrationCommit).calibration_commit.crc32 = 0xCBF43926u;
  ASSERT_EQ(cmds.size(), 16u);

  FrameSender tx(65534);  // crosses the sequence wrap
  Bytes stream;
  for (Command& c : cmds) {
    c.seq = tx.next_seq();
    uint8_t out[kMaxWireFrame];
    const auto r = encode_command(tx, c, out, sizeof out);
    ASSERT_TRUE(r.ok()) << to_string(c.id);
    stream.insert(stream.end(), out, out + r.size);
  }
  FrameReceiver rx;
  std::vector<Command> got;
  rx.feed(stream.data(), stream.size(), [&](const FrameView& f) {
    const ParseResult p = parse_command(f);
    EXPECT_TRUE(p.ok()) << to_string(static_cast<MessageId>(f.message_id)) << " "
                        << to_string(p.nack.reason);
    got.push_back(p.command);
  });
  ASSERT_EQ(got.size(), cmds.size());
  for (size_t i = 0; i < cmds.size(); ++i) EXPECT_EQ(got[i], cmds[i]) << to_string(cmds[i].id);
  EXPECT_EQ(rx.counters().seq_gaps, 0u);
}

TEST(Commands, SerialiseRefusesNonFinite) {
  Command c;
  c.id = MessageId::kSetD;
  c.set_d.d_m = kNaN;
  EXPECT_FALSE(serialise_command(c).ok);
  FrameSender tx;
  uint8_t out[kMaxWireFrame];
  EXPECT_EQ(encode_command(tx, c, out, sizeof out).error, EncodeError::kBadPayload);
  c.id = static_cast<MessageId>(0x01);
  EXPECT_FALSE(serialise_command(c).ok);
}

TEST(Commands, RefusedCommandChangesNothing) {
  ConfigStore store;
  const ConfigStore before = store;
  Ack ack;
  Nack nack;
  // Parse-level refusal: nothing to apply.
  const auto r = reference(500.0f, 95.0f, 0.0f);
  ASSERT_FALSE(r.ok());
  // Apply-level: a Command built without the parser (as a bug would) with one
  // bad field of three is refused whole.
  Command c;
  c.id = MessageId::kSetGeomagneticReference;
  c.seq = 5;
  c.set_reference = {500.0f, 73.0f, 181.0f};
  EXPECT_EQ(store.apply(c, ack, nack), ConfigStore::Applied::kNack);
  EXPECT_EQ(nack.reason, NackReason::kOutOfRange);
  EXPECT_EQ(nack.detail, static_cast<uint8_t>(ConfigKey::kDeclinationDeg));
  EXPECT_EQ(nack.command_seq, 5);
  for (uint8_t k = 1; k <= kConfigKeyCount; ++k) {
    float a = 0, b = 0;
    ASSERT_TRUE(store.read(k, a));
    ASSERT_TRUE(before.read(k, b));
    EXPECT_EQ(a, b) << int(k);
  }
  EXPECT_EQ(store.write(static_cast<uint8_t>(ConfigKey::kDM), kNaN), NackReason::kNotFinite);
  EXPECT_EQ(store.get(ConfigKey::kDM), 0.6f);
}

TEST(Commands, ConfigStoreApplies) {
  ConfigStore store;
  Ack ack;
  Nack nack;
  auto apply = [&](const Bytes& p, MessageId id) {
    const auto r = parse(id, p);
    EXPECT_TRUE(r.ok());
    return store.apply(r.command, ack, nack);
  };
  Bytes d;
  put_f32(d, 1.25f);
  EXPECT_EQ(apply(d, MessageId::kSetD), ConfigStore::Applied::kAck);
  EXPECT_EQ(store.get(ConfigKey::kDM), 1.25f);
  EXPECT_EQ(ack.key, static_cast<uint8_t>(ConfigKey::kDM));
  EXPECT_EQ(ack.value, 1.25f);
  EXPECT_EQ(ack.command_seq, 77);
  EXPECT_EQ(apply(Bytes{16, 0}, MessageId::kSetDecimation), ConfigStore::Applied::kAck);
  EXPECT_EQ(store.get(ConfigKey::kTelemetryDecimation), 16.0f);
  EXPECT_EQ(apply(Bytes{}, MessageId::kStopStreaming), ConfigStore::Applied::kAck);
  EXPECT_EQ(store.get(ConfigKey::kStreaming), 0.0f);
  EXPECT_EQ(apply(Bytes{static_cast<uint8_t>(ConfigKey::kBaud)}, MessageId::kReadConfig),
            ConfigStore::Applied::kAck);
  EXPECT_EQ(ack.value, 115200.0f);
  Bytes wc{static_cast<uint8_t>(ConfigKey::kBaud)};
  put_f32(wc, 921600.0f);
  EXPECT_EQ(apply(wc, MessageId::kWriteConfig), ConfigStore::Applied::kAck);
  EXPECT_EQ(store.get(ConfigKey::kBaud), 921600.0f);
  EXPECT_EQ(apply(Bytes{}, MessageId::kTakeSurvey), ConfigStore::Applied::kNotConfig);
  // Ping's ack carries the protocol version.
  Command ping;
  ping.id = MessageId::kPing;
  const Ack pa = make_ack(ping);
  EXPECT_EQ(pa.key, static_cast<uint8_t>(ConfigKey::kProtocolVersion));
  EXPECT_EQ(pa.value, static_cast<float>(kFrameVersion));
}
