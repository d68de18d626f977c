// fusion/shock_gate.hpp: the gyro rates are bridged across a shock with the
// pre-shock rate, released hold_s after the last trip, never frozen longer
// than max_gate_s, the rate the held ticks missed comes back as one turn
// (the bridge correction), and nothing non-finite gets through.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "fusion/gyro_attitude.hpp"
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

// A rig speeding up about a skew axis while three hits 0.4 s apart ring the
// accelerometers for 50 ticks each (so the gate closes 7 ticks before the
// next hit) and the gyros +-100 deg/s (zero net angle). Attitude from the
// gated rates, with and without the bridge's turns, against the true rates.
struct BridgeRun {
  float err_deg[2] = {0.0f, 0.0f};  // unit a, unit b
  uint64_t corrections = 0, dropped = 0, trips = 0;
};
BridgeRun run_bridge(bool correct, int b_missing_tick = -1) {
  ShockGate::Settings s;
  s.correct_bridge = correct;
  ShockGate g;
  EXPECT_TRUE(g.init(s));
  fusion::GyroIntegrator::Settings gs;
  gs.earth_rate_compensation = false;
  fusion::GyroIntegrator est[2], truth[2];
  for (int u = 0; u < 2; ++u) {
    est[u].init(gs);
    truth[u].init(gs);
    EXPECT_TRUE(est[u].start({0, 0, 1}, {160, 0, -540}, {}));
    EXPECT_TRUE(truth[u].start({0, 0, 1}, {160, 0, -540}, {}));
  }
  const int hit0 = 300, spacing = 82, ring_ticks = 50;
  for (int k = 0; k < 1000; ++k) {
    const float t = static_cast<float>(k) * kDt;
    // Body rates ramping on every axis (deg/s, deg/s^2 of the case1 size).
    const fusion::Vec3f w{-15.0f + 1.5f * t, 16.0f + 4.0f * t, -5.0f - 8.0f * t};
    ImuInput in[2];
    bool hit = false;
    float ring = 0.0f;
    for (int h = 0; h < 3; ++h) {
      const int j = k - (hit0 + h * spacing);
      if (j >= 0 && j < ring_ticks) {
        hit = true;
        ring = j < 20 ? (j % 2 ? 100.0f : -100.0f) : 0.0f;
      }
    }
    for (int u = 0; u < 2; ++u) {
      in[u].valid = !(u == 1 && k == b_missing_tick);
      in[u].gyro_dps[0] = w.x + ring;
      in[u].gyro_dps[1] = w.y - ring;
      in[u].gyro_dps[2] = w.z + 0.5f * ring;
      in[u].accel_g[2] = hit ? 4.0f : 1.0f;
    }
    g.update(in[0], in[1]);
    for (int u = 0; u < 2; ++u) {
      truth[u].step(w);
      if (!in[u].valid) continue;
      const fusion::Vec3f turn{in[u].turn_deg[0], in[u].turn_deg[1], in[u].turn_deg[2]};
      EXPECT_TRUE(std::isfinite(turn.x) && std::isfinite(turn.y) && std::isfinite(turn.z));
      if (turn.x != 0.0f || turn.y != 0.0f || turn.z != 0.0f) {
        EXPECT_TRUE(est[u].turn(turn));
      }
      est[u].step({in[u].gyro_dps[0], in[u].gyro_dps[1], in[u].gyro_dps[2]});
    }
  }
  BridgeRun r;
  for (int u = 0; u < 2; ++u) {
    const fusion::Quatf a = est[u].quaternion(), b = truth[u].quaternion();
    const float d = std::fabs(a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z);
    r.err_deg[u] = 2.0f * std::acos(std::fmin(1.0f, d)) * 57.29578f;
  }
  r.corrections = g.output().corrections;
  r.dropped = g.output().corrections_dropped;
  r.trips = g.output().trips;
  return r;
}

TEST(ShockGate, BridgeCorrectionGivesBackWhatTheHeldRateMissed) {
  const BridgeRun held = run_bridge(false), corrected = run_bridge(true);
  std::printf("[bridge] attitude after three hits on a ramping turn: held %.3f deg, corrected %.4f deg\n",
              static_cast<double>(held.err_deg[0]), static_cast<double>(corrected.err_deg[0]));
  EXPECT_EQ(held.trips, 3u);
  EXPECT_EQ(corrected.trips, 3u);
  EXPECT_EQ(held.corrections, 0u);
  EXPECT_EQ(corrected.corrections, 6u);  // one per gate and unit
  EXPECT_EQ(corrected.dropped, 0u);
  // The ringing's net angle is zero, so all of the held error is the ramp's.
  // Without the turns that is ~1 deg; the turns leave the part a straight
  // line between r0 and r1 cannot hold (none: the ramp is linear) and the
  // first-order carriage of the sum.
  for (int u = 0; u < 2; ++u) {
    EXPECT_GT(held.err_deg[u], 0.8f) << u;
    EXPECT_LT(corrected.err_deg[u], 0.05f) << u;
  }
}

TEST(ShockGate, BridgeCorrectionDroppedForAUnitThatWentMissing) {
  // IMU B gives nothing for one tick during the second gate: its pending
  // turn is dropped (and counted), IMU A's still comes.
  const BridgeRun r = run_bridge(true, 300 + 82 + 10);
  EXPECT_EQ(r.dropped, 1u);
  EXPECT_EQ(r.corrections, 5u);
  EXPECT_LT(r.err_deg[0], 0.05f);
  EXPECT_GT(r.err_deg[1], 0.1f);  // the second gate's held error stays in B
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
    for (const ImuInput* x : {&a, &b}) {  // a turn is finite and within the bound
      const float t2 = x->turn_deg[0] * x->turn_deg[0] + x->turn_deg[1] * x->turn_deg[1] +
                       x->turn_deg[2] * x->turn_deg[2];
      ASSERT_TRUE(std::isfinite(t2) && t2 <= 100.0f) << i;
    }
  }
}

}  // namespace
