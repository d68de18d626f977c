// The --send command line: text → comms::Command, refused locally exactly
// when the probe's own parser would nack it, and the ack/nack wording.
#include <gtest/gtest.h>

#include "command_text.hpp"

namespace {

using comms::MessageId;
using surface::parse_command_text;

TEST(CommandText, EveryCommandParses) {
  struct Case {
    const char* text;
    MessageId id;
  };
  for (const Case& c : {Case{"ping", MessageId::kPing}, Case{"version", MessageId::kPing},
                        Case{"set-md 1234.5", MessageId::kSetMeasuredDepth}, Case{"set-d 0.6", MessageId::kSetD},
                        Case{"set-ref 56125 70.1 14.2", MessageId::kSetGeomagneticReference},
                        Case{"set-decimation 8", MessageId::kSetDecimation},
                        Case{"start", MessageId::kStartStreaming}, Case{"stop", MessageId::kStopStreaming},
                        Case{"survey", MessageId::kTakeSurvey}, Case{"start-cal gyro 30", MessageId::kStartCalibration},
                        Case{"stop-cal", MessageId::kStopCalibration}, Case{"read-config d_m", MessageId::kReadConfig},
                        Case{"write-config status_period_s 2", MessageId::kWriteConfig},
                        Case{"reset-counters", MessageId::kResetCounters}, Case{"  PING  ", MessageId::kPing},
                        Case{"set-mounting tool", MessageId::kSetMounting}}) {
    const auto r = parse_command_text(c.text);
    EXPECT_TRUE(r.ok) << c.text << ": " << r.error;
    EXPECT_EQ(r.command.id, c.id) << c.text;
  }
}

TEST(CommandText, ValuesAndUnits) {
  auto r = parse_command_text("set-md 1234.5");
  EXPECT_EQ(r.command.set_md.md_m, 1234.5f);
  // B in nT by default (IGRF/WMM units), mG with the suffix: 1 mG = 100 nT.
  r = parse_command_text("set-ref 56125 70.1 14.2");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_FLOAT_EQ(r.command.set_reference.btotal_mgauss, 561.25f);
  EXPECT_FLOAT_EQ(r.command.set_reference.dip_deg, 70.1f);
  EXPECT_FLOAT_EQ(r.command.set_reference.declination_deg, 14.2f);
  r = parse_command_text("set-ref 561.25mG -60 -3");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_FLOAT_EQ(r.command.set_reference.btotal_mgauss, 561.25f);
  r = parse_command_text("set-ref 48000nT 60 0");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_FLOAT_EQ(r.command.set_reference.btotal_mgauss, 480.0f);
  r = parse_command_text("start-cal mag 60");
  EXPECT_EQ(r.command.start_calibration.kind, comms::CalibrationKind::kMagnetometer);
  EXPECT_EQ(r.command.start_calibration.duration_s, 60);
  r = parse_command_text("read-config 7");
  EXPECT_EQ(r.command.read_config.key, 7);
  r = parse_command_text("write-config DIP_TOL_DEG 0.3");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.command.write_config.key, static_cast<uint8_t>(comms::ConfigKey::kDipTolDeg));
  EXPECT_EQ(r.command.write_config.value, 0.3f);
  r = parse_command_text("set-decimation 1024");
  EXPECT_EQ(r.command.set_decimation.decimation, 1024);
}

TEST(CommandText, RefusedExactlyWhereTheProbeWouldNack) {
  for (const char* bad :
       {"", "launch", "set-md", "set-md 1 2", "set-md abc", "set-md 1e40", "set-md nan", "set-md inf", "set-md -1",
        "set-md 20000.5", "set-d 0", "set-d 10.5", "set-ref 10000 70 0", "set-ref 56125 91 0", "set-ref 56125 70 181",
        "set-ref 56125uT 70 0", "set-decimation 0", "set-decimation 1025", "set-decimation 2.5",
        "set-decimation 99999", "start-cal heat 10", "start-cal mag 0", "start-cal mag 3601", "read-config nokey",
        "read-config 99", "write-config protocol_version 1", "write-config telemetry_decimation 2.5",
        "write-config baud 1234", "write-config d_m", "ping now", "survey 1", "set-mounting", "set-mounting 1",
        "set-mounting sideways", "set-mounting rig tool", "write-config mounting 2", "set-md 0x10", "set-md 0x1p4",
        "set-d 1e-45", "set-d 0x0.1", "set-ref 0xDB3D 70 0", "write-config d_m 1e-40"}) {
    const auto r = parse_command_text(bad);
    EXPECT_FALSE(r.ok) << "'" << bad << "' accepted";
    EXPECT_FALSE(r.error.empty());
    EXPECT_EQ(r.error.find('\n'), std::string::npos) << r.error;
  }
  EXPECT_NE(parse_command_text("set-d 12").error.find("out-of-range (D in (0, 10] m)"), std::string::npos);
  EXPECT_NE(parse_command_text("launch").error.find("unknown command 'launch'"), std::string::npos);
}

TEST(CommandText, SetMounting) {
  auto r = parse_command_text("set-mounting tool");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.command.id, MessageId::kSetMounting);
  EXPECT_EQ(r.command.set_mounting.mounting, comms::Mounting::kTool);
  r = parse_command_text("Set-Mounting RIG");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.command.set_mounting.mounting, comms::Mounting::kRig);
  // The frame's payload is the one byte the probe reads.
  const comms::CommandPayload p = comms::serialise_command(r.command);
  ASSERT_TRUE(p.ok);
  ASSERT_EQ(p.size, 1u);
  EXPECT_EQ(p.bytes[0], 0);
  EXPECT_EQ(parse_command_text("set-mounting sideways").error,
            "'set-mounting sideways': 'sideways' is not a mounting (rig, tool)");
  EXPECT_EQ(parse_command_text("set-mounting").error,
            "'set-mounting': expected set-mounting rig|tool (1 argument, got 0)");
  EXPECT_NE(std::string(surface::command_text_usage()).find("set-mounting rig|tool"), std::string::npos);
  // The ack names the mounting; read-config reads it by name.
  r = parse_command_text("set-mounting tool");
  comms::Ack a = comms::make_ack(r.command, static_cast<uint8_t>(comms::ConfigKey::kMounting), 1.0f);
  a.command_seq = 9;
  EXPECT_EQ(surface::describe_ack(r.command, a), "seq 9, mounting = tool");
  r = parse_command_text("read-config mounting");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.command.read_config.key, static_cast<uint8_t>(comms::ConfigKey::kMounting));
  a = comms::make_ack(r.command, static_cast<uint8_t>(comms::ConfigKey::kMounting), 0.0f);
  EXPECT_EQ(surface::describe_ack(r.command, a), "seq 0, mounting = rig");
  comms::Nack n;
  n.command_seq = 4;
  n.command_id = static_cast<uint8_t>(MessageId::kSetMounting);
  n.reason = comms::NackReason::kBadValue;
  EXPECT_EQ(surface::describe_nack(n), "seq 4: bad-value (detail 0)");
}

TEST(CommandText, DescribesAcksAndNacks) {
  auto r = parse_command_text("read-config dip_deg");
  comms::Ack a = comms::make_ack(r.command, static_cast<uint8_t>(comms::ConfigKey::kDipDeg), 70.1f);
  a.command_seq = 42;
  EXPECT_EQ(surface::describe_ack(r.command, a), "seq 42, dip_deg = 70.1");
  r = parse_command_text("ping");
  EXPECT_EQ(surface::describe_ack(r.command, comms::make_ack(r.command)), "seq 0, protocol version 1");
  comms::Nack n;
  n.command_seq = 7;
  n.command_id = static_cast<uint8_t>(MessageId::kWriteConfig);
  n.reason = comms::NackReason::kWrongState;
  n.detail = static_cast<uint8_t>(comms::ConfigKey::kBaud);
  EXPECT_EQ(surface::describe_nack(n), "seq 7: wrong-state (key baud)");
}

}  // namespace
