#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "comms/messages.hpp"
#include "test_util.hpp"

using namespace comms;
using comms_test::Bytes;
using comms_test::feed_all;

namespace {

Telemetry sample_telemetry() {
  Telemetry t;
  t.t_us = 0x0102030405060708ull;
  t.tick = 123456;
  t.azimuth_deg = 359.875f;
  t.inclination_deg = 91.5f;
  t.gravity_toolface_deg = 12.25f;
  t.magnetic_toolface_deg = 270.0f;
  t.rate_dps[0] = -1.5f;
  t.rate_dps[1] = 0.001f;
  t.rate_dps[2] = 250.0f;
  for (int i = 0; i < kAzimuthSources; ++i) t.weight[i] = 0.1f * static_cast<float>(i);
  t.slf_azimuth_deg = 0.5f;
  t.flags = health::kImuAValid | health::kSingleImu | health::kMagDisturbed;
  t.sigma_azimuth_deg = 0.625f;
  t.sigma_inclination_deg = 0.125f;
  t.sigma_toolface_deg = 1.5f;
  return t;
}

Survey sample_survey() {
  Survey s;
  s.t_us = 99;
  s.station = 7;
  s.md_m = 1234.5f;
  s.inclination_deg = 45.0f;
  s.azimuth_deg = 123.4f;
  s.north_m = 100.0f;
  s.east_m = -20.0f;
  s.tvd_m = 1100.0f;
  s.gtotal_g = 1.0012f;
  s.btotal_mgauss = 561.2f;
  s.dip_deg = 73.3f;
  s.gtotal_qc = QcVerdict::kPass;
  s.btotal_qc = QcVerdict::kFail;
  s.dip_qc = QcVerdict::kNotChecked;
  s.flags = survey_flags::kPositionValid | survey_flags::kRequested | survey_flags::kDlsValid;
  s.dls_deg_30m = 2.75f;
  return s;
}

Status sample_status() {
  Status s;
  s.t_us = 5'000'000;
  for (int u = 0; u < kImuCount; ++u) {
    ImuCounters& c = s.imu[u];
    c.state = u == 0 ? ImuState::kRunning : ImuState::kFailed;
    c.samples_ok = 1000u + static_cast<uint32_t>(u);
    c.crc_errors = 2;
    c.bus_errors = 3;
    c.spi_failures = 4;
    c.diag_errors = 5;
    c.drdy_timeouts = 6;
    c.repeated_samples = 7;
    c.stuck_events = 8;
    c.config_mismatches = 9;
    c.bringup_failures = 10;
    c.reinits = 11;
    c.unit_failures = 12;
    c.recoveries = 0xFFFFFFFFu;
  }
  s.ticks = 1024;
  s.overruns = 1;
  s.missed_edges = 2;
  s.max_work_us = 1500;
  s.max_jitter_us = 40;
  s.rx_frames_ok = 10;
  s.rx_bad_frames = 1;
  s.rx_seq_gaps = 1;
  s.tx_frames_dropped = 3;
  s.commands_nacked = 2;
  s.temp_c[0] = 85.5f;
  s.temp_c[1] = -10.25f;
  set_text(s.build_version, "0.1.0-abcdef");
  s.calibration_state = CalibrationState::kCorrupt;
  s.calibration_reason = 6;
  s.calibration_version = 2;
  s.calibration_crc32 = 0x1A2B3C4Du;
  s.calibration_fit[0] = {2.25f, 0.0004f};
  s.calibration_fit[1] = {2.5f, kNoFitQuality};
  return s;
}

Event sample_event() {
  Event e;
  e.t_us = 42;
  e.kind = EventKind::kUnitFailed;
  e.unit = 1;
  e.code = 0x4040;
  set_text(e.text, "PROD_ID 0x0000");
  return e;
}

template <class M>
void expect_round_trip(const M& m) {
  FrameSender tx(500);
  const Bytes wire = comms_test::message_frame(tx, m);
  ASSERT_FALSE(wire.empty());
  EXPECT_LE(wire.size(), frame_wire_size(wire_size<M>()));
  FrameReceiver rx;
  M back{};
  int frames = 0;
  rx.feed(wire.data(), wire.size(), [&](const FrameView& f) {
    ++frames;
    EXPECT_EQ(f.message_id, static_cast<uint8_t>(M::kId));
    EXPECT_EQ(f.seq, 500);
    EXPECT_EQ(f.length, wire_size<M>());
    EXPECT_TRUE(parse_message(f, back));
  });
  EXPECT_EQ(frames, 1);
  EXPECT_EQ(back, m);
}

}  // namespace

TEST(Messages, TelemetryRoundTrip) { expect_round_trip(sample_telemetry()); }
TEST(Messages, SurveyRoundTrip) { expect_round_trip(sample_survey()); }
TEST(Messages, StatusRoundTrip) { expect_round_trip(sample_status()); }
TEST(Messages, EventRoundTrip) { expect_round_trip(sample_event()); }
TEST(Messages, AckRoundTrip) { expect_round_trip(Ack{0xBEEF, 0x41, 1, 0.6f}); }
TEST(Messages, NackRoundTrip) { expect_round_trip(Nack{0x1234, 0x40, NackReason::kOutOfRange, 0}); }
TEST(Messages, DefaultsRoundTrip) {
  expect_round_trip(Telemetry{});
  expect_round_trip(Survey{});
  expect_round_trip(Status{});
  expect_round_trip(Event{});
}

// Extension 1 of the survey (dls_deg_30m at offset 50): a 50-byte payload
// from a probe built before it still parses, with the field at its default;
// a payload ending inside the field does not.
TEST(Messages, SurveyExtensionReadsTheOlderFormAndRefusesAPartialField) {
  static_assert(base_wire_size<Survey>() == 50 && wire_size<Survey>() == 54);
  uint8_t b[64];
  const Survey s = sample_survey();
  ASSERT_EQ(serialise(s, b, sizeof b), 54u);
  float dls = 0.0f;
  std::memcpy(&dls, b + 50, 4);  // little-endian host
  EXPECT_EQ(dls, 2.75f);
  Survey full;
  EXPECT_EQ(parse(b, 54, full), WireError::kNone);
  EXPECT_EQ(full, s);
  // The older form: the same first 50 bytes, with bit 3 clear as such a probe sends.
  b[49] = static_cast<uint8_t>(b[49] & ~survey_flags::kDlsValid);
  Survey old_form;
  EXPECT_EQ(parse(b, 50, old_form), WireError::kNone);
  EXPECT_EQ(old_form.dls_deg_30m, 0.0f);
  EXPECT_EQ(old_form.flags & survey_flags::kDlsValid, 0);
  EXPECT_EQ(old_form.md_m, s.md_m);
  EXPECT_EQ(old_form.dip_qc, s.dip_qc);
  for (size_t len : {size_t{49}, size_t{51}, size_t{52}, size_t{53}, size_t{55}}) {
    Survey out = sample_survey();
    EXPECT_EQ(parse(b, len, out), WireError::kShort) << len;
    EXPECT_EQ(out, sample_survey()) << "unchanged, " << len;
  }
  // A non-finite DLS is refused both ways.
  Survey bad = s;
  bad.dls_deg_30m = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(serialise(bad, b, sizeof b), 0u);
}

TEST(Messages, TelemetryIsLittleEndianAtDocumentedOffsets) {
  const Telemetry t = sample_telemetry();
  uint8_t b[128];
  ASSERT_EQ(serialise(t, b, sizeof b), 88u);
  EXPECT_EQ(b[0], 0x08);  // t_us LSB first
  EXPECT_EQ(b[7], 0x01);
  EXPECT_EQ(b[8] | (b[9] << 8) | (b[10] << 16) | (b[11] << 24), 123456);
  uint32_t az = 0;
  for (int i = 0; i < 4; ++i) az |= static_cast<uint32_t>(b[12 + i]) << (8 * i);
  float azf;
  std::memcpy(&azf, &az, 4);
  EXPECT_EQ(azf, 359.875f);
  // weight[0] at 40, slf at 68, flags at 72 (README table).
  uint32_t flags = 0;
  for (int i = 0; i < 4; ++i) flags |= static_cast<uint32_t>(b[72 + i]) << (8 * i);
  EXPECT_EQ(flags, t.flags);
  // Extension 1: the three sigmas at 76, 80, 84.
  float sigma[3];
  std::memcpy(sigma, b + 76, sizeof sigma);  // little-endian host
  EXPECT_EQ(sigma[0], 0.625f);
  EXPECT_EQ(sigma[1], 0.125f);
  EXPECT_EQ(sigma[2], 1.5f);
}

// Extension 1 of telemetry (the three sigmas from offset 76): a 76-byte
// payload from a probe built before it parses with the sigmas 0 (none); a
// payload ending inside them does not.
TEST(Messages, TelemetryExtensionReadsTheOlderFormAndRefusesAPartialField) {
  static_assert(base_wire_size<Telemetry>() == 76 && wire_size<Telemetry>() == 88);
  uint8_t b[128];
  const Telemetry t = sample_telemetry();
  ASSERT_EQ(serialise(t, b, sizeof b), 88u);
  Telemetry old_form;
  EXPECT_EQ(parse(b, 76, old_form), WireError::kNone);
  EXPECT_EQ(old_form.sigma_azimuth_deg, 0.0f);
  EXPECT_EQ(old_form.sigma_inclination_deg, 0.0f);
  EXPECT_EQ(old_form.sigma_toolface_deg, 0.0f);
  EXPECT_EQ(old_form.flags, t.flags);
  EXPECT_EQ(old_form.slf_azimuth_deg, t.slf_azimuth_deg);
  for (size_t len : {size_t{75}, size_t{77}, size_t{80}, size_t{84}, size_t{87}, size_t{89}}) {
    Telemetry out = sample_telemetry();
    EXPECT_EQ(parse(b, len, out), WireError::kShort) << len;
    EXPECT_EQ(out, sample_telemetry()) << "unchanged, " << len;
  }
  Telemetry bad = t;
  bad.sigma_toolface_deg = std::numeric_limits<float>::infinity();
  EXPECT_EQ(serialise(bad, b, sizeof b), 0u);
}

TEST(Messages, NonFiniteIsNeverSent) {
  Telemetry t = sample_telemetry();
  t.weight[3] = std::numeric_limits<float>::quiet_NaN();
  uint8_t b[128];
  WireError e = WireError::kNone;
  EXPECT_EQ(serialise(t, b, sizeof b, &e), 0u);
  EXPECT_EQ(e, WireError::kNotFinite);
  FrameSender tx;
  uint8_t out[kMaxWireFrame];
  EXPECT_EQ(encode_message(tx, t, out, sizeof out).error, EncodeError::kBadPayload);
  EXPECT_EQ(tx.next_seq(), 0);
  t.weight[3] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(serialise(t, b, sizeof b), 0u);
}

TEST(Messages, ParseRejectsNonFiniteBadEnumAndBadText) {
  uint8_t b[256];
  Survey s = sample_survey();
  const size_t n = serialise(s, b, sizeof b);
  ASSERT_EQ(n, 54u);
  Survey out = sample_survey();
  out.station = 1;
  const Survey before = out;
  // NaN in md_m (offset 10).
  Bytes nan_bytes(b, b + n);
  nan_bytes[10] = 0x00;
  nan_bytes[11] = 0x00;
  nan_bytes[12] = 0xC0;
  nan_bytes[13] = 0x7F;
  EXPECT_EQ(parse(nan_bytes.data(), n, out), WireError::kNotFinite);
  EXPECT_EQ(out, before) << "failed parse leaves the target unchanged";
  // QC verdict 3 (offset 46).
  Bytes bad_enum(b, b + n);
  bad_enum[46] = 3;
  EXPECT_EQ(parse(bad_enum.data(), n, out), WireError::kBadEnum);
  // Wrong sizes.
  EXPECT_EQ(parse(b, n - 1, out), WireError::kShort);
  EXPECT_EQ(parse(b, n + 1, out), WireError::kShort);
  // Text without NUL.
  Event e = sample_event();
  uint8_t eb[64];
  const size_t en = serialise(e, eb, sizeof eb);
  ASSERT_EQ(en, 36u);
  eb[35] = 'x';
  Event eo;
  EXPECT_EQ(parse(eb, en, eo), WireError::kBadText);
}

TEST(Messages, TextIsTruncatedAndPadded) {
  Event e;
  set_text(e.text, "a text that is much longer than twenty-three characters");
  EXPECT_EQ(std::strlen(e.text), kEventTextLength - 1);
  set_text(e.text, "ok");
  EXPECT_STREQ(e.text, "ok");
  for (size_t i = 2; i < kEventTextLength; ++i) EXPECT_EQ(e.text[i], '\0');
}

TEST(Messages, ParseMessageChecksId) {
  FrameSender tx;
  const Bytes wire = comms_test::message_frame(tx, sample_event());
  FrameReceiver rx;
  rx.feed(wire.data(), wire.size(), [](const FrameView& f) {
    Telemetry t;
    EXPECT_FALSE(parse_message(f, t));
    Event e;
    EXPECT_TRUE(parse_message(f, e));
  });
}

TEST(Messages, IdsAndNames) {
  EXPECT_STREQ(to_string(MessageId::kSetMeasuredDepth), "set-md");
  EXPECT_STREQ(to_string(static_cast<MessageId>(0x7F)), "?");
  EXPECT_STREQ(to_string(NackReason::kOutOfRange), "out-of-range");
  EXPECT_STREQ(to_string(EventKind::kCalibrationMissing), "calibration-missing");
  for (uint8_t id = 1; id <= 6; ++id) EXPECT_TRUE(is_up_message(id));
  EXPECT_FALSE(is_up_message(0x40));
  EXPECT_TRUE(is_command(0x4C));
  EXPECT_TRUE(is_command(0x4D));  // set-mounting
  EXPECT_TRUE(is_command(0x4E));  // calibration-data
  EXPECT_TRUE(is_command(0x4F));  // calibration-commit
  EXPECT_FALSE(is_command(0x50));
}

TEST(Messages, StatusAndEventOffsetsAsDocumented) {
  Status s = sample_status();
  uint8_t b[256];
  ASSERT_EQ(serialise(s, b, sizeof b), 201u);
  EXPECT_EQ(b[8], static_cast<uint8_t>(ImuState::kRunning));   // imu[0].state
  EXPECT_EQ(b[9], 0xE8);                                       // imu[0].samples_ok = 1000
  EXPECT_EQ(b[61], static_cast<uint8_t>(ImuState::kFailed));   // imu[1].state
  EXPECT_EQ(b[61 + 49], 0xFF);                                 // imu[1].recoveries
  EXPECT_EQ(b[114] | (b[115] << 8), 1024);                     // ticks
  EXPECT_EQ(b[150], 2);                                        // commands_nacked
  EXPECT_EQ(std::memcmp(b + 162, "0.1.0-abcdef", 12), 0);      // build_version
  EXPECT_EQ(b[177], 0);
  // Extension 1: the calibration identity at 178.
  EXPECT_EQ(b[178], static_cast<uint8_t>(CalibrationState::kCorrupt));
  EXPECT_EQ(b[179], 6);                                        // calibration_reason
  EXPECT_EQ(b[180], 2);                                        // calibration_version
  EXPECT_EQ(b[181] | (b[182] << 8) | (b[183] << 16) | (static_cast<uint32_t>(b[184]) << 24), 0x1A2B3C4Du);
  float fit;
  std::memcpy(&fit, b + 185, 4);
  EXPECT_EQ(fit, 2.25f);                                       // calibration_fit[0].mag_residual_rms_mgauss
  std::memcpy(&fit, b + 197, 4);
  EXPECT_EQ(fit, kNoFitQuality);                               // calibration_fit[1].accel_residual_rms_g
  // The 178-byte status of a probe built before extension 1 parses, the
  // identity not reported.
  Status older;
  ASSERT_EQ(parse(b, 178, older), WireError::kNone);
  EXPECT_EQ(older.calibration_state, CalibrationState::kNotReported);
  EXPECT_EQ(older.calibration_crc32, 0u);
  EXPECT_EQ(std::strcmp(older.build_version, "0.1.0-abcdef"), 0);
  Status back;
  ASSERT_EQ(parse(b, 201, back), WireError::kNone);
  EXPECT_EQ(back, s);
  EXPECT_NE(parse(b, 190, back), WireError::kNone);  // ends inside the extension
  Event e = sample_event();
  ASSERT_EQ(serialise(e, b, sizeof b), 36u);
  EXPECT_EQ(b[8], static_cast<uint8_t>(EventKind::kUnitFailed));
  EXPECT_EQ(b[9], 1);
  EXPECT_EQ(b[10] | (b[11] << 8), 0x4040);
  EXPECT_EQ(std::memcmp(b + 12, "PROD_ID", 7), 0);
}
