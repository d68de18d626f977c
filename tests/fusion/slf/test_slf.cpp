// SLF behaviour on constructed OrientationOutputs: weights from modelled
// errors, circular averaging, guards. Uses fake error models (function
// pointers) so each property is tested on its own, and the trained models
// for the two behaviours the thesis shows (Fig 4.1.10).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "fusion/angles.hpp"
#include "fusion/slf.hpp"

namespace {

using fusion::AzimuthSource;

fusion::OrientationOutput sources(float mag_a, float mag_b, float gyro_a, float gyro_b) {
  fusion::OrientationOutput o;
  auto set = [&](AzimuthSource s, float v) {
    auto& a = o.azimuth[static_cast<size_t>(s)];
    a.azimuth_deg = v;
    a.valid = true;
    a.flags = 0;
  };
  set(AzimuthSource::mag_a, mag_a);
  set(AzimuthSource::mag_b, mag_b);
  set(AzimuthSource::gyro_a, gyro_a);
  set(AzimuthSource::gyro_b, gyro_b);
  for (size_t u = 0; u < 2; ++u) {
    o.inclination[u].inclination_deg = 30.0f;
    o.inclination[u].valid = true;
    o.unit[u].present = true;
    o.unit[u].gyro_inclination_deg = 30.0f;
    o.unit[u].field_mgauss = 561.0f;
    o.unit[u].dip_deg = 73.3f;
    o.unit[u].gravity_g = 1.0f;
  }
  return o;
}

// Fake models: the magnetometer model reads the field anomaly input, so a
// disturbed magnetometer gets a large error; the gyro model a constant.
float fake_mag(const fusion::MagFeatures& x, uint8_t&) { return 0.5f + 100.0f * x[fusion::kMagFieldAnomaly]; }
float fake_gyro(const fusion::GyroFeatures&, uint8_t&) { return 0.5f; }

fusion::Slf make(const fusion::SlfModels* m, uint32_t reference_samples = 10) {
  fusion::Slf slf;
  fusion::Slf::Settings s;
  s.models = m;
  s.reference_samples = reference_samples;
  EXPECT_EQ(slf.init(s), fusion::Slf::Status::kOk);
  return slf;
}

TEST(Slf, UntrainedWeighsValidSourcesEquallyAndAveragesAcrossNorth) {
  fusion::Slf slf = make(nullptr);
  slf.update(sources(359.0f, 1.0f, 358.0f, 2.0f));
  const auto& o = slf.output();
  ASSERT_TRUE(o.azimuth_valid);
  EXPECT_TRUE(o.flags & fusion::kSlfUntrained);
  // The mean of 359, 1, 358, 2 is 0 (an arithmetic mean would give 180).
  EXPECT_LT(std::fabs(fusion::circular_diff_deg(o.azimuth_deg, 0.0f)), 1e-3f);
  for (size_t i = 0; i < 4; ++i) EXPECT_NEAR(o.azimuth_weight[i], 0.25f, 1e-6f);
  for (size_t i = 4; i < 7; ++i) EXPECT_EQ(o.azimuth_weight[i], 0.0f) << "invalid source got weight";
}

TEST(Slf, ADisturbedMagnetometerGetsAWeightNearZero) {
  fusion::SlfModels m;
  m.mag = fake_mag;
  m.gyro = fake_gyro;
  fusion::Slf slf = make(&m);
  fusion::OrientationOutput o = sources(100.0f, 100.0f, 100.0f, 100.0f);
  for (int i = 0; i < 10; ++i) slf.update(o);  // learns the field reference
  // IMU B's magnetometer sees a magnet: field +150 mgauss, azimuth 40 deg off.
  o = sources(100.0f, 140.0f, 100.2f, 99.8f);
  o.unit[1].field_mgauss = 711.0f;
  slf.update(o);
  const auto& out = slf.output();
  const size_t b = static_cast<size_t>(AzimuthSource::mag_b);
  EXPECT_LT(out.azimuth_weight[b], 1e-3f);
  EXPECT_GT(out.azimuth_error_deg[b], 50.0f);
  EXPECT_NEAR(out.azimuth_deg, 100.0f, 0.1f);
  float sum = 0.0f;
  for (float w : out.azimuth_weight) sum += w;
  EXPECT_NEAR(sum, 1.0f, 1e-5f);
}

TEST(Slf, NoValidSourceHoldsAndFlags) {
  fusion::Slf slf = make(nullptr);
  slf.update(sources(10.0f, 10.0f, 10.0f, 10.0f));
  ASSERT_TRUE(slf.output().azimuth_valid);
  fusion::OrientationOutput none;  // every source invalid
  slf.update(none);
  EXPECT_FALSE(slf.output().azimuth_valid);
  EXPECT_TRUE(slf.output().flags & fusion::kSlfNoAzimuthSource);
  EXPECT_FLOAT_EQ(slf.output().azimuth_deg, 10.0f) << "held value";
}

TEST(Slf, GarbageNeverGivesNaNAndTheResultStaysInsideTheSources) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> any(-1e6f, 1e6f), angle(0.0f, 360.0f), u01(0.0f, 1.0f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (const fusion::SlfModels* models : {static_cast<const fusion::SlfModels*>(nullptr), &fusion::trained_slf_models()}) {
    fusion::Slf slf = make(models);
    for (int it = 0; it < 20000; ++it) {
      // Four sources inside a random arc of at most 120 deg.
      const float base = angle(rng), spread = 120.0f * u01(rng);
      float v[4];
      for (float& x : v) x = fusion::wrap360_deg(base + spread * u01(rng));
      fusion::OrientationOutput o = sources(v[0], v[1], v[2], v[3]);
      o.unit[0].field_mgauss = (it % 7 == 0) ? nan : any(rng);
      o.unit[1].dip_deg = (it % 11 == 0) ? inf : any(rng);
      o.unit[0].gravity_g = any(rng);
      o.unit[1].gyro_inclination_deg = (it % 13 == 0) ? nan : any(rng);
      slf.update(o);
      const auto& out = slf.output();
      ASSERT_TRUE(std::isfinite(out.azimuth_deg));
      ASSERT_TRUE(std::isfinite(out.inclination_deg));
      ASSERT_TRUE(std::isfinite(out.azimuth_rate.rate_dps));
      ASSERT_TRUE(std::isfinite(out.inclination_rate.rate_dps));
      ASSERT_TRUE(out.azimuth_valid);
      // Inside the arc [base, base + spread] (a weighted circular mean of
      // directions within a half circle lies between them).
      const float from_base = fusion::wrap360_deg(out.azimuth_deg - base);
      ASSERT_LE(from_base, spread + 1e-2f) << "iteration " << it;
      for (float w : out.azimuth_weight) ASSERT_TRUE(std::isfinite(w) && w >= 0.0f && w <= 1.0f);
    }
  }
}

TEST(Slf, TrainedModelsDeweightADisturbedMagnetometer) {
  fusion::Slf slf = make(&fusion::trained_slf_models(), 50);
  fusion::OrientationOutput quiet = sources(45.0f, 45.2f, 45.1f, 44.9f);
  for (int i = 0; i < 60; ++i) slf.update(quiet);
  // Magnet on IMU B: field +120 mgauss, dip 8 deg off, azimuth 35 deg off.
  fusion::OrientationOutput o = sources(45.0f, 80.0f, 45.3f, 44.8f);
  o.unit[1].field_mgauss = 681.0f;
  o.unit[1].dip_deg = 81.3f;
  slf.update(o);
  const auto& out = slf.output();
  EXPECT_LT(out.azimuth_weight[static_cast<size_t>(AzimuthSource::mag_b)], 0.02f);
  EXPECT_GT(out.azimuth_error_deg[static_cast<size_t>(AzimuthSource::mag_b)], 5.0f);
  EXPECT_LT(std::fabs(fusion::circular_diff_deg(out.azimuth_deg, 45.0f)), 1.0f);
}

TEST(Slf, TrainedModelsDeweightDriftedGyros) {
  fusion::Slf slf = make(&fusion::trained_slf_models(), 50);
  fusion::OrientationOutput quiet = sources(45.0f, 45.2f, 45.1f, 44.9f);
  for (int i = 0; i < 60; ++i) slf.update(quiet);
  // Three hammer hits (Fig 4.1.6: tens of g for ~50 ms each, 0.4 s apart),
  // then 20 s on: the gyro integrals are 7 and 5 deg off (Fig 4.1.8) while
  // both magnetometers agree and see the undisturbed field.
  for (int hit = 0; hit < 3; ++hit) {
    for (int i = 0; i < 82; ++i) {
      fusion::OrientationOutput o = sources(45.0f, 45.2f, 45.1f, 44.9f);
      if (i < 10) o.unit[0].gravity_g = o.unit[1].gravity_g = 20.0f;
      slf.update(o);
    }
  }
  for (int i = 0; i < 4096; ++i) slf.update(quiet);
  slf.update(sources(45.0f, 45.3f, 52.0f, 50.0f));
  const auto& out = slf.output();
  EXPECT_LT(out.azimuth_weight[static_cast<size_t>(AzimuthSource::gyro_a)], 0.1f);
  EXPECT_LT(out.azimuth_weight[static_cast<size_t>(AzimuthSource::gyro_b)], 0.1f);
  EXPECT_LT(std::fabs(fusion::circular_diff_deg(out.azimuth_deg, 45.15f)), 1.0f);
}

TEST(Slf, RatesComeFromTheGyroIntegralsAndTheAngleDifference) {
  fusion::Slf slf = make(nullptr);
  const float dt = 1.0f / 204.8f;
  // A steady turn of 10 deg/s seen by every source.
  for (int k = 0; k < 100; ++k) {
    const float az = fusion::wrap360_deg(355.0f + 10.0f * dt * static_cast<float>(k));  // crosses north
    fusion::OrientationOutput o = sources(az, az, az, az);
    for (size_t u = 0; u < 2; ++u) o.unit[u].gyro_inclination_deg = 30.0f + 2.0f * dt * static_cast<float>(k);
    slf.update(o);
  }
  const auto& r = slf.output().azimuth_rate;
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.rate_dps, 10.0f, 0.01f);
  for (size_t i = 0; i < 3; ++i) EXPECT_TRUE(r.source_valid[i]);
  // Inclination: the gyro integrals move at 2 deg/s, the accelerometer
  // inclinations stand still, so the (equal-weight) SLF inclination moves at
  // 1 deg/s; the three rate sources average to (2 + 2 + 1) / 3.
  EXPECT_NEAR(slf.output().inclination_rate.rate_dps, 5.0f / 3.0f, 0.01f);
}

TEST(Slf, SettingsOutOfRangeAreReplaced) {
  fusion::Slf slf;
  fusion::Slf::Settings s;
  s.dt_s = -1.0f;
  s.rate_window_samples = 1000;
  EXPECT_EQ(slf.init(s), fusion::Slf::Status::kSettingsAdjusted);
  EXPECT_GT(slf.settings().dt_s, 0.0f);
  EXPECT_LE(slf.settings().rate_window_samples, 64u);
}

TEST(Slf, OnlyMagnetometersOffTheirFieldGiveNoValidAzimuth) {
  // A magnet may turn a field while moving its norm and dip little; with no
  // other source nothing says by how much.
  fusion::SlfModels m;
  m.mag = fake_mag;
  m.gyro = fake_gyro;
  fusion::Slf slf = make(&m);
  fusion::OrientationOutput o = sources(10.0f, 10.0f, 10.0f, 10.0f);
  for (int i = 0; i < 10; ++i) slf.update(o);  // learns the field references (561 mgauss, 73.3 deg)
  auto only_mag_b = [](float az, float field_mgauss, float dip_deg) {
    fusion::OrientationOutput b = sources(0.0f, az, 0.0f, 0.0f);
    for (AzimuthSource s : {AzimuthSource::mag_a, AzimuthSource::gyro_a, AzimuthSource::gyro_b}) {
      b.azimuth[static_cast<size_t>(s)].valid = false;
    }
    b.unit[0].present = false;
    b.unit[1].field_mgauss = field_mgauss;
    b.unit[1].dip_deg = dip_deg;
    return b;
  };
  // B alone, its field within 3 % and 3 deg of its reference: its azimuth stands.
  slf.update(only_mag_b(20.0f, 570.0f, 75.0f));
  ASSERT_TRUE(slf.output().azimuth_valid);
  EXPECT_NEAR(slf.output().azimuth_deg, 20.0f, 1e-3f);
  EXPECT_EQ(slf.output().flags & fusion::kSlfFieldsDisturbed, 0u);
  // Its dip 6 deg off (the fault soak's case): held, not valid, flagged.
  slf.update(only_mag_b(60.0f, 549.0f, 79.5f));
  EXPECT_FALSE(slf.output().azimuth_valid);
  EXPECT_TRUE(slf.output().flags & fusion::kSlfFieldsDisturbed);
  EXPECT_EQ(slf.output().flags & fusion::kSlfNoAzimuthSource, 0u);
  EXPECT_NEAR(slf.output().azimuth_deg, 20.0f, 1e-3f) << "held value";
  for (float w : slf.output().azimuth_weight) EXPECT_EQ(w, 0.0f);
  // Its norm 4 % off, dip right: the same.
  slf.update(only_mag_b(60.0f, 584.0f, 73.3f));
  EXPECT_FALSE(slf.output().azimuth_valid);
  // Its field inside both tests but moving while its gyro source waits to
  // re-anchor (a magnet taken away): the same.
  fusion::OrientationOutput moving = only_mag_b(60.0f, 570.0f, 75.0f);
  moving.unit[1].field_moving = true;
  slf.update(moving);
  EXPECT_FALSE(slf.output().azimuth_valid);
  EXPECT_TRUE(slf.output().flags & fusion::kSlfFieldsDisturbed);
  // Beside a gyro source: the fusion weighs them as ever.
  fusion::OrientationOutput with_gyro = only_mag_b(60.0f, 549.0f, 79.5f);
  with_gyro.azimuth[static_cast<size_t>(AzimuthSource::gyro_b)].valid = true;
  with_gyro.azimuth[static_cast<size_t>(AzimuthSource::gyro_b)].azimuth_deg = 21.0f;
  slf.update(with_gyro);
  EXPECT_TRUE(slf.output().azimuth_valid);
  EXPECT_EQ(slf.output().flags & fusion::kSlfFieldsDisturbed, 0u);
}

}  // namespace

// The peer bound (fusion/slf.hpp apply_peer_floor).
TEST(SlfPeerFloor, RaisesAnOutlierTheModelsMissedButNotAGoodSource) {
  using A = std::array<float, 5>;
  using V = std::array<bool, 5>;
  const V all{true, true, true, true, true};
  // Source 4 is 27 deg from the other four, which agree, but modelled at 0.1.
  {
    const A angle{90.0f, 90.2f, 89.9f, 90.1f, 63.0f};
    A err{0.3f, 0.3f, 0.5f, 0.5f, 0.1f};
    EXPECT_TRUE(fusion::apply_peer_floor(angle, all, err));
    EXPECT_NEAR(err[4], 27.0f - 0.5f, 0.15f);  // second smallest of |diff| - e_peer
    EXPECT_FLOAT_EQ(err[0], 0.3f);             // the agreeing sources keep their models' errors
    EXPECT_FLOAT_EQ(err[2], 0.5f);
  }
  // A good source (0) with one peer (1) 38 deg off whose own error is
  // underestimated: one peer alone never raises it.
  {
    const A angle{45.0f, 83.0f, 45.3f, 44.8f, 45.1f};
    A err{0.2f, 2.0f, 0.4f, 0.4f, 0.4f};
    fusion::apply_peer_floor(angle, all, err);
    EXPECT_FLOAT_EQ(err[0], 0.2f);
    EXPECT_GT(err[1], 30.0f);  // the bad one is raised by its four disagreeing peers
  }
  // Across north: 359.9 and 0.1 are 0.2 deg apart.
  {
    const A angle{359.9f, 0.1f, 0.0f, 359.8f, 0.2f};
    A err{0.15f, 0.15f, 0.15f, 0.15f, 0.15f};
    EXPECT_FALSE(fusion::apply_peer_floor(angle, all, err));
  }
  // Fewer than three valid peers: no bound.
  {
    const A angle{10.0f, 50.0f, 90.0f, 0.0f, 0.0f};
    const V three{true, true, true, false, false};
    A err{0.1f, 0.1f, 0.1f, 0.1f, 0.1f};
    EXPECT_FALSE(fusion::apply_peer_floor(angle, three, err));
    EXPECT_FLOAT_EQ(err[0], 0.1f);
  }
}
