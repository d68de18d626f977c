// The SLF's and SL-KF's accuracy claims through the whole chain (simulated chips →
// driver → firmware loop with the committed calibration → sources → SLF →
// SL-KF), as probe-eval scores them, averaged over seeds 9001-9005: seeds the
// models were not trained on (scripts/train-models.sh trains on 101-103 and
// 201-202), and verify1/verify2 never trained on at all.
//
// Where we reach the thesis's number the test asserts the thesis's number;
// where we do not (case1, see fusion/README.md "SLF and SL-KF, measured"),
// it asserts what we measured with a margin, so a regression still fails,
// and the README says why the gap is there.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "fw_host/run.hpp"
#include "probe_eval/eval.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"
#include "fusion/angles.hpp"
#include "fusion/slkf.hpp"

namespace {

size_t key(const char* name) {
  for (size_t k = 0; k < probe_eval::kAzimuthKeys.size(); ++k) {
    if (std::string(probe_eval::kAzimuthKeys[k]) == name) return k;
  }
  ADD_FAILURE() << name;
  return 0;
}

struct Mean {
  double slf_rms = 0, slf_max = 0, slkf_rms = 0, slkf_max = 0, kf_a = 0, kf_b = 0, slkf_inc = 0, acc_a_inc = 0;
  uint64_t nan = 0;
  size_t min_valid = ~size_t{0};
  size_t ticks = 0;
};

Mean run(const char* scenario) {
  std::vector<uint8_t> blob;
  std::string err;
  EXPECT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  Mean m;
  const int n = 5;
  for (uint64_t seed = 9001; seed < 9001 + n; ++seed) {
    const auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario(scenario));
    probe::sim::Simulator sim(sc, seed);
    std::vector<probe::SampleRow> samples(sim.tick_count());
    std::vector<probe::TruthRow> truth(sim.tick_count());
    for (size_t k = 0; k < samples.size(); ++k) sim.step(samples[k], truth[k]);
    probe_eval::EvalResult r;
    EXPECT_TRUE(probe_eval::evaluate(samples, truth, r, err, nullptr, &blob)) << err;
    const auto& slf = r.azimuth[key("slf")];
    const auto& slkf = r.azimuth[key("slkf")];
    if (!slf.rms || !slkf.rms || !r.azimuth[key("kf_a")].rms || !r.azimuth[key("kf_b")].rms ||
        !r.inclination[2].rms || !r.inclination[0].rms) {
      ADD_FAILURE() << scenario << " seed " << seed << ": an estimate was never valid";
      return m;
    }
    m.slf_rms += *slf.rms / n;
    m.slf_max += *slf.max_abs / n;
    m.slkf_rms += *slkf.rms / n;
    m.slkf_max += *slkf.max_abs / n;
    m.kf_a += *r.azimuth[key("kf_a")].rms / n;
    m.kf_b += *r.azimuth[key("kf_b")].rms / n;
    m.slkf_inc += *r.inclination[2].rms / n;
    m.acc_a_inc += *r.inclination[0].rms / n;
    m.nan += r.nan_outputs;
    m.min_valid = std::min({m.min_valid, slf.valid_ticks, slkf.valid_ticks});
    m.ticks = r.ticks;
  }
  std::printf("%-8s SLF rms %.3f max %.3f | SL-KF rms %.3f max %.3f | kf_a %.3f kf_b %.3f | incl SL-KF %.3f acc_a %.3f\n",
              scenario, m.slf_rms, m.slf_max, m.slkf_rms, m.slkf_max, m.kf_a, m.kf_b, m.slkf_inc, m.acc_a_inc);
  EXPECT_EQ(m.nan, 0u);
  EXPECT_GE(m.min_valid, m.ticks - 1) << "SLF / SL-KF valid on every tick after the first";
  return m;
}

TEST(SlfScenarios, Case1OneMagnetometerDisturbedAndShocks) {
  const Mean m = run("case1");
  // Both beat the baseline KFs (thesis: AME 11 and 47 deg).
  EXPECT_LT(m.slf_rms, m.kf_b);
  EXPECT_LT(m.slkf_rms, m.kf_a);
  EXPECT_LT(m.slkf_rms, m.kf_b);
  EXPECT_LT(m.slkf_max, 0.5 * m.kf_b * 4.0);
  // The thesis's 0.26 deg RMS for both and 0.98 deg max for the SLF (§4.1.3;
  // measured SLF 0.114 / max 0.83, SL-KF 0.114; the largest errors are the
  // first tick of seeds 9002 and 9005, one magnetometer reading each),
  // and the SLF beats kf_a (0.167).
  EXPECT_LE(m.slkf_rms, 0.26);
  EXPECT_LE(m.slf_rms, 0.26);
  EXPECT_LT(m.slf_rms, m.kf_a);
  EXPECT_LE(m.slf_max, 0.98);
  // Inclination: SL-KF at least as good as the better accelerometer.
  EXPECT_LT(m.slkf_inc, m.acc_a_inc * 1.05);
}

TEST(SlfScenarios, Case2AllSensorsDisturbed) {
  const Mean m = run("case2");
  // §4.2.2 has the SL-KF 56 % below the SLF. Not met: the SLF itself is as
  // low as the SL-KF (measured 0.112 and 0.115 deg), and what is left of its
  // error is low-frequency, which no filter on the SLF's own rate and angle
  // removes (fusion/README.md). Regression bounds:
  EXPECT_LT(m.slf_rms, 0.2);
  EXPECT_LT(m.slkf_rms, 0.2);
  EXPECT_LT(m.slf_rms, m.kf_b);
}

TEST(SlfScenarios, Verify1Untrained) {
  const Mean m = run("verify1");
  EXPECT_LE(m.slf_rms, 2.23);       // §4.1.4
  EXPECT_LE(m.slkf_rms, m.slf_rms); // §4.2.3: "as well as SLF"
}

TEST(SlfScenarios, Verify2Untrained) {
  const Mean m = run("verify2");
  EXPECT_LE(m.slf_rms, 2.84);  // §4.1.4
  // §4.2.3 claims SL-KF 45 % below SLF here. Not met: the SLF is at 0.52 deg
  // (measured) and the SL-KF follows it (0.54), trusting IMU A's
  // magnetometer, which the magnet 0.9 m away turns by 1-2 deg with no field
  // anomaly to show it (fusion/README.md).
  // Regression bounds until that is solved:
  EXPECT_LE(m.slkf_rms, 1.15 * m.slf_rms);
  EXPECT_LT(m.slkf_rms, 0.7);
}

// The SL-KF must not amplify rounding: R's model reads the filter's own
// innovation, and without the hold on R (SlKf::Settings::r_release_s) 2e-5
// deg of noise on the SLF azimuth moves the SL-KF azimuth by 0.19 deg on
// case1 (and the M4 build parts from the host's by 0.4 deg). Seed 9006 is
// not trained on.
TEST(SlfScenarios, SlkfDoesNotAmplifyRoundingOfItsInputs) {
  std::vector<uint8_t> blob;
  std::string err;
  ASSERT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  const auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario("case1"));
  probe::sim::Simulator sim(sc, 9006);
  std::vector<probe::SampleRow> samples(sim.tick_count());
  std::vector<probe::TruthRow> truth(sim.tick_count());
  for (size_t k = 0; k < samples.size(); ++k) sim.step(samples[k], truth[k]);
  std::vector<fusion::SlfOutput> slf;
  probe_eval::EvalResult r;
  ASSERT_TRUE(probe_eval::evaluate(samples, truth, r, err, nullptr, &blob,
                                   [&](const firmware::Tick& t, const probe::TruthRow*) {
                                     if (t.fused) slf.push_back(t.slf);
                                   }))
      << err;
  ASSERT_GT(slf.size(), 10000u);
  fusion::SlKf a, b;
  ASSERT_EQ(a.init({}), fusion::SlKf::Status::kOk);
  ASSERT_EQ(b.init({}), fusion::SlKf::Status::kOk);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> noise(-1e-5f, 1e-5f);
  float worst = 0.0f;
  for (const fusion::SlfOutput& o : slf) {
    fusion::SlfOutput p = o;
    p.azimuth_deg = fusion::wrap360_deg(p.azimuth_deg + noise(rng));
    a.update(o);
    b.update(p);
    worst = std::fmax(worst, std::fabs(fusion::circular_diff_deg(a.output().azimuth.angle_deg,
                                                                 b.output().azimuth.angle_deg)));
  }
  std::printf("SL-KF azimuth moved by at most %.2g deg for 1e-5 deg of input noise\n", static_cast<double>(worst));
  EXPECT_LT(worst, 1e-3f);
}

}  // namespace
