// The geometry is configuration: case1 on an arm that is not the rig's
// (tests/tools/probe-eval/data/case1_long_arm.toml: IMU A at 0.25 m, IMU B at 1.45 m,
// D = 1.2 m), through the whole chain as probe-eval runs it, on held-out
// seeds 7101-7103 (used for no tuning or training). With the scenario's
// geometry the SLF keeps case1's accuracy (case1 itself on the same seed is
// the reference) and the DAD-KF finds the arm's radii; with the rig's (0.4 /
// 1.0 m) what the geometry drives - the dual-accelerometer term (eq 4.1.3),
// the acceleration correction's prediction (eq 3.3.20) and the DAD-KF (eq
// 5.1.13, 5.1.22) - is measurably off, so the setting is what the fusion uses.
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

const std::string kLongArm = PROBE_REPO_DIR "/tests/tools/probe-eval/data/case1_long_arm.toml";

// What the geometry drives, per run.
struct GeometryRun {
  double slf_rms_deg = 1e9, slf_max_deg = 1e9;
  // probe-eval's DAD-KFs (md and accelerometer radius): worst NED axis of A
  // and B, and the radii at the end. probe-eval scores them only where the
  // truth starts at rho_A u, which the wrong geometry does not.
  double md_pos_rms_m = 1e9, acc_pos_rms_m = 1e9;
  float md_rho_a_m = NAN, md_rho_b_m = NAN, acc_rho_a_m = NAN, acc_rho_b_m = NAN;
  // The loop's own DAD-KF (md mode) against the truth, every valid tick.
  double loop_pos_rms_m = 1e9;
  float loop_rho_a_m = NAN, loop_rho_b_m = NAN;
  // The dual-acc centripetal term (eq 4.1.3, divided by D) against the
  // gyros' w_perp^2: the least-squares ratio, 1 on the right geometry.
  double centripetal_ratio = 0.0;
  // The correction's Err1 along the arm (eq 3.3.20, D k / g predicted), RMS
  // while the arm turns faster than 5 deg/s (both away from the hits).
  double err1_x_rms_g = 0.0;
  uint16_t adjusted = 0;
};

double worst(const probe_eval::PositionScore& s) {
  double w = 0.0;
  for (const auto& v : {s.a, s.b}) {
    if (!v) return 1e9;
    for (double x : *v) w = std::fmax(w, x);
  }
  return w;
}

GeometryRun run(const std::string& scenario, uint64_t seed, const fusion::Geometry& geometry,
                const std::vector<uint8_t>& blob) {
  const auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario(scenario));
  probe::sim::Simulator sim(sc, seed);
  std::vector<probe::SampleRow> samples(sim.tick_count());
  std::vector<probe::TruthRow> truth(sim.tick_count());
  for (size_t k = 0; k < samples.size(); ++k) sim.step(samples[k], truth[k]);
  firmware::LoopSettings loop;
  loop.mounting = fusion::Mounting::kRig;
  loop.orientation.geometry = geometry;
  GeometryRun g;
  double cw = 0.0, ww = 0.0, e1 = 0.0, pos = 0.0;
  size_t n_rot = 0, n_pos = 0;
  const probe_eval::TickObserver observe = [&](const firmware::Tick& t, const probe::TruthRow* tr) {
    if (!t.fused || tr == nullptr) return;
    const fusion::AccCorrectionOutput& co = t.orientation.acc_correction;
    const double w = static_cast<double>(co.gyro_perp_rate_dps) * M_PI / 180.0;
    // Away from the hits (13.6-14.4 s, ringing for ~0.5 s), whose
    // accelerations are no rotation.
    const bool hits = tr->t_s > 13.5 && tr->t_s < 15.0;
    if (!hits && co.features_valid && co.gyro_perp_rate_dps > 5.0f) {
      const double w2 = w * w;
      cw += static_cast<double>(t.orientation.dual_acc.centripetal_radps2) * w2;
      ww += w2 * w2;
      e1 += static_cast<double>(co.err1_g[0]) * static_cast<double>(co.err1_g[0]);
      ++n_rot;
    }
    const fusion::DadKfOutput& d = t.dadkf;
    if (d.valid && tr->have_position[0] && tr->have_position[1]) {
      for (size_t j = 0; j < 3; ++j) {
        const double ea = static_cast<double>(d.pos_a_ned_m[j]) - tr->a_ned_m[j];
        const double eb = static_cast<double>(d.pos_b_ned_m[j]) - tr->b_ned_m[j];
        pos += ea * ea + eb * eb;
      }
      ++n_pos;
      g.loop_rho_a_m = d.rho_a_m;
      g.loop_rho_b_m = d.rho_b_m;
    }
  };
  probe_eval::EvalResult r;
  std::string err;
  EXPECT_TRUE(probe_eval::evaluate(samples, truth, r, err, nullptr, &blob, observe, loop)) << err;
  const auto& slf = r.azimuth[key("slf")];
  g.slf_rms_deg = slf.rms.value_or(1e9);
  g.slf_max_deg = slf.max_abs.value_or(1e9);
  g.md_pos_rms_m = worst(r.position.dadkf_md);
  g.acc_pos_rms_m = worst(r.position.dadkf_acc);
  g.md_rho_a_m = r.position.dadkf_md.rho_a_m;
  g.md_rho_b_m = r.position.dadkf_md.rho_b_m;
  g.acc_rho_a_m = r.position.dadkf_acc.rho_a_m;
  g.acc_rho_b_m = r.position.dadkf_acc.rho_b_m;
  g.centripetal_ratio = ww > 0.0 ? cw / ww : 0.0;
  g.err1_x_rms_g = n_rot ? std::sqrt(e1 / static_cast<double>(n_rot)) : 1e9;
  g.loop_pos_rms_m = n_pos ? std::sqrt(pos / static_cast<double>(6 * n_pos)) : 1e9;
  g.adjusted = r.report.settings_adjusted;
  return g;
}

void print(const char* what, uint64_t seed, const GeometryRun& g) {
  std::printf("seed %llu %s: slf %.3f/%.3f deg (RMS/max); centripetal/w^2 %.3f, Err1_x %.4f g RMS; loop DAD-KF "
              "%.4f m rho %.3f/%.3f; dadkf_md %.4f m rho %.3f/%.3f, dadkf_acc %.4f m rho %.3f/%.3f\n",
              static_cast<unsigned long long>(seed), what, g.slf_rms_deg, g.slf_max_deg, g.centripetal_ratio,
              g.err1_x_rms_g, g.loop_pos_rms_m, static_cast<double>(g.loop_rho_a_m),
              static_cast<double>(g.loop_rho_b_m), g.md_pos_rms_m, static_cast<double>(g.md_rho_a_m),
              static_cast<double>(g.md_rho_b_m), g.acc_pos_rms_m, static_cast<double>(g.acc_rho_a_m),
              static_cast<double>(g.acc_rho_b_m));
}

TEST(EvalGeometry, LongArmKeepsCase1AccuracyAndTheRigGeometryIsOff) {
  std::vector<uint8_t> blob;
  std::string err;
  ASSERT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  const auto sc = probe::sim::load_scenario_file(kLongArm);
  ASSERT_EQ(sc.rig.rho_a_m, 0.25);
  ASSERT_EQ(sc.rig.rho_b_m, 1.45);
  const fusion::Geometry arm{0.25f, 1.45f}, rig{};
  for (uint64_t seed = 7101; seed <= 7103; ++seed) {
    const GeometryRun ref = run("case1", seed, rig, blob);
    const GeometryRun right = run(kLongArm, seed, arm, blob), wrong = run(kLongArm, seed, rig, blob);
    print("case1, rig 0.40/1.00", seed, ref);
    print("long arm, 0.25/1.45", seed, right);
    print("long arm, rig 0.40/1.00", seed, wrong);
    EXPECT_EQ(right.adjusted, 0) << seed;
    // The SLF on the long arm within 0.05 deg RMS of case1's on the same
    // seed (case1's golden, seed 1001: 0.159 deg RMS, 0.77 max; the thesis's
    // goal 0.26 RMS, 0.98 max), and its max within 0.1 deg of case1's.
    EXPECT_LE(right.slf_rms_deg, ref.slf_rms_deg + 0.05) << seed;
    EXPECT_LE(right.slf_rms_deg, 0.26) << seed;
    EXPECT_LE(right.slf_max_deg, ref.slf_max_deg + 0.1) << seed;
    // The DAD-KF finds the arm: md radii (eq 5.1.7) and the dual-acc radius
    // (eq 5.1.9, which scales with D) near 0.25 / 1.45 m.
    EXPECT_NEAR(right.md_rho_a_m, 0.25f, 0.01f) << seed;
    EXPECT_NEAR(right.md_rho_b_m, 1.45f, 0.01f) << seed;
    EXPECT_NEAR(right.acc_rho_a_m, 0.25f, 0.03f) << seed;
    EXPECT_NEAR(right.acc_rho_b_m, 1.45f, 0.03f) << seed;
    EXPECT_LE(right.md_pos_rms_m, 0.01) << seed;
    EXPECT_LE(right.acc_pos_rms_m, 0.05) << seed;
    // The rig's geometry on this arm: the dual-acc centripetal term is off by
    // D's ratio 1.2 / 0.6, the correction's prediction D k / g leaves half
    // the difference in Err1 (1.4-1.5 times its RMS along the arm, where
    // noise dominates), and the loop's DAD-KF starts both IMUs at the wrong
    // radii and holds them -D u = 0.6 m apart (23 cm RMS against 2 mm).
    EXPECT_NEAR(right.centripetal_ratio, 1.0, 0.1) << seed;
    EXPECT_NEAR(wrong.centripetal_ratio, 2.0, 0.2) << seed;
    EXPECT_GT(wrong.err1_x_rms_g, 1.3 * right.err1_x_rms_g) << seed;
    EXPECT_LE(right.loop_pos_rms_m, 0.01) << seed;
    EXPECT_GT(wrong.loop_pos_rms_m, 10.0 * right.loop_pos_rms_m) << seed;
  }
}

}  // namespace
