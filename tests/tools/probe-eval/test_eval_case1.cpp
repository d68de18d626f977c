// The accuracy claims, measured through the whole chain as probe-eval
// runs it (simulated chips → driver → firmware loop with the simulated
// probe's committed calibration → fusion), on case1 with noise, seeds
// 9001–9005 (not the demo's 1001, not used for any training).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fw_host/run.hpp"
#include "probe_eval/eval.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace {

size_t key(const char* name) {
  for (size_t k = 0; k < probe_eval::kAzimuthKeys.size(); ++k) {
    if (std::string(probe_eval::kAzimuthKeys[k]) == name) return k;
  }
  return 0;
}

struct EvalRun {
  probe_eval::EvalResult result;
  std::vector<probe_eval::TickEstimates> ticks;
  std::vector<probe::TruthRow> truth;
};

EvalRun run_case1(uint64_t seed, const std::vector<uint8_t>* blob, const firmware::LoopSettings& loop = {}) {
  const auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario("case1"));
  probe::sim::Simulator sim(sc, seed);
  std::vector<probe::SampleRow> samples(sim.tick_count());
  EvalRun r;
  r.truth.resize(sim.tick_count());
  for (size_t k = 0; k < samples.size(); ++k) sim.step(samples[k], r.truth[k]);
  std::string err;
  EXPECT_TRUE(probe_eval::evaluate(samples, r.truth, r.result, err, &r.ticks, blob, {}, loop)) << err;
  return r;
}

// Mean signed azimuth error of one key over [t0, t1).
double mean_error(const EvalRun& r, size_t k, double t0, double t1) {
  double sum = 0.0;
  size_t n = 0;
  for (size_t i = 0; i < r.ticks.size() && i < r.truth.size(); ++i) {
    const auto& e = r.ticks[i];
    if (e.t_s < t0 || e.t_s >= t1 || !e.azimuth_valid[k]) continue;
    double d = static_cast<double>(e.azimuth_deg[k]) - r.truth[i].azimuth_deg;
    while (d > 180.0) d -= 360.0;
    while (d <= -180.0) d += 360.0;
    sum += d;
    ++n;
  }
  return n ? sum / static_cast<double>(n) : 0.0;
}

// How far the hits (13.6-14.4 s) moved one key: its mean error over
// [t0, t0 + 0.2 s) minus that over 13.3-13.5 s, just before them.
double step_across_hits(const EvalRun& r, size_t k, double t0) {
  return mean_error(r, k, t0, t0 + 0.2) - mean_error(r, k, 13.3, 13.5);
}

// RMS azimuth error of one key over [t0, t1).
double rms_error(const EvalRun& r, size_t k, double t0, double t1) {
  double sum = 0.0;
  size_t n = 0;
  for (size_t i = 0; i < r.ticks.size() && i < r.truth.size(); ++i) {
    const auto& e = r.ticks[i];
    if (e.t_s < t0 || e.t_s >= t1 || !e.azimuth_valid[k]) continue;
    const double d = std::remainder(static_cast<double>(e.azimuth_deg[k]) - r.truth[i].azimuth_deg, 360.0);
    sum += d * d;
    ++n;
  }
  return n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

TEST(EvalCase1, BaselineSourcesShowTheThesisBehaviour) {
  std::vector<uint8_t> blob;
  std::string err;
  ASSERT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  // The thesis's baseline sees the raw gyro rates through the hits: the
  // shock gate (fusion/shock_gate.hpp) off. ShockGateRemovesTheGyroSteps
  // below runs the same seeds with it on.
  // Likewise the raw magnetometer of each tick (no gyro-carried field,
  // OrientationCore::Settings::field_tc_s = 0): the KF's R comes from the
  // rest window's scatter, as the thesis's did, and a carried field's
  // smaller scatter would make it a different filter.
  // And the gyro sources' heading is the gyros' alone (the rests would
  // otherwise hold it near the confirmed magnetometers,
  // rest_heading_mag_agree_deg, and undo the drift after the hits shown
  // here).
  firmware::LoopSettings raw_gyros;
  raw_gyros.shock_gate.enabled = false;
  raw_gyros.orientation.field_tc_s = 0.0f;
  raw_gyros.orientation.rest_heading_mag_agree_deg = 0.0f;
  for (uint64_t seed = 9001; seed <= 9005; ++seed) {
    const EvalRun r = run_case1(seed, &blob, raw_gyros);
    const auto& az = r.result.azimuth;
    const auto rms = [&](const char* k) { return az[key(k)].rms.value_or(1e9); };
    const auto mx = [&](const char* k) { return az[key(k)].max_abs.value_or(0.0); };
    std::printf("seed %llu: mag_a %.2f/%.1f mag_b %.2f/%.1f gyro_a %.2f/%.1f gyro_b %.2f/%.1f "
                "kf_a %.2f/%.1f kf_b %.2f/%.1f (RMS/max deg)\n",
                static_cast<unsigned long long>(seed), rms("mag_a"), mx("mag_a"), rms("mag_b"), mx("mag_b"),
                rms("gyro_a"), mx("gyro_a"), rms("gyro_b"), mx("gyro_b"), rms("kf_a"), mx("kf_a"), rms("kf_b"),
                mx("kf_b"));
    // The undisturbed IMU A's magnetometer stays at the noise level.
    EXPECT_LE(rms("mag_a"), 1.5) << seed;
    // The disturbed IMU B's magnetometer is tens of degrees off under the magnet.
    EXPECT_GT(mx("mag_b"), 20.0) << seed;
    // The integrated gyro azimuths drift after the hammer hits (13.6–14.4 s).
    const size_t ga = key("gyro_a"), gb = key("gyro_b");
    EXPECT_LT(std::fabs(mean_error(r, ga, 6.0, 13.0)), 1.0) << seed;
    EXPECT_GT(std::fabs(mean_error(r, ga, 20.0, 40.0)), 3.0) << seed;
    EXPECT_GT(std::fabs(mean_error(r, gb, 20.0, 40.0)), 2.0) << seed;
    // The baseline KFs fail as in Fig 4.1.11: kf_a carries the shock error,
    // kf_b is pulled by the magnet; both worse than at rest before them.
    const size_t ka = key("kf_a"), kb = key("kf_b");
    EXPECT_LT(std::fabs(mean_error(r, ka, 6.0, 13.0)), 1.0) << seed;
    EXPECT_GT(mx("kf_a"), 3.0) << seed;
    EXPECT_GT(mx("kf_b"), 10.0) << seed;
    // Several degrees on average under the magnet (4.97-5.6 deg measured
    // since the acceleration correction steadied the tilt; 1 deg at rest).
    EXPECT_GT(std::fabs(mean_error(r, kb, 43.5, 46.0)), 4.0) << seed;
    // And the chain stays healthy.
    EXPECT_EQ(r.result.nan_outputs, 0u);
    EXPECT_EQ(r.result.crc_errors, 0u);
    EXPECT_EQ(r.result.dropped_samples, 0u);
    EXPECT_EQ(r.result.report.calibration, "ok (ellipsoid, units A+B)");
  }
}

TEST(EvalCase1, ShockGateRemovesTheGyroSteps) {
  // With the gate (the default) the three hits (13.6-14.4 s) step the
  // integrated gyro azimuths by 0.25-0.42 deg by 14.7-14.9 s (0.6-0.8
  // before the bridge correction; the first two gates' corrections are in by
  // then, the third's comes later: see the next test) where the raw rates
  // step them by 3.3-4.4 deg. The persistent bias shift per hit (the
  // simulator's 0.14 deg/s per kN) stays: that drift is the SLF's and
  // SL-KF's to handle.
  std::vector<uint8_t> blob;
  std::string err;
  ASSERT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  firmware::LoopSettings raw_gyros;
  raw_gyros.shock_gate.enabled = false;
  for (uint64_t seed = 9001; seed <= 9003; ++seed) {
    const EvalRun gated = run_case1(seed, &blob);
    const EvalRun raw = run_case1(seed, &blob, raw_gyros);
    for (const char* k : {"gyro_a", "gyro_b"}) {
      const size_t g = key(k);
      const double step_gated = step_across_hits(gated, g, 14.7);
      const double step_raw = step_across_hits(raw, g, 14.7);
      std::printf("seed %llu %s: step across the hits %.2f deg gated, %.2f raw\n",
                  static_cast<unsigned long long>(seed), k, step_gated, step_raw);
      EXPECT_LT(std::fabs(step_gated), 1.0) << seed << " " << k;
      EXPECT_LT(std::fabs(step_gated), 0.3 * std::fabs(step_raw)) << seed << " " << k;
      EXPECT_GT(std::fabs(step_raw), 2.0) << seed << " " << k;
    }
    EXPECT_EQ(gated.result.nan_outputs, 0u);
  }
}

TEST(EvalCase1, BridgeCorrectionTakesBackWhatTheHeldRatesMissed) {
  // The hits come while the rig speeds up; the rate the gate held missed is
  // handed back after each gate (fusion/shock_gate.hpp, bridge correction).
  // Measured (seeds 9001-9003): the gyro steps from before the hits to
  // 15.2-15.4 s -0.21..-0.38 deg with it, -0.71..-0.93 without; IMU A's
  // magnetometer (tilt from the gyro-carried gravity) 0.46-0.49 deg RMS over
  // 14.5-16.5 s with it, 0.99-1.10 without.
  std::vector<uint8_t> blob;
  std::string err;
  ASSERT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  firmware::LoopSettings held;
  held.shock_gate.correct_bridge = false;
  for (uint64_t seed = 9001; seed <= 9003; ++seed) {
    const EvalRun corrected = run_case1(seed, &blob);
    const EvalRun plain = run_case1(seed, &blob, held);
    for (const char* k : {"gyro_a", "gyro_b"}) {
      const size_t g = key(k);
      const double step_c = step_across_hits(corrected, g, 15.2);
      const double step_h = step_across_hits(plain, g, 15.2);
      std::printf("seed %llu %s: step across the hits %.2f deg corrected, %.2f held\n",
                  static_cast<unsigned long long>(seed), k, step_c, step_h);
      EXPECT_LT(std::fabs(step_c), 0.45) << seed << " " << k;
      EXPECT_LT(std::fabs(step_c), 0.6 * std::fabs(step_h)) << seed << " " << k;
    }
    const size_t m = key("mag_a");
    const double mag_c = rms_error(corrected, m, 14.5, 16.5), mag_h = rms_error(plain, m, 14.5, 16.5);
    std::printf("seed %llu mag_a 14.5-16.5 s: %.2f deg RMS corrected, %.2f held\n",
                static_cast<unsigned long long>(seed), mag_c, mag_h);
    EXPECT_LT(mag_c, 0.65) << seed;
    EXPECT_LT(mag_c, 0.6 * mag_h) << seed;
    EXPECT_EQ(corrected.result.nan_outputs, 0u);
  }
}

TEST(EvalCase1, MissingOrCorruptCalibrationIsReportedAndShowsInTheMagnetometer) {
  const EvalRun none = run_case1(9006, nullptr);
  EXPECT_EQ(none.result.report.calibration, "missing: identity calibration in use");
  std::vector<uint8_t> blob;
  std::string err;
  ASSERT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  blob[40] ^= 0x01;  // one bit in unit A's parameters: CRC mismatch
  const EvalRun corrupt = run_case1(9006, &blob);
  EXPECT_NE(corrupt.result.report.calibration.find("corrupt"), std::string::npos)
      << corrupt.result.report.calibration;
  // Identity calibration leaves the simulated hard/soft iron in: IMU A's
  // magnetometer azimuth is clearly worse than with its calibration.
  EXPECT_GT(none.result.azimuth[key("mag_a")].rms.value_or(0.0), 3.0);
  EXPECT_EQ(none.result.nan_outputs, 0u);
}

}  // namespace
