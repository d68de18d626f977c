// set-d, set-reference, the radii and set-mounting reach the running loop
// (firmware::apply_link_settings):
// the real ProbeLoop on a simulated board, the SurfaceLink on a fake port,
// commands encoded as the surface sends them.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "comms/commands.hpp"
#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "fusion/angles.hpp"
#include "fw_host/run.hpp"
#include "fw_host/sim_board.hpp"
#include "firmware/surface_link.hpp"
#include "test_common/link_rig.hpp"

namespace {

TEST(ApplyLinkSettings, DeclinationAndSeparationFromTheSurfaceReachTheLoop) {
  const auto rows = test_common::rest_rows(12.0, 30.0);
  fw_host::SimBoard board(rows);
  firmware::LoopSettings ls;
  ls.orientation.geometry = fusion::with_d(fusion::Geometry{}, 0.5f);  // the probe's own configuration (probe.toml)
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1), ls);
  test_common::QueuedSerialPort port;
  firmware::SurfaceLink link(&port);
  firmware::AppliedLinkSettings applied;
  comms::FrameSender surface;
  auto send = [&](const comms::Command& c) {
    uint8_t out[comms::kMaxWireFrame];
    const comms::EncodeResult r = comms::encode_command(surface, c, out, sizeof out);
    ASSERT_TRUE(r.ok());
    port.rx.insert(port.rx.end(), out, out + r.size);
  };
  float az_before = 0.0f, az_after = 0.0f;
  int took = 0, stations = 0;
  double station_md = -1.0;
  bool md_sent = false, ref_sent = false, d_sent = false;
  fw_host::RunOptions opt;
  opt.first_t_s = rows.front().t_s;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  opt.hooks.tick = [&](const firmware::Tick& tick, firmware::ProbeLoop& l) {
    link.on_tick(tick, firmware::link_inputs(l));
    took += firmware::apply_link_settings(link, l, applied) ? 1 : 0;
    if (tick.survey_made) {
      ++stations;
      station_md = tick.survey.station.md_m;
    }
    const double t = static_cast<double>(tick.t_ns) * 1e-9;
    if (t > 7.0 && !md_sent) {
      // set-md is a measured-depth event (a depth reading and a survey
      // station for the loop) but changes neither D nor declination: the
      // loop's own D (0.5, not the link's default 0.6) must stay.
      comms::Command c;
      c.id = comms::MessageId::kSetMeasuredDepth;
      c.set_md.md_m = 12.0f;
      send(c);
      md_sent = true;
    }
    if (t > 8.0 && !ref_sent) {
      ASSERT_TRUE(tick.slkf.azimuth.valid);
      az_before = tick.slkf.azimuth.angle_deg;
      comms::Command c;
      c.id = comms::MessageId::kSetGeomagneticReference;
      c.set_reference = {561.25f, 73.3f, 12.5f};
      send(c);
      ref_sent = true;
    }
    if (t > 9.0 && !d_sent) {
      az_after = tick.slkf.azimuth.angle_deg;
      comms::Command c;
      c.id = comms::MessageId::kSetD;
      c.set_d.d_m = 0.75f;
      send(c);
      d_sent = true;
    }
  };
  fw_host::run_loop(loop, board.clock(), opt, [](const firmware::Tick&) {});
  ASSERT_TRUE(d_sent);
  EXPECT_EQ(took, 3) << "set-md (a station), the declination change and the D change";
  EXPECT_EQ(stations, 1) << "one station for the one set-md, from the still window after it";
  EXPECT_DOUBLE_EQ(station_md, 12.0);
  EXPECT_FLOAT_EQ(loop.orientation_settings().declination_deg, 12.5f);
  EXPECT_FLOAT_EQ(loop.orientation_settings().geometry.d_m(), 0.75f);
  EXPECT_FLOAT_EQ(loop.orientation_settings().geometry.rho_b_m, loop.orientation_settings().geometry.rho_a_m + 0.75f);
  // The SL-KF turned with the declination (no step to converge through).
  EXPECT_NEAR(fusion::circular_diff_deg(az_after, az_before), 12.5f, 0.3f);
}

// set-mounting on a running loop: the rig at rest, switched to the tool and
// back by the surface. The ticks after the switch run the tool's full
// attitude and telemetry carries it; back on the rig, the SLF and the SL-KF
// start again from their init state.
TEST(SurfaceLinkMounting, SwitchesTheRunningLoopToTheToolAndBack) {
  auto rows = test_common::rest_rows(26.0, 30.0);
  // Sensor noise of a few LSB per channel, as a real chip's, so the drivers
  // do not take a channel holding its value for a frozen unit.
  uint32_t lcg = 12345u;
  auto noise = [&lcg](double scale) {
    lcg = lcg * 1664525u + 1013904223u;
    return scale * (static_cast<double>(lcg >> 8) / 16777216.0 - 0.5);
  };
  for (probe::SampleRow& r : rows) {
    for (auto* u : {&r.a, &r.b}) {
      for (double& v : (*u)->accel_g) v += noise(0.01);
      for (double& v : (*u)->mag_mgauss) v += noise(0.5);
      for (double& v : (*u)->gyro_dps) v += noise(0.4);
    }
  }
  fw_host::SimBoard board(rows);
  firmware::LoopSettings ls;  // the rig (LoopSettings' default)
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1), ls);
  ASSERT_EQ(loop.mounting(), fusion::Mounting::kRig);
  test_common::QueuedSerialPort port;
  port.keep_tx = true;
  firmware::SurfaceLink link(&port);
  firmware::AppliedLinkSettings applied;
  comms::FrameSender surface;
  comms::FrameReceiver receiver;
  size_t consumed = 0;
  auto send = [&](comms::Mounting m) {
    comms::Command c;
    c.id = comms::MessageId::kSetMounting;
    c.set_mounting.mounting = m;
    uint8_t out[comms::kMaxWireFrame];
    const comms::EncodeResult r = comms::encode_command(surface, c, out, sizeof out);
    ASSERT_TRUE(r.ok());
    port.rx.insert(port.rx.end(), out, out + r.size);
  };
  enum class Phase { kRig, kToTool, kTool, kToRig, kRigAgain };
  Phase phase = Phase::kRig;
  int took = 0, acked = 0, nacked = 0, events = 0;
  int tool_ticks = 0, tool_telemetry = 0, rig_telemetry_after = 0;
  bool restarted = false, no_roll_on_tool = true, no_roll_on_rig = false;
  double reference_back_after_s = -1.0, back_t_s = 0.0;
  float rig_azimuth = 0.0f, tool_azimuth = 0.0f, tool_inclination = 0.0f;
  float rig_bias_var = 0.0f;
  fw_host::RunOptions opt;
  opt.first_t_s = rows.front().t_s;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  opt.hooks.event = [&](const firmware::LoopEvent& e, const firmware::ProbeLoop&, int64_t t_ns, const char* text) {
    ++events;
    link.on_loop_event(e, t_ns, text);
  };
  opt.hooks.tick = [&](const firmware::Tick& tick, firmware::ProbeLoop& l) {
    link.on_tick(tick, firmware::link_inputs(l));
    took += firmware::apply_link_settings(link, l, applied) ? 1 : 0;
    // What went up this tick (telemetry is framed from this very tick).
    std::vector<comms::Telemetry> tel;
    receiver.feed(port.tx.data() + consumed, port.tx.size() - consumed, [&](const comms::FrameView& f) {
      comms::Telemetry t;
      if (comms::parse_message(f, t)) tel.push_back(t);
      comms::Ack a;
      if (comms::parse_message(f, a) && a.command_id == static_cast<uint8_t>(comms::MessageId::kSetMounting)) ++acked;
      if (f.message_id == static_cast<uint8_t>(comms::MessageId::kNack)) ++nacked;
    });
    consumed = port.tx.size();
    const double t_s = static_cast<double>(tick.t_ns) * 1e-9;
    switch (phase) {
      case Phase::kRig:
        EXPECT_EQ(tick.mounting, fusion::Mounting::kRig);
        if (t_s > 8.0) {
          ASSERT_TRUE(tick.slkf.azimuth.valid) << "the rig's SL-KF runs before the switch";
          EXPECT_EQ(tick.slf.flags & fusion::kSlfNoReference, 0u) << "the SLF has learned its field reference";
          rig_azimuth = tick.slkf.azimuth.angle_deg;
          rig_bias_var = tick.slkf.azimuth.var_bias_dps2;
          send(comms::Mounting::kTool);
          phase = Phase::kToTool;
        }
        break;
      case Phase::kToTool:  // the command is read on this tick, the loop switches after it
        EXPECT_EQ(tick.mounting, fusion::Mounting::kRig);
        phase = Phase::kTool;
        break;
      case Phase::kTool:
        EXPECT_EQ(tick.mounting, fusion::Mounting::kTool) << "t " << t_s;
        ++tool_ticks;
        no_roll_on_tool = no_roll_on_tool && l.orientation_settings().no_roll_constraint;
        // The reported angles are the tool attitude's.
        EXPECT_EQ(tick.slkf.azimuth.angle_deg, tick.tool_attitude.azimuth_deg);
        for (const comms::Telemetry& t : tel) {
          ++tool_telemetry;
          ASSERT_TRUE(tick.tool_attitude.azimuth_valid && tick.tool_attitude.inclination_valid) << "t " << t_s;
          EXPECT_FLOAT_EQ(t.azimuth_deg, tick.tool_attitude.azimuth_deg);
          EXPECT_FLOAT_EQ(t.inclination_deg, tick.tool_attitude.inclination_deg);
          EXPECT_FLOAT_EQ(t.magnetic_toolface_deg, tick.tool_attitude.magnetic_toolface_deg);
          EXPECT_NE(t.flags & comms::health::kAzimuthValid, 0u);
          tool_azimuth = t.azimuth_deg;
          tool_inclination = t.inclination_deg;
        }
        if (t_s > 14.0) {
          send(comms::Mounting::kRig);
          phase = Phase::kToRig;
        }
        break;
      case Phase::kToRig:
        EXPECT_EQ(tick.mounting, fusion::Mounting::kTool);
        phase = Phase::kRigAgain;
        back_t_s = t_s;
        break;
      case Phase::kRigAgain:
        EXPECT_EQ(tick.mounting, fusion::Mounting::kRig) << "t " << t_s;
        if (!restarted) {
          // The first tick back: the SLF without its field reference, the
          // SL-KF started afresh from the SLF's angle (its rate-bias
          // variance at the initial 0.5 deg/s sigma), the orientation core
          // in its init window (IMU A's baseline KF not valid).
          restarted = true;
          no_roll_on_rig = l.orientation_settings().no_roll_constraint;
          EXPECT_NE(tick.slf.flags & fusion::kSlfNoReference, 0u);
          EXPECT_GT(tick.slkf.azimuth.var_bias_dps2, 100.0f * rig_bias_var);
          EXPECT_GT(tick.slkf.azimuth.var_bias_dps2, 0.1f);
          EXPECT_FALSE(tick.orientation.kf_a.valid);
        }
        rig_telemetry_after += static_cast<int>(tel.size());
        for (const comms::Telemetry& t : tel) EXPECT_FLOAT_EQ(t.azimuth_deg, tick.slkf.azimuth.angle_deg);
        if (reference_back_after_s < 0.0 && (tick.slf.flags & fusion::kSlfNoReference) == 0)
          reference_back_after_s = t_s - back_t_s;
        break;
    }
  };
  fw_host::run_loop(loop, board.clock(), opt, [](const firmware::Tick&) {});
  ASSERT_EQ(phase, Phase::kRigAgain);
  EXPECT_EQ(events, 2) << "the units came up once and stayed up";
  EXPECT_EQ(acked, 2);
  EXPECT_EQ(nacked, 0);
  EXPECT_EQ(took, 2) << "two switches";
  EXPECT_EQ(link.mounting_requests(), 2u);
  EXPECT_EQ(loop.mounting(), fusion::Mounting::kRig);
  EXPECT_GT(tool_ticks, 5 * 204);
  EXPECT_GE(tool_telemetry, tool_ticks / 8);  // every 8th tick
  EXPECT_FALSE(no_roll_on_tool) << "no no-roll constraint on the tool";
  EXPECT_TRUE(no_roll_on_rig) << "the rig's no-roll constraint is back";
  // The tool attitude of the arm lying horizontal: where the rig had it.
  EXPECT_NEAR(fusion::circular_diff_deg(tool_azimuth, rig_azimuth), 0.0f, 1.0f);
  EXPECT_NEAR(tool_inclination, 90.0f, 1.0f);
  // Back on the rig the SLF learns its field reference again over its rest
  // window (1000 ticks, 4.9 s).
  EXPECT_TRUE(restarted);
  EXPECT_GT(rig_telemetry_after, 0);
  EXPECT_NEAR(reference_back_after_s, 1000.0 / 204.8, 0.1);
  // A value that is not a mounting changes nothing.
  EXPECT_FALSE(loop.set_mounting(static_cast<fusion::Mounting>(2)));
  EXPECT_EQ(loop.mounting(), fusion::Mounting::kRig);
  EXPECT_TRUE(loop.set_mounting(fusion::Mounting::kRig));  // the one in effect
}

}  // namespace

namespace {
float norm3(const float (&v)[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// The surface's side of a link on a queued port: write-config commands
// encoded as probe-surface encodes them, and the acks and nacks the probe
// sends back, read after each tick's link work and hand-over.
struct ConfigSession {
  test_common::QueuedSerialPort port;
  firmware::SurfaceLink link{&port};
  firmware::AppliedLinkSettings applied;
  comms::FrameSender surface;
  comms::FrameReceiver receiver;
  size_t consumed = 0;
  std::vector<comms::Ack> acks;
  std::vector<comms::Nack> nacks;
  ConfigSession() { port.keep_tx = true; }
  void write_config(comms::ConfigKey key, float value) {
    comms::Command c;
    c.id = comms::MessageId::kWriteConfig;
    c.write_config = {static_cast<uint8_t>(key), value};
    uint8_t out[comms::kMaxWireFrame];
    const comms::EncodeResult r = comms::encode_command(surface, c, out, sizeof out);
    ASSERT_TRUE(r.ok());
    port.rx.insert(port.rx.end(), out, out + r.size);
  }
  /// The link's work for one tick; true when the loop took new settings.
  bool on_tick(const firmware::Tick& tick, firmware::ProbeLoop& l) {
    link.on_tick(tick, firmware::link_inputs(l));
    const bool took = firmware::apply_link_settings(link, l, applied);
    receiver.feed(port.tx.data() + consumed, port.tx.size() - consumed, [&](const comms::FrameView& f) {
      comms::Ack a;
      comms::Nack n;
      if (comms::parse_message(f, a)) acks.push_back(a);
      if (comms::parse_message(f, n)) nacks.push_back(n);
    });
    consumed = port.tx.size();
    return took;
  }
};
}  // namespace

// write-config of rho_a_m (16) and rho_b_m (17) from the surface, encoded as
// probe-surface encodes them, on a running loop: each acked with the value
// in effect, the loop's geometry and the DAD-KF's radii follow, its
// positions move to the new arm; a value outside its key's range is nacked
// and changes nothing; a pair in range that leaves IMU B less than 0.01 m
// beyond IMU A is acked by the link but refused by the loop, which keeps its
// geometry.
TEST(ApplyLinkSettings, TheRadiiFromTheSurfaceMoveTheLoopsArm) {
  const auto rows = test_common::rest_rows(14.0, 30.0);
  fw_host::SimBoard board(rows);
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1), firmware::LoopSettings{});
  ConfigSession session;
  auto write_config = [&](comms::ConfigKey key, float value) { session.write_config(key, value); };
  const std::vector<comms::Ack>& acks = session.acks;
  const std::vector<comms::Nack>& nacks = session.nacks;
  struct Seen {
    float rho_a_m = 0.0f, rho_b_m = 0.0f, polar_b_m = 0.0f, pos_b_m = 0.0f;
  };
  Seen before, after_a, after_b, at_end;
  int step = 0, took = 0, refused_ticks = 0;
  fw_host::RunOptions opt;
  opt.first_t_s = rows.front().t_s;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  opt.hooks.tick = [&](const firmware::Tick& tick, firmware::ProbeLoop& l) {
    took += session.on_tick(tick, l) ? 1 : 0;
    const double t = static_cast<double>(tick.t_ns) * 1e-9;
    const Seen now{tick.dadkf.rho_a_m, tick.dadkf.rho_b_m, norm3(tick.dadkf.polar_b_ned_m), norm3(tick.dadkf.pos_b_ned_m)};
    if (step == 0 && t > 4.0 && tick.dadkf.valid) {
      before = now;
      write_config(comms::ConfigKey::kRhoAM, 0.25f);
      step = 1;
    } else if (step == 1 && t > 5.0) {
      after_a = now;
      write_config(comms::ConfigKey::kRhoBM, 1.45f);
      step = 2;
    } else if (step == 2 && t > 6.0) {
      after_b = now;
      write_config(comms::ConfigKey::kRhoBM, 150.0f);   // beyond (0, 100] m
      write_config(comms::ConfigKey::kRhoAM, -0.1f);    // below [0, 100] m
      step = 3;
    } else if (step == 3 && t > 7.0) {
      write_config(comms::ConfigKey::kRhoAM, 1.445f);  // in range, but 5 mm from IMU B
      step = 4;
    } else if (step == 4 && t > 7.5) {
      const fusion::Geometry g = l.orientation_settings().geometry;
      if (g.rho_a_m == 0.25f && g.rho_b_m == 1.45f) ++refused_ticks;
      if (t > rows.back().t_s - 0.5) {
        at_end = now;
        step = 5;
      }
    }
  };
  fw_host::run_loop(loop, board.clock(), opt, [](const firmware::Tick&) {});
  ASSERT_EQ(step, 5);

  // The acks carry each key and the value now in effect, in order.
  ASSERT_EQ(acks.size(), 3u);
  EXPECT_EQ(acks[0].key, 16);
  EXPECT_FLOAT_EQ(acks[0].value, 0.25f);
  EXPECT_EQ(acks[1].key, 17);
  EXPECT_FLOAT_EQ(acks[1].value, 1.45f);
  EXPECT_EQ(acks[2].key, 16);
  EXPECT_FLOAT_EQ(acks[2].value, 1.445f);
  // Out of its key's range: nacked, naming the key.
  ASSERT_EQ(nacks.size(), 2u);
  for (const comms::Nack& n : nacks) {
    EXPECT_EQ(n.command_id, static_cast<uint8_t>(comms::MessageId::kWriteConfig));
    EXPECT_EQ(n.reason, comms::NackReason::kOutOfRange);
  }
  EXPECT_EQ(nacks[0].detail, 17);
  EXPECT_EQ(nacks[1].detail, 16);

  // The DAD-KF's radii (the geometry prior at rest, no depth) follow each
  // key alone: rho_a moves IMU A, IMU B stays; then rho_b moves IMU B.
  EXPECT_FLOAT_EQ(before.rho_a_m, 0.4f);
  EXPECT_FLOAT_EQ(before.rho_b_m, 1.0f);
  EXPECT_FLOAT_EQ(after_a.rho_a_m, 0.25f);
  EXPECT_FLOAT_EQ(after_a.rho_b_m, 1.0f);
  EXPECT_FLOAT_EQ(after_b.rho_a_m, 0.25f);
  EXPECT_FLOAT_EQ(after_b.rho_b_m, 1.45f);
  // A measurable effect: IMU B's polar measurement is rho_B along the arm,
  // and the DAD-KF, restarted on the new arm, puts IMU B there.
  EXPECT_NEAR(before.polar_b_m, 1.0f, 1e-4f);
  EXPECT_NEAR(after_b.polar_b_m, 1.45f, 1e-4f);
  EXPECT_NEAR(before.pos_b_m, 1.0f, 0.02f);
  EXPECT_NEAR(at_end.pos_b_m, 1.45f, 0.02f);

  // Two hand-overs taken (rho_a, rho_b); the 5 mm pair refused by the loop,
  // which kept its arm to the end (the nacked values never reached it).
  EXPECT_EQ(took, 2);
  EXPECT_GT(refused_ticks, 200);
  EXPECT_FLOAT_EQ(at_end.rho_a_m, 0.25f);
  EXPECT_FLOAT_EQ(at_end.rho_b_m, 1.45f);
  EXPECT_FLOAT_EQ(loop.orientation_settings().geometry.rho_a_m, 0.25f);
  EXPECT_FLOAT_EQ(loop.orientation_settings().geometry.rho_b_m, 1.45f);
}

// The offsets from the tool axis travel as config keys 18-21: each one the
// surface writes reaches its unit's full attitude (the lever arm it takes
// off) from the next tick, the others stay; one beyond +-0.5 m is nacked.
TEST(ApplyLinkSettings, TheOffsetsFromTheToolAxisReachEachUnitsAttitude) {
  const auto rows = test_common::rest_rows(8.0, 30.0);
  fw_host::SimBoard board(rows);
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1), firmware::LoopSettings{});
  ConfigSession session;
  auto write_config = [&](comms::ConfigKey key, float value) { session.write_config(key, value); };
  const std::vector<comms::Ack>& acks = session.acks;
  const std::vector<comms::Nack>& nacks = session.nacks;
  fusion::Vec3f lever_before[2], lever_after[2];
  int step = 0;
  fw_host::RunOptions opt;
  opt.first_t_s = rows.front().t_s;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  opt.hooks.tick = [&](const firmware::Tick& tick, firmware::ProbeLoop& l) {
    session.on_tick(tick, l);
    const double t = static_cast<double>(tick.t_ns) * 1e-9;
    if (step == 0 && t > 2.0) {
      for (int u = 0; u < 2; ++u) lever_before[u] = l.ahrs_settings(u).lever_arm_m;
      write_config(comms::ConfigKey::kOffsetAYM, 0.03f);
      write_config(comms::ConfigKey::kOffsetBZM, -0.02f);
      write_config(comms::ConfigKey::kOffsetAZM, 0.6f);  // beyond +-0.5 m
      step = 1;
    } else if (step == 1 && t > 3.0) {
      for (int u = 0; u < 2; ++u) lever_after[u] = l.ahrs_settings(u).lever_arm_m;
      step = 2;
    }
  };
  fw_host::run_loop(loop, board.clock(), opt, [](const firmware::Tick&) {});
  ASSERT_EQ(step, 2);
  ASSERT_EQ(acks.size(), 2u);
  EXPECT_EQ(acks[0].key, 18);
  EXPECT_FLOAT_EQ(acks[0].value, 0.03f);
  EXPECT_EQ(acks[1].key, 21);
  ASSERT_EQ(nacks.size(), 1u);
  EXPECT_EQ(nacks[0].reason, comms::NackReason::kOutOfRange);
  EXPECT_EQ(nacks[0].detail, 19);
  for (int u = 0; u < 2; ++u) {
    EXPECT_EQ(lever_before[u].y, 0.0f);
    EXPECT_EQ(lever_before[u].z, 0.0f);
  }
  EXPECT_FLOAT_EQ(lever_after[0].y, 0.03f);
  EXPECT_FLOAT_EQ(lever_after[0].z, 0.0f);
  EXPECT_FLOAT_EQ(lever_after[1].y, 0.0f);
  EXPECT_FLOAT_EQ(lever_after[1].z, -0.02f);
  const fusion::Geometry g = loop.orientation_settings().geometry;
  EXPECT_FLOAT_EQ(g.offset_a_y_m, 0.03f);
  EXPECT_FLOAT_EQ(g.offset_b_z_m, -0.02f);
  EXPECT_FLOAT_EQ(g.rho_a_m, 0.4f);  // the arm stays
}
