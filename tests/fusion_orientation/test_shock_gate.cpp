// fusion/shock_gate.hpp: the gyro rates are bridged across a shock with the
// pre-shock rate, released hold_s after the last trip, never frozen longer
// than max_gate_s, and nothing non-finite gets through.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "fusion/shock_gate.hpp"

namespace {

using fusion::ImuInput;
using fusion::ShockGate;

ImuInput unit(float rate_z_dps, float accel_x_g = 1.0f) {
  ImuInput u;
  u.valid = true;
  u.gyro_dps[2] = rate_z_dps;
  u.accel_g[0] = accel_x_g;
  return u;
}

constexpr float kDt = 1.0f / 204.8f;

TEST(ShockGate, BridgesTheHitWithThePreShockRate) {
  ShockGate g;
  ASSERT_TRUE(g.init({}));
  // 20 quiet ticks turning at 15 deg/s (A) and 15.2 deg/s (B: another bias).
  for (int i = 0; i < 20; ++i) {
    ImuInput a = unit(15.0f), b = unit(15.2f);
    g.update(a, b);
    EXPECT_EQ(a.gyro_dps[2], 15.0f);
    EXPECT_EQ(g.output().flags, 0u);
  }
  // A hit: 6 g at A (B's accelerometer quiet), both gyros ringing +-200 deg/s.
  double angle_a = 0.0, angle_b = 0.0;
  for (int i = 0; i < 10; ++i) {
    const float ring = (i % 2 ? 200.0f : -150.0f);
    ImuInput a = unit(15.0f + ring, i < 4 ? 6.0f : 1.0f), b = unit(15.2f + 0.5f * ring);
    g.update(a, b);
    EXPECT_TRUE(g.output().flags & fusion::kShockGateBridging) << i;
    EXPECT_FLOAT_EQ(a.gyro_dps[2], 15.0f) << i;  // each unit's own pre-shock rate
    EXPECT_FLOAT_EQ(b.gyro_dps[2], 15.2f) << i;
    angle_a += static_cast<double>(a.gyro_dps[2] * kDt);
    angle_b += static_cast<double>(b.gyro_dps[2] * kDt);
  }
  EXPECT_NEAR(angle_a, 10 * 15.0 * static_cast<double>(kDt), 1e-5);  // the ringing's net angle is gone
  EXPECT_NEAR(angle_b, 10 * 15.2 * static_cast<double>(kDt), 1e-5);
  EXPECT_EQ(g.output().trips, 1u);
  // hold_s = 0.12 s after the last trip (tick 3 of the hit) it lets go.
  int released_after = -1;
  for (int i = 0; i < 60; ++i) {
    ImuInput a = unit(16.0f), b = unit(16.2f);
    g.update(a, b);
    if (!(g.output().flags & fusion::kShockGateBridging)) {
      released_after = i;
      EXPECT_EQ(a.gyro_dps[2], 16.0f);
      break;
    }
  }
  const int hold_ticks = static_cast<int>(0.12f / kDt + 0.5f);  // 25
  // Released at the hold_ticks-th quiet tick after the last trip (6 of the
  // hit's 10 ticks were already quiet).
  EXPECT_EQ(released_after, hold_ticks - 6 - 1);
}

TEST(ShockGate, ContinuesARampingRate) {
  // The rig speeding up at 20 deg/s^2 through a hit: the bridge continues
  // the pre-shock line, so the integrated angle over the gate is the true
  // one (a held constant rate would be 20 * 0.2^2 / 2 = 0.4 deg short).
  ShockGate::Settings s;
  s.extrapolate_max_s = 0.3f;  // the slope on (default off: fusion/shock_gate.hpp)
  ShockGate g;
  ASSERT_TRUE(g.init(s));
  const float accel_dps2 = 20.0f;
  int k = 0;
  auto rate_at = [&](int tick) { return 5.0f + accel_dps2 * kDt * static_cast<float>(tick); };
  for (; k < 30; ++k) {
    ImuInput a = unit(rate_at(k)), b = unit(rate_at(k));
    g.update(a, b);
  }
  double bridged = 0.0, truth = 0.0;
  for (int i = 0; i < 30; ++i, ++k) {  // 10 tripping ticks + less than hold_s
    ImuInput a = unit(rate_at(k) + (i % 2 ? 300.0f : -280.0f), i < 10 ? 8.0f : 1.0f), b = unit(rate_at(k));
    g.update(a, b);
    ASSERT_TRUE(g.output().flags & fusion::kShockGateBridging) << i;
    bridged += static_cast<double>(a.gyro_dps[2] * kDt);
    truth += static_cast<double>(rate_at(k) * kDt);
  }
  EXPECT_NEAR(bridged, truth, 0.002);  // deg over 0.15 s (held: 0.1 deg short)
}

TEST(ShockGate, SaturationTripsAndContinuousVibrationExpires) {
  ShockGate::Settings s;
  s.max_gate_s = 0.2f;
  ShockGate g;
  ASSERT_TRUE(g.init(s));
  for (int i = 0; i < 20; ++i) {
    ImuInput a = unit(1.0f), b = unit(1.0f);
    g.update(a, b);
  }
  // One axis at the 18 g range with |f| otherwise plausible: still a trip.
  ImuInput a = unit(50.0f), b = unit(50.0f);
  a.accel_g[1] = 17.9f;
  g.update(a, b);
  EXPECT_TRUE(g.output().flags & fusion::kShockGateTripped);
  EXPECT_FLOAT_EQ(a.gyro_dps[2], 1.0f);
  // Vibration that never stops: after max_gate_s the raw rates come through.
  bool expired = false;
  for (int i = 0; i < 100 && !expired; ++i) {
    ImuInput x = unit(30.0f, 3.0f), y = unit(30.0f);
    g.update(x, y);
    expired = (g.output().flags & fusion::kShockGateExpired) != 0;
    if (expired) {
      EXPECT_EQ(x.gyro_dps[2], 30.0f);
      EXPECT_GE(i, static_cast<int>(0.2f / kDt) - 2);
    }
  }
  EXPECT_TRUE(expired);
}

TEST(ShockGate, NoHistoryPassesRawAndDisabledDoesNothing) {
  ShockGate g;
  ASSERT_TRUE(g.init({}));
  ImuInput a = unit(5.0f, 9.0f), b = unit(5.0f);
  g.update(a, b);  // a hit on the very first tick: nothing to hold
  EXPECT_TRUE(g.output().flags & fusion::kShockGateNoHistory);
  EXPECT_EQ(a.gyro_dps[2], 5.0f);

  ShockGate::Settings off;
  off.enabled = false;
  ShockGate h;
  ASSERT_TRUE(h.init(off));
  for (int i = 0; i < 10; ++i) {
    ImuInput x = unit(2.0f, i > 5 ? 9.0f : 1.0f), y = unit(2.0f);
    x.gyro_dps[2] = static_cast<float>(i);
    h.update(x, y);
    EXPECT_EQ(x.gyro_dps[2], static_cast<float>(i));
    EXPECT_EQ(h.output().flags, 0u);
  }
  // Bad settings are replaced by the defaults.
  ShockGate::Settings bad;
  bad.trip_g = std::numeric_limits<float>::quiet_NaN();
  bad.pre_ticks = 0;
  EXPECT_FALSE(h.init(bad));
  EXPECT_EQ(h.settings().pre_ticks, ShockGate::Settings{}.pre_ticks);
  EXPECT_EQ(h.settings().trip_g, ShockGate::Settings{}.trip_g);
}

TEST(ShockGate, GarbageNeverBecomesTheHeldRate) {
  ShockGate g;
  ASSERT_TRUE(g.init({}));
  std::mt19937 rng(77);
  std::uniform_real_distribution<float> any(-1e6f, 1e6f);
  const float specials[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(), 1e38f};
  for (int i = 0; i < 20000; ++i) {
    ImuInput a = unit(any(rng), any(rng) * 1e-4f), b = unit(any(rng), 1.0f);
    if (i % 7 == 0) a.gyro_dps[i % 3] = specials[(i / 7) % 4];
    if (i % 11 == 0) b.accel_g[i % 3] = specials[(i / 11) % 4];
    a.valid = (i % 13) != 0;
    g.update(a, b);
    // A bridged rate is always a mean of plausible history (|rate| <= 1e4
    // deg/s: 1e38 in the history would overflow the mean), never NaN/Inf.
    if (g.output().flags & fusion::kShockGateBridging) {
      for (float v : b.gyro_dps) ASSERT_TRUE(std::isfinite(v) && std::fabs(v) <= 1e4f) << i;
      if (a.valid) {
        for (float v : a.gyro_dps) ASSERT_TRUE(std::isfinite(v) && std::fabs(v) <= 1e4f) << i;
      }
    }
    ASSERT_TRUE(std::isfinite(g.output().excess_g)) << i;
  }
}

}  // namespace
