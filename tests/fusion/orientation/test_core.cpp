// OrientationCore API: names, single-IMU mode, garbage input, settings, and
// wrap-around at 0/360 in every source and in the KF innovation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "fusion/orientation.hpp"
#include "fusion/slf.hpp"
#include "helpers.hpp"

using namespace fusion;

namespace {
void expect_finite(const OrientationOutput& o) {
  for (const auto& a : o.azimuth) {
    ASSERT_TRUE(std::isfinite(a.azimuth_deg));
    ASSERT_GE(a.azimuth_deg, 0.0f);
    ASSERT_LT(a.azimuth_deg, 360.0f);
  }
  for (const auto& i : o.inclination) {
    ASSERT_TRUE(std::isfinite(i.inclination_deg));
    ASSERT_TRUE(std::isfinite(i.mwd_inclination_deg));
  }
  for (const KfOutput* k : {&o.kf_a, &o.kf_b}) {
    ASSERT_TRUE(std::isfinite(k->azimuth_deg));
    ASSERT_TRUE(std::isfinite(k->inclination_deg));
    ASSERT_TRUE(std::isfinite(k->var_azimuth_deg2));
    ASSERT_TRUE(std::isfinite(k->var_inclination_deg2));
  }
  for (float v : {o.dual_acc.perp_rate_dps, o.dual_acc.centripetal_radps2, o.dual_acc.tangential_y_radps2,
                  o.dual_acc.tangential_z_radps2, o.dual_acc.centre_inclination_deg})
    ASSERT_TRUE(std::isfinite(v));
  for (const auto& u : o.unit)
    for (float v : {u.tool_azimuth_deg, u.gravity_toolface_deg, u.magnetic_toolface_deg, u.gyro_inclination_deg,
                    u.gyro_tool_azimuth_deg, u.field_mgauss, u.gravity_g, u.dip_deg, u.gyro_bias_dps[0],
                    u.gyro_bias_dps[1], u.gyro_bias_dps[2]})
      ASSERT_TRUE(std::isfinite(v));
}

const char* kWrap = R"(
[scenario]
name = "wrap"
kind = "rig"
duration_s = 30.0
[rig]
initial_inclination_deg = 60.0
initial_azimuth_deg = 350.0
[[motion]]
axis = "azimuth"
start_s = 6.0
end_s = 12.0
to = 375.0
[[motion]]
axis = "azimuth"
start_s = 16.0
end_s = 24.0
to = 340.0
)";
}  // namespace

TEST(Core, SourceNamesAreTheProbeEvalKeys) {
  const char* expect[] = {"mag_a", "mag_b", "gyro_a", "gyro_b", "acc_tangential", "acc_ratio_a", "acc_ratio_b"};
  for (std::size_t i = 0; i < kAzimuthSourceCount; ++i)
    EXPECT_STREQ(name(static_cast<AzimuthSource>(i)), expect[i]);
  EXPECT_STREQ(name(static_cast<AzimuthSource>(7)), "?");
  EXPECT_STREQ(name(InclinationSource::acc_a), "acc_a");
  EXPECT_STREQ(name(InclinationSource::acc_b), "acc_b");
}

TEST(Core, SettingsAreValidated) {
  OrientationCore core;
  OrientationCore::Settings s;
  EXPECT_EQ(core.init(s), OrientationCore::Status::kOk);
  s.geometry.rho_b_m = s.geometry.rho_a_m;  // D = 0
  s.dt_s = std::numeric_limits<float>::quiet_NaN();
  s.ratio_window_samples = 1000;
  EXPECT_EQ(core.init(s), OrientationCore::Status::kSettingsAdjusted);
  EXPECT_FLOAT_EQ(core.settings().geometry.d_m(), 0.6f);
  EXPECT_FLOAT_EQ(core.settings().dt_s, 1.0f / 204.8f);
  EXPECT_EQ(core.settings().ratio_window_samples, 20u);
}

TEST(Core, SingleImuModeKeepsTheOtherUnitGoing) {
  for (int missing = 0; missing < 2; ++missing) {
    probe::sim::Simulator sim(probe::sim::load_scenario_file(probe::sim::find_scenario("case1")), 1,
                              probe::sim::SimOptions::noiseless());
    OrientationCore core;
    core.init({});
    probe::SampleRow row;
    probe::TruthRow truth;
    orient_test::ErrStats mag, mag_moving, gyro;  // magnetometers: exact at rest only
    const AzimuthSource mag_ok = missing ? AzimuthSource::mag_a : AzimuthSource::mag_b;
    const AzimuthSource gyro_ok = missing ? AzimuthSource::gyro_a : AzimuthSource::gyro_b;
    const AzimuthSource mag_gone = missing ? AzimuthSource::mag_b : AzimuthSource::mag_a;
    const AzimuthSource gyro_gone = missing ? AzimuthSource::gyro_b : AzimuthSource::gyro_a;
    while (!sim.done()) {
      sim.step(row, truth);
      const ImuInput a = missing == 0 ? ImuInput{} : orient_test::to_input(row.a);
      const ImuInput b = missing == 1 ? ImuInput{} : orient_test::to_input(row.b);
      core.update(a, b);
      const OrientationOutput& o = core.output();
      expect_finite(o);
      EXPECT_FALSE(o[mag_gone].valid);
      EXPECT_TRUE(o[mag_gone].flags & kSrcUnitMissing);
      EXPECT_FALSE(o[gyro_gone].valid);
      for (AzimuthSource s : {AzimuthSource::acc_tangential, AzimuthSource::acc_ratio_a, AzimuthSource::acc_ratio_b}) {
        EXPECT_FALSE(o[s].valid);
        EXPECT_TRUE(o[s].flags & kSrcNeedsBothUnits);
      }
      EXPECT_FALSE(o.dual_acc.valid);
      EXPECT_TRUE(o.dual_acc.flags & kSrcNeedsBothUnits);
      const KfOutput& kf_gone = missing ? o.kf_b : o.kf_a;
      const KfOutput& kf_ok = missing ? o.kf_a : o.kf_b;
      EXPECT_FALSE(kf_gone.valid);
      EXPECT_FALSE(o.inclination[missing ? 1 : 0].valid);
      EXPECT_TRUE(o.inclination[missing ? 0 : 1].valid);
      if (o.tick > 1000) {
        ASSERT_TRUE(o[mag_ok].valid) << o.tick << " flags " << o[mag_ok].flags;
        ASSERT_TRUE(o[gyro_ok].valid);
        ASSERT_TRUE(kf_ok.valid);
        const double t = truth.t_s;
        const bool rest = t < 11.0 || (t > 21.0 && t < 40.0) || t > 50.0;  // 2 s to settle the carried gravity
        const double em = orient_test::circ_err(o[mag_ok].azimuth_deg, truth.azimuth_deg);
        if (rest) mag.add(em);
        else mag_moving.add(em);
        gyro.add(orient_test::circ_err(o[gyro_ok].azimuth_deg, truth.azimuth_deg));
      }
    }
    std::printf("[single IMU, %c missing] %s max %.4f at rest (%.2f while the arm accelerates its IMU), %s max %.4f deg\n",
                missing ? 'B' : 'A', name(mag_ok), mag.max_abs, mag_moving.max_abs, name(gyro_ok), gyro.max_abs);
    EXPECT_LT(mag.max_abs, 0.01);
    EXPECT_LT(gyro.max_abs, 0.01);
  }
}

TEST(Core, UnitDropoutIsFlaggedAsGap) {
  probe::sim::Simulator sim(probe::sim::load_scenario_file(probe::sim::find_scenario("case1")), 1,
                            probe::sim::SimOptions::noiseless());
  OrientationCore core;
  core.init({});
  probe::SampleRow row;
  probe::TruthRow truth;
  uint32_t k = 0;
  bool saw_gap_flag = false;
  while (!sim.done() && k < 3000) {
    sim.step(row, truth);
    ++k;
    const bool drop = k > 1500 && k <= 1510;
    core.update(orient_test::to_input(row.a), drop ? ImuInput{} : orient_test::to_input(row.b));
    const OrientationOutput& o = core.output();
    expect_finite(o);
    if (drop) {
      EXPECT_FALSE(o[AzimuthSource::gyro_b].valid);
      EXPECT_TRUE(o[AzimuthSource::gyro_b].flags & kSrcHeld);
      EXPECT_TRUE(o[AzimuthSource::gyro_a].valid);
    }
    if (k > 1510) {
      EXPECT_TRUE(o[AzimuthSource::gyro_b].valid);  // back, with the informational gap bit
      saw_gap_flag = saw_gap_flag || (o[AzimuthSource::gyro_b].flags & kSrcGap);
    }
  }
  EXPECT_TRUE(saw_gap_flag);
}

TEST(Core, GarbageInputNeverGivesNaN) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float specials[] = {nan, inf, -inf, 0.0f, 1e30f, -1e30f, 3.4e38f, 1e-38f, -0.0f, 1999.0f, 17.9f, 1.0f};
  std::mt19937 rng(4242);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(sizeof specials / sizeof specials[0]) - 1);
  std::uniform_real_distribution<float> any(-2000.0f, 2000.0f);
  std::bernoulli_distribution coin(0.5), mostly(0.9);
  OrientationCore::Settings st;
  st.init_samples = 50;  // start the integrators inside the garbage
  st.kf_init_samples = 60;
  OrientationCore core;
  core.init(st);
  uint32_t bad_seen = 0, missing_seen = 0;
  for (int k = 0; k < 20000; ++k) {
    ImuInput in[2];
    for (auto& u : in) {
      u.valid = mostly(rng);
      for (int i = 0; i < 3; ++i) {
        u.gyro_dps[i] = coin(rng) ? specials[pick(rng)] : any(rng);
        u.accel_g[i] = coin(rng) ? specials[pick(rng)] : any(rng) / 100.0f;
        u.mag_mgauss[i] = coin(rng) ? specials[pick(rng)] : any(rng);
      }
      if (k % 7 == 0)  // sometimes plausible all-zero or clean vectors
        for (int i = 0; i < 3; ++i) u.gyro_dps[i] = u.accel_g[i] = u.mag_mgauss[i] = 0.0f;
    }
    core.update(in[0], in[1]);
    const OrientationOutput& o = core.output();
    expect_finite(o);
    if (o[AzimuthSource::mag_a].flags & kSrcBadInput) ++bad_seen;
    if (o[AzimuthSource::mag_a].flags & kSrcUnitMissing) ++missing_seen;
    for (const auto& a : o.azimuth)
      if (a.valid) {
        ASSERT_TRUE(flags_valid(a.flags));
      }
  }
  EXPECT_GT(bad_seen, 100u);
  EXPECT_GT(missing_seen, 100u);
}

TEST(Core, WrapAroundZeroInEverySourceAndTheKf) {
  // 350 -> 15 -> 340 deg through north, noiseless and with noise (the KF's innovation).
  for (int noisy = 0; noisy < 2; ++noisy) {
    const probe::sim::Scenario sc = orient_test::scenario_from_text(kWrap);
    probe::sim::SimOptions opt = noisy ? probe::sim::SimOptions{} : probe::sim::SimOptions::noiseless();
    probe::sim::Simulator sim(sc, 9011, opt);
    const orient_test::MagCal ca = orient_test::MagCal::from(sim.resolved(), 0);
    const orient_test::MagCal cb = orient_test::MagCal::from(sim.resolved(), 1);
    OrientationCore core;
    core.init({});
    orient_test::ErrStats e[kAzimuthSourceCount], ekf[2], mag_rest[2];
    probe::SampleRow row;
    probe::TruthRow truth;
    while (!sim.done()) {
      sim.step(row, truth);
      core.update(orient_test::to_input(row.a, noisy ? &ca : nullptr), orient_test::to_input(row.b, noisy ? &cb : nullptr));
      const OrientationOutput& o = core.output();
      if (o.tick <= 1000) continue;
      for (std::size_t i = 0; i < 4; ++i) e[i].add(orient_test::circ_err(o.azimuth[i].azimuth_deg, truth.azimuth_deg));
      const double t = truth.t_s;
      if (t < 6.0 || (t > 14.0 && t < 16.0) || t > 26.0) {
        mag_rest[0].add(orient_test::circ_err(o.azimuth[0].azimuth_deg, truth.azimuth_deg));
        mag_rest[1].add(orient_test::circ_err(o.azimuth[1].azimuth_deg, truth.azimuth_deg));
      }
      ekf[0].add(orient_test::circ_err(o.kf_a.azimuth_deg, truth.azimuth_deg));
      ekf[1].add(orient_test::circ_err(o.kf_b.azimuth_deg, truth.azimuth_deg));
    }
    std::printf("[wrap 350->15->340, %s] mag_a %.3f mag_b %.3f gyro_a %.3f gyro_b %.3f kf_a %.3f kf_b %.3f (max |err| deg)\n",
                noisy ? "noise" : "noiseless", e[0].max_abs, e[1].max_abs, e[2].max_abs, e[3].max_abs, ekf[0].max_abs,
                ekf[1].max_abs);
    // The magnetometers are exact at rest; moving, their IMU's own acceleration
    // tilts the gravity used for tilt compensation (physics, not wrap-around).
    const double tol_mag = noisy ? 8.0 : 2.0, tol_gyro = noisy ? 2.0 : 0.01;
    EXPECT_LT(e[0].max_abs, tol_mag);
    EXPECT_LT(e[1].max_abs, tol_mag);
    EXPECT_LT(e[2].max_abs, tol_gyro);
    EXPECT_LT(e[3].max_abs, tol_gyro);
    if (!noisy) {
      // 0.015, not 0.01: the in-run rest bias (RestBias) may learn from a
      // block that still holds the last few hundredths of a degree of a
      // turn's tail (under its 0.05 deg test), and the carried gravity turns
      // that bias into ~0.01 deg of azimuth (0.006 / 0.012 measured).
      EXPECT_LT(mag_rest[0].max_abs, 0.015);
      EXPECT_LT(mag_rest[1].max_abs, 0.015);
    }
    EXPECT_LT(ekf[0].max_abs, noisy ? 5.0 : 1.0);
    EXPECT_LT(ekf[1].max_abs, noisy ? 5.0 : 1.0);
  }
}

// set-d / set-reference while running (OrientationCore::set_runtime): every
// azimuth source turns with a new declination at once, a new D changes the
// dual-accelerometer rate as sqrt(|f_B - f_A| g / D), bad values change nothing.
TEST(Core, RuntimeDeclinationAndSeparation) {
  probe::sim::Simulator sim(probe::sim::load_scenario_file(probe::sim::find_scenario("case1")), 1,
                            probe::sim::SimOptions::noiseless());
  OrientationCore core;
  core.init({});
  probe::SampleRow row;
  probe::TruthRow truth;
  auto tick = [&] {
    sim.step(row, truth);
    core.update(orient_test::to_input(row.a), orient_test::to_input(row.b));
  };
  while (truth.t_s < 10.0) tick();  // at rest, every source started
  const OrientationOutput before = core.output();
  ASSERT_TRUE(before[AzimuthSource::mag_a].valid && before[AzimuthSource::gyro_b].valid);
  const Geometry rig{};
  EXPECT_FALSE(core.set_runtime(with_d(rig, 0.0f), 10.0f)) << "D = 0";
  EXPECT_FALSE(core.set_runtime(Geometry{-0.1f, 1.0f}, 10.0f)) << "IMU A behind the centre";
  EXPECT_FALSE(core.set_runtime(Geometry{0.4f, 101.0f}, 10.0f)) << "IMU B beyond 100 m";
  EXPECT_FALSE(core.set_runtime(rig, 200.0f)) << "declination beyond 180";
  EXPECT_FALSE(core.set_runtime(with_d(rig, std::numeric_limits<float>::quiet_NaN()), 0.0f));
  EXPECT_EQ(core.settings().declination_deg, 0.0f) << "a refused change changes nothing";
  EXPECT_EQ(core.settings().geometry.rho_b_m, 1.0f) << "a refused change changes nothing";
  ASSERT_TRUE(core.set_runtime(rig, 14.5f));
  tick();
  const OrientationOutput after = core.output();
  for (AzimuthSource s : {AzimuthSource::mag_a, AzimuthSource::mag_b, AzimuthSource::gyro_a, AzimuthSource::gyro_b}) {
    EXPECT_NEAR(circular_diff_deg(after[s].azimuth_deg, before[s].azimuth_deg), 14.5f, 0.05f) << name(s);
  }
  // During the first rotation (11-19 s) the dual-acc rate scales with 1/sqrt(D).
  while (truth.t_s < 15.0) tick();
  const float w06 = core.output().dual_acc.perp_rate_dps;
  ASSERT_GT(w06, 1.0f);
  ASSERT_TRUE(core.set_runtime(with_d(core.settings().geometry, 0.3f), 14.5f));
  tick();
  EXPECT_NEAR(core.output().dual_acc.perp_rate_dps / w06, std::sqrt(2.0f), 0.05f);
  EXPECT_EQ(core.settings().geometry.rho_b_m, core.settings().geometry.rho_a_m + 0.3f);
}

// The gyro-carried magnetic field (Settings::field_tc_s): at rest it cuts the
// magnetometer azimuth noise by averaging; turning, the gyro turns the
// carried vector, so it does not lag the way a plain low-pass would (at
// 22.5 deg/s a 0.25 s low-pass lags ~5.6 deg).
TEST(Core, CarriedFieldCutsMagnetometerNoiseWithoutLag) {
  const char* kTurn = R"(
[scenario]
name = "turn"
kind = "rig"
duration_s = 24.0
[rig]
initial_inclination_deg = 70.0
initial_azimuth_deg = 30.0
[[motion]]
axis = "azimuth"
start_s = 12.0
end_s = 16.0
to = 120.0
)";
  struct Run {
    orient_test::ErrStats rest, turn;
  };
  auto run = [&](float field_tc_s, bool noisy) {
    const probe::sim::Scenario sc = orient_test::scenario_from_text(kTurn);
    probe::sim::Simulator sim(sc, 9017, noisy ? probe::sim::SimOptions{} : probe::sim::SimOptions::noiseless());
    const orient_test::MagCal ca = orient_test::MagCal::from(sim.resolved(), 0);
    const orient_test::MagCal cb = orient_test::MagCal::from(sim.resolved(), 1);
    OrientationCore core;
    OrientationCore::Settings s;
    s.field_tc_s = field_tc_s;
    EXPECT_EQ(core.init(s), OrientationCore::Status::kOk);
    Run r;
    probe::SampleRow row;
    probe::TruthRow truth;
    while (!sim.done()) {
      sim.step(row, truth);
      // The noiseless simulator has no hard or soft iron to undo.
      core.update(orient_test::to_input(row.a, noisy ? &ca : nullptr), orient_test::to_input(row.b, noisy ? &cb : nullptr));
      const AzimuthOutput& m = core.output()[AzimuthSource::mag_a];
      if (!m.valid || truth.t_s < 6.0) continue;
      const double e = orient_test::circ_err(m.azimuth_deg, truth.azimuth_deg);
      if (truth.t_s > 12.5 && truth.t_s < 15.5) r.turn.add(e);
      if (truth.t_s < 11.5 || truth.t_s > 17.0) r.rest.add(e);
    }
    return r;
  };
  const Run raw = run(0.0f, true), carried = run(0.25f, true);
  const Run raw0 = run(0.0f, false), carried0 = run(0.25f, false);
  std::printf("[carried field] mag_a rest RMS raw %.3f carried %.3f; turning max |err| noiseless raw %.3f carried %.3f\n",
              raw.rest.rms(), carried.rest.rms(), raw0.turn.max_abs, carried0.turn.max_abs);
  ASSERT_GT(raw.rest.n, 1000u);
  ASSERT_GT(carried0.turn.n, 500u);
  // 0.85 -> 0.33 deg measured: the magnetometer's white noise averages
  // away; what stays is the tilt's share (carried gravity, gravity_tc_s).
  EXPECT_LT(carried.rest.rms(), raw.rest.rms() / 2.0);
  EXPECT_LT(carried0.turn.max_abs, raw0.turn.max_abs + 0.2) << "no lag while turning";
  EXPECT_LT(carried.turn.rms(), raw.turn.rms()) << "and still less noise while turning";
}

TEST(Core, BridgeTurnTurnsTheGyroAttitudeAndTheCarriedField) {
  // The shock gate's correction arrives as ImuInput::turn_deg (body axes).
  // On the still, upright rig (x_s up) a turn about x_s is a heading change
  // of y_s: IMU A's gyro azimuth must move by it against IMU B's, and IMU A's
  // magnetometer azimuth (through the carried field) by the same amount in
  // the same direction on the next tick, before the raw field pulls it back.
  probe::sim::Simulator sim(probe::sim::load_scenario_file(probe::sim::find_scenario("case1")), 1,
                            probe::sim::SimOptions::noiseless());
  OrientationCore core;
  core.init({});
  probe::SampleRow row;
  probe::TruthRow truth;
  const auto diff = [](float a, float b) { return std::remainder(a - b, 360.0f); };
  float gyro_rel = 0.0f, mag_a = 0.0f;
  for (uint32_t k = 1; k <= 1700 && !sim.done(); ++k) {
    sim.step(row, truth);
    ImuInput a = orient_test::to_input(row.a);
    if (k == 1501) a.turn_deg[0] = 2.0f;
    core.update(a, orient_test::to_input(row.b));
    const OrientationOutput& o = core.output();
    expect_finite(o);
    if (k == 1500) {
      ASSERT_TRUE(o[AzimuthSource::gyro_a].valid && o[AzimuthSource::gyro_b].valid && o[AzimuthSource::mag_a].valid);
      gyro_rel = diff(o[AzimuthSource::gyro_a].azimuth_deg, o[AzimuthSource::gyro_b].azimuth_deg);
      mag_a = o[AzimuthSource::mag_a].azimuth_deg;
    }
    if (k == 1501) {
      const float d_gyro = diff(diff(o[AzimuthSource::gyro_a].azimuth_deg, o[AzimuthSource::gyro_b].azimuth_deg),
                                gyro_rel);
      const float d_mag = diff(o[AzimuthSource::mag_a].azimuth_deg, mag_a);
      EXPECT_NEAR(std::fabs(d_gyro), 2.0f, 0.02f);
      // The carried field gives 1 - dt/tau of the turn this tick (tau 0.25 s).
      EXPECT_NEAR(d_mag, d_gyro, 0.1f);
    }
    if (k == 1700) {
      EXPECT_LT(std::fabs(diff(o[AzimuthSource::mag_a].azimuth_deg, static_cast<float>(truth.azimuth_deg))), 0.05f);  // pulled back
    }
  }
}

namespace {
// Noiseless case1 at rest (upright, x_s up, until ~11.7 s) with a false turn
// of 3 deg about x_s put into A's gyro integral at 5.4 s (as a hit's would):
// A's gyro azimuth minus A's magnetometer azimuth at 11.2 s, after the first
// rest the RestBias sees (~10.9 s). `b_field_turn_deg` turns B's field about
// x_s (a magnet near B).
float rest_heading_offset(const OrientationCore::Settings& s, float b_field_turn_deg, uint32_t* headings) {
  probe::sim::Simulator sim(probe::sim::load_scenario_file(probe::sim::find_scenario("case1")), 1,
                            probe::sim::SimOptions::noiseless());
  OrientationCore core;
  core.init(s);
  probe::SampleRow row;
  probe::TruthRow truth;
  const float c = std::cos(b_field_turn_deg * kRadPerDeg_f), sn = std::sin(b_field_turn_deg * kRadPerDeg_f);
  for (uint32_t k = 1; k <= 2300 && !sim.done(); ++k) {
    sim.step(row, truth);
    ImuInput a = orient_test::to_input(row.a);
    ImuInput b = orient_test::to_input(row.b);
    const float my = b.mag_mgauss[1], mz = b.mag_mgauss[2];
    b.mag_mgauss[1] = c * my - sn * mz;
    b.mag_mgauss[2] = sn * my + c * mz;
    if (k == 1100) a.turn_deg[0] = 3.0f;
    core.update(a, b);
  }
  const OrientationOutput& o = core.output();
  EXPECT_TRUE(o[AzimuthSource::gyro_a].valid && o[AzimuthSource::mag_a].valid);
  *headings = o.unit[kUnitA].gyro_rest_headings;
  return std::remainder(o[AzimuthSource::gyro_a].azimuth_deg - o[AzimuthSource::mag_a].azimuth_deg, 360.0f);
}
}  // namespace

TEST(Core, ARestHoldsTheGyroHeadingToMagnetometersThatAgree) {
  // Levelling at a rest gives the tilt back; the heading a hit turned the
  // integral by stays unless the rest also holds it to the unit's own
  // magnetometer, while the other unit's confirms that one.
  uint32_t headings = 0;
  OrientationCore::Settings s;
  // Back to the band's edge (rest_heading_band_deg, 1 deg).
  const float held = rest_heading_offset(s, 0.0f, &headings);
  EXPECT_NEAR(std::fabs(held), 1.0f, 0.05f);
  EXPECT_GE(headings, 1u);
  s.rest_heading_band_deg = 0.0f;
  const float onto = rest_heading_offset(s, 0.0f, &headings);
  EXPECT_LT(std::fabs(onto), 0.05f);
  // A magnet near B (its azimuth 10 deg off A's): no magnetometer is
  // confirmed, the heading is kept.
  const float disturbed = rest_heading_offset(s, 10.0f, &headings);
  EXPECT_NEAR(std::fabs(disturbed), 3.0f, 0.05f);
  EXPECT_EQ(headings, 0u);
  // Off: the hit's turn stays in the heading.
  s.rest_heading_mag_agree_deg = 0.0f;
  const float kept = rest_heading_offset(s, 0.0f, &headings);
  EXPECT_NEAR(std::fabs(kept), 3.0f, 0.05f);
  EXPECT_EQ(headings, 0u);
}

namespace {
// case1 (seed 7, with noise) with A missing for `gap` ticks from 16 s, as the
// rig turns from vertical to 90/90: the largest |A's gyro azimuth minus the
// run without the gap| over the 2 s after it.
float gap_azimuth_offset(uint32_t bridge_ticks, uint32_t gap) {
  const auto scenario = probe::sim::load_scenario_file(probe::sim::find_scenario("case1"));
  probe::sim::Simulator with_gap(scenario, 7), clean(scenario, 7);
  OrientationCore::Settings s;
  s.gyro_bridge_gap_ticks = bridge_ticks;
  OrientationCore a, b;
  a.init(s);
  b.init(s);
  probe::SampleRow row;
  probe::TruthRow truth;
  float worst = 0.0f;
  const uint32_t from = 16 * 2048 / 10;
  for (uint32_t k = 1; k <= from + 500 && !with_gap.done(); ++k) {
    with_gap.step(row, truth);
    const bool drop = k > from && k <= from + gap;
    a.update(drop ? ImuInput{} : orient_test::to_input(row.a), orient_test::to_input(row.b));
    clean.step(row, truth);
    b.update(orient_test::to_input(row.a), orient_test::to_input(row.b));
    if (k > from + gap && k <= from + gap + 410) {
      const float d = std::remainder(a.output()[AzimuthSource::gyro_a].azimuth_deg -
                                         b.output()[AzimuthSource::gyro_a].azimuth_deg, 360.0f);
      worst = std::fmax(worst, std::fabs(d));
    }
  }
  return worst;
}
}  // namespace

TEST(Core, AShortGapIsBridgedWithTheNextRate) {
  // A tick or a few lost in motion: the integral bridges them with the next
  // sample's rate; re-anchored instead on that sample's specific force and
  // field, which the rig's own acceleration tilts, it jumps.
  const float bridged = gap_azimuth_offset(16, 1);
  const float bridged8 = gap_azimuth_offset(16, 8);
  const float reanchored = gap_azimuth_offset(0, 1);
  std::printf("[core] A's gyro azimuth after a gap in motion: 1 tick bridged %.3f deg, 8 ticks %.3f, "
              "1 tick re-anchored %.3f\n", static_cast<double>(bridged), static_cast<double>(bridged8),
              static_cast<double>(reanchored));
  EXPECT_LT(bridged, 0.05f);
  EXPECT_LT(bridged8, 0.2f);
  EXPECT_GT(reanchored, 4.0f * bridged8);
}

namespace {
// case1 (seed 7, with noise) with A missing for `gap` ticks from 16 s, as the
// rig turns from vertical to 90/90: the largest |A's magnetometer azimuth
// minus the run without the gap| over the 2 s after it.
float gap_mag_offset(uint32_t gap) {
  const auto scenario = probe::sim::load_scenario_file(probe::sim::find_scenario("case1"));
  probe::sim::Simulator with_gap(scenario, 7), clean(scenario, 7);
  OrientationCore a, b;
  a.init(OrientationCore::Settings{});
  b.init(OrientationCore::Settings{});
  probe::SampleRow row;
  probe::TruthRow truth;
  float worst = 0.0f;
  const uint32_t from = 16 * 2048 / 10;
  for (uint32_t k = 1; k <= from + gap + 410 && !with_gap.done(); ++k) {
    with_gap.step(row, truth);
    const bool drop = k > from && k <= from + gap;
    a.update(drop ? ImuInput{} : orient_test::to_input(row.a), orient_test::to_input(row.b));
    clean.step(row, truth);
    b.update(orient_test::to_input(row.a), orient_test::to_input(row.b));
    if (k > from + gap && a.output()[AzimuthSource::mag_a].valid) {
      const float d = std::remainder(a.output()[AzimuthSource::mag_a].azimuth_deg -
                                         b.output()[AzimuthSource::mag_a].azimuth_deg, 360.0f);
      worst = std::fmax(worst, std::fabs(d));
    }
  }
  return worst;
}
}  // namespace

TEST(Core, AGapRestartsTheCarriedGravity) {
  // The magnetometer azimuth tilt-compensates with the carried gravity,
  // which only the gyro turns: after 2 s without samples while the rig
  // turns it would be that far behind. A gap the gyro bridges turns it with
  // the next rate; a longer one restarts it from the accelerometer.
  const float bridged = gap_mag_offset(8);
  const float long_gap = gap_mag_offset(410);
  std::printf("[core] A's magnetometer azimuth after a gap in motion: 8 ticks %.3f deg, 2 s %.3f deg\n",
              static_cast<double>(bridged), static_cast<double>(long_gap));
  // Measured 0.84 and 1.09 deg (the carried field restarts too: the first
  // samples' magnetometer noise); carried on stale, 2.5 and 43 deg.
  EXPECT_LT(bridged, 1.2f);
  EXPECT_LT(long_gap, 2.0f);
}

namespace {
// case1 (held-out seed 9302, calibrated with the run's own constants) at the
// 90/90 rest: B's samples missing 25-26 s, and from 24 to 32 s B's field
// turned by `turn_deg` about its gravity (a disturbance that turns the
// heading and moves neither the field norm nor the dip); A missing over
// `a_from_s`..`a_to_s` when given. B's gyro azimuth after the gap: when it
// became valid and its worst error (against the run without faults) while
// valid up to 38 s.
struct BackBesideATurnedField {
  double valid_at_s = -1, worst_deg = 0;
  // The SLF (trained models) on the same outputs: its worst azimuth error
  // while valid from 26 s, the worst error of B's magnetometer azimuth where
  // the SLF held it, and the ticks B's field was judged moving.
  double slf_worst_deg = 0, held_mag_worst_deg = 0;
  uint32_t moving_ticks = 0;
};
BackBesideATurnedField back_beside_a_turned_field(const OrientationCore::Settings& s, double turn_deg,
                                                  double a_from_s = -1, double a_to_s = -1, double ramp_to_s = -1) {
  const auto scenario = probe::sim::load_scenario_file(probe::sim::find_scenario("case1"));
  probe::sim::Simulator faulty(scenario, 9302), clean(scenario, 9302);
  const orient_test::MagCal ca = orient_test::MagCal::from(faulty.resolved(), 0);
  const orient_test::MagCal cb = orient_test::MagCal::from(faulty.resolved(), 1);
  OrientationCore core, ref;
  core.init(s);
  ref.init(s);
  fusion::Slf slf, slf_ref;
  slf.init(fusion::Slf::Settings{});
  slf_ref.init(fusion::Slf::Settings{});
  probe::SampleRow row;
  probe::TruthRow truth;
  BackBesideATurnedField out;
  for (uint32_t k = 1; !faulty.done(); ++k) {
    const double t = k / 204.8;
    if (t > 38.0) break;
    faulty.step(row, truth);
    clean.step(row, truth);  // same seed: the same row
    const ImuInput a = orient_test::to_input(row.a, &ca);
    ImuInput b = orient_test::to_input(row.b, &cb);
    ref.update(a, b);
    // Turned from 24 s to 32 s, or from 24 s with the turn ramping down to
    // nothing from 26 s to ramp_to_s (a magnet taken away).
    const double turn = ramp_to_s > 0 ? turn_deg * std::clamp((ramp_to_s - t) / (ramp_to_s - 26.0), 0.0, 1.0)
                                       : (t < 32.0 ? turn_deg : 0.0);
    const double c = std::cos(turn * M_PI / 180.0), sn = std::sin(turn * M_PI / 180.0);
    if (t >= 24.0 && turn != 0.0) {  // Rodrigues: m turned about the unit gravity direction g
      double g[3], m[3], gn = 0;
      for (int i = 0; i < 3; ++i) {
        g[i] = b.accel_g[i];
        m[i] = b.mag_mgauss[i];
        gn += g[i] * g[i];
      }
      gn = std::sqrt(gn);
      for (double& x : g) x /= gn;
      const double gm = g[0] * m[0] + g[1] * m[1] + g[2] * m[2];
      const double cr[3] = {g[1] * m[2] - g[2] * m[1], g[2] * m[0] - g[0] * m[2], g[0] * m[1] - g[1] * m[0]};
      for (int i = 0; i < 3; ++i) b.mag_mgauss[i] = static_cast<float>(m[i] * c + cr[i] * sn + g[i] * gm * (1 - c));
    }
    const bool a_out = t >= a_from_s && t < a_to_s;
    const bool b_out = t >= 25.0 && t < 26.0;
    core.update(a_out ? ImuInput{} : a, b_out ? ImuInput{} : b);
    slf.update(core.output());
    slf_ref.update(ref.output());
    if (t >= 26.0) {
      const auto err = [](float x, float y) { return std::fabs(std::remainder(x - y, 360.0f)); };
      if (core.output().unit[1].field_moving) ++out.moving_ticks;
      if (slf.output().azimuth_valid) {
        out.slf_worst_deg = std::fmax(out.slf_worst_deg, err(slf.output().azimuth_deg, slf_ref.output().azimuth_deg));
      } else if (core.output()[AzimuthSource::mag_b].valid) {
        out.held_mag_worst_deg = std::fmax(out.held_mag_worst_deg, err(core.output()[AzimuthSource::mag_b].azimuth_deg,
                                                                       ref.output()[AzimuthSource::mag_b].azimuth_deg));
      }
    }
    const AzimuthOutput& g = core.output()[AzimuthSource::gyro_b];
    if (t < 26.0 || !g.valid) continue;
    if (out.valid_at_s < 0) out.valid_at_s = t;
    const double e = std::remainder(g.azimuth_deg - ref.output()[AzimuthSource::gyro_b].azimuth_deg, 360.0f);
    out.worst_deg = std::fmax(out.worst_deg, std::fabs(e));
  }
  return out;
}
}  // namespace

TEST(Core, AReanchorWaitsWhileTheTwoMagnetometersDisagree) {
  // A field turned about the vertical passes the re-anchor's norm and dip
  // tests whatever the turn: the gyro source would carry it for as long as
  // it runs. The other unit's magnetometer is the witness.
  OrientationCore::Settings s;
  const BackBesideATurnedField witnessed = back_beside_a_turned_field(s, 20.0);
  const BackBesideATurnedField clean = back_beside_a_turned_field(s, 0.0);
  const BackBesideATurnedField alone = back_beside_a_turned_field(s, 20.0, 24.5, 33.0);
  const BackBesideATurnedField leaving = back_beside_a_turned_field(s, 20.0, 24.5, 33.0, 28.0);
  s.reanchor_still_s = 0.0f;
  const BackBesideATurnedField leaving_unchecked = back_beside_a_turned_field(s, 20.0, 24.5, 33.0, 28.0);
  s.reanchor_still_s = OrientationCore::Settings{}.reanchor_still_s;
  s.reanchor_mag_agree_deg = 0.0f;
  const BackBesideATurnedField unwitnessed = back_beside_a_turned_field(s, 20.0);
  std::printf("[core] B back at 26 s beside a field turned 20 deg: its gyro azimuth valid at %.2f s, worst %.2f deg "
              "(no turn: %.2f s, %.2f deg; no witness test: %.2f s, %.2f deg; A out: %.2f s, %.2f deg)\n",
              witnessed.valid_at_s, witnessed.worst_deg, clean.valid_at_s, clean.worst_deg, unwitnessed.valid_at_s,
              unwitnessed.worst_deg, alone.valid_at_s, alone.worst_deg);
  // Measured: valid at 32.28 s (the field still from 32.00 s), 0.17 deg
  // worst; no turn 26.50 s, 1.13 deg (one sample's field: its noise); no
  // witness test, or A out, 26.50 s and 20.95 deg. Ramping away: 28.33 s and
  // 0.63 deg; without the stillness test 26.50 s and 18.0 deg.
  // Waits for the turn to end, then on track.
  EXPECT_GE(witnessed.valid_at_s, 31.99);
  EXPECT_LT(witnessed.worst_deg, 1.0);
  // Undisturbed, the witness lets it re-anchor as soon as the accelerometer settles.
  EXPECT_LT(clean.valid_at_s, 27.5);
  EXPECT_LT(clean.worst_deg, 1.5);
  // Without the test, or with no witness (A out too), it takes the turn.
  EXPECT_LT(unwitnessed.valid_at_s, 27.5);
  EXPECT_GT(unwitnessed.worst_deg, 15.0);
  EXPECT_LT(alone.valid_at_s, 27.5);
  EXPECT_GT(alone.worst_deg, 15.0);
  // Alone beside a magnet that is taken away (the turn ramps from 20 deg at
  // 26 s to nothing at 28 s): the field moves where the gyro says nothing
  // turns, and the re-anchor waits for it to stand still.
  std::printf("[core] ... alone, the turn ramping away 26-28 s: valid at %.2f s, worst %.2f deg (no stillness test: "
              "%.2f s, %.2f deg)\n", leaving.valid_at_s, leaving.worst_deg, leaving_unchecked.valid_at_s,
              leaving_unchecked.worst_deg);
  EXPECT_GE(leaving.valid_at_s, 28.0);
  EXPECT_LT(leaving.worst_deg, 1.5);
  // Meanwhile B's magnetometer is the only azimuth left, its field inside
  // the SLF's norm and dip tests: moving, it is no witness, and the SLF
  // holds rather than report the magnet's turn as valid. Measured: 1.04 deg
  // worst while valid, 451 ticks moving; without the rule 17.3 deg.
  std::printf("[core] ... the SLF meanwhile: worst %.2f deg while valid; B's magnetometer up to %.2f deg off where "
              "it held; %u ticks moving\n", leaving.slf_worst_deg, leaving.held_mag_worst_deg, leaving.moving_ticks);
  EXPECT_LT(leaving.slf_worst_deg, 1.5);
  EXPECT_GT(leaving.held_mag_worst_deg, 10.0);
  EXPECT_GT(leaving.moving_ticks, 200u);
  EXPECT_LT(leaving_unchecked.valid_at_s, 27.0);
  EXPECT_GT(leaving_unchecked.worst_deg, 10.0);
}
