// Quaternion gyro integration (fusion/gyro_attitude.hpp, thesis eq 2.3) on
// noiseless probe-sim data.
#include <gtest/gtest.h>

#include <cmath>

#include "fusion/gyro_attitude.hpp"
#include "fusion/orientation.hpp"
#include "helpers.hpp"

using namespace fusion;

namespace {
Vec3f arr(const std::array<double, 3>& v) {
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}
}  // namespace

TEST(Gyro, EquationTwoThreeIsRightMultiplication) {
  // q' = 1/2 Omega(w) q with the thesis's matrix equals 1/2 q (x) (0, w).
  const Quatf q{0.8f, 0.2f, -0.4f, 0.4f};
  const float wx = 0.3f, wy = -0.7f, wz = 1.1f;
  const float m[4][4] = {{0, -wx, -wy, -wz}, {wx, 0, wz, -wy}, {wy, -wz, 0, wx}, {wz, wy, -wx, 0}};
  const float qv[4] = {q.w, q.x, q.y, q.z};
  float d[4] = {0, 0, 0, 0};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) d[i] += 0.5f * m[i][j] * qv[j];
  const Quatf r = quat_mul(q, Quatf{0.0f, wx, wy, wz});
  EXPECT_NEAR(d[0], 0.5f * r.w, 1e-6f);
  EXPECT_NEAR(d[1], 0.5f * r.x, 1e-6f);
  EXPECT_NEAR(d[2], 0.5f * r.y, 1e-6f);
  EXPECT_NEAR(d[3], 0.5f * r.z, 1e-6f);
}

TEST(Gyro, Case1NoiselessWithin0p01DegOver59s) {
  probe::sim::Simulator sim(probe::sim::load_scenario_file(probe::sim::find_scenario("case1")), 1,
                            probe::sim::SimOptions::noiseless());
  GyroIntegrator g[2];
  GyroIntegrator::Settings gs;  // Earth rate on, Calgary: the simulator includes it
  gs.bias_from_rest = false;
  orient_test::ErrStats az[2], inc[2];
  probe::SampleRow row;
  probe::TruthRow truth;
  bool first = true;
  while (!sim.done()) {
    sim.step(row, truth);
    for (int u = 0; u < 2; ++u) {
      const auto& s = u == 0 ? row.a : row.b;
      if (first) {
        g[u].init(gs);
        ASSERT_TRUE(g[u].start(arr(s->accel_g), arr(s->mag_mgauss), arr(s->gyro_dps)));
      } else {
        ASSERT_TRUE(g[u].step(arr(s->gyro_dps)));
      }
      const RigAngles a = g[u].angles();
      az[u].add(orient_test::circ_err(a.azimuth_deg, truth.azimuth_deg));
      inc[u].add(static_cast<double>(a.inclination_deg) - truth.inclination_deg);
    }
    first = false;
  }
  for (int u = 0; u < 2; ++u) {
    std::printf("[gyro noiseless case1] unit %c: azimuth max %.4f deg, inclination max %.4f deg (%zu ticks)\n",
                u == 0 ? 'A' : 'B', az[u].max_abs, inc[u].max_abs, az[u].n);
    EXPECT_LT(az[u].max_abs, 0.01);
    EXPECT_LT(inc[u].max_abs, 0.01);
  }
}

TEST(Gyro, ConstantRateAboutSkewAxisMatchesExactRotation) {
  // 60 s at 37 deg/s about a fixed skew axis, against the exact rotation (double).
  GyroIntegrator g;
  GyroIntegrator::Settings gs;
  gs.earth_rate_compensation = false;
  gs.bias_from_rest = false;
  g.init(gs);
  ASSERT_TRUE(g.start({0, 0, 1}, {160, 0, -540}, {0, 0, 0}));  // x_s, y_s level, z_s up
  const double ax[3] = {0.48, -0.6, 0.64};  // unit
  const double rate = 37.0;
  const Quatf q0f = g.quaternion();
  struct { double w, x, y, z; } q0{q0f.w, q0f.x, q0f.y, q0f.z};
  const int n = 60 * 2048 / 10;
  for (int k = 0; k < n; ++k)
    g.step({static_cast<float>(rate * ax[0]), static_cast<float>(rate * ax[1]), static_cast<float>(rate * ax[2])});
  const double ang = rate * n / 204.8 * probe::sim::kRadPerDeg;
  const double s = std::sin(0.5 * ang), c = std::cos(0.5 * ang);
  // Exact: q0 (x) (c, s ax), in double.
  const double e[4] = {q0.w * c - (q0.x * ax[0] + q0.y * ax[1] + q0.z * ax[2]) * s,
                       q0.w * ax[0] * s + q0.x * c + (q0.y * ax[2] - q0.z * ax[1]) * s,
                       q0.w * ax[1] * s + q0.y * c + (q0.z * ax[0] - q0.x * ax[2]) * s,
                       q0.w * ax[2] * s + q0.z * c + (q0.x * ax[1] - q0.y * ax[0]) * s};
  const Quatf q = g.quaternion();
  const double dotp = std::fabs(e[0] * static_cast<double>(q.w) + e[1] * static_cast<double>(q.x) +
                                e[2] * static_cast<double>(q.y) + e[3] * static_cast<double>(q.z));
  const double err_deg = 2.0 * std::acos(std::fmin(1.0, dotp)) * probe::sim::kDegPerRad;
  std::printf("[gyro skew axis] 2220 deg of rotation in 60 s: attitude error %.4f deg\n", err_deg);
  EXPECT_LT(err_deg, 0.01);
}

TEST(Gyro, CoreGyroSourcesNoiselessCase1) {
  probe::sim::Simulator sim(probe::sim::load_scenario_file(probe::sim::find_scenario("case1")), 1,
                            probe::sim::SimOptions::noiseless());
  OrientationCore core;
  ASSERT_EQ(core.init({}), OrientationCore::Status::kOk);
  orient_test::ErrStats e[2];
  probe::SampleRow row;
  probe::TruthRow truth;
  while (!sim.done()) {
    sim.step(row, truth);
    core.update(orient_test::to_input(row.a), orient_test::to_input(row.b));
    const OrientationOutput& o = core.output();
    if (o.tick <= core.settings().init_samples) continue;
    for (int u = 0; u < 2; ++u) {
      const AzimuthOutput& g = o[u == 0 ? AzimuthSource::gyro_a : AzimuthSource::gyro_b];
      ASSERT_TRUE(g.valid) << o.tick;
      e[u].add(orient_test::circ_err(g.azimuth_deg, truth.azimuth_deg));
    }
  }
  std::printf("[core gyro noiseless case1] gyro_a max %.4f deg, gyro_b max %.4f deg\n", e[0].max_abs, e[1].max_abs);
  EXPECT_LT(e[0].max_abs, 0.01);
  EXPECT_LT(e[1].max_abs, 0.01);
}
