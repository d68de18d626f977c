// Scenario accuracy of the lab-scale positions (thesis Table 5.1.1 / 5.1.2),
// measured through the whole chain as probe-eval runs it (simulated chips ->
// driver -> firmware loop with the simulated probe's calibration -> fusion ->
// probe_eval::PositionEval), on case1 and case2 with probe-sim's default
// noise, seeds 9001-9005 (not the demo seed 1001, not used for any training).
//
// Set POSITION_DIAG=DIR to write DIR/<scenario>_<seed>.csv per tick.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <span>

#include "fusion/calibration.hpp"
#include "fw_host/run.hpp"
#include "helpers.hpp"
#include "probe_eval/eval.hpp"
#include "probe_eval/position_eval.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace {

struct ChainRun {
  probe_eval::EvalResult result;
  double md_stretch_m_per_km = 0.0;
};

std::vector<uint8_t> sim_blob() {
  std::vector<uint8_t> blob;
  std::string err;
  EXPECT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  return blob;
}

ChainRun run(const std::string& scenario, uint64_t seed, double stretch_m_per_km = 0.0) {
  auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario(scenario));
  sc.md_stretch_m_per_km = stretch_m_per_km;
  probe::sim::Simulator sim(sc, seed);
  std::vector<probe::SampleRow> samples(sim.tick_count());
  std::vector<probe::TruthRow> truth(sim.tick_count());
  for (size_t k = 0; k < samples.size(); ++k) sim.step(samples[k], truth[k]);
  const std::vector<uint8_t> blob = sim_blob();
  ChainRun r;
  r.md_stretch_m_per_km = stretch_m_per_km;
  std::string err;
  std::FILE* diag = nullptr;
  if (const char* dir = std::getenv("POSITION_DIAG")) {
    diag = std::fopen((std::string(dir) + "/" + scenario + "_" + std::to_string(seed) + ".csv").c_str(), "w");
  }
  probe_eval::PositionEval mirror(&blob);
  probe_eval::TickObserver obs;
  if (diag != nullptr) {
    std::fprintf(diag,
                 "t_s,azi_true,inc_true,azi_fed,inc_fed,ta_n,ta_e,ta_d,tb_n,tb_e,tb_d,md_a_n,md_a_e,md_a_d,md_b_n,"
                 "md_b_e,md_b_d,pol_a_n,pol_a_e,pol_a_d,acc_a_n,acc_a_e,acc_a_d,acc_b_n,acc_b_e,acc_b_d,"
                 "rho_md,rho_acc,flags_md,flags_acc,eproc_n,eproc_e,eproc_d,qa\n");
    obs = [&](const firmware::Tick& tick, const probe::TruthRow* tr) {
      if (tr == nullptr) return;
      const size_t i = static_cast<size_t>(tr - truth.data());
      mirror.add(tick, samples[i], *tr);
      const float no_gyro[3] = {0.0f, 0.0f, 0.0f};
      const probe_eval::PositionAngles fed = probe_eval::position_angles(tick, no_gyro);
      const auto& m = mirror.dadkf_md().output();
      const auto& a = mirror.dadkf_acc().output();
      std::fprintf(diag,
                   "%.4f,%.3f,%.3f,%.3f,%.3f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,"
                   "%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%u,%u,%.6f,%.6f,%.6f,%.4g\n",
                   tr->t_s, tr->azimuth_deg, tr->inclination_deg, double(fed.azimuth_deg),
                   double(fed.inclination_deg), tr->a_ned_m[0], tr->a_ned_m[1], tr->a_ned_m[2],
                   tr->b_ned_m[0], tr->b_ned_m[1], tr->b_ned_m[2], double(m.pos_a_ned_m[0]),
                   double(m.pos_a_ned_m[1]), double(m.pos_a_ned_m[2]), double(m.pos_b_ned_m[0]),
                   double(m.pos_b_ned_m[1]), double(m.pos_b_ned_m[2]), double(m.polar_a_ned_m[0]),
                   double(m.polar_a_ned_m[1]), double(m.polar_a_ned_m[2]), double(a.pos_a_ned_m[0]),
                   double(a.pos_a_ned_m[1]), double(a.pos_a_ned_m[2]), double(a.pos_b_ned_m[0]),
                   double(a.pos_b_ned_m[1]), double(a.pos_b_ned_m[2]), double(m.rho_a_m), double(a.rho_a_m),
                   m.flags, a.flags, double(m.e_proc_m[0]), double(m.e_proc_m[1]), double(m.e_proc_m[2]),
                   double(m.q_accel_var_a));
    };
  }
  EXPECT_TRUE(probe_eval::evaluate(samples, truth, r.result, err, nullptr, &blob, obs)) << err;
  if (diag != nullptr) std::fclose(diag);
  return r;
}

using Axes = std::array<double, 3>;

Axes mean_axes(const std::vector<Axes>& v) {
  Axes m{};
  for (const Axes& a : v) {
    for (size_t j = 0; j < 3; ++j) m[j] += a[j] / static_cast<double>(v.size());
  }
  return m;
}

struct Collected {
  std::vector<Axes> md_a, md_b, acc_a, acc_b, di_a, di_b;
};

Collected collect(const std::string& scenario, double stretch = 0.0) {
  Collected c;
  for (uint64_t seed = 9001; seed <= 9005; ++seed) {
    const ChainRun r = run(scenario, seed, stretch);
    const probe_eval::PositionResult& p = r.result.position;
    EXPECT_EQ(r.result.nan_outputs, 0u) << seed;
    if (!p.dadkf_md.a || !p.dadkf_md.b || !p.dadkf_acc.a || !p.dadkf_acc.b || !p.double_integration.a ||
        !p.double_integration.b) {
      ADD_FAILURE() << "a position key is null, seed " << seed;
      continue;
    }
    c.md_a.push_back(*p.dadkf_md.a);
    c.md_b.push_back(*p.dadkf_md.b);
    c.acc_a.push_back(*p.dadkf_acc.a);
    c.acc_b.push_back(*p.dadkf_acc.b);
    c.di_a.push_back(*p.double_integration.a);
    c.di_b.push_back(*p.double_integration.b);
    std::printf("%s seed %llu (stretch %.1f m/km): md A %.4f %.4f %.4f B %.4f %.4f %.4f | acc A %.4f %.4f %.4f "
                "B %.4f %.4f %.4f | double int A %.2f %.2f %.2f B %.2f %.2f %.2f (RMS m)\n",
                scenario.c_str(), static_cast<unsigned long long>(seed), stretch, (*p.dadkf_md.a)[0],
                (*p.dadkf_md.a)[1], (*p.dadkf_md.a)[2], (*p.dadkf_md.b)[0], (*p.dadkf_md.b)[1], (*p.dadkf_md.b)[2],
                (*p.dadkf_acc.a)[0], (*p.dadkf_acc.a)[1], (*p.dadkf_acc.a)[2], (*p.dadkf_acc.b)[0],
                (*p.dadkf_acc.b)[1], (*p.dadkf_acc.b)[2], (*p.double_integration.a)[0],
                (*p.double_integration.a)[1], (*p.double_integration.a)[2], (*p.double_integration.b)[0],
                (*p.double_integration.b)[1], (*p.double_integration.b)[2]);
  }
  return c;
}

void print_mean(const char* what, const Axes& m, const Axes& thesis) {
  std::printf("  %-24s n %.4f e %.4f d %.4f m   (thesis x %.4f y %.4f z %.4f)\n", what, m[0], m[1], m[2], thesis[0],
              thesis[1], thesis[2]);
}

// Everything below: means over seeds 9001-9005 of the per-run RMS.
// The fused angle fed to the position filters is the reported attitude
// (probe_eval::position_angles: the SL-KF, kf_a until it has started), as
// the firmware loop feeds its DAD-KF. The polar measurement is rho u(angles),
// so the md-mode errors are rho times the angle errors (rho_A * 1 deg = 7 mm):
// the SL-KF's 1 deg during rotation 1 (hits, magnet) and its inclination's
// +0.16..0.33 deg at the vertical rests (a magnitude from noisy f_y, f_z is
// biased up; it shows as north at the vertical) are what is left.
// AccurateAnglesMeetTable511 shows the filter meets the table with accurate
// angles, the condition the thesis states for it.

TEST(PositionScenario, Case1AgainstTable511) {
  const Collected c = collect("case1");
  ASSERT_EQ(c.md_a.size(), 5u);
  const Axes md_a = mean_axes(c.md_a), md_b = mean_axes(c.md_b), acc_a = mean_axes(c.acc_a),
             acc_b = mean_axes(c.acc_b), di_a = mean_axes(c.di_a), di_b = mean_axes(c.di_b);
  std::printf("case1, mean over seeds 9001-9005:\n");
  print_mean("DAD-KF md, IMU A", md_a, {0.003, 0.0016, 0.0024});
  print_mean("DAD-KF md, IMU B", md_b, {0.008, 0.004, 0.007});
  print_mean("DAD-KF acc, IMU A", acc_a, {0.019, 0.086, 0.055});
  print_mean("DAD-KF acc, IMU B", acc_b, {0.017, 0.086, 0.057});
  print_mean("double integration, A", di_a, {1.607, 1.953, 2.779});
  print_mean("double integration, B", di_b, {15.08, 18.113, 25.668});
  // With md: Table 5.1.1 itself on every axis (measured A 1.4/1.0/1.0 mm,
  // B 3.3/1.3/1.4 mm).
  EXPECT_LT(md_a[0], 0.003);   // Table 5.1.1: 3 mm
  EXPECT_LT(md_a[1], 0.0016);  // 1.6 mm
  EXPECT_LT(md_a[2], 0.0024);  // 2.4 mm
  EXPECT_LT(md_b[0], 0.008);   // 8 mm
  EXPECT_LT(md_b[1], 0.004);   // 4 mm
  EXPECT_LT(md_b[2], 0.007);   // 7 mm
  // Without md (measured A 10/43/41 mm, B 11/43/40 mm; per seed y 28-61 mm):
  // within the table on every axis (A 19/86/55, B 17/86/57 mm).
  EXPECT_LT(acc_a[0], 0.019);
  EXPECT_LT(acc_b[0], 0.017);
  for (size_t j = 1; j < 3; ++j) {
    EXPECT_LT(acc_a[j], 0.055) << j;
    EXPECT_LT(acc_b[j], 0.057) << j;
  }
  // With md beats without, per axis for both IMUs. Double integration
  // drifts by metres (horizontal tens of metres here: 5 mg of accelerometer
  // noise plus the attitude error leaking gravity, and the hits).
  const auto norm3 = [](const Axes& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); };
  EXPECT_LT(norm3(md_b), 0.5 * norm3(acc_b));
  for (size_t j = 0; j < 3; ++j) {
    EXPECT_LT(md_a[j], acc_a[j]) << j;
    EXPECT_LT(md_b[j], acc_b[j]) << j;
    EXPECT_GT(di_a[j], 1.0) << j;
    EXPECT_GT(di_b[j], 1.0) << j;
    EXPECT_GT(di_a[j], 50.0 * acc_a[j]) << j;
  }
}

TEST(PositionScenario, Case2AgainstTable512) {
  const Collected c = collect("case2");
  ASSERT_EQ(c.md_a.size(), 5u);
  const Axes md_a = mean_axes(c.md_a), md_b = mean_axes(c.md_b), acc_a = mean_axes(c.acc_a),
             acc_b = mean_axes(c.acc_b), di_a = mean_axes(c.di_a), di_b = mean_axes(c.di_b);
  std::printf("case2, mean over seeds 9001-9005 (Table 5.1.2 gives the md row only):\n");
  print_mean("DAD-KF md, IMU A", md_a, {0.007, 0.0065, 0.0024});
  print_mean("DAD-KF md, IMU B", md_b, {0.0173, 0.0163, 0.007});
  std::printf("  DAD-KF acc, IMU A        n %.4f e %.4f d %.4f m\n", acc_a[0], acc_a[1], acc_a[2]);
  std::printf("  DAD-KF acc, IMU B        n %.4f e %.4f d %.4f m\n", acc_b[0], acc_b[1], acc_b[2]);
  std::printf("  double integration, A    n %.2f e %.2f d %.2f m\n", di_a[0], di_a[1], di_a[2]);
  std::printf("  double integration, B    n %.2f e %.2f d %.2f m\n", di_b[0], di_b[1], di_b[2]);
  // Table 5.1.2's second row is A 7/6.5/2.4 mm, B 17.3/16.3/7 mm.
  // Measured A 1.4/0.8/0.8 mm, B 3.2/1.2/1.2 mm. Case2's magnet sits 0.32 m
  // from IMU A, so an attitude source that follows it (kf_a: 5.4 deg RMS
  // of azimuth error) moves the positions by centimetres. The bounds are
  // tighter than the table (it is met by 2-5x) so that a regression shows.
  EXPECT_LT(md_a[0], 0.004);
  EXPECT_LT(md_a[1], 0.003);
  EXPECT_LT(md_a[2], 0.0024);  // Table 5.1.2: 2.4 mm
  EXPECT_LT(md_b[0], 0.009);
  EXPECT_LT(md_b[1], 0.004);
  EXPECT_LT(md_b[2], 0.004);
  // The thesis's case 2 is worse than case 1 because its angles were; with
  // the SL-KF it is not on every axis, so that comparison is not asserted.
  // Without md (measured A 9/34/32 mm, B 10/34/31 mm).
  for (size_t j = 0; j < 3; ++j) {
    EXPECT_LT(acc_a[j], 0.05) << j;
    EXPECT_LT(acc_b[j], 0.05) << j;
    EXPECT_GT(di_a[j], 1.0) << j;
    EXPECT_GT(di_b[j], 1.0) << j;
  }
}

TEST(PositionScenario, StretchedDrillStringDoesNotBreakIt) {
  // md_m with +2.5 m per 1000 m of stretch (probe-sim's limit): the radius
  // from md grows by 0.25 % (1 mm at IMU A), nothing else changes.
  const ChainRun plain = run("case1", 9003), stretched = run("case1", 9003, 2.5);
  const auto& p = *plain.result.position.dadkf_md.a;
  const auto& s = *stretched.result.position.dadkf_md.a;
  const auto& pb = *plain.result.position.dadkf_md.b;
  const auto& sb = *stretched.result.position.dadkf_md.b;
  for (size_t j = 0; j < 3; ++j) {
    std::printf("axis %zu: A %.4f -> %.4f, B %.4f -> %.4f m\n", j, p[j], s[j], pb[j], sb[j]);
    EXPECT_LT(std::fabs(s[j] - p[j]), 0.0015) << j;
    EXPECT_LT(std::fabs(sb[j] - pb[j]), 0.0025) << j;
  }
  EXPECT_EQ(stretched.result.nan_outputs, 0u);
}

// The DAD-KF itself, apart from the angle source: case1 with probe-sim's
// default noise, shocks and magnets on the samples (calibrated with the
// simulated probe's blob, as the firmware does), but the TRUTH angles as the
// fused attitude - "using the drill string length correction and accurate
// orientation angles" (§5.1.3).
TEST(PositionScenario, AccurateAnglesMeetTable511) {
  const std::vector<uint8_t> blob = sim_blob();
  const fusion::calib::LoadedCalibration cal = fusion::calib::load(std::span<const uint8_t>(blob));
  ASSERT_EQ(cal.status, fusion::calib::BlobStatus::kOk);
  std::vector<Axes> ra, rb, aa, ab;
  for (uint64_t seed = 9001; seed <= 9005; ++seed) {
    const auto r = position_test::simulate("case1", seed, probe::sim::SimOptions{});
    fusion::DadKf md, acc;
    md.init(probe_eval::PositionEval::md_settings());
    acc.init(probe_eval::PositionEval::acc_settings());
    position_test::Rms3 ea, eb, fa, fb;
    for (size_t k = 0; k < r.samples.size(); ++k) {
      fusion::DadKfInput in = position_test::input_at(r, k);
      for (int u = 0; u < 2; ++u) {
        const auto& row = u == 0 ? r.samples[k].a : r.samples[k].b;
        fusion::calib::ImuVectors raw, out;
        for (size_t j = 0; j < 3; ++j) {
          raw.gyro_dps[j] = static_cast<float>(row->gyro_dps[j]);
          raw.accel_g[j] = static_cast<float>(row->accel_g[j]);
          raw.mag_mgauss[j] = static_cast<float>(row->mag_mgauss[j]);
        }
        fusion::calib::apply(cal.set.unit[static_cast<size_t>(u)], raw, out);
        float* f = u == 0 ? in.accel_a_g : in.accel_b_g;
        for (size_t j = 0; j < 3; ++j) f[j] = out.accel_g[j];
      }
      md.update(in);
      acc.update(in);
      if (r.truth[k].t_s < 5.0) continue;  // the chain's filters start after the 1000-tick rest window
      ea.add(md.output().pos_a_ned_m, r.truth[k].a_ned_m);
      eb.add(md.output().pos_b_ned_m, r.truth[k].b_ned_m);
      fa.add(acc.output().pos_a_ned_m, r.truth[k].a_ned_m);
      fb.add(acc.output().pos_b_ned_m, r.truth[k].b_ned_m);
    }
    ra.push_back({ea.rms(0), ea.rms(1), ea.rms(2)});
    rb.push_back({eb.rms(0), eb.rms(1), eb.rms(2)});
    aa.push_back({fa.rms(0), fa.rms(1), fa.rms(2)});
    ab.push_back({fb.rms(0), fb.rms(1), fb.rms(2)});
  }
  const Axes a = mean_axes(ra), b = mean_axes(rb), xa = mean_axes(aa), xb = mean_axes(ab);
  std::printf("case1 with truth angles, mean over seeds 9001-9005:\n");
  print_mean("DAD-KF md, IMU A", a, {0.003, 0.0016, 0.0024});
  print_mean("DAD-KF md, IMU B", b, {0.008, 0.004, 0.007});
  print_mean("DAD-KF acc, IMU A", xa, {0.019, 0.086, 0.055});
  print_mean("DAD-KF acc, IMU B", xb, {0.017, 0.086, 0.057});
  const Axes ta = {0.003, 0.0016, 0.0024}, tb = {0.008, 0.004, 0.007};
  for (size_t j = 0; j < 3; ++j) {
    EXPECT_LT(a[j], ta[j]) << j;  // Table 5.1.1, with md
    EXPECT_LT(b[j], tb[j]) << j;
  }
  // Without md (measured 11/43/41 mm for both IMUs: the radius from the
  // gravity-free y_s components of eq 5.1.9).
  EXPECT_LT(xa[1], 0.055);
  EXPECT_LT(xb[1], 0.055);
}

}  // namespace

namespace {

TEST(PositionJson, ShapeAndNulls) {
  probe_eval::PositionResult r;
  EXPECT_EQ(probe_eval::position_json(r), "{\"dadkf_md\":null,\"dadkf_acc\":null,\"double_integration\":null}");
  r.dadkf_md.a = std::array<double, 3>{0.001, 0.002, 0.5};
  r.dadkf_md.b = std::array<double, 3>{1.0, std::nan(""), 3.0};
  EXPECT_EQ(probe_eval::position_json(r),
            "{\"dadkf_md\":{\"a\":[0.001,0.002,0.5],\"b\":[1,null,3]},\"dadkf_acc\":null,\"double_integration\":null}");
}

TEST(PositionEvalNoDepth, DadkfMdIsNullWithoutMd) {
  // A run whose samples carry no md_m: dadkf_md does not apply (null), the
  // others are scored.
  auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario("case1"));
  probe::sim::Simulator sim(sc, 9004);
  std::vector<probe::SampleRow> samples(sim.tick_count());
  std::vector<probe::TruthRow> truth(sim.tick_count());
  for (size_t k = 0; k < samples.size(); ++k) {
    sim.step(samples[k], truth[k]);
    samples[k].md_m.reset();
  }
  const std::vector<uint8_t> blob = sim_blob();
  probe_eval::EvalResult res;
  std::string err;
  ASSERT_TRUE(probe_eval::evaluate(samples, truth, res, err, nullptr, &blob)) << err;
  EXPECT_FALSE(res.position.dadkf_md.a.has_value());
  ASSERT_TRUE(res.position.dadkf_acc.a.has_value());
  EXPECT_LT((*res.position.dadkf_acc.a)[1], 0.1);
  EXPECT_EQ(res.nan_outputs, 0u);
  const std::string j = probe_eval::to_json(res);
  EXPECT_NE(j.find("\"position_rms_m\":{\"dadkf_md\":null,\"dadkf_acc\":{\"a\":["), std::string::npos) << j;
}

}  // namespace

namespace {

TEST(PositionEvalFrame, NullWhenTheTruthIsNotInTheRigFrame) {
  // A field run's truth has its origin at the first station, not at a centre
  // of rotation: the lab-scale estimators do not apply and report null.
  // Simulated here by moving case1's truth origin 1 m north.
  auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario("case1"));
  probe::sim::Simulator sim(sc, 9005);
  std::vector<probe::SampleRow> samples(sim.tick_count());
  std::vector<probe::TruthRow> truth(sim.tick_count());
  for (size_t k = 0; k < samples.size(); ++k) {
    sim.step(samples[k], truth[k]);
    truth[k].a_ned_m[0] -= 1.0;
    truth[k].b_ned_m[0] -= 1.0;
  }
  const std::vector<uint8_t> blob = sim_blob();
  probe_eval::EvalResult res;
  std::string err;
  ASSERT_TRUE(probe_eval::evaluate(samples, truth, res, err, nullptr, &blob)) << err;
  EXPECT_EQ(probe_eval::position_json(res.position),
            "{\"dadkf_md\":null,\"dadkf_acc\":null,\"double_integration\":null}");
}

}  // namespace
