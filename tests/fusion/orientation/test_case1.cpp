// Thesis §4.1.3 first case study (Table 4.1.1) with probe-sim's default
// noise, seeds 9001-9005 (not the demo's 1001, not a training seed).
//
// The magnetometers get the simulator's KNOWN per-unit calibration (hard and
// soft iron from the run's resolved parameters), applied here in the test
// only: uncalibrated, the 38 mgauss hard iron against the 161 mgauss
// horizontal field puts mag_a ~13 deg off, and fusion/calibration is another
// module. Gyro and accelerometer errors are left as simulated (the core takes
// the turn-on gyro bias from the rest window).
#include <gtest/gtest.h>

#include <cmath>

#include "fusion/orientation.hpp"
#include "helpers.hpp"

using namespace fusion;

namespace {
struct Case1Result {
  orient_test::ErrStats az[kAzimuthSourceCount], kf[2], inc[2];
  double mag_b_magnet_max = 0.0;  // during 13-16 s and 43-46 s
  double kf_a_pre_shock_max = 0.0, kf_a_post_shock_max = 0.0;  // [5, 13.5) and [13.5, 25)
  double kf_b_magnet_max = 0.0, kf_a_magnet_max = 0.0;      // both magnet windows
  double kf_b_magnet2_max = 0.0, kf_a_magnet2_max = 0.0;    // 43-46 s (no shocks then)
  double gyro_pre[2] = {0, 0}, gyro_post[2] = {0, 0};  // mean |err| over [5, 13) and [20, 40)
  size_t n_pre = 0, n_post = 0;
};

bool in_magnet(double t) { return (t >= 13.0 && t <= 16.0) || (t >= 43.0 && t <= 46.0); }

Case1Result run_case1(uint64_t seed, float kf_q_scale) {
  probe::sim::Simulator sim(probe::sim::load_scenario_file(probe::sim::find_scenario("case1")), seed);
  const orient_test::MagCal ca = orient_test::MagCal::from(sim.resolved(), 0);
  const orient_test::MagCal cb = orient_test::MagCal::from(sim.resolved(), 1);
  OrientationCore core;
  OrientationCore::Settings st;
  st.kf_q_scale = kf_q_scale;
  st.field_tc_s = 0.0f;  // the thesis's sources: the raw magnetometer of each tick
  // and a gyro source whose heading is the gyro's alone (the rests would
  // otherwise hold it near the confirmed magnetometers: the drift after the
  // shocks that this test shows is the thesis's failure mode).
  st.rest_heading_mag_agree_deg = 0.0f;
  core.init(st);
  Case1Result r;
  probe::SampleRow row;
  probe::TruthRow truth;
  while (!sim.done()) {
    sim.step(row, truth);
    core.update(orient_test::to_input(row.a, &ca), orient_test::to_input(row.b, &cb));
    const OrientationOutput& o = core.output();
    if (o.tick <= core.settings().init_samples) continue;  // rest window: sources initialising
    const double t = truth.t_s;
    for (std::size_t i = 0; i < kAzimuthSourceCount; ++i)
      r.az[i].add(orient_test::circ_err(o.azimuth[i].azimuth_deg, truth.azimuth_deg));
    const double ka = orient_test::circ_err(o.kf_a.azimuth_deg, truth.azimuth_deg);
    const double kb = orient_test::circ_err(o.kf_b.azimuth_deg, truth.azimuth_deg);
    r.kf[0].add(ka);
    r.kf[1].add(kb);
    r.inc[0].add(static_cast<double>(o.inclination[0].inclination_deg) - truth.inclination_deg);
    r.inc[1].add(static_cast<double>(o.inclination[1].inclination_deg) - truth.inclination_deg);
    if (in_magnet(t)) {
      r.mag_b_magnet_max = std::fmax(r.mag_b_magnet_max,
                                     std::fabs(orient_test::circ_err(o[AzimuthSource::mag_b].azimuth_deg, truth.azimuth_deg)));
      r.kf_b_magnet_max = std::fmax(r.kf_b_magnet_max, std::fabs(kb));
      r.kf_a_magnet_max = std::fmax(r.kf_a_magnet_max, std::fabs(ka));
      if (t >= 43.0) {
        r.kf_b_magnet2_max = std::fmax(r.kf_b_magnet2_max, std::fabs(kb));
        r.kf_a_magnet2_max = std::fmax(r.kf_a_magnet2_max, std::fabs(ka));
      }
    }
    if (t >= 5.0 && t < 13.5) r.kf_a_pre_shock_max = std::fmax(r.kf_a_pre_shock_max, std::fabs(ka));
    if (t >= 13.5 && t < 25.0) r.kf_a_post_shock_max = std::fmax(r.kf_a_post_shock_max, std::fabs(ka));
    const double ga = std::fabs(orient_test::circ_err(o[AzimuthSource::gyro_a].azimuth_deg, truth.azimuth_deg));
    const double gb = std::fabs(orient_test::circ_err(o[AzimuthSource::gyro_b].azimuth_deg, truth.azimuth_deg));
    if (t >= 5.0 && t < 13.0) {
      r.gyro_pre[0] += ga;
      r.gyro_pre[1] += gb;
      ++r.n_pre;
    }
    if (t >= 20.0 && t < 40.0) {
      r.gyro_post[0] += ga;
      r.gyro_post[1] += gb;
      ++r.n_post;
    }
  }
  for (int u = 0; u < 2; ++u) {
    r.gyro_pre[u] /= static_cast<double>(r.n_pre);
    r.gyro_post[u] /= static_cast<double>(r.n_post);
  }
  return r;
}

void print(uint64_t seed, const char* what, const Case1Result& r) {
  std::printf("  seed %llu %s RMS/max:", static_cast<unsigned long long>(seed), what);
  for (std::size_t i = 0; i < kAzimuthSourceCount; ++i)
    std::printf(" %s %.2f/%.1f", name(static_cast<AzimuthSource>(i)), r.az[i].rms(), r.az[i].max_abs);
  std::printf(" | kf_a %.2f/%.1f kf_b %.2f/%.1f | incl acc_a %.3f/%.2f acc_b %.3f/%.2f\n", r.kf[0].rms(),
              r.kf[0].max_abs, r.kf[1].rms(), r.kf[1].max_abs, r.inc[0].rms(), r.inc[0].max_abs, r.inc[1].rms(),
              r.inc[1].max_abs);
  std::printf("    mag_b max in magnet %.1f | kf max in magnet A %.1f B %.1f (43-46 s: A %.1f B %.1f) | kf_a max "
              "5-13.5 s %.2f, 13.5-25 s %.2f | gyro mean |err| 5-13 s A %.2f B %.2f -> 20-40 s A %.2f B %.2f\n",
              r.mag_b_magnet_max, r.kf_a_magnet_max, r.kf_b_magnet_max, r.kf_a_magnet2_max, r.kf_b_magnet2_max,
              r.kf_a_pre_shock_max, r.kf_a_post_shock_max, r.gyro_pre[0], r.gyro_pre[1], r.gyro_post[0],
              r.gyro_post[1]);
}
}  // namespace

TEST(Case1, BaselineSourcesAndKfFailureModes) {
  double mag_a_rms_sum = 0.0, kf_max[2] = {0, 0}, kf12_max[2] = {0, 0};
  std::printf("[case1 noise] errors after the 1000-tick rest window (t > 4.88 s), deg; "
              "thesis: KF AME 11 (Fig 4.1.11) and 47 (Fig 4.1.12), SLF AME 0.98\n");
  for (uint64_t seed = 9001; seed <= 9005; ++seed) {
    // Fig 4.1.11: the baseline KF, Q and R from the first 1000 samples.
    const Case1Result r = run_case1(seed, 1.0f);
    print(seed, "Fig 4.1.11 KF", r);
    mag_a_rms_sum += r.az[0].rms();
    kf_max[0] = std::fmax(kf_max[0], r.kf[0].max_abs);
    kf_max[1] = std::fmax(kf_max[1], r.kf[1].max_abs);
    // The undisturbed magnetometer stays at the noise level.
    EXPECT_LE(r.az[0].rms(), 1.5) << seed;
    // The disturbed one is far off during the magnet.
    EXPECT_GT(r.mag_b_magnet_max, 20.0) << seed;
    // Gyro azimuths drift after the shocks (13.6-14.4 s).
    EXPECT_GT(r.gyro_post[0] - r.gyro_pre[0], 2.0) << seed;
    EXPECT_GT(r.gyro_post[1] - r.gyro_pre[1], 1.0) << seed;
    // The KF trusts the gyro (constant Q from rest) and drifts after the shocks ...
    EXPECT_GT(r.kf_a_post_shock_max, r.kf_a_pre_shock_max + 3.0) << seed;
    // ... and the unknown magnet (not in R) drags KF_B off, not KF_A.
    EXPECT_GT(r.kf_b_magnet2_max, r.kf_a_magnet2_max + 3.0) << seed;

    // Fig 4.1.12: the thesis "put the gyroscope error [of the shocks] into Q":
    // with a larger Q the KF follows its magnetometer, so KF_A rides through
    // the shocks and KF_B follows the magnet.
    const Case1Result q = run_case1(seed, 1000.0f);
    print(seed, "Fig 4.1.12 KF (Q x 1000)", q);
    kf12_max[0] = std::fmax(kf12_max[0], q.kf[0].max_abs);
    kf12_max[1] = std::fmax(kf12_max[1], q.kf[1].max_abs);
    EXPECT_LT(q.kf_a_post_shock_max, r.kf_a_post_shock_max) << seed;
    EXPECT_GT(q.kf_b_magnet_max, 20.0) << seed;
    EXPECT_GT(q.kf_b_magnet_max, r.kf_b_magnet_max) << seed;
  }
  std::printf("  mean mag_a RMS over the 5 seeds: %.3f deg; KF AME (max |err|) Fig 4.1.11 setup: kf_a %.1f kf_b %.1f "
              "(thesis 11); Fig 4.1.12 setup: kf_a %.1f kf_b %.1f (thesis 47)\n",
              mag_a_rms_sum / 5.0, kf_max[0], kf_max[1], kf12_max[0], kf12_max[1]);
}
