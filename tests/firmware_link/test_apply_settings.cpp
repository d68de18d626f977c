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

namespace {

class Port final : public hal::SerialPort {
 public:
  std::deque<uint8_t> rx;
  hal::Status write(const uint8_t*, size_t len, size_t& written) override {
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

// 12 s at rest, arm horizontal, heading 30 deg (field and gravity only).
std::vector<probe::SampleRow> rest_rows() {
  std::vector<probe::SampleRow> rows(12 * 205);
  const double hz = 161.15, vz = 537.6, az = 30.0 * 3.14159265358979 / 180.0;
  for (size_t i = 0; i < rows.size(); ++i) {
    probe::UnitSample s;
    s.accel_g = {0.0, 0.0, 1.0};
    // Rig axes, arm horizontal: x_s along the arm, z_s up; field north, down.
    s.mag_mgauss = {hz * std::cos(az), -hz * std::sin(az), -vz};
    s.temp_c = 25.0;
    rows[i].t_s = static_cast<double>(i) / 204.8;
    rows[i].a = s;
    rows[i].b = s;
  }
  return rows;
}

TEST(ApplyLinkSettings, DeclinationAndSeparationFromTheSurfaceReachTheLoop) {
  const auto rows = rest_rows();
  fw_host::SimBoard board(rows);
  firmware::LoopSettings ls;
  ls.orientation.d_m = 0.5f;  // the probe's own configuration (probe.toml)
  ls.orientation.rho_b_m = ls.orientation.rho_a_m + 0.5f;
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1), ls);
  Port port;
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
