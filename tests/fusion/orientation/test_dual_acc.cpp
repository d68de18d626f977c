// Dual-accelerometer angular rate and the three accelerometer azimuths
// (fusion/dual_acc.hpp, thesis §4.1.1 eq 4.1.2-4.1.7, DESIGN.md §10).
#include <gtest/gtest.h>

#include <cmath>

#include "fusion/dual_acc.hpp"
#include "fusion/orientation.hpp"
#include "helpers.hpp"
#include "probe_sim/kinematics.hpp"

using namespace fusion;

namespace {
// Fast rig motions (rates 150-450 deg/s, inside the ADIS16448's 1000 deg/s):
// 1-3 s inclination 0 -> 90; 4-7 s two azimuth turns with the arm horizontal
// (the thesis's case); 8-11 s azimuth back by 420 deg while the inclination
// goes 90 -> 30 (the general case, sin(theta_y) != 1).
const char* kFast = R"(
[scenario]
name = "fast"
kind = "rig"
duration_s = 12.0
[[motion]]
axis = "inclination"
start_s = 1.0
end_s = 3.0
to = 90.0
[[motion]]
axis = "azimuth"
start_s = 4.0
end_s = 7.0
to = 720.0
[[motion]]
axis = "inclination"
start_s = 8.0
end_s = 10.0
to = 30.0
[[motion]]
axis = "azimuth"
start_s = 8.0
end_s = 11.0
to = 300.0
)";

Vec3f arr(const std::array<double, 3>& v) {
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}
}  // namespace

TEST(DualAcc, PerpendicularRateWithinOnePercentAbove140) {
  probe::sim::Simulator sim(orient_test::scenario_from_text(kFast), 1, probe::sim::SimOptions::noiseless());
  const Geometry geo{0.4f, 1.0f};
  probe::SampleRow row;
  probe::TruthRow truth;
  double worst_rel = 0.0, worst_thesis_rel = 0.0;
  size_t n_fast = 0;
  while (!sim.done()) {
    sim.step(row, truth);
    const DualAccSample d = dual_acc_sample(arr(row.a->accel_g), arr(row.b->accel_g), geo);
    ASSERT_TRUE(d.valid);
    const probe::sim::BodyState s = sim.trajectory().eval(truth.t_s);
    const probe::sim::Vec3 w = probe::sim::body_rate_radps(s.ang);
    const double perp_dps = std::sqrt(w.y * w.y + w.z * w.z) * probe::sim::kDegPerRad;
    // The thesis's horizontal-arm form sqrt(theta_y'^2 + theta_z'^2).
    const double thesis_dps = std::sqrt(s.ang.dty * s.ang.dty + s.ang.dtz * s.ang.dtz) * probe::sim::kDegPerRad;
    if (perp_dps > 140.0) {
      ++n_fast;
      worst_rel = std::fmax(worst_rel, std::fabs(static_cast<double>(d.perp_rate_dps) - perp_dps) / perp_dps);
      worst_thesis_rel = std::fmax(worst_thesis_rel, std::fabs(static_cast<double>(d.perp_rate_dps) - thesis_dps) / thesis_dps);
    }
    // The centre-of-rotation gravity has no rotational acceleration: exact inclination.
    if (d.centre_inclination_valid) {
      EXPECT_NEAR(d.centre_inclination_deg, truth.inclination_deg, 0.01) << truth.t_s;
    }
  }
  std::printf("[dual-acc] %zu ticks above 140 deg/s: worst |W - truth|/truth = %.2e; "
              "against the thesis's sqrt(ty'^2+tz'^2): %.3f (differs off horizontal)\n",
              n_fast, worst_rel, worst_thesis_rel);
  ASSERT_GT(n_fast, 500u);
  EXPECT_LT(worst_rel, 0.01);
  EXPECT_GT(worst_thesis_rel, 0.05);  // general form is needed when the arm is not horizontal
}

TEST(DualAcc, AzimuthsTrackFastMotionWithSignFromRatioSource) {
  probe::sim::Simulator sim(orient_test::scenario_from_text(kFast), 1, probe::sim::SimOptions::noiseless());
  OrientationCore::Settings st;
  st.init_samples = 150;  // rest is 1 s
  st.kf_init_samples = 150;
  OrientationCore core;
  ASSERT_EQ(core.init(st), OrientationCore::Status::kOk);
  const AzimuthSource acc[] = {AzimuthSource::acc_tangential, AzimuthSource::acc_ratio_a, AzimuthSource::acc_ratio_b};
  orient_test::ErrStats e[3], e_fast[3];
  probe::SampleRow row;
  probe::TruthRow truth;
  float prev_az = 0.0f;
  bool saw_negative = false, saw_positive = false;
  while (!sim.done()) {
    sim.step(row, truth);
    core.update(orient_test::to_input(row.a), orient_test::to_input(row.b));
    const OrientationOutput& o = core.output();
    if (o.tick <= st.init_samples) continue;
    for (int i = 0; i < 3; ++i) {
      const AzimuthOutput& a = o[acc[i]];
      ASSERT_TRUE(std::isfinite(a.azimuth_deg));
      const double err = orient_test::circ_err(a.azimuth_deg, truth.azimuth_deg);
      e[i].add(err);
      if (a.valid) e_fast[i].add(err);
      if (a.valid) {
        EXPECT_FALSE(a.flags & kSrcBelowRateThreshold);
      }
    }
    const float az = o[AzimuthSource::acc_ratio_a].azimuth_deg;
    const float d = circular_diff_deg(az, prev_az);
    if (truth.t_s > 4.5 && truth.t_s < 6.5) saw_positive = saw_positive || d > 0.5f;
    if (truth.t_s > 8.5 && truth.t_s < 10.5) saw_negative = saw_negative || d < -0.5f;
    prev_az = az;
  }
  for (int i = 0; i < 3; ++i) {
    std::printf("[dual-acc noiseless fast] %-15s whole run RMS %.3f max %.3f deg; while valid (>140 deg/s) max %.3f deg (%zu ticks)\n",
                name(acc[i]), e[i].rms(), e[i].max_abs, e_fast[i].max_abs, e_fast[i].n);
    EXPECT_GT(e_fast[i].n, 300u);
  }
  EXPECT_TRUE(saw_positive);
  EXPECT_TRUE(saw_negative);  // direction of the unsigned W from the ratio source
  // With the ratio taken from the (exact, noiseless) magnetometer+gravity angles
  // the azimuth follows 1140 deg of turning to within ~1 deg (the backward
  // difference lags 0.05 s at the direction changes).
  EXPECT_LT(e[1].max_abs, 2.0);
  EXPECT_LT(e[2].max_abs, 2.0);
  EXPECT_LT(e[0].max_abs, 2.0);
}

TEST(DualAcc, HorizontalArmReducesToThesisRatioFactors) {
  // ty = 90: theta_z' = gamma_Azi W, gamma_Azi = tz'/sqrt(tz'^2 + ty'^2) (eq 4.1.4, 4.1.6).
  AccAzimuth a;
  AccAzimuth::Settings s;
  s.threshold_dps = 0.0f;
  a.init(s);
  a.start(0.0f, 90.0f);
  const float w = 200.0f;  // |w_perp|
  RatioRates r;
  r.azimuth_rate_dps = -30.0f;  // the direction (and the sign) only
  r.inclination_rate_dps = 40.0f;
  r.valid = true;
  a.step(w, r, 90.0f);
  EXPECT_NEAR(a.azimuth_rate_dps(), w * -30.0f / 50.0f, 1e-3f);
  EXPECT_NEAR(a.inclination_rate_dps(), w * 40.0f / 50.0f, 1e-3f);
  // No direction: rates 0, flagged.
  RatioRates still;
  still.valid = true;
  const uint32_t f = a.step(w, still, 90.0f);
  EXPECT_TRUE(f & kAccNoDirection);
  EXPECT_EQ(a.azimuth_rate_dps(), 0.0f);
  // Below the threshold the raw rate is still integrated, but flagged.
  AccAzimuth b;
  b.init(AccAzimuth::Settings{});
  b.start(10.0f, 90.0f);
  const uint32_t fb = b.step(50.0f, r, 90.0f);
  EXPECT_TRUE(fb & kAccBelowThreshold);
  EXPECT_NE(b.azimuth_rate_dps(), 0.0f);
}

TEST(DualAcc, OnARollingToolTheAccelerometerAzimuthsAreNotMade) {
  // The same fast motion with the no-roll constraint off (the tool
  // mounting): W, the axis's turn rate, is still measured, but the three
  // azimuths built on the rig's split are never valid and say why.
  probe::sim::Simulator sim(orient_test::scenario_from_text(kFast), 1, probe::sim::SimOptions::noiseless());
  OrientationCore::Settings st;
  st.init_samples = 150;
  st.kf_init_samples = 150;
  st.no_roll_constraint = false;
  OrientationCore core;
  ASSERT_EQ(core.init(st), OrientationCore::Status::kOk);
  const AzimuthSource acc[] = {AzimuthSource::acc_tangential, AzimuthSource::acc_ratio_a, AzimuthSource::acc_ratio_b};
  probe::SampleRow row;
  probe::TruthRow truth;
  size_t fast_ticks = 0;
  while (!sim.done()) {
    sim.step(row, truth);
    core.update(orient_test::to_input(row.a), orient_test::to_input(row.b));
    const OrientationOutput& o = core.output();
    if (o.tick <= st.init_samples + 1) continue;
    for (const AzimuthSource s : acc) {
      EXPECT_FALSE(o[s].valid) << name(s) << " t=" << truth.t_s;
      EXPECT_TRUE(o[s].flags & kSrcRigOnly) << name(s) << " t=" << truth.t_s;
      EXPECT_TRUE(std::isfinite(o[s].azimuth_deg));
    }
    if (o.dual_acc.perp_rate_dps > 140.0f) ++fast_ticks;
  }
  EXPECT_GT(fast_ticks, 300u);
}
