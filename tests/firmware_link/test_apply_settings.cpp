// set-d and set-reference reach the running loop (firmware::apply_link_settings):
// the real ProbeLoop on a simulated board, the SurfaceLink on a fake port,
// commands encoded as the surface sends them.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <vector>

#include "comms/commands.hpp"
#include "comms/frame.hpp"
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
  ls.orientation.d_m = 0.5f;  // the probe's own configuration (probe.toml)
  ls.orientation.rho_b_m = ls.orientation.rho_a_m + 0.5f;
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
  EXPECT_FLOAT_EQ(loop.orientation_settings().d_m, 0.75f);
  EXPECT_FLOAT_EQ(loop.orientation_settings().rho_b_m, loop.orientation_settings().rho_a_m + 0.75f);
  // The SL-KF turned with the declination (no step to converge through).
  EXPECT_NEAR(fusion::circular_diff_deg(az_after, az_before), 12.5f, 0.3f);
}

}  // namespace
