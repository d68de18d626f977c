// Circular angle arithmetic (fusion/angles.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "fusion/angles.hpp"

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
