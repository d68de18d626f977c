// probe-calib's methods on simulated runs, against the simulator's true
// per-unit parameters: the ellipsoid fit recovers hard and soft iron to 1 %
// and beats min/max on the same tumble; the 2D method recovers the horizontal
// hard iron on the level turn; apply() inverts the error model on other runs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "calib_test_util.hpp"
#include "fusion/calibration.hpp"
#include "probe_calib/calib.hpp"

using namespace calib_test;
namespace pc = probe::calib;
namespace fc = fusion::calib;

namespace {

constexpr uint64_t kTumbleSeed = 11;

const SimRun& tumble() {
  static const SimRun r = simulate(builtin("tumble"), kTumbleSeed);
  return r;
}

pc::UnitResult calibrate(const SimRun& r, int u, pc::Method m) {
  pc::Options o;
  o.method = m;
  pc::UnitResult res;
  const auto err = pc::calibrate_unit(unit_data(r, u), o, res);
  EXPECT_FALSE(err.has_value()) << *err;
  return res;
}

double rel_err(const M3& a, const M3& b) { return (a - b).norm() / b.norm(); }

double norm_f(const fc::Vec3& v) {
  return std::sqrt(static_cast<double>(v[0]) * static_cast<double>(v[0]) + static_cast<double>(v[1]) * static_cast<double>(v[1]) +
                   static_cast<double>(v[2]) * static_cast<double>(v[2]));
}

}  // namespace

TEST(CalibrationMethods, EllipsoidRecoversHardAndSoftIronToOnePercentAndBeatsMinMax) {
  const SimRun& r = tumble();
  for (int u = 0; u < 2; ++u) {
    const V3 h_true = to_v3(r.resolved.units[static_cast<size_t>(u)].mag.hard_iron);
    const M3 W_true = true_soft_iron(r.resolved, u).inverse();
    const pc::UnitResult e = calibrate(r, u, pc::Method::kEllipsoid);
    const pc::UnitResult mm = calibrate(r, u, pc::Method::kMinMax);
    const double eh = (e.mag.hard_iron - h_true).norm() / h_true.norm();
    const double ew = rel_err(e.mag.soft_iron, W_true);
    const double mh = (mm.mag.hard_iron - h_true).norm() / h_true.norm();
    const double mw = rel_err(mm.mag.soft_iron, W_true);
    std::printf("[ tumble seed %llu unit %c ] ellipsoid: hard iron err %.4f %% (%.3f mgauss), soft iron err %.4f %%, "
                "residual RMS %.3f mgauss (max %.2f); min/max: hard iron err %.3f %%, soft iron err %.3f %%, residual "
                "RMS %.3f mgauss (max %.2f); raw %.2f\n",
                static_cast<unsigned long long>(kTumbleSeed), u ? 'b' : 'a', 100 * eh, (e.mag.hard_iron - h_true).norm(),
                100 * ew, e.mag.residual_rms_mgauss, e.mag.residual_max_mgauss, 100 * mh, 100 * mw,
                mm.mag.residual_rms_mgauss, mm.mag.residual_max_mgauss, e.mag.raw_residual_rms_mgauss);
    EXPECT_LT(eh, 0.01);
    EXPECT_LT(ew, 0.01);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(e.mag.hard_iron[i], h_true[i], 0.01 * h_true.norm());
    EXPECT_LT(e.mag.residual_rms_mgauss, mm.mag.residual_rms_mgauss);
    EXPECT_GT(e.mag.coverage, 0.99);
    // The calibrated field norm is the reference one, to the sensor noise (2.4 mgauss).
    EXPECT_LT(e.mag.residual_rms_mgauss, 3.0);
  }
}

TEST(CalibrationMethods, EllipsoidRecoversAFullSoftIronMatrixThatMinMaxCannot) {
  // A unit with off-diagonal soft iron (eq 3.3.4, which eq 3.3.11 drops).
  probe::sim::Scenario sc = builtin("tumble");
  probe::sim::Mat3 S = probe::sim::Mat3::diag({1.05, 0.97, 1.02});
  S.row[0].y = S.row[1].x = 0.04;
  S.row[0].z = S.row[2].x = -0.03;
  S.row[1].z = S.row[2].y = 0.02;
  sc.units[0].mag.soft_iron = S;
  const SimRun r = simulate(sc, 21);
  const M3 W_true = true_soft_iron(r.resolved, 0).inverse();
  const V3 h_true = to_v3(r.resolved.units[0].mag.hard_iron);
  const pc::UnitResult e = calibrate(r, 0, pc::Method::kEllipsoid);
  const pc::UnitResult mm = calibrate(r, 0, pc::Method::kMinMax);
  std::printf("[ full soft iron ] ellipsoid: W err %.4f %%, h err %.3f mgauss, residual %.3f mgauss; min/max: W err "
              "%.2f %%, h err %.3f mgauss, residual %.3f mgauss\n",
              100 * rel_err(e.mag.soft_iron, W_true), (e.mag.hard_iron - h_true).norm(), e.mag.residual_rms_mgauss,
              100 * rel_err(mm.mag.soft_iron, W_true), (mm.mag.hard_iron - h_true).norm(), mm.mag.residual_rms_mgauss);
  EXPECT_LT(rel_err(e.mag.soft_iron, W_true), 0.01);
  EXPECT_LT((e.mag.hard_iron - h_true).norm(), 0.01 * h_true.norm());
  EXPECT_GT(rel_err(mm.mag.soft_iron, W_true), 0.02);
  EXPECT_LT(e.mag.residual_rms_mgauss, 0.5 * mm.mag.residual_rms_mgauss);
}

TEST(CalibrationMethods, TwoDimensionalMethodRecoversTheHorizontalHardIron) {
  // The horizontal frame comes from the accelerometer's tilt. A tilt error ε
  // (accelerometer bias ~1 mg, misalignment ~0.05°: ε ≈ 0.07°) moves B_v ε
  // ≈ 0.7 mgauss of the vertical field into the horizontal centre: the 2D
  // method cannot tell it from hard iron at one tilt (and it is what makes
  // the heading right at that tilt). So: to 1 % with an ideal accelerometer,
  // and within B_v·(2 mg) ≈ 1.1 mgauss with the simulated one.
  for (bool ideal_accel : {true, false}) {
    probe::sim::Scenario sc = builtin("level_turn");
    if (ideal_accel) {
      for (probe::sim::UnitSpec& us : sc.units) {
        us.accel.bias = {};
        us.accel.bias_sigma = 0.0;
        us.accel.scale_factor_sigma = 0.0;
        us.accel.misalignment_sigma_deg = 0.0;
        us.accel.tempco = 0.0;
        us.accel.noise.bias_instability = 0.0;
      }
    }
    const SimRun r = simulate(sc, 12);
    for (int u = 0; u < 2; ++u) {
      const V3 h_true = to_v3(r.resolved.units[static_cast<size_t>(u)].mag.hard_iron);
      const M3 S = true_soft_iron(r.resolved, u);
      const pc::UnitResult t = calibrate(r, u, pc::Method::kHorizontal2d);
      // The arm is level in the turn: x_s and y_s are the horizontal axes.
      std::printf("[ level_turn seed 12 unit %c, %s accel ] 2d: tilt %.3f deg, %zu samples, coverage %.2f; hard iron "
                  "x %.3f (true %.3f), y %.3f (true %.3f), z %.3f (true %.3f, not observable level); W_xx %.5f (true "
                  "%.5f), W_yy %.5f (true %.5f); horizontal residual RMS %.3f mgauss, |B| residual RMS %.3f\n",
                  u ? 'b' : 'a', ideal_accel ? "ideal" : "simulated", t.mag.tilt_deg, t.mag.samples_used,
                  t.mag.coverage, t.mag.hard_iron.x(), h_true.x(), t.mag.hard_iron.y(), h_true.y(), t.mag.hard_iron.z(),
                  h_true.z(), t.mag.soft_iron(0, 0), 1.0 / S(0, 0), t.mag.soft_iron(1, 1), 1.0 / S(1, 1),
                  t.mag.horizontal_residual_rms_mgauss, t.mag.residual_rms_mgauss);
      EXPECT_NEAR(t.mag.tilt_deg, 90.0, 0.2);
      const double tol = ideal_accel ? 0.01 * std::hypot(h_true.x(), h_true.y()) : 537.6 * 2e-3;
      EXPECT_NEAR(t.mag.hard_iron.x(), h_true.x(), tol);
      EXPECT_NEAR(t.mag.hard_iron.y(), h_true.y(), tol);
      EXPECT_NEAR(t.mag.soft_iron(0, 0), 1.0 / S(0, 0), 0.01 / S(0, 0));
      EXPECT_NEAR(t.mag.soft_iron(1, 1), 1.0 / S(1, 1), 0.01 / S(1, 1));
      EXPECT_LT(t.mag.horizontal_residual_rms_mgauss, 3.0);
    }
  }
}

TEST(CalibrationMethods, AccelerometerAndGyroFromTheTumble) {
  const SimRun& r = tumble();
  for (int u = 0; u < 2; ++u) {
    const probe::sim::UnitSpec& us = r.resolved.units[static_cast<size_t>(u)];
    const pc::UnitResult e = calibrate(r, u, pc::Method::kEllipsoid);
    ASSERT_TRUE(e.accel.calibrated) << e.accel.note;
    ASSERT_TRUE(e.gyro.bias_calibrated);
    const V3 ba = to_v3(us.accel.bias), bg = to_v3(us.gyro.bias);
    const M3 Ma = sensitivity(us.accel), Mg = sensitivity(us.gyro);
    // Symmetric part of the accelerometer: W_a^-2 = M_a M_aᵀ.
    const M3 Wa_inv = e.accel.matrix.inverse();
    const double ea = rel_err(Wa_inv * Wa_inv.transpose(), Ma * Ma.transpose());
    const double eg = (e.gyro.matrix * Mg - M3::Identity()).norm();
    std::printf("[ tumble unit %c ] %zu rests; accel bias err %.3f mg, |f|-1g at rests RMS %.3f mg (raw %.3f); gyro "
                "bias err %.4f deg/s; gyro C*M - I %.5f (uncalibrated %.5f), turns %zu, mismatch %.4f deg (bias only "
                "%.4f)\n",
                u ? 'b' : 'a', e.rests.size(), 1e3 * (e.accel.bias - ba).norm(), 1e3 * e.accel.rest_rms_g,
                1e3 * e.accel.raw_rest_rms_g, (e.gyro.bias - bg).norm(), eg, (Mg - M3::Identity()).norm(),
                e.gyro.moves, e.gyro.move_rms_deg, e.gyro.raw_move_rms_deg);
    EXPECT_GE(e.rests.size(), 24u);
    // In-run bias instability is 0.25 mg (Table 3.3.1): the bias is known to ~1 mg.
    EXPECT_LT((e.accel.bias - ba).norm(), 1.0e-3);
    EXPECT_LT(ea, 1e-3);
    EXPECT_LT(e.accel.rest_rms_g, 0.5e-3);
    // Bias: the constant + turn-on part; flicker and the warm-up tempco leave ~0.01 deg/s.
    EXPECT_LT((e.gyro.bias - bg).norm(), 0.015);
    ASSERT_TRUE(e.gyro.matrix_calibrated) << e.gyro.note;
    EXPECT_LT(eg, 0.5 * (Mg - M3::Identity()).norm());
  }
}

TEST(CalibrationMethods, ApplyInvertsTheErrorModelOnOtherRunsOfTheProbe) {
  // One calibration (tumble, seed 11) holds for every run of the probe:
  // the unit constants come from the unit identity, not the run seed.
  fc::CalibrationSet set;
  for (int u = 0; u < 2; ++u) set.unit[static_cast<size_t>(u)] = calibrate(tumble(), u, pc::Method::kEllipsoid).cal;
  for (const char* name : {"tumble", "case1"}) {
    probe::sim::SimOptions opt;
    opt.magnets = false;
    opt.shocks = false;
    const SimRun r = simulate(builtin(name), 31, opt);
    for (int u = 0; u < 2; ++u) {
      const pc::UnitData d = unit_data(r, u);
      double sb = 0.0, sb_raw = 0.0;
      for (size_t k = 0; k < d.mag_mgauss.size(); ++k) {
        fc::ImuVectors raw, cal;
        for (int i = 0; i < 3; ++i) {
          const size_t j = static_cast<size_t>(i);
          raw.gyro_dps[j] = static_cast<float>(d.gyro_dps[k][i]);
          raw.accel_g[j] = static_cast<float>(d.accel_g[k][i]);
          raw.mag_mgauss[j] = static_cast<float>(d.mag_mgauss[k][i]);
        }
        ASSERT_EQ(fc::apply(set.unit[static_cast<size_t>(u)], raw, cal), 0);
        const double nb = norm_f(cal.mag_mgauss);
        sb += (nb - 561.25) * (nb - 561.25);
        sb_raw += (d.mag_mgauss[k].norm() - 561.25) * (d.mag_mgauss[k].norm() - 561.25);
      }
      const double n = static_cast<double>(d.mag_mgauss.size());
      // Accelerometer at the rests of this run.
      double sa = 0.0, sa_raw = 0.0;
      const std::vector<pc::Rest> rests = pc::find_rests(d, 1.0 / 204.8);
      for (const pc::Rest& rs : rests) {
        fc::ImuVectors raw, cal;
        for (size_t i = 0; i < 3; ++i) raw.accel_g[i] = static_cast<float>(rs.accel_g[static_cast<int>(i)]);
        fc::apply(set.unit[static_cast<size_t>(u)], raw, cal);
        const double na = norm_f(cal.accel_g);
        sa += (na - 1.0) * (na - 1.0);
        sa_raw += (rs.accel_g.norm() - 1.0) * (rs.accel_g.norm() - 1.0);
      }
      const double ra = std::sqrt(sa / static_cast<double>(rests.size()));
      std::printf("[ %s seed 31 unit %c ] calibrated |B| - 561.25 RMS %.3f mgauss (raw %.2f); %zu rests: |f| - 1 g "
                  "RMS %.3f mg (raw %.3f)\n",
                  name, u ? 'b' : 'a', std::sqrt(sb / n), std::sqrt(sb_raw / n), rests.size(), 1e3 * ra,
                  1e3 * std::sqrt(sa_raw / static_cast<double>(rests.size())));
      EXPECT_LT(std::sqrt(sb / n), 3.0);
      EXPECT_GT(std::sqrt(sb_raw / n), 20.0);
      // Another run: its own turn-on bias (σ 0.5 mg per axis) and flicker remain.
      ASSERT_FALSE(rests.empty());
      EXPECT_LT(ra, 1.5e-3);
      EXPECT_LT(ra, 0.6 * std::sqrt(sa_raw / static_cast<double>(rests.size())));
    }
  }
}

TEST(CalibrationMethods, TheRigAloneCannotCoverTheSphere) {
  // case1 moves only theta_y and theta_z: y_s stays horizontal, so the field
  // never points along ±y_s. Both 3D methods refuse and say what is missing.
  const SimRun r = simulate(builtin("case1"), 5);
  for (pc::Method m : {pc::Method::kEllipsoid, pc::Method::kMinMax}) {
    pc::Options o;
    o.method = m;
    pc::UnitResult res;
    const auto err = pc::calibrate_unit(unit_data(r, 0), o, res);
    ASSERT_TRUE(err.has_value());
    EXPECT_NE(err->find("poor coverage"), std::string::npos) << *err;
    EXPECT_NE(err->find("+y"), std::string::npos) << *err;
    EXPECT_NE(err->find("-y"), std::string::npos) << *err;
    EXPECT_NE(err->find("about its own axis"), std::string::npos) << *err;
  }
  // The 2D method needs the full turn: case1's azimuth goes 0 -> 90 only.
  pc::Options o;
  o.method = pc::Method::kHorizontal2d;
  pc::UnitResult res;
  const auto err = pc::calibrate_unit(unit_data(r, 0), o, res);
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->find("full 360"), std::string::npos) << *err;
}

TEST(CalibrationMethods, UnusableDataGivesAReason) {
  pc::UnitData d = unit_data(tumble(), 0);
  pc::Options o;
  pc::UnitResult res;
  pc::UnitData few;
  few.gyro_dps.assign(d.gyro_dps.begin(), d.gyro_dps.begin() + 100);
  few.accel_g.assign(d.accel_g.begin(), d.accel_g.begin() + 100);
  few.mag_mgauss.assign(d.mag_mgauss.begin(), d.mag_mgauss.begin() + 100);
  auto err = pc::calibrate_unit(few, o, res);
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->find("too few samples"), std::string::npos) << *err;
  d.mag_mgauss[500].y() = std::nan("");
  err = pc::calibrate_unit(d, o, res);
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->find("sample 500 is not finite"), std::string::npos) << *err;
}
