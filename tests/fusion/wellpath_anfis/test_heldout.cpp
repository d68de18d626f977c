// The two-level well path on held-out field paths whose headings lie in a
// gap of the local models' training data (10-80 and 190-220 deg), seeds
// 9001-9005, none trained on: tests/data/wellpath/field65_heading120.toml
// (120-155 deg, where no training run went) and field65_turn60.toml (60 to
// 120 deg, leaving the training headings at 80). In the gap the local models
// only extrapolate their nearest rules; the local level stands down there
// (fusion::kWpLocalOutsideA/B) and the two-level path is no worse than the
// global level alone. On field65 (40-65 deg, inside the training headings)
// the local level keeps its gain (test_field65.cpp).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fw_host/run.hpp"
#include "probe_eval/eval.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"
#include "test_common/sim_run.hpp"

namespace {

probe_eval::EvalResult run(const std::string& scenario_path, uint64_t seed) {
  const test_common::SimRun sim = test_common::simulate(scenario_path, seed);
  probe_eval::EvalResult r;
  std::string err;
  EXPECT_TRUE(probe_eval::evaluate(sim.samples, sim.truth, r, err, nullptr, &sim.calibration_blob)) << err;
  return r;
}

// The two-level path with the local models used everywhere, as without the
// coverage test.
double everywhere_rms_m(const probe_eval::WellpathResult& w) {
  std::vector<fusion::wellpath::Position> p;
  EXPECT_TRUE(probe_eval::run_two_level(w.stations, true, p, nullptr, nullptr, false));
  const probe_eval::HorizontalScore s = probe_eval::horizontal_score(p, w.stations);
  EXPECT_TRUE(s.rms_m.has_value());
  return s.rms_m.value_or(0.0);
}

size_t stood_down(const probe_eval::WellpathResult& w, uint32_t bit) {
  size_t n = 0;
  for (uint32_t f : w.anfis_flags) n += (f & bit) != 0u ? 1u : 0u;
  return n;
}

const uint64_t kSeeds[] = {9001, 9002, 9003, 9004, 9005};

std::string held_out(const char* name) { return std::string(PROBE_REPO_DIR) + "/tests/data/wellpath/" + name; }

TEST(WellpathHeldOut, OutsideTheTrainingHeadingsTheLocalLevelStandsDown) {
  const std::string path = held_out("field65_heading120.toml");
  double anfis = 0.0, global = 0.0, everywhere = 0.0, mcm = 0.0;
  for (uint64_t seed : kSeeds) {
    const probe_eval::EvalResult r = run(path, seed);
    const probe_eval::WellpathResult& w = r.wellpath;
    ASSERT_TRUE(w.applies);
    ASSERT_EQ(w.stations.size(), 65u);
    ASSERT_TRUE(w.anfis.rms_m && w.anfis_no_local.rms_m && w.mcm.rms_m);
    EXPECT_EQ(r.nan_outputs, 0u);
    // Every station is in the gap, for both units: flagged, and the path is
    // the global level's (the same stations, the same weights).
    ASSERT_EQ(w.anfis_flags.size(), 65u);
    EXPECT_EQ(stood_down(w, fusion::kWpLocalOutsideA), 65u) << "seed " << seed;
    EXPECT_EQ(stood_down(w, fusion::kWpLocalOutsideB), 65u) << "seed " << seed;
    EXPECT_NEAR(*w.anfis.rms_m, *w.anfis_no_local.rms_m, 1e-9) << "seed " << seed;
    // The failure the stand-down removes: used everywhere, the local
    // models' extrapolation makes this path 2-10x worse than the global
    // level alone (measured 0.144-0.205 m against 0.016-0.071 m).
    const double ev = everywhere_rms_m(w);
    EXPECT_GT(ev, 1.5 * *w.anfis_no_local.rms_m) << "seed " << seed;
    // The global level still hands the magnet stations to IMU B.
    EXPECT_LT(*w.anfis.rms_m, 0.1 * *w.mcm.rms_m) << "seed " << seed;
    anfis += *w.anfis.rms_m;
    global += *w.anfis_no_local.rms_m;
    everywhere += ev;
    mcm += *w.mcm.rms_m;
  }
  const double n = 5.0;
  RecordProperty("anfis_rms_mean_m", std::to_string(anfis / n));
  RecordProperty("anfis_no_local_rms_mean_m", std::to_string(global / n));
  RecordProperty("anfis_everywhere_rms_mean_m", std::to_string(everywhere / n));
  RecordProperty("mcm_rms_mean_m", std::to_string(mcm / n));
  // Measured means: mcm 1.170, global alone 0.042, local everywhere 0.174,
  // with the stand-down 0.042 m.
  EXPECT_LE(anfis / n, global / n + 0.005);
  EXPECT_LT(anfis / n, 0.06);
  EXPECT_GT(everywhere / n, 0.12);
}

TEST(WellpathHeldOut, LeavingTheTrainingHeadingsTheLocalLevelHelpsOnlyWhereItWasTaught) {
  const std::string path = held_out("field65_turn60.toml");
  double anfis = 0.0, global = 0.0, everywhere = 0.0;
  for (uint64_t seed : kSeeds) {
    const probe_eval::EvalResult r = run(path, seed);
    const probe_eval::WellpathResult& w = r.wellpath;
    ASSERT_TRUE(w.applies);
    ASSERT_EQ(w.stations.size(), 65u);
    ASSERT_TRUE(w.anfis.rms_m && w.anfis_no_local.rms_m);
    EXPECT_EQ(r.nan_outputs, 0u);
    // The heading passes 80 deg a third of the way along: IMU B (never
    // disturbed) is inside up to there and outside after (measured 40 of
    // 65 stations outside).
    ASSERT_EQ(w.anfis_flags.size(), 65u);
    for (size_t k = 0; k < 20; ++k) {
      EXPECT_EQ(w.anfis_flags[k] & fusion::kWpLocalOutsideB, 0u) << "seed " << seed << " station " << k;
    }
    for (size_t k = 28; k < 65; ++k) {
      EXPECT_NE(w.anfis_flags[k] & fusion::kWpLocalOutsideB, 0u) << "seed " << seed << " station " << k;
    }
    // Per seed no worse than the global level alone (measured: equal to
    // 0.001 m on 9004, 0.023-0.055 m better on the others).
    EXPECT_LE(*w.anfis.rms_m, *w.anfis_no_local.rms_m + 0.005) << "seed " << seed;
    anfis += *w.anfis.rms_m;
    global += *w.anfis_no_local.rms_m;
    everywhere += everywhere_rms_m(w);
  }
  const double n = 5.0;
  RecordProperty("anfis_rms_mean_m", std::to_string(anfis / n));
  RecordProperty("anfis_no_local_rms_mean_m", std::to_string(global / n));
  RecordProperty("anfis_everywhere_rms_mean_m", std::to_string(everywhere / n));
  // Measured means: global alone 0.065, local everywhere 0.079, with the
  // stand-down 0.030 m: the taught third keeps the local level's gain, the
  // rest loses the extrapolation.
  EXPECT_LT(anfis / n, 0.7 * global / n);
  EXPECT_LT(anfis / n, 0.7 * everywhere / n);
}

}  // namespace
