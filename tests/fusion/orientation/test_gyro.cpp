// Quaternion gyro integration (fusion/gyro_attitude.hpp, thesis eq 2.3) on
// noiseless probe-sim data.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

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

// ---- In-run bias at rests (RestBias, GyroIntegrator::update_bias) ----------

namespace {
// A vector turned about a unit axis by angle_deg (Rodrigues).
Vec3f turned(const Vec3f& v, const Vec3f& axis, float angle_deg) {
  const float a = deg_to_rad(angle_deg), c = std::cos(a), s = std::sin(a);
  return c * v + s * cross(axis, v) + (1.0f - c) * dot(axis, v) * axis;
}
}  // namespace

TEST(RestBias, OffersTheMeanRateAfterTwoStillBlocksAndNotBefore) {
  RestBias rb;
  rb.init({});  // 2 s blocks (410 ticks), two still blocks
  const Vec3f bias{0.13f, -0.05f, 0.02f}, f{0.1f, 0.2f, 0.97f}, m{160.0f, 20.0f, 530.0f};
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0.0f, 1.0f);
  int first_offer = -1;
  Vec3f mean;
  for (int k = 0; k < 3 * 410; ++k) {
    const Vec3f w = bias + 0.2f * Vec3f{n(rng), n(rng), n(rng)};
    const Vec3f fk = f + 0.005f * Vec3f{n(rng), n(rng), n(rng)};
    const Vec3f mk = m + 2.4f * Vec3f{n(rng), n(rng), n(rng)};
    if (rb.update(w, fk, mk, mean) && first_offer < 0) {
      first_offer = k;
      EXPECT_LT(max_abs(mean - bias), 0.02f);  // 820 samples of 0.2 deg/s noise: sigma 0.007
    }
  }
  // The first block has no predecessor, the second is the first still one,
  // the third completes two: offered at the end of block three.
  EXPECT_EQ(first_offer, 3 * 410 - 1);
  EXPECT_EQ(rb.rests(), 1u);
}

TEST(RestBias, SlowTurnsAndShocksAreNotRests) {
  const Vec3f f0{0.0f, 0.0f, 1.0f}, m0{160.0f, 0.0f, 530.0f};
  Vec3f mean;
  // 0.2 deg/s about the vertical (only the field moves) and about the field
  // (only gravity moves, by sin 17 deg of it): both seen as motion.
  const Vec3f axes[2] = {f0, (1.0f / norm(m0)) * m0};
  for (const Vec3f& axis : axes) {
    RestBias rb;
    rb.init({});
    for (int k = 0; k < 10 * 410; ++k) {
      const float ang = 0.2f * static_cast<float>(k) / 204.8f;
      EXPECT_FALSE(rb.update({0.1f, 0.0f, 0.0f}, turned(f0, axis, ang), turned(m0, axis, ang), mean)) << k;
    }
    EXPECT_EQ(rb.rests(), 0u);
  }
  // A still rig with one 3 g tick every block: no rest either.
  RestBias rb;
  rb.init({});
  for (int k = 0; k < 10 * 410; ++k) {
    const Vec3f f = k % 410 == 200 ? 3.0f * f0 : f0;
    EXPECT_FALSE(rb.update({0.1f, 0.0f, 0.0f}, f, m0, mean));
  }
  // Non-finite input restarts the blocks and is never offered.
  EXPECT_FALSE(rb.update({NAN, 0.0f, 0.0f}, f0, m0, mean));
  EXPECT_EQ(rb.rests(), 0u);
}

TEST(RestBias, UndoesWhatAShiftedBiasIntegratedSinceTheShock) {
  // Turn-on bias known; at t = 10 s a hit shifts it by (0.05, -0.08, 0.13)
  // deg/s; the rig turns 20 deg/s about a skew axis for 6 s, then rests.
  // The rest's bias with the undo puts the attitude back; without it the
  // gyro attitude stays ~2.6 deg off.
  GyroIntegrator::Settings gs;
  gs.earth_rate_compensation = false;
  const Vec3f b0{0.02f, 0.01f, -0.03f}, shift{0.05f, -0.08f, 0.13f};
  const Vec3f axis = (1.0f / std::sqrt(0.77f)) * Vec3f{0.3f, -0.4f, 0.72f};
  float err_deg[2];
  for (int undo = 0; undo < 2; ++undo) {
    GyroIntegrator g, truth;
    g.init(gs);
    GyroIntegrator::Settings ts = gs;
    ts.bias_from_rest = false;
    truth.init(ts);
    ASSERT_TRUE(g.start({0, 0, 1}, {160, 0, -540}, b0));
    ASSERT_TRUE(truth.start({0, 0, 1}, {160, 0, -540}, {}));
    Vec3f rest_sum;
    int rest_n = 0;
    for (int k = 0; k < 30 * 2048 / 10; ++k) {
      const float t = static_cast<float>(k) / 204.8f;
      const Vec3f w_true = (t >= 12.0f && t < 18.0f) ? 20.0f * axis : Vec3f{};
      const Vec3f bias = t >= 10.0f ? b0 + shift : b0;
      if (k == 2048) g.mark_shock();
      g.step(w_true + bias);
      truth.step(w_true);
      if (t >= 20.0f) {
        rest_sum = rest_sum + (w_true + bias);
        ++rest_n;
      }
    }
    ASSERT_TRUE(g.update_bias((1.0f / static_cast<float>(rest_n)) * rest_sum, 0.5f, undo == 1));
    EXPECT_LT(max_abs(g.bias_dps() - (b0 + shift)), 1e-4f);
    const Quatf a = g.quaternion(), b = truth.quaternion();
    const float d = std::fabs(a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z);
    err_deg[undo] = rad_to_deg(2.0f * std::acos(std::fmin(1.0f, d)));
    if (undo == 1) {
      EXPECT_GT(g.last_undo_deg(), 2.0f);
    }
  }
  std::printf("[rest bias] attitude error after 20 s of a shifted bias: %.3f deg kept, %.4f deg undone\n",
              static_cast<double>(err_deg[0]), static_cast<double>(err_deg[1]));
  EXPECT_GT(err_deg[0], 2.0f);   // 0.16 deg/s for 20 s
  EXPECT_LT(err_deg[1], 0.02f);  // first order in a 2.6 deg error: ~0.5 % of it
  // A bias change beyond the bound is refused and changes nothing.
  GyroIntegrator g;
  g.init(gs);
  ASSERT_TRUE(g.start({0, 0, 1}, {160, 0, -540}, b0));
  EXPECT_FALSE(g.update_bias(b0 + Vec3f{0.6f, 0.0f, 0.0f}, 0.5f, true));
  EXPECT_LT(max_abs(g.bias_dps() - b0), 1e-6f);
}
