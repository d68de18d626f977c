// SL-KF behaviour on constructed SLF outputs: the process follows the fused
// rate, the measurement pulls, the bias state learns a rate offset, Q and R
// come from the models, circular innovations, guards.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "fusion/angles.hpp"
#include "fusion/slkf.hpp"

namespace {

constexpr float kDt = 1.0f / 204.8f;

fusion::SlfOutput slf_out(float az, float inc, float az_rate, float inc_rate, float angle_err = 0.6f,
                          float rate_err = 0.3f) {
  fusion::SlfOutput s;
  s.azimuth_deg = fusion::wrap360_deg(az);
  s.azimuth_valid = true;
  s.inclination_deg = inc;
  s.inclination_valid = true;
  s.azimuth_modelled_error_deg = angle_err;
  s.inclination_modelled_error_deg = angle_err;
  s.azimuth_rate.rate_dps = az_rate;
  s.azimuth_rate.valid = true;
  s.azimuth_rate.modelled_error_dps = rate_err;
  s.azimuth_rate.source_valid = {true, true, true};
  s.azimuth_rate.rate_source_dps = {az_rate, az_rate, az_rate};
  s.inclination_rate = s.azimuth_rate;
  s.inclination_rate.rate_dps = inc_rate;
  s.inclination_rate.rate_source_dps = {inc_rate, inc_rate, inc_rate};
  s.flags = 0;
  return s;
}

// Fake uncertainty models: constant expected errors (deg/s and deg).
float q_small(const fusion::SlkfQFeatures&, uint8_t&) { return 0.05f; }
float r_noisy(const fusion::SlkfRFeatures&, uint8_t&) { return 0.8f; }
float r_from_innovation(const fusion::SlkfRFeatures& x, uint8_t&) {
  // A large innovation means a disturbed measurement (what the trained model learns).
  return x[fusion::kRInnovation] > 0.6f ? 50.0f : 0.8f;
}

fusion::SlKf make(const fusion::SlkfModels* m) {
  fusion::SlKf kf;
  fusion::SlKf::Settings s;
  s.models = m;
  EXPECT_EQ(kf.init(s), fusion::SlKf::Status::kOk);
  return kf;
}

TEST(SlKf, AveragesMeasurementNoiseAndLearnsTheRateBiasAcrossNorth) {
  fusion::SlkfModels m{q_small, r_noisy, q_small, r_noisy};
  fusion::SlKf kf = make(&m);
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  // Truth turns at 2 deg/s from 350 deg (through north); the fused rate
  // carries a +0.3 deg/s bias, the fused angle 1 deg of white noise.
  double sum_sq = 0.0;
  int n = 0;
  const int ticks = 204 * 60;
  for (int k = 0; k < ticks; ++k) {
    const float truth = 350.0f + 2.0f * kDt * static_cast<float>(k);
    kf.update(slf_out(truth + noise(rng), 45.0f + 0.5f * noise(rng), 2.0f + 0.3f, 0.3f));
    if (k > ticks / 2) {
      const float e = fusion::circular_diff_deg(kf.output().azimuth.angle_deg, fusion::wrap360_deg(truth));
      sum_sq += static_cast<double>(e) * static_cast<double>(e);
      ++n;
    }
  }
  const double rms = std::sqrt(sum_sq / n);
  EXPECT_LT(rms, 0.2) << "filtered error well below the 1 deg measurement noise";
  EXPECT_NEAR(kf.output().azimuth.bias_dps, 0.3f, 0.05f);
  EXPECT_NEAR(kf.output().inclination.bias_dps, 0.3f, 0.05f);
  EXPECT_NEAR(kf.output().inclination.angle_deg, 45.0f, 0.2f);
  EXPECT_GT(kf.output().azimuth.var_angle_deg2, 0.0f);
  EXPECT_GT(kf.output().azimuth.var_bias_dps2, 0.0f);
}

TEST(SlKf, ADisturbedMeasurementWithALargeModelledRIsCoastedThrough) {
  fusion::SlkfModels m{q_small, r_from_innovation, q_small, r_from_innovation};
  fusion::SlKf kf = make(&m);
  for (int k = 0; k < 2000; ++k) kf.update(slf_out(100.0f, 30.0f, 0.0f, 0.0f));
  // 3 s of a measurement 40 deg off (both magnetometers disturbed).
  float worst = 0.0f;
  for (int k = 0; k < 614; ++k) {
    kf.update(slf_out(140.0f, 30.0f, 0.0f, 0.0f));
    worst = std::fmax(worst, std::fabs(fusion::circular_diff_deg(kf.output().azimuth.angle_deg, 100.0f)));
  }
  EXPECT_LT(worst, 1.0f);
  EXPECT_GT(kf.output().azimuth.r_deg2, 1000.0f);
}

// A model whose answer jumps: 9 deg on one tick in 50, 0.1 deg otherwise.
int g_r_calls = 0;
float r_spiky(const fusion::SlkfRFeatures&, uint8_t&) { return (g_r_calls++ % 50) == 0 ? 9.0f : 0.1f; }

TEST(SlKf, ModelledMeasurementErrorRisesAtOnceAndIsReleasedSlowly) {
  fusion::SlkfModels m{q_small, r_spiky, q_small, r_noisy};
  fusion::SlKf kf;
  fusion::SlKf::Settings s;
  s.models = &m;
  ASSERT_EQ(kf.init(s), fusion::SlKf::Status::kOk);
  ASSERT_GT(s.r_release_s, 0.0f) << "the default holds R";
  g_r_calls = 0;
  const float sr_spike = 1.25331414f * 9.0f, sr_quiet = 1.25331414f * 0.1f;
  kf.update(slf_out(10.0f, 20.0f, 0.0f, 0.0f));  // the spike: taken at once
  EXPECT_NEAR(kf.output().azimuth.r_deg2, sr_spike * sr_spike, 1e-3f);
  // Then the model says 0.1 deg, and R's sigma falls by exp(-dt / 0.25 s) per tick.
  for (int k = 1; k <= 20; ++k) {
    kf.update(slf_out(10.0f, 20.0f, 0.0f, 0.0f));
    const float want = sr_spike * std::exp(-kDt * static_cast<float>(k) / s.r_release_s);
    EXPECT_NEAR(std::sqrt(kf.output().azimuth.r_deg2), want, 1e-3f * want) << k;
  }
  // Without the hold (release 0) R follows the model tick by tick.
  fusion::SlKf raw;
  s.r_release_s = 0.0f;
  ASSERT_EQ(raw.init(s), fusion::SlKf::Status::kOk);
  g_r_calls = 0;
  raw.update(slf_out(10.0f, 20.0f, 0.0f, 0.0f));
  raw.update(slf_out(10.0f, 20.0f, 0.0f, 0.0f));
  EXPECT_NEAR(raw.output().azimuth.r_deg2, sr_quiet * sr_quiet, 1e-6f);
  // A release time out of range is replaced by the default and reported.
  s.r_release_s = -1.0f;
  EXPECT_EQ(raw.init(s), fusion::SlKf::Status::kSettingsAdjusted);
}

TEST(SlKf, WithoutModelsItStillFiltersAndSaysSo) {
  fusion::SlKf kf = make(nullptr);
  for (int k = 0; k < 100; ++k) kf.update(slf_out(10.0f, 20.0f, 0.0f, 0.0f));
  EXPECT_TRUE(kf.output().azimuth.flags & fusion::kSlkfUntrained);
  EXPECT_NEAR(kf.output().azimuth.angle_deg, 10.0f, 1e-3f);
}

TEST(SlKf, NotStartedUntilAMeasurementThenCoastsWithoutOne) {
  fusion::SlKf kf = make(&fusion::trained_slkf_models());
  fusion::SlfOutput none;  // nothing valid
  kf.update(none);
  EXPECT_FALSE(kf.output().azimuth.valid);
  EXPECT_TRUE(kf.output().azimuth.flags & fusion::kSlkfNotStarted);
  kf.update(slf_out(200.0f, 60.0f, 5.0f, 0.0f));
  ASSERT_TRUE(kf.output().azimuth.valid);
  fusion::SlfOutput rate_only = slf_out(0.0f, 60.0f, 5.0f, 0.0f);
  rate_only.azimuth_valid = false;
  for (int k = 0; k < 205; ++k) kf.update(rate_only);  // 1 s at 5 deg/s, no measurement
  EXPECT_TRUE(kf.output().azimuth.flags & fusion::kSlkfCoasting);
  EXPECT_NEAR(kf.output().azimuth.angle_deg, 205.0f, 0.3f);
}

TEST(SlKf, GarbageNeverGivesNaNAndCovarianceStaysPositive) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> any(-1e7f, 1e7f), u01(0.0f, 1.0f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const fusion::SlkfModels* models : {static_cast<const fusion::SlkfModels*>(nullptr), &fusion::trained_slkf_models()}) {
    fusion::SlKf kf = make(models);
    for (int k = 0; k < 50000; ++k) {
      fusion::SlfOutput s = slf_out(any(rng), any(rng), any(rng), any(rng), any(rng), any(rng));
      if (k % 5 == 0) s.azimuth_deg = nan;
      if (k % 7 == 0) s.azimuth_rate.rate_dps = std::numeric_limits<float>::infinity();
      if (k % 3 == 0) s.inclination_valid = u01(rng) < 0.5f;
      kf.update(s);
      for (const fusion::SlkfAxisOutput* a : {&kf.output().azimuth, &kf.output().inclination}) {
        ASSERT_TRUE(std::isfinite(a->angle_deg)) << k;
        if (!a->valid) continue;  // not started yet: no covariance
        ASSERT_TRUE(std::isfinite(a->bias_dps)) << k;
        ASSERT_GT(a->var_angle_deg2, 0.0f) << k;
        ASSERT_GT(a->var_bias_dps2, 0.0f) << k;
      }
      ASSERT_GE(kf.output().azimuth.angle_deg, 0.0f);
      ASSERT_LT(kf.output().azimuth.angle_deg, 360.0f);
      ASSERT_GE(kf.output().inclination.angle_deg, 0.0f);
      ASSERT_LE(kf.output().inclination.angle_deg, 180.0f);
    }
  }
}

}  // namespace

TEST(SlKf, ABlindStretchIsNotValidAndTheNextAngleRestartsIt) {
  // Both units out: the SLF gives neither an angle nor a rate. Up to
  // restart_blind_ticks the axis coasts and stays valid; beyond, it is
  // flagged blind and not valid, and the first angle after is the state
  // (the tool turned 100 deg meanwhile), not a pull from the stale one.
  fusion::SlkfModels m{q_small, r_noisy, q_small, r_noisy};
  fusion::SlKf kf = make(&m);
  fusion::SlKf::Settings def;
  ASSERT_EQ(def.restart_blind_ticks, 16u);
  for (int k = 0; k < 400; ++k) kf.update(slf_out(10.0f + 20.0f * kDt * static_cast<float>(k), 40.0f, 20.0f, 0.0f));
  fusion::SlfOutput none;  // default: no angle, no rate
  for (uint32_t k = 1; k <= def.restart_blind_ticks; ++k) {
    kf.update(none);
    ASSERT_TRUE(kf.output().azimuth.valid) << "tick " << k;
    ASSERT_EQ(kf.output().azimuth.flags & fusion::kSlkfBlind, 0u);
  }
  kf.update(none);
  EXPECT_FALSE(kf.output().azimuth.valid);
  EXPECT_FALSE(kf.output().inclination.valid);
  EXPECT_NE(kf.output().azimuth.flags & fusion::kSlkfBlind, 0u);
  for (int k = 0; k < 1000; ++k) kf.update(none);
  kf.update(slf_out(150.0f, 70.0f, 20.0f, 0.0f));
  EXPECT_TRUE(kf.output().azimuth.valid);
  EXPECT_EQ(kf.output().azimuth.flags & fusion::kSlkfBlind, 0u);
  EXPECT_NEAR(kf.output().azimuth.angle_deg, 150.0f, 0.2f);
  EXPECT_NEAR(kf.output().inclination.angle_deg, 70.0f, 0.2f);
  // Its variance is the measurement's, not the coasted one's.
  EXPECT_LT(kf.output().azimuth.var_angle_deg2, 2.0f);

  // A stretch with the rate and without the angle is not blind: it coasts on the rate.
  fusion::SlKf rated = make(&m);
  for (int k = 0; k < 400; ++k) rated.update(slf_out(10.0f + 20.0f * kDt * static_cast<float>(k), 40.0f, 20.0f, 0.0f));
  fusion::SlfOutput rate_only = slf_out(0.0f, 0.0f, 20.0f, 0.0f);
  rate_only.azimuth_valid = rate_only.inclination_valid = false;
  for (int k = 0; k < 100; ++k) rated.update(rate_only);
  EXPECT_TRUE(rated.output().azimuth.valid);
  EXPECT_NEAR(rated.output().azimuth.angle_deg, 10.0f + 20.0f * kDt * 499.0f, 0.3f);
}

TEST(SlKf, ItsSigmaNeverClaimsMoreThanTheSlfAngleItFilters) {
  // 2 000 ticks of an SLF angle modelled 0.4 deg off: P_aa falls far below
  // that (each tick counts as a fresh measurement), but the SLF's error is
  // correlated over seconds and does not average out. The reported sigma
  // keeps sqrt(pi/2) sqrt(0.4^2 + e0^2) as its floor (the angle is steady:
  // the filter sits on it); coasting, it grows from there.
  fusion::SlkfModels m{q_small, r_noisy, q_small, r_noisy};
  fusion::SlKf kf = make(&m);
  for (int k = 0; k < 2000; ++k) kf.update(slf_out(30.0f, 40.0f, 0.0f, 0.0f, 0.4f));
  const fusion::SlkfAxisOutput& az = kf.output().azimuth;
  const float e0 = fusion::SlKf::Settings{}.sigma_floor_deg;
  const float floor = 1.25331414f * std::sqrt(0.4f * 0.4f + e0 * e0);
  EXPECT_LT(std::sqrt(az.var_angle_deg2), 0.5f * floor);
  EXPECT_GE(az.sigma_deg, floor);
  EXPECT_NEAR(az.sigma_deg, std::sqrt(az.var_angle_deg2 + floor * floor), 1e-5f);
  EXPECT_NEAR(kf.output().inclination.sigma_deg,
              std::sqrt(kf.output().inclination.var_angle_deg2 + floor * floor), 1e-5f);
  fusion::SlfOutput coast = slf_out(30.0f, 40.0f, 0.0f, 0.0f, 0.4f);
  coast.azimuth_valid = false;
  const float before = az.sigma_deg;
  for (int k = 0; k < 200; ++k) kf.update(coast);
  EXPECT_GT(kf.output().azimuth.sigma_deg, before);
  EXPECT_TRUE(std::isfinite(kf.output().azimuth.sigma_deg));
}

TEST(SlKf, ItsSigmaHasAFloorWhereTheSlfRatesItsAngleExact) {
  // The SLF's models clip an expected |error| at zero: an angle rated 0 deg
  // off still carries the error of what it was carried from. The sigma
  // keeps sqrt(pi/2) e0 (sigma_floor_deg); with e0 = 0 it is sqrt(P) alone.
  fusion::SlkfModels m{q_small, r_noisy, q_small, r_noisy};
  fusion::SlKf kf = make(&m);
  for (int k = 0; k < 2000; ++k) kf.update(slf_out(30.0f, 40.0f, 0.0f, 0.0f, 0.0f));
  const float e0 = fusion::SlKf::Settings{}.sigma_floor_deg;
  EXPECT_GE(e0, 0.05f);
  const float f2 = 1.25331414f * 1.25331414f * e0 * e0;
  EXPECT_NEAR(kf.output().azimuth.sigma_deg, std::sqrt(kf.output().azimuth.var_angle_deg2 + f2), 1e-5f);
  EXPECT_NEAR(kf.output().inclination.sigma_deg, std::sqrt(kf.output().inclination.var_angle_deg2 + f2), 1e-5f);

  fusion::SlKf bare;
  fusion::SlKf::Settings s;
  s.models = &m;
  s.sigma_floor_deg = 0.0f;
  ASSERT_EQ(bare.init(s), fusion::SlKf::Status::kOk);
  for (int k = 0; k < 2000; ++k) bare.update(slf_out(30.0f, 40.0f, 0.0f, 0.0f, 0.0f));
  EXPECT_NEAR(bare.output().azimuth.sigma_deg, std::sqrt(bare.output().azimuth.var_angle_deg2), 1e-6f);
  EXPECT_LT(bare.output().azimuth.sigma_deg, kf.output().azimuth.sigma_deg);

  // Out of range: the default, and init says so.
  s.sigma_floor_deg = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(bare.init(s), fusion::SlKf::Status::kSettingsAdjusted);
  s.sigma_floor_deg = -1.0f;
  EXPECT_EQ(bare.init(s), fusion::SlKf::Status::kSettingsAdjusted);
}

TEST(SlKf, ItsSigmaCoversHowFarItLagsTheSlfAngle) {
  // The SLF angle turns at 30 deg/s while the fused rate says 0 (a rate
  // the SLF could not give): the filter trails the angle it is given. Its
  // error is at most that distance plus the angle's own, so the sigma is
  // never below the distance.
  fusion::SlkfModels m{q_small, r_noisy, q_small, r_noisy};
  fusion::SlKf kf = make(&m);
  for (int k = 0; k < 400; ++k) kf.update(slf_out(30.0f, 40.0f, 0.0f, 0.0f, 0.1f));
  float worst_lag = 0.0f;
  for (int k = 0; k < 200; ++k) {
    const float z = 30.0f + 30.0f * kDt * static_cast<float>(k);
    kf.update(slf_out(z, 40.0f, 0.0f, 0.0f, 0.1f));
    const float lag = std::fabs(fusion::circular_diff_deg(z, kf.output().azimuth.angle_deg));
    worst_lag = std::max(worst_lag, lag);
    ASSERT_GE(kf.output().azimuth.sigma_deg, lag) << "tick " << k;
  }
  EXPECT_GT(worst_lag, 0.3f) << "the case lags: the test tests something";
}
