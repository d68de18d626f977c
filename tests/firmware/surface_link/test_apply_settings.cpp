// set-d and set-reference reach the running loop (firmware::apply_link_settings):
// the real ProbeLoop on a simulated board, the SurfaceLink on a fake port,
// commands encoded as the surface sends them.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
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

/// A QueuedSerialPort that also keeps what the probe sent.
class CapturingPort final : public hal::SerialPort {
 public:
  std::deque<uint8_t> rx;
  std::vector<uint8_t> tx;
  hal::Status write(const uint8_t* data, size_t len, size_t& written) override {
    tx.insert(tx.end(), data, data + len);
    written = len;
    return hal::Status::kOk;
  }
  hal::Status read(uint8_t* data, size_t cap, size_t& got, uint32_t) override {
    got = 0;
    while (got < cap && !rx.empty()) {
      data[got++] = rx.front();
      rx.pop_front();
    }
    return hal::Status::kOk;
  }
  hal::Status set_direction(hal::SerialDirection) override { return hal::Status::kOk; }
};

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
  CapturingPort port;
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
