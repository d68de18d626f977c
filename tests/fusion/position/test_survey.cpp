// Survey stations on md events (fusion/survey.hpp): still-window averaging,
// station position and DLS from the running minimum-curvature path, the
// fallback without a still window, guards.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "fusion/survey.hpp"

namespace {

using fusion::SurveyInput;
using fusion::SurveyTaker;

SurveyInput tick(float inc, float azi, bool moving, std::mt19937& rng) {
  std::normal_distribution<float> n(0.0f, 1.0f);
  SurveyInput in;
  in.inc_deg = inc + 0.05f * n(rng);
  in.azi_deg = fusion::wrap360_deg(azi + 0.3f * n(rng));
  in.angles_valid = true;
  in.imu_valid = true;
  for (int j = 0; j < 3; ++j) in.gyro_dps[j] = 0.27f * n(rng) + (moving && j == 2 ? 10.0f : 0.0f);
  in.accel_g[0] = 0.005f * n(rng);
  in.accel_g[1] = 0.005f * n(rng);
  in.accel_g[2] = 1.0f + 0.005f * n(rng) + (moving ? 0.2f : 0.0f);
  return in;
}

TEST(Survey, StationsFromStillWindowsFollowMinimumCurvature) {
  SurveyTaker st;
  ASSERT_EQ(st.init(SurveyTaker::Settings{}), SurveyTaker::Status::kOk);
  std::mt19937 rng(11);
  // Three stations 30 m apart: inc 1 -> 10 -> 20 deg, azimuth 359.9 -> 0.1
  // (dithering across north must average to ~0, not 180).
  const float inc[3] = {1.0f, 10.0f, 20.0f}, azi[3] = {359.9f, 0.1f, 0.1f};
  fusion::wellpath::SurveyPath ref;
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(st.request(1000.0 + 30.0 * k));
    for (int i = 0; i < 100; ++i) EXPECT_FALSE(st.update(tick(inc[k], azi[k], true, rng)));  // still moving
    bool made = false;
    for (int i = 0; i < 400 && !made; ++i) made = st.update(tick(inc[k], azi[k], false, rng));
    ASSERT_TRUE(made) << k;
    const fusion::SurveyResult& r = st.result();
    EXPECT_EQ(r.flags, 0u);
    EXPECT_EQ(r.samples, 205u);
    EXPECT_NEAR(r.station.inc_deg, inc[k], 0.02f);
    EXPECT_LT(std::fabs(fusion::circular_diff_deg(r.station.azi_deg, azi[k])), 0.1f);
    EXPECT_EQ(r.sequence, static_cast<uint32_t>(k + 1));
    const fusion::wellpath::Station s{1000.0 + 30.0 * k, inc[k], azi[k]};
    if (k == 0) {
      ref.reset(s, fusion::wellpath::Position{0.0, 0.0, 1000.0});
    } else {
      ref.add(s);
    }
    EXPECT_NEAR(r.position.north_m, ref.position().north_m, 0.01);
    EXPECT_NEAR(r.position.tvd_m, ref.position().tvd_m, 0.01);
    EXPECT_NEAR(r.dls_deg_30m, ref.dls_deg_30m(), 0.05f);
    EXPECT_EQ(r.dls_valid, k > 0) << "the first station has no interval";
  }
  EXPECT_NEAR(st.result().dls_deg_30m, 10.0f, 0.05f);  // 10 deg of build per 30 m
  EXPECT_NEAR(st.result().position.east_m, 0.0, 0.05);
}

TEST(Survey, NoStillWindowFallsBackAndFlags) {
  SurveyTaker st;
  SurveyTaker::Settings s;
  s.max_wait_ticks = 2000;
  st.init(s);
  std::mt19937 rng(3);
  st.request(500.0);
  bool made = false;
  int n = 0;
  for (; n < 3000 && !made; ++n) made = st.update(tick(45.0f, 120.0f, true, rng));
  ASSERT_TRUE(made);
  EXPECT_EQ(n, 2000);
  EXPECT_TRUE(st.result().flags & fusion::kSurveyNotStill);
  EXPECT_NEAR(st.result().station.inc_deg, 45.0f, 0.05f);
  EXPECT_NEAR(st.result().station.azi_deg, 120.0f, 0.2f);
}

TEST(Survey, GuardsAndRejections) {
  SurveyTaker st;
  st.init(SurveyTaker::Settings{});
  std::mt19937 rng(5);
  EXPECT_FALSE(st.request(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_TRUE(st.result().flags & fusion::kSurveyBadDepth);
  // No angles at all: the request times out without a station.
  st.request(100.0);
  SurveyInput none;
  for (int i = 0; i < 12288; ++i) EXPECT_FALSE(st.update(none));
  EXPECT_FALSE(st.pending());
  EXPECT_TRUE(st.result().flags & fusion::kSurveyNoAngles);
  // A station, then a shallower one: the path rejects it, position unchanged.
  st.request(100.0);
  while (!st.update(tick(5.0f, 10.0f, false, rng))) {
  }
  const auto first = st.result().position;
  st.request(90.0);
  while (!st.update(tick(5.0f, 10.0f, false, rng))) {
  }
  EXPECT_TRUE(st.result().flags & fusion::kSurveyRejected);
  EXPECT_EQ(st.result().path_status, fusion::wellpath::Status::kDepthNotIncreasing);
  EXPECT_EQ(st.result().position.tvd_m, first.tvd_m);
  // A newer request replaces a pending one.
  st.request(130.0);
  st.request(131.0);
  while (!st.update(tick(5.0f, 10.0f, false, rng))) {
  }
  EXPECT_TRUE(st.result().flags & fusion::kSurveySuperseded);
  EXPECT_DOUBLE_EQ(st.result().station.md_m, 131.0);
  // Garbage ticks never make NaN.
  const float bad[] = {std::nanf(""), std::numeric_limits<float>::infinity(), 1e30f, -1e30f};
  st.request(200.0);
  for (int i = 0; i < 20000; ++i) {
    SurveyInput in = tick(7.0f, 11.0f, false, rng);
    if (i % 3 == 0) in.azi_deg = bad[i % 4];
    if (i % 5 == 0) in.inc_deg = bad[(i / 5) % 4];
    if (i % 7 == 0) in.gyro_dps[1] = bad[(i / 7) % 4];
    st.update(in);
    const auto& r = st.result();
    ASSERT_TRUE(std::isfinite(r.position.north_m) && std::isfinite(r.position.tvd_m) &&
                std::isfinite(r.station.azi_deg) && std::isfinite(r.station.inc_deg) && std::isfinite(r.dls_deg_30m));
  }
  SurveyTaker::Settings s;
  s.window_ticks = 0;
  s.method = fusion::wellpath::Method::kAdvancedSplineCurve;
  EXPECT_EQ(st.init(s), SurveyTaker::Status::kSettingsAdjusted);
}

}  // namespace
