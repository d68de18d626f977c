// Circular angle arithmetic (fusion/angles.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "fusion/angles.hpp"
#include "mathf/trig.hpp"

using namespace fusion;

TEST(Angles, Wrap360) {
  EXPECT_FLOAT_EQ(wrap360_deg(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(wrap360_deg(360.0f), 0.0f);
  EXPECT_FLOAT_EQ(wrap360_deg(725.0f), 5.0f);
  EXPECT_FLOAT_EQ(wrap360_deg(-90.0f), 270.0f);
  EXPECT_LT(wrap360_deg(-1.0e-8f), 360.0f);  // -tiny + 360 rounds to 360 -> 0
  EXPECT_GE(wrap360_deg(-1.0e-8f), 0.0f);
  const float big = wrap360_deg(1.0e30f);
  EXPECT_GE(big, 0.0f);
  EXPECT_LT(big, 360.0f);
  EXPECT_EQ(wrap360_deg(std::numeric_limits<float>::quiet_NaN()), 0.0f);
  EXPECT_EQ(wrap360_deg(std::numeric_limits<float>::infinity()), 0.0f);
}

// The fast paths of wrap360_deg must give bit for bit what the plain fmod
// form gives (they exist only for speed on the M4).
float wrap360_reference(float deg) {
  if (!std::isfinite(deg)) return 0.0f;
  float w = std::fmod(deg, 360.0f);
  if (w < 0.0f) w += 360.0f;
  if (w >= 360.0f) w = 0.0f;
  return w;
}

TEST(Angles, Wrap360FastPathsEqualTheFmodForm) {
  std::mt19937 rng(360);
  std::uniform_real_distribution<float> wide(-1000.0f, 1000.0f), tiny(-1e-5f, 1e-5f);
  std::vector<float> xs = {0.0f, -0.0f, 360.0f, -360.0f, 720.0f, -720.0f, 359.99997f, -359.99997f,
                           719.99994f, -719.99994f, 1e-30f, -1e-30f, -1e-8f, 360.00003f, -360.00003f};
  for (int i = 0; i < 200000; ++i) xs.push_back(wide(rng));
  for (int i = 0; i < 20000; ++i) {
    xs.push_back(tiny(rng));
    xs.push_back(360.0f + tiny(rng));
    xs.push_back(-360.0f + tiny(rng));
  }
  for (float x : xs) {
    const float a = wrap360_deg(x), b = wrap360_reference(x);
    ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << x << ": " << a << " vs " << b;
  }
}

// fast_atan2 against the double-precision atan2 over every direction and
// twelve decades of magnitude: within its documented 3.5e-7 rad, in the
// right quadrant, and on the axes and diagonals. Near +-pi half a float ulp
// is already 1.2e-7, so the bound is 3.5e-7 (2e-5 deg).
TEST(Angles, FastAtan2WithinItsBoundEverywhere) {
  double worst = 0.0;
  for (int k = 0; k < 200000; ++k) {
    const double a = -M_PI + 2.0 * M_PI * (k + 0.5) / 200000.0;
    for (float r : {1.0e-6f, 1.0f, 561.0f, 1.0e6f}) {
      const float y = r * static_cast<float>(std::sin(a)), x = r * static_cast<float>(std::cos(a));
      const double e = std::fabs(static_cast<double>(fast_atan2(y, x)) -
                                 std::atan2(static_cast<double>(y), static_cast<double>(x)));
      worst = std::max(worst, e);
    }
  }
  std::printf("fast_atan2 worst error %.3g rad\n", worst);
  EXPECT_LT(worst, 3.5e-7);
  EXPECT_GT(worst, 1.0e-9);  // it is an approximation: a test that says so
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int k = 0; k < 100000; ++k) {  // unequal magnitudes (t near 0 and 1)
    const float y = u(rng) * std::pow(10.0f, 3.0f * u(rng)), x = u(rng) * std::pow(10.0f, 3.0f * u(rng));
    ASSERT_NEAR(fast_atan2(y, x), std::atan2(static_cast<double>(y), static_cast<double>(x)), 3.5e-7) << y << " " << x;
  }
  EXPECT_EQ(fast_atan2(0.0f, 0.0f), 0.0f);
  EXPECT_EQ(fast_atan2(0.0f, 2.0f), 0.0f);
  EXPECT_NEAR(fast_atan2(0.0f, -2.0f), M_PI, 1e-7);
  EXPECT_NEAR(fast_atan2(3.0f, 0.0f), M_PI / 2, 1e-7);
  EXPECT_NEAR(fast_atan2(-3.0f, 0.0f), -M_PI / 2, 1e-7);
  EXPECT_NEAR(fast_atan2(-1.0f, -1.0f), -3 * M_PI / 4, 3.5e-7);
  EXPECT_NEAR(fast_atan2(1.0f, 1.0f), M_PI / 4, 3.5e-7);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  EXPECT_TRUE(std::isnan(fast_atan2(nan, 1.0f)));
  EXPECT_TRUE(std::isnan(fast_atan2(1.0f, nan)));
  EXPECT_NEAR(fast_atan2(1.0f, inf), 0.0f, 1e-7);
  EXPECT_NEAR(fast_atan2(inf, 1.0f), M_PI / 2, 1e-7);
}

TEST(Angles, CircularDifference) {
  EXPECT_FLOAT_EQ(circular_diff_deg(1.0f, 359.0f), 2.0f);
  EXPECT_FLOAT_EQ(circular_diff_deg(359.0f, 1.0f), -2.0f);
  EXPECT_FLOAT_EQ(circular_diff_deg(180.0f, 0.0f), 180.0f);  // (-180, 180]
  EXPECT_FLOAT_EQ(circular_diff_deg(0.0f, 180.0f), 180.0f);
  EXPECT_FLOAT_EQ(circular_diff_deg(-710.0f, 10.0f), 0.0f);
  EXPECT_FLOAT_EQ(wrap180_deg(-180.0f), 180.0f);
  EXPECT_EQ(circular_diff_deg(std::numeric_limits<float>::quiet_NaN(), 1.0f), 0.0f);
  EXPECT_TRUE(finite(circular_diff_deg(3.0e38f, -3.0e38f)));
}

TEST(Angles, CircularWeightedMeanAcrossZero) {
  float m = -1.0f, r = 0.0f;
  const float a[] = {359.0f, 1.0f};
  ASSERT_TRUE(circular_weighted_mean_deg(a, nullptr, 2, m, &r));
  EXPECT_NEAR(circular_diff_deg(m, 0.0f), 0.0f, 1e-4f);  // not 180
  EXPECT_NEAR(r, 1.0f, 1e-3f);
  const float w[] = {3.0f, 1.0f};
  ASSERT_TRUE(circular_weighted_mean_deg(a, w, 2, m));
  EXPECT_NEAR(circular_diff_deg(m, 359.5f), 0.0f, 1e-3f);
  // Opposite directions cancel: no mean.
  const float opp[] = {10.0f, 190.0f};
  EXPECT_FALSE(circular_weighted_mean_deg(opp, nullptr, 2, m));
  EXPECT_EQ(m, 0.0f);
  // Garbage weights are rejected, not propagated.
  CircularMean cm;
  cm.add(350.0f, 1.0f);
  cm.add(std::numeric_limits<float>::quiet_NaN(), 1.0f);
  cm.add(20.0f, -1.0f);
  cm.add(20.0f, std::numeric_limits<float>::infinity());
  EXPECT_EQ(cm.rejected(), 3u);
  ASSERT_TRUE(cm.get(m));
  EXPECT_NEAR(m, 350.0f, 1e-3f);
  EXPECT_FALSE(circular_weighted_mean_deg(nullptr, nullptr, 0, m));
}

TEST(Angles, CircularStatsAcrossZero) {
  CircularStats s;
  for (int i = 0; i < 1000; ++i) s.add((i % 2) ? 359.0f : 1.0f);
  EXPECT_NEAR(circular_diff_deg(s.mean_deg(), 0.0f), 0.0f, 1e-3f);
  EXPECT_NEAR(s.stddev_deg(), 1.0f, 1e-3f);  // not ~180
  LinearStats l;
  for (int i = 0; i < 10; ++i) l.add(static_cast<float>(i));
  EXPECT_NEAR(l.mean(), 4.5f, 1e-5f);
  EXPECT_NEAR(l.variance(), 8.25f, 1e-4f);
}

TEST(Trig, SinCosTanWithinTheirBoundEverywhere) {
  // mathf/trig.hpp against double std::sin/cos: every step of 1e-3 rad
  // over +-5999 rad (the exact-reduction range), the float neighbours
  // of every multiple of pi/4 there (the quadrant edges), and tiny angles.
  double worst_s = 0.0, worst_c = 0.0;
  const auto check = [&](float x) {
    float s, c;
    mathf::sincos_rad(x, s, c);
    const double xd = static_cast<double>(x);
    worst_s = std::max(worst_s, std::fabs(static_cast<double>(s) - std::sin(xd)));
    worst_c = std::max(worst_c, std::fabs(static_cast<double>(c) - std::cos(xd)));
  };
  for (int i = -5999000; i <= 5999000; ++i) check(static_cast<float>(i) * 1e-3f);
  for (int k = -7638; k <= 7638; ++k) {
    const float x = static_cast<float>(k * 0.78539816339744831);
    check(x);
    check(std::nextafter(x, 1e9f));
    check(std::nextafter(x, -1e9f));
  }
  for (float x = 1e-30f; x < 1e-2f; x *= 1.7f) {
    check(x);
    check(-x);
    EXPECT_EQ(mathf::sin_rad(x), x);  // below 1e-4 rad sin x rounds to x in float
    if (x > 1e-4f) break;
  }
  std::printf("[trig] worst |sin - sin_exact| %.3g, |cos - cos_exact| %.3g\n", worst_s, worst_c);
  EXPECT_LT(worst_s, 2.5e-7);
  EXPECT_LT(worst_c, 2.5e-7);
  // tan = sin / cos: relative error where cos is not tiny.
  for (int i = -1500; i <= 1500; ++i) {
    const float x = static_cast<float>(i) * 1e-3f;
    EXPECT_NEAR(static_cast<double>(mathf::tan_rad(x)), std::tan(static_cast<double>(x)),
                4e-7 * (1.0 + std::fabs(std::tan(static_cast<double>(x)))));
  }
  // Beyond the reduction range a finite angle still gives a finite sine and
  // cosine in [-1, 1]; NaN and +-Inf give NaN, as std::sin does.
  for (float x : {6001.0f, -1.0e5f, 3.0e9f, -3.4e38f, 3.4e38f}) {
    float s, c;
    mathf::sincos_rad(x, s, c);
    EXPECT_TRUE(std::isfinite(s) && std::isfinite(c) && std::fabs(s) <= 1.0f && std::fabs(c) <= 1.0f) << x;
    EXPECT_NEAR(s * s + c * c, 1.0f, 1e-6f) << x;
  }
  EXPECT_NEAR(mathf::sin_rad(1.0e4f), std::sin(1.0e4), 5e-4);  // off by ~|x| 3e-8 there (2 pi in float)
  for (float x : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                  -std::numeric_limits<float>::infinity()}) {
    float s, c;
    mathf::sincos_rad(x, s, c);
    EXPECT_TRUE(std::isnan(s) && std::isnan(c)) << x;
  }
}
