// DAD-KF (thesis §5.1.2): block-structured predict/update equal to the dense
// textbook form on random data, covariance symmetric positive definite over
// a long run (reduced here; the 24-hour run is test_position_long), no NaN
// from any input, settings and flags.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "dadkf_reference.hpp"
#include "fusion/dadkf.hpp"
#include "helpers.hpp"

namespace {

using fusion::DadKf;
using fusion::Vec3f;
namespace dad = fusion::dad;
namespace ref = fusion::dadkf_ref;

DadKf::StateMat random_spd(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  DadKf::StateMat A;
  for (int r = 0; r < dad::kStates; ++r) {
    for (int c = 0; c < dad::kStates; ++c) A(r, c) = u(rng);
  }
  const DadKf::StateMat P = A * A.transpose() * 0.01f + DadKf::StateMat::Identity() * 1e-3f;
  return 0.5f * (P + P.transpose());
}

double rel_diff(const DadKf::StateMat& a, const DadKf::StateMat& b) {
  return static_cast<double>((a - b).cwiseAbs().maxCoeff() / (a.cwiseAbs().maxCoeff() + 1e-30f));
}

TEST(DadKfBlocks, PredictEqualsDenseOnRandomData) {
  std::mt19937 rng(2019);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int trial = 0; trial < 200; ++trial) {
    DadKf::StateVec x;
    for (int i = 0; i < dad::kStates; ++i) x(i) = u(rng);  // arbitrary: dp, dv need not equal A - B
    const DadKf::StateMat P = random_spd(rng);
    const Vec3f aa{u(rng) * 5, u(rng) * 5, u(rng) * 5}, ab{u(rng) * 5, u(rng) * 5, u(rng) * 5};
    const float dt = trial % 2 ? 1.0f / 204.8f : 0.05f + 0.2f * std::fabs(u(rng));
    const Vec3f var_a{std::fabs(u(rng)), 0.3f, 2.0f};
    const Vec3f var_b{0.1f, std::fabs(u(rng)), 0.7f};
    const DadKf::StateMat Q = ref::process_noise(var_a, var_b, 1e-6f, dt);
    DadKf::StateVec xd = x, xb = x, xs = x;
    DadKf::StateMat Pd = P, Pb = P, Ps = P;
    ref::predict_dense(xd, Pd, aa, ab, dt, Q);
    ref::predict_blocks(xb, Pb, aa, ab, dt, Q);
    // What update() runs: Q added from its nonzeros.
    ref::predict_sparse(xs, Ps, aa, ab, dt, var_a, var_b, 1e-6f);
    EXPECT_EQ(xs, xb) << trial;
    EXPECT_LT(rel_diff(Pd, Ps), 1e-5) << trial;
    EXPECT_EQ(Ps, Ps.transpose());
    EXPECT_LT((xd - xb).cwiseAbs().maxCoeff(), 1e-5f) << trial;
    EXPECT_LT(rel_diff(Pd, Pb), 1e-5) << trial;
    EXPECT_EQ(Pb, Pb.transpose());  // exactly symmetric
    // The difference states are A - B of the predicted states (same tick).
    for (int k = 0; k < dad::kBlock; ++k) {
      EXPECT_NEAR(xb(dad::kBlockD + k), xb(dad::kBlockA + k) - xb(dad::kBlockB + k), 1e-5f);
    }
  }
}

TEST(DadKfBlocks, UpdateEqualsDenseOnRandomData) {
  std::mt19937 rng(16448);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int trial = 0; trial < 200; ++trial) {
    DadKf::StateVec x;
    for (int i = 0; i < dad::kStates; ++i) x(i) = u(rng);
    const DadKf::StateMat P = random_spd(rng);
    ref::MeasVec z, r;
    for (int i = 0; i < dad::kMeas; ++i) {
      z(i) = u(rng);
      r(i) = 1e-4f + 0.01f * std::fabs(u(rng));
    }
    DadKf::StateVec xd = x, xb = x;
    DadKf::StateMat Pd = P, Pb = P;
    ASSERT_TRUE(ref::update_dense(xd, Pd, z, r));
    ASSERT_TRUE(ref::update_blocks(xb, Pb, z, r));
    EXPECT_LT((xd - xb).cwiseAbs().maxCoeff(), 2e-4f * (1.0f + xd.cwiseAbs().maxCoeff())) << trial;
    EXPECT_LT(rel_diff(Pd, Pb), 2e-4) << trial;
    EXPECT_EQ(Pb, Pb.transpose());
    // The update shrinks the observed variances below the prior and R.
    for (int i = 0; i < dad::kMeas; ++i) {
      const int s = dad::kMeasState[i];
      EXPECT_LE(Pb(s, s), P(s, s) + 1e-6f);
      EXPECT_LE(Pb(s, s), r(i) * 1.0001f + 1e-7f);
    }
  }
  // H is the selection of kMeasState.
  const ref::HMat H = ref::measurement_matrix();
  EXPECT_FLOAT_EQ(H.sum(), static_cast<float>(dad::kMeas));
  EXPECT_EQ(H(dad::kZbE, dad::kPbE), 1.0f);
  EXPECT_EQ(H(dad::kZdD, dad::kDpD), 1.0f);
}

/// A random SPD covariance with no cross-axis terms (the structure the
/// filter's P always has: dadkf.hpp, per-axis form).
DadKf::StateMat random_axis_spd(std::mt19937& rng) {
  DadKf::StateMat P = random_spd(rng);
  for (int a = 0; a < dad::kStates; ++a) {
    for (int b = 0; b < dad::kStates; ++b) {
      if (a % 3 != b % 3) P(a, b) = 0.0f;  // full_index(j, k) = 3 k + j: the axis is index % 3
    }
  }
  return P;
}

float max_cross_axis(const DadKf::StateMat& P) {
  float m = 0.0f;
  for (int a = 0; a < dad::kStates; ++a) {
    for (int b = 0; b < dad::kStates; ++b) {
      if (a % 3 != b % 3) m = std::max(m, std::fabs(P(a, b)));
    }
  }
  return m;
}

// The 18-state forms keep a P without cross-axis terms free of them (so the
// filter decouples by axis), and the per-axis form equals them.
TEST(DadKfAxes, PredictAxesEqualsTheEighteenStateForms) {
  std::mt19937 rng(5117);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int trial = 0; trial < 200; ++trial) {
    DadKf::StateVec x;
    for (int i = 0; i < dad::kStates; ++i) x(i) = u(rng);
    const DadKf::StateMat P = random_axis_spd(rng);
    const Vec3f aa{u(rng) * 5, u(rng) * 5, u(rng) * 5}, ab{u(rng) * 5, u(rng) * 5, u(rng) * 5};
    const float dt = trial % 2 ? 1.0f / 204.8f : 0.05f + 0.2f * std::fabs(u(rng));
    const Vec3f var_a{std::fabs(u(rng)), 0.3f, 2.0f}, var_b{0.1f, std::fabs(u(rng)), 0.7f};
    DadKf::StateVec xd = x, xs = x, xa = x;
    DadKf::StateMat Pd = P, Ps = P, Pa = P;
    ref::predict_dense(xd, Pd, aa, ab, dt, ref::process_noise(var_a, var_b, 1e-6f, dt));
    ref::predict_sparse(xs, Ps, aa, ab, dt, var_a, var_b, 1e-6f);
    ref::predict_axes(xa, Pa, aa, ab, dt, var_a, var_b, 1e-6f);
    EXPECT_EQ(max_cross_axis(Ps), 0.0f) << trial;
    EXPECT_LT(max_cross_axis(Pd), 1e-7f) << trial;
    EXPECT_LT((xa - xs).cwiseAbs().maxCoeff(), 1e-6f * (1.0f + xs.cwiseAbs().maxCoeff())) << trial;
    EXPECT_LT(rel_diff(Ps, Pa), 1e-5) << trial;
    EXPECT_LT(rel_diff(Pd, Pa), 1e-5) << trial;
    EXPECT_EQ(Pa, Pa.transpose());
  }
}

TEST(DadKfAxes, UpdateAxesEqualsTheEighteenStateForms) {
  std::mt19937 rng(6065);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int trial = 0; trial < 200; ++trial) {
    DadKf::StateVec x;
    for (int i = 0; i < dad::kStates; ++i) x(i) = u(rng);
    const DadKf::StateMat P = random_axis_spd(rng);
    ref::MeasVec z, r;
    for (int i = 0; i < dad::kMeas; ++i) {
      z(i) = u(rng);
      r(i) = 1e-4f + 0.01f * std::fabs(u(rng));
    }
    DadKf::StateVec xd = x, xb = x, xa = x;
    DadKf::StateMat Pd = P, Pb = P, Pa = P;
    ASSERT_TRUE(ref::update_dense(xd, Pd, z, r));
    ASSERT_TRUE(ref::update_blocks(xb, Pb, z, r));
    ASSERT_TRUE(ref::update_axes(xa, Pa, z, r));
    EXPECT_LT(max_cross_axis(Pb), 1e-7f) << trial;
    EXPECT_LT(max_cross_axis(Pd), 1e-7f) << trial;
    EXPECT_LT((xa - xb).cwiseAbs().maxCoeff(), 2e-4f * (1.0f + xb.cwiseAbs().maxCoeff())) << trial;
    EXPECT_LT((xa - xd).cwiseAbs().maxCoeff(), 2e-4f * (1.0f + xd.cwiseAbs().maxCoeff())) << trial;
    EXPECT_LT(rel_diff(Pb, Pa), 2e-4) << trial;
    EXPECT_LT(rel_diff(Pd, Pa), 2e-4) << trial;
    EXPECT_EQ(Pa, Pa.transpose());
  }
  // A non-positive innovation variance is refused and leaves the filter as it was.
  DadKf::StateVec x = DadKf::StateVec::Zero();
  DadKf::StateMat P = -DadKf::StateMat::Identity();
  const ref::MeasVec z = ref::MeasVec::Ones(), r = ref::MeasVec::Constant(1e-3f);
  EXPECT_FALSE(ref::update_axes(x, P, z, r));
  EXPECT_EQ(x, DadKf::StateVec::Zero());
}

TEST(DadKfBlocks, UpdateRefusesIndefiniteInnovation) {
  DadKf::StateVec x = DadKf::StateVec::Zero();
  DadKf::StateMat P = -DadKf::StateMat::Identity();
  ref::MeasVec z = ref::MeasVec::Ones(), r = ref::MeasVec::Constant(1e-3f);
  EXPECT_FALSE(ref::update_blocks(x, P, z, r));
  EXPECT_FALSE(ref::update_dense(x, P, z, r));
  EXPECT_EQ(x, DadKf::StateVec::Zero());  // unchanged
}

/// Symmetric and positive definite (in double, by eigenvalues).
bool spd(const DadKf::StateMat& P, double* min_eig = nullptr) {
  if (!(P == P.transpose()) || !P.allFinite()) return false;
  const Eigen::Matrix<double, 18, 18> Pd = P.cast<double>();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 18, 18>> es(Pd, Eigen::EigenvaluesOnly);
  if (min_eig != nullptr) *min_eig = es.eigenvalues()(0);
  return es.eigenvalues()(0) > 0.0;
}

// The reduced form of the 24-hour run (test_position_long): 20 simulated
// minutes (245760 ticks) of the synthetic rig with hits and md gaps.
TEST(DadKfLongRun, CovarianceStaysSymmetricPositiveDefiniteReduced) {
  for (auto mode : {DadKf::Mode::kMeasuredDepth, DadKf::Mode::kAccelerometers}) {
    position_test::SyntheticRig rig(42);
    rig.hit_every_s = 120.0;
    rig.md_gap_every_s = 60.0;
    DadKf kf;
    DadKf::Settings s;
    s.mode = mode;
    ASSERT_EQ(kf.init(s), DadKf::Status::kOk);
    double worst_min_eig = 1e300;
    position_test::Rms3 ea;
    const uint32_t ticks = 20u * 60u * 2048u / 10u;
    for (uint32_t k = 0; k < ticks; ++k) {
      kf.update(rig.next());
      if (k % 4096 == 0) {
        double me = 0.0;
        ASSERT_TRUE(spd(kf.P(), &me)) << "tick " << k << " min eigenvalue " << me;
        worst_min_eig = std::fmin(worst_min_eig, me);
      }
      ASSERT_TRUE(kf.x().allFinite()) << k;
      if (k > 2048) ea.add(kf.output().pos_a_ned_m, rig.pos_a());
    }
    EXPECT_EQ(kf.output().resets, 0u);
    std::printf("mode %d: smallest eigenvalue of P %.3e, position RMS A %.4f %.4f %.4f m\n", static_cast<int>(mode),
                worst_min_eig, ea.rms(0), ea.rms(1), ea.rms(2));
    // The positions stay where the rig is (0.05 deg angle noise: millimetres).
    EXPECT_LT(ea.worst_rms(), mode == DadKf::Mode::kMeasuredDepth ? 0.01 : 0.05);
  }
}

TEST(DadKfGuards, NoNaNFromAnyInput) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float bad[] = {nan, inf, -inf, 1e30f, -1e30f, 3.4e38f, 0.0f, -1e-30f, 1e6f};
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(sizeof bad / sizeof bad[0]) - 1);
  std::uniform_int_distribution<int> coin(0, 3);
  for (auto mode : {DadKf::Mode::kMeasuredDepth, DadKf::Mode::kAccelerometers}) {
    for (auto src : {DadKf::AccRadius::kDualAcc, DadKf::AccRadius::kSingleAccEach}) {
      DadKf kf;
      DadKf::Settings s;
      s.mode = mode;
      s.acc_radius = src;
      kf.init(s);
      position_test::SyntheticRig rig(9);
      for (int k = 0; k < 40000; ++k) {
        fusion::DadKfInput in = rig.next();
        if (k > 500 && coin(rng) == 0) {
          // Corrupt some fields with the edge values.
          float* fields[] = {&in.azimuth_deg, &in.inclination_deg, &in.azimuth_rate_dps, &in.inclination_rate_dps,
                             &in.accel_a_g[0], &in.accel_a_g[1], &in.accel_b_g[2], &in.gyro_a_dps[1], &in.dt_s};
          *fields[k % 9] = bad[pick(rng)];
          if (coin(rng) == 0) in.md_m = static_cast<double>(bad[pick(rng)]);
          if (coin(rng) == 0) in.md_valid = !in.md_valid;
          if (coin(rng) == 0) in.a_valid = false;
        }
        kf.update(in);
        const auto& o = kf.output();
        for (int j = 0; j < 3; ++j) {
          ASSERT_TRUE(std::isfinite(o.pos_a_ned_m[j]) && std::isfinite(o.pos_b_ned_m[j]) &&
                      std::isfinite(o.vel_a_ned_mps[j]) && std::isfinite(o.dpos_ned_m[j]) &&
                      std::isfinite(o.polar_a_ned_m[j]) && std::isfinite(o.polar_b_ned_m[j]))
              << "tick " << k;
        }
        ASSERT_TRUE(std::isfinite(o.rho_a_m) && std::isfinite(o.rho_b_m)) << k;
        for (float p : o.p_diag) ASSERT_TRUE(std::isfinite(p)) << k;
        ASSERT_TRUE(kf.P().allFinite());
      }
      // After the abuse, clean input brings it back to the rig.
      for (int k = 0; k < 8000; ++k) kf.update(rig.next());
      const auto& o = kf.output();
      EXPECT_TRUE(o.valid);
      const float* p = o.pos_b_ned_m;
      const float r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
      EXPECT_GT(r, 0.2f) << static_cast<int>(mode);  // somewhere sensible, finite
      EXPECT_LT(r, 50.0f) << static_cast<int>(mode);
    }
  }
}

TEST(DadKfGuards, SettingsAreValidated) {
  DadKf kf;
  DadKf::Settings s;
  EXPECT_EQ(kf.init(s), DadKf::Status::kOk);
  s.geometry.rho_a_m = -1.0f;
  s.angle_sigma_deg = std::nanf("");
  s.md_window_ticks = 0;
  EXPECT_EQ(kf.init(s), DadKf::Status::kSettingsAdjusted);
  EXPECT_FLOAT_EQ(kf.settings().geometry.rho_a_m, 0.4f);
  EXPECT_FLOAT_EQ(kf.settings().geometry.d_m(), 0.6f);
  EXPECT_FLOAT_EQ(kf.settings().angle_sigma_deg, 0.5f);
  EXPECT_EQ(kf.settings().md_window_ticks, 20u);
}

TEST(DadKfFlags, StartMissingDepthAndUnits) {
  DadKf kf;
  kf.init(DadKf::Settings{});
  fusion::DadKfInput in;
  kf.update(in);  // no angles yet
  EXPECT_FALSE(kf.output().valid);
  EXPECT_TRUE(kf.output().flags & fusion::kDadNotStarted);
  position_test::SyntheticRig rig(1);
  rig.md_gap_every_s = 0.0;
  rig.hit_every_s = 0.0;
  in = rig.next();
  kf.update(in);
  EXPECT_TRUE(kf.output().valid);
  EXPECT_FALSE(kf.output().flags & fusion::kDadNotStarted);
  // Initial positions are rho u(ty0, tz0) (eq 5.1.13 x_c) and dp = -D u.
  const auto& o = kf.output();
  const Vec3f u = fusion::arm_direction(in.inclination_deg, in.azimuth_deg);
  EXPECT_NEAR(o.pos_a_ned_m[0], 0.4f * u.x, 1e-5f);
  EXPECT_NEAR(o.pos_b_ned_m[2], 1.0f * u.z, 1e-5f);
  EXPECT_NEAR(o.dpos_ned_m[1], -0.6f * u.y, 1e-5f);
  // Until the md windows have swept enough arc the geometry prior is used.
  EXPECT_TRUE(o.flags & fusion::kDadRadiusPrior);
  for (int k = 0; k < 4000; ++k) kf.update(rig.next());
  EXPECT_FALSE(kf.output().flags & fusion::kDadRadiusPrior);
  EXPECT_NEAR(kf.output().rho_a_m, 0.4f, 0.01f);
  // No md: flagged, radius held, still valid.
  in = rig.next();
  in.md_valid = false;
  kf.update(in);
  EXPECT_TRUE(kf.output().flags & fusion::kDadNoDepth);
  EXPECT_TRUE(kf.output().valid);
  // A unit missing: its acceleration input is dropped and flagged.
  in = rig.next();
  in.b_valid = false;
  kf.update(in);
  EXPECT_TRUE(kf.output().flags & fusion::kDadAccelMissingB);
  EXPECT_TRUE(kf.output().valid);
  // Saturated accelerometer (beyond 17.5 g): dropped too.
  in = rig.next();
  in.accel_a_g[1] = 18.0f;
  kf.update(in);
  EXPECT_TRUE(kf.output().flags & fusion::kDadAccelMissingA);
  // No angles: prediction only, not valid.
  in = rig.next();
  in.angles_valid = false;
  kf.update(in);
  EXPECT_TRUE(kf.output().flags & fusion::kDadNoAngles);
  EXPECT_FALSE(kf.output().valid);
}

TEST(DadKfQr, HitInflatesQAndHandsOverToTheMeasurement) {
  // A hit (every accelerometer channel +18 g for 4 ticks) makes the predicted
  // A - B separation disagree with the DAD reference: Q grows by orders of
  // magnitude that tick (kDadShock) and the position does not jump.
  position_test::SyntheticRig rig(3);
  rig.hit_every_s = 0.0;
  DadKf kf;
  kf.init(DadKf::Settings{});
  for (int k = 0; k < 3000; ++k) kf.update(rig.next());
  const float q_quiet = kf.output().q_accel_var_a;
  fusion::DadKfInput in = rig.next();
  for (int j = 0; j < 3; ++j) in.accel_a_g[j] += 12.0f;  // A only: the separation changes
  kf.update(in);
  in = rig.next();
  kf.update(in);
  EXPECT_TRUE(kf.output().flags & fusion::kDadShock);
  EXPECT_GT(kf.output().q_accel_var_a, 100.0f * q_quiet);
  const auto& o = kf.output();
  double e = 0.0;
  for (size_t j = 0; j < 3; ++j) e = std::fmax(e, std::fabs(static_cast<double>(o.pos_a_ned_m[j]) - rig.pos_a()[j]));
  EXPECT_LT(e, 0.005);
}

}  // namespace

// The velocity difference Dv = Va - Vb + e_v: after the scalar updates its
// row is re-derived from A's and B's (dad::axis_rederive_dv), so the
// direction Va - Vb - Dv keeps its true variance, this tick's rigid noise
// rigid_var / dt^2, however large the velocity variances grow. Hit-sized
// process noise (a 45 g ringing's acceleration error) on both IMUs, the
// probe's measurement variances, 400 ticks per trial.
TEST(DadKfAxes, RederivedVelocityDifferenceKeepsItsRigidVariance) {
  namespace dad = fusion::dad;
  std::mt19937 rng(6071);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f), q(1.0e5f, 2.0e7f);
  const float dt = 1.0f / 204.8f, rigid_var = 1.0e-8f, ev = rigid_var / (dt * dt);
  const double evd = static_cast<double>(ev);
  double worst_rel = 0.0, worst_unrederived = 0.0;
  double max_var_v = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    dad::AxisKf kf, plain;
    for (int k = 0; k < dad::kAxisStates; ++k) kf.P[k][k] = 1.0f;
    dad::axis_predict(kf, 0.0f, 0.0f, dt, 1.0f, 1.0f, rigid_var);
    dad::axis_rederive_dv(kf, ev);
    plain = kf;
    for (int tick = 0; tick < 400; ++tick) {
      const bool hit = tick % 100 < 40;  // 0.2 s of ringing every 0.5 s
      const float qa = hit ? q(rng) : 10.0f, qb = hit ? q(rng) : 10.0f;
      const float aa = 400.0f * u(rng), ab = 400.0f * u(rng);
      const float z[3] = {kf.x[dad::kAxPa] + 0.001f * u(rng), kf.x[dad::kAxPb] + 0.001f * u(rng),
                          kf.x[dad::kAxPa] - kf.x[dad::kAxPb] + 1.0e-4f * u(rng)};
      const float r[3] = {1.0e-6f, 1.0e-6f, 1.0e-8f};
      for (dad::AxisKf* f : {&kf, &plain}) {
        dad::axis_predict(*f, aa, ab, dt, qa, qb, rigid_var);
        ASSERT_TRUE(dad::axis_update(*f, z, r));
      }
      dad::axis_rederive_dv(kf, ev);
      // u' P u for u = e_Va - e_Vb - e_Dv, in double from the float P.
      const auto quad = [](const dad::AxisKf& f) {
        const int idx[3] = {dad::kAxVa, dad::kAxVb, dad::kAxDv};
        const double w[3] = {1.0, -1.0, -1.0};
        double s = 0.0;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) s += w[i] * w[j] * static_cast<double>(f.P[idx[i]][idx[j]]);
        return s;
      };
      const double v = quad(kf);
      worst_rel = std::max(worst_rel, std::fabs(v - evd) / evd);
      worst_unrederived = std::max(worst_unrederived, std::fabs(quad(plain) - evd) / evd);
      max_var_v = std::max(max_var_v, static_cast<double>(kf.P[dad::kAxVa][dad::kAxVa]));
      ASSERT_GT(v, 0.0) << "trial " << trial << " tick " << tick;
      // Still the same filter: Dv's row is what the update would give, to
      // the float precision of the entries.
      for (int c = 0; c < dad::kAxisStates; ++c) {
        EXPECT_NEAR(kf.P[dad::kAxDv][c], kf.P[c][dad::kAxDv], 0.0f);
      }
      EXPECT_FLOAT_EQ(kf.x[dad::kAxDv], kf.x[dad::kAxVa] - kf.x[dad::kAxVb]);
    }
  }
  std::printf("velocity variance up to %.0f (m/s)^2; |u'Pu - rigid| / rigid: re-derived %.3f, as updated %.3f\n",
              max_var_v, worst_rel, worst_unrederived);
  EXPECT_GT(max_var_v, 100.0);  // the test reached hit-sized variances
  // Measured: re-derived 0.06, as the updates left it 0.39 (the soak's
  // -8.6e-4 was -3 times the rigid variance).
  EXPECT_LT(worst_rel, 0.15);
}
