// probe-eval's "wellpath" on field65 (thesis §5.2.4, Fig 5.2.9-5.2.10) on
// seeds 9001-9005, which trained nothing (scripts/train-models.sh trains on
// 201-210): the two-level ANFIS beats the spline without the magnetic
// disturbances (Fig 5.2.10's red dashed line: IMU B's stations) and is far
// below the spline on the disturbed IMU A. Its headings (40-65 deg) are
// inside the local models' training coverage: the local level stands down
// only where a magnet turns IMU A's azimuth out of it, and keeps its gain
// over the global level alone. A rig run keeps the keys null.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fw_host/run.hpp"
#include "probe_eval/eval.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"
#include "test_common/sim_run.hpp"

namespace {

probe_eval::EvalResult run(const std::string& scenario, uint64_t seed) {
  const test_common::SimRun sim = test_common::simulate(scenario, seed);
  probe_eval::EvalResult r;
  std::string err;
  EXPECT_TRUE(probe_eval::evaluate(sim.samples, sim.truth, r, err, nullptr, &sim.calibration_blob)) << err;
  return r;
}

TEST(WellpathField65, TwoLevelAnfisBeatsTheUndisturbedSpline) {
  double anfis = 0.0, undisturbed = 0.0, spline = 0.0, anfis_max = 0.0, undisturbed_max = 0.0, global = 0.0;
  const uint64_t seeds[] = {9001, 9002, 9003, 9004, 9005};
  for (uint64_t seed : seeds) {
    const probe_eval::EvalResult r = run("field65", seed);
    const probe_eval::WellpathResult& w = r.wellpath;
    ASSERT_TRUE(w.applies);
    EXPECT_EQ(w.stations.size(), 65u);
    ASSERT_TRUE(w.anfis.rms_m && w.spline.rms_m && w.spline_undisturbed.rms_m && w.mcm.rms_m && w.anfis_no_local.rms_m);
    EXPECT_EQ(r.nan_outputs, 0u);
    // Per seed: the magnets ruin IMU A's spline; the two-level filter is far below it.
    EXPECT_LT(*w.anfis.rms_m, 0.25 * *w.spline.rms_m) << "seed " << seed;
    EXPECT_LT(*w.anfis.max_m, 0.25 * *w.spline.max_m) << "seed " << seed;
    // The magnet stations (10, 30, 50) go to IMU B.
    ASSERT_EQ(w.anfis_weight_a.size(), w.stations.size());
    for (size_t k : {10u, 30u, 50u}) EXPECT_LT(w.anfis_weight_a[k], 0.2f) << "seed " << seed << " station " << k;
    // Inside the training headings the local level works at every station
    // but where a magnet turns IMU A's azimuth out of them (station 10,
    // measured; A has no weight there), and the path is the one the local
    // models give without the coverage test to 0.01 mm (measured 2-7 um).
    ASSERT_EQ(w.anfis_flags.size(), w.stations.size());
    for (size_t k = 0; k < w.anfis_flags.size(); ++k) {
      EXPECT_EQ(w.anfis_flags[k] & fusion::kWpLocalOutsideB, 0u) << "seed " << seed << " station " << k;
      if (k != 10 && k != 30 && k != 50) {
        EXPECT_EQ(w.anfis_flags[k] & fusion::kWpLocalOutsideA, 0u) << "seed " << seed << " station " << k;
      }
    }
    std::vector<fusion::wellpath::Position> everywhere;
    ASSERT_TRUE(probe_eval::run_two_level(w.stations, true, everywhere, nullptr, nullptr, false));
    EXPECT_NEAR(*probe_eval::horizontal_score(everywhere, w.stations).rms_m, *w.anfis.rms_m, 1e-5)
        << "seed " << seed;
    global += *w.anfis_no_local.rms_m;
    anfis += *w.anfis.rms_m;
    undisturbed += *w.spline_undisturbed.rms_m;
    spline += *w.spline.rms_m;
    anfis_max += *w.anfis.max_m;
    undisturbed_max += *w.spline_undisturbed.max_m;
  }
  const double n = 5.0;
  RecordProperty("anfis_rms_mean_m", std::to_string(anfis / n));
  RecordProperty("spline_undisturbed_rms_mean_m", std::to_string(undisturbed / n));
  RecordProperty("spline_rms_mean_m", std::to_string(spline / n));
  RecordProperty("anfis_no_local_rms_mean_m", std::to_string(global / n));
  // The local level's gain over the global level alone.
  EXPECT_LT(anfis / n, 0.9 * global / n);
  // Fig 5.2.10: below the spline without the azimuth deviation.
  EXPECT_LT(anfis / n, undisturbed / n);
  EXPECT_LT(anfis_max / n, undisturbed_max / n);
  EXPECT_LT(anfis / n, 0.1 * spline / n);
}

TEST(WellpathField65, RigScenarioKeepsWellpathNull) {
  const probe_eval::EvalResult r = run("case1", 9001);
  EXPECT_FALSE(r.wellpath.applies);
  const std::string j = probe_eval::to_json(r);
  EXPECT_NE(j.find("\"wellpath\":{\"horizontal_rms_m\":{\"mcm\":null,\"spline\":null,\"anfis\":null"),
            std::string::npos)
      << j;
  EXPECT_NE(j.find("\"anfis_local_outside\":{\"a\":null,\"b\":null}}"), std::string::npos) << j;
}

}  // namespace
