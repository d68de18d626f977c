// Disturbances at the thesis's size: the magnet (§3.1, Table 3.1.1; Fig 4.1.7,
// 4.1.15, 4.1.20, 5.2.8) and the hammer hits (§4.1.3, Fig 4.1.6-4.1.9).
#include <gtest/gtest.h>

#include <cmath>

#include "sim_test_util.hpp"

using namespace probe;
using namespace probe::sim;
using namespace probe::sim::test;

namespace {

struct AzErr {
  std::array<double, 2> max_abs_deg{};
  std::array<double, 2> rms_deg{};
};

/// Tilt-compensated magnetometer azimuth error per unit (accelerometer tilt,
/// ideal iron calibration), over ticks where `use(t)` holds.
template <class F>
AzErr mag_azimuth_error(const SimRun& r, F use) {
  AzErr e;
  std::array<double, 2> ss{};
  size_t n = 0;
  for (size_t k = 0; k < r.samples.size(); ++k) {
    if (!use(r.samples[k].t_s)) continue;
    ++n;
    for (int u = 0; u < 2; ++u) {
      const double az = rig_azimuth_deg(v3(unit(r.samples[k], u).accel_g), calibrated_mag(r, r.samples[k], u));
      const double d = std::fabs(wrap180(az - r.truth[k].azimuth_deg));
      e.max_abs_deg[static_cast<size_t>(u)] = std::max(e.max_abs_deg[static_cast<size_t>(u)], d);
      ss[static_cast<size_t>(u)] += d * d;
    }
  }
  for (size_t u = 0; u < 2; ++u) e.rms_deg[u] = std::sqrt(ss[u] / static_cast<double>(n));
  return e;
}

SimOptions magnets_only(bool sensor_errors) {
  SimOptions o = SimOptions::noiseless();
  o.magnets = true;
  o.sensor_errors = sensor_errors;
  return o;
}

}  // namespace

TEST(ProbeSimMagnet, DipoleCalibratedToTable3_1_1) {
  const double c = kThesisMagnetCentreBehindFace_m;
  const Vec3 m{kThesisMagnetMomentAm2, 0, 0};
  // 4.16e5 nT = 4160 mgauss at 50 mm from the face, collinear axis (§3.1).
  EXPECT_NEAR(dipole_field_mgauss(m, {0.05 + c, 0, 0}).x / 4160.0, 1.0, 0.002);
  const double table_nT[4][2] = {{100, 139773.4}, {150, 59421.7}, {200, 28934.1}, {250, 15191.8}};
  for (const auto& row : table_nT) {
    const double b = dipole_field_mgauss(m, {row[0] / 1000.0 + c, 0, 0}).x * 100.0;
    EXPECT_NEAR(b / row[1], 1.0, 0.17) << row[0] << " mm";
  }
  // Falls as r^-3 far away; perpendicular axis is half and opposite.
  EXPECT_NEAR(dipole_field_mgauss(m, {0, 1.0, 0}).x, -kThesisMagnetMomentAm2, 1e-12);
}

TEST(ProbeSimMagnet, Case1DisturbsImuBByTensOfDegreesAndLeavesImuA) {
  const SimRun clean = run(builtin("case1"), 1, magnets_only(false));
  const AzErr e = mag_azimuth_error(clean, [](double) { return true; });
  EXPECT_GT(e.max_abs_deg[1], 30.0);
  EXPECT_LT(e.max_abs_deg[1], 90.0);
  // The undisturbed one: the few degrees left are the accelerometer tilt
  // error from the rotation's own accelerations (physics, not the magnet).
  EXPECT_LT(e.max_abs_deg[0], 5.0);
  // Outside the magnet windows B is as clean as A.
  const AzErr out = mag_azimuth_error(clean, [](double t) { return t < 12.9 || (t > 16.1 && t < 42.9) || t > 46.1; });
  EXPECT_LT(out.max_abs_deg[1], 5.0);
  const AzErr rest = mag_azimuth_error(clean, [](double t) { return t < 11.0 || (t > 19.0 && t < 40.0) || t > 48.0; });
  EXPECT_LT(rest.max_abs_deg[0] + rest.max_abs_deg[1], 1e-6);
  // With the full sensor noise (and an ideal iron calibration) the undisturbed
  // magnetometer stays within a few degrees: per-sample RMS, and the maximum
  // of a 0.25 s moving average as a plot would show it.
  const SimRun noisy = run(builtin("case1"), 1, magnets_only(true));
  const AzErr n = mag_azimuth_error(noisy, [](double) { return true; });
  EXPECT_LT(n.rms_deg[0], 2.0);
  double max_smooth = 0.0;
  {
    std::vector<double> err;
    for (size_t k = 0; k < noisy.samples.size(); ++k) {
      const double az = rig_azimuth_deg(v3(noisy.samples[k].a->accel_g), calibrated_mag(noisy, noisy.samples[k], 0));
      err.push_back(wrap180(az - noisy.truth[k].azimuth_deg));
    }
    for (size_t k = 51; k < err.size(); ++k) {
      double m = 0.0;
      for (size_t j = k - 51; j < k; ++j) m += err[j] / 51.0;
      max_smooth = std::max(max_smooth, std::fabs(m));
    }
  }
  EXPECT_LT(max_smooth, 5.0);
  std::printf("[ case1 magnet ] max |az err| A %.1f deg (noisy: rms %.2f, max %.1f, 0.25 s mean max %.1f), B %.1f deg\n",
              e.max_abs_deg[0], n.rms_deg[0], n.max_abs_deg[0], max_smooth, e.max_abs_deg[1]);
}

TEST(ProbeSimMagnet, VerificationCasesMatchFig4_1_15And4_1_20) {
  const AzErr v1 = mag_azimuth_error(run(builtin("verify1"), 1, magnets_only(false)), [](double) { return true; });
  const AzErr v2 = mag_azimuth_error(run(builtin("verify2"), 1, magnets_only(false)), [](double) { return true; });
  EXPECT_NEAR(v1.max_abs_deg[1], 40.0, 8.0);  // Fig 4.1.15: 40 deg
  EXPECT_NEAR(v2.max_abs_deg[1], 80.0, 10.0); // Fig 4.1.20: 80 deg
  EXPECT_LT(v1.max_abs_deg[0], 5.0);
  EXPECT_LT(v2.max_abs_deg[0], 5.0);
  std::printf("[ verify magnet ] verify1 B %.1f deg (A %.1f), verify2 B %.1f deg (A %.1f)\n", v1.max_abs_deg[1],
              v1.max_abs_deg[0], v2.max_abs_deg[1], v2.max_abs_deg[0]);
}

TEST(ProbeSimMagnet, Case2DisturbsBothAtOnce) {
  const AzErr e = mag_azimuth_error(run(builtin("case2"), 1, magnets_only(false)), [](double) { return true; });
  EXPECT_GT(e.max_abs_deg[0], 15.0);
  EXPECT_GT(e.max_abs_deg[1], 15.0);
  std::printf("[ case2 magnet ] max |az err| A %.1f B %.1f deg\n", e.max_abs_deg[0], e.max_abs_deg[1]);
}

TEST(ProbeSimMagnet, Field65StationsTenThirtyFifty) {
  const Scenario sc = builtin("field65");
  Simulator sim(sc, 1, SimOptions::noiseless());
  const SimRun r = run(sc, 1, magnets_only(false));
  for (int st = 0; st < 65; ++st) {
    const auto [a, b] = sim.station_rest_s(st);
    const AzErr e = mag_azimuth_error(r, [&](double t) { return t > a + 1.05 && t < b - 1.05; });
    if (st == 10 || st == 30 || st == 50) {
      EXPECT_GT(e.max_abs_deg[0], 30.0) << "station " << st;
      EXPECT_LT(e.max_abs_deg[1], 3.0) << "station " << st;
      std::printf("[ field65 magnet ] station %d: A %.1f deg, B %.2f deg\n", st, e.max_abs_deg[0], e.max_abs_deg[1]);
    } else {
      EXPECT_LT(e.max_abs_deg[0], 0.5) << "station " << st;
    }
  }
}

TEST(ProbeSimMagnet, ApproachAndRemovalAreSmooth) {
  const SimRun r = run(builtin("case1"), 1, magnets_only(false));
  const SimRun clean = run(builtin("case1"), 1, SimOptions::noiseless());
  double max_step = 0.0, peak = 0.0;
  for (size_t k = 1; k < r.samples.size(); ++k) {
    const Vec3 d = v3(r.samples[k].b->mag_mgauss) - v3(clean.samples[k].b->mag_mgauss);
    const Vec3 d0 = v3(r.samples[k - 1].b->mag_mgauss) - v3(clean.samples[k - 1].b->mag_mgauss);
    peak = std::max(peak, norm(d));
    max_step = std::max(max_step, norm(d - d0));
  }
  // One of the six stacked magnets (0.425 A m^2) 16 cm from IMU B along the
  // arm, moment across it: B = m / r^3 = 0.425e-7 / 0.16^3 T = 104 mgauss.
  EXPECT_NEAR(peak, 103.8, 5.0);
  EXPECT_LT(max_step, 0.15 * peak);  // brought in over 0.5 s, not switched on
}

TEST(ProbeSimShock, HitsSaturateAccelAndDriftTheIntegratedGyroAzimuth) {
  const Scenario sc = builtin("case1");
  Simulator sim(sc, 1, SimOptions::noiseless());
  SimOptions o = SimOptions{};
  o.magnets = false;
  const SimRun with = run(sc, 21, o);
  o.shocks = false;
  const SimRun without = run(sc, 21, o);
  std::array<double, 2> drift{}, control{}, before{};
  for (int u = 0; u < 2; ++u) {
    const std::vector<double> az = gyro_azimuth(with, sim.trajectory(), u, 10.5);
    const std::vector<double> az0 = gyro_azimuth(without, sim.trajectory(), u, 10.5);
    const size_t pre = static_cast<size_t>(13.5 * kSampleRate_hz);
    before[static_cast<size_t>(u)] = wrap180(az[pre] - with.truth[pre].azimuth_deg);
    drift[static_cast<size_t>(u)] = wrap180(az.back() - with.truth.back().azimuth_deg);
    control[static_cast<size_t>(u)] = wrap180(az0.back() - without.truth.back().azimuth_deg);
  }
  for (size_t u = 0; u < 2; ++u) {
    EXPECT_LT(std::fabs(before[u]), 1.0);
    EXPECT_GT(std::fabs(drift[u]), 5.0) << "unit " << u;  // Fig 4.1.8: about 10 deg
    EXPECT_LT(std::fabs(drift[u]), 15.0) << "unit " << u;
    EXPECT_LT(std::fabs(control[u]), 2.0) << "unit " << u;
  }
  std::printf("[ shock ] gyro azimuth drift at 59 s: A %.2f B %.2f deg (no shocks: A %.2f B %.2f)\n", drift[0],
              drift[1], control[0], control[1]);
  // Accelerometer transients saturate IMU A (Fig 4.1.9); the magnetometer effect is small.
  double max_acc_a = 0, max_acc_b = 0, max_gyro = 0, max_mag = 0;
  for (size_t k = 0; k < with.samples.size(); ++k) {
    const double t = with.samples[k].t_s;
    if (t < 13.6 || t > 15.0) continue;
    for (size_t i = 0; i < 3; ++i) {
      max_acc_a = std::max(max_acc_a, std::fabs(with.samples[k].a->accel_g[i]));
      max_acc_b = std::max(max_acc_b, std::fabs(with.samples[k].b->accel_g[i]));
      max_gyro = std::max(max_gyro, std::fabs(with.samples[k].a->gyro_dps[i] - without.samples[k].a->gyro_dps[i]));
      max_mag = std::max(max_mag, std::fabs(with.samples[k].a->mag_mgauss[i] - without.samples[k].a->mag_mgauss[i]));
    }
  }
  EXPECT_EQ(max_acc_a, 18.0);
  EXPECT_GT(max_acc_b, 5.0);
  EXPECT_GT(max_gyro, 20.0);
  EXPECT_GT(max_mag, 1.0);
  EXPECT_LT(max_mag, 20.0);
  std::printf("[ shock ] peak |accel| A %.1f g (saturated) B %.1f g, gyro transient %.0f dps, mag %.1f mgauss\n",
              max_acc_a, max_acc_b, max_gyro, max_mag);
}
