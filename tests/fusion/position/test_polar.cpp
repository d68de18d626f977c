// Polar/spherical positions of thesis §5.1.1 (eq 5.1.1-5.1.15), the radius
// equations (5.1.7-5.1.9, general form), the double integration baseline,
// and the DAD-KF on noiseless probe-sim runs with the truth angles: the
// position maths must be exact where the physics is.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fusion/dadkf.hpp"
#include "fusion/position.hpp"
#include "helpers.hpp"

namespace {

using fusion::Vec3f;
constexpr float kDeg = 0.0174532925f;

TEST(Polar, RigAxesAreDesignSection4) {
  for (float ty = 0.0f; ty <= 180.0f; ty += 15.0f) {
    for (float tz = 0.0f; tz < 360.0f; tz += 30.0f) {
      const fusion::RigAxes a = fusion::rig_axes(ty, tz);
      const Vec3f u = fusion::arm_direction(ty, tz);
      EXPECT_NEAR(u.x, std::sin(ty * kDeg) * std::cos(tz * kDeg), 1e-6f);
      EXPECT_NEAR(u.y, std::sin(ty * kDeg) * std::sin(tz * kDeg), 1e-6f);
      EXPECT_NEAR(u.z, -std::cos(ty * kDeg), 1e-6f);
      EXPECT_NEAR(mathf::norm(a.x_s - u), 0.0f, 1e-6f);
      // Orthonormal and right-handed: y_s = z_s x x_s, y_s horizontal.
      EXPECT_NEAR(mathf::norm(mathf::cross(a.z_s, a.x_s) - a.y_s), 0.0f, 2e-6f);
      EXPECT_NEAR(mathf::dot(a.x_s, a.z_s), 0.0f, 1e-6f);
      EXPECT_NEAR(a.y_s.z, 0.0f, 1e-7f);
      // At rest the specific force is +1 g "up" in NED, i.e. gravity reaction:
      // expressed in sensor axes and converted back it gives zero kinematic acceleration.
      const Vec3f up{0.0f, 0.0f, -1.0f};
      const Vec3f f_s{mathf::dot(up, a.x_s), mathf::dot(up, a.y_s), mathf::dot(up, a.z_s)};
      const Vec3f acc = fusion::kinematic_accel_ned_mps2(f_s, a);
      EXPECT_LT(mathf::max_abs(acc), 2e-5f) << ty << " " << tz;
      EXPECT_NEAR(fusion::along_arm_accel_mps2(f_s.x, ty), 0.0f, 2e-5f);
    }
  }
}

TEST(Polar, RadiusEquationsLiteral) {
  // An IMU at 0.4 m turning at w_perp: dS = rho * arc (eq 5.1.7).
  float rho = 0.0f;
  ASSERT_TRUE(fusion::radius_from_arc(0.4f * 0.01f, 0.01f, 1e-6f, rho));
  EXPECT_NEAR(rho, 0.4f, 1e-6f);
  EXPECT_FALSE(fusion::radius_from_arc(0.001f, 0.0f, 1e-6f, rho));
  EXPECT_EQ(rho, 0.0f);
  // Eq 5.1.8: a_x = -rho w^2.
  ASSERT_TRUE(fusion::radius_single_acc(-0.4f * 0.25f, 0.25f, 1e-3f, rho));
  EXPECT_NEAR(rho, 0.4f, 1e-6f);
  EXPECT_FALSE(fusion::radius_single_acc(-0.1f, 1e-5f, 1e-3f, rho));
  // Eq 5.1.9: (rho + D)/rho = a_xB/a_xA with D = 0.6.
  const float w2 = 0.3f;
  ASSERT_TRUE(fusion::radius_dual_acc(-0.4f * w2, -1.0f * w2, 0.6f, 1e-3f, rho));
  EXPECT_NEAR(rho, 0.4f, 1e-5f);
  EXPECT_NEAR((rho + 0.6f) / rho, (-1.0f * w2) / (-0.4f * w2), 1e-4f);
  EXPECT_FALSE(fusion::radius_dual_acc(-0.1f, -0.1f, 0.6f, 1e-3f, rho));  // no difference: no rotation
  // Non-finite inputs are refused, never NaN.
  const float nan = std::nanf("");
  EXPECT_FALSE(fusion::radius_from_arc(nan, 0.1f, 0.0f, rho));
  EXPECT_FALSE(fusion::radius_single_acc(-0.1f, nan, 0.0f, rho));
  EXPECT_FALSE(fusion::radius_dual_acc(nan, 1.0f, 0.6f, 0.0f, rho));
  EXPECT_EQ(rho, 0.0f);
}

TEST(Polar, PerpendicularRateIsGeneralForm) {
  // DESIGN.md §10: ty'^2 + tz'^2 sin^2 ty; equals the thesis's ty'^2 + tz'^2 at ty = 90.
  const float r = kDeg;
  EXPECT_NEAR(fusion::perpendicular_rate2_radps2(90.0f, 20.0f, 10.0f), (400.0f + 100.0f) * r * r, 1e-7f);
  EXPECT_NEAR(fusion::perpendicular_rate2_radps2(30.0f, 20.0f, 10.0f), (100.0f + 400.0f * 0.25f) * r * r, 1e-7f);
  EXPECT_NEAR(fusion::perpendicular_rate2_radps2(0.0f, 20.0f, 0.0f), 0.0f, 1e-9f);  // spin about the arm
}

TEST(Polar, ChordAndArc) {
  const Vec3f u0 = fusion::arm_direction(90.0f, 10.0f), u1 = fusion::arm_direction(90.0f, 12.0f);
  EXPECT_NEAR(fusion::chord_angle_rad(u0, u1), 2.0f * kDeg, 2e-6f);
  EXPECT_NEAR(fusion::angular_arc_rad(90.0f, 359.0f, 90.0f, 1.0f), 2.0f * kDeg, 2e-6f);  // circular
  EXPECT_NEAR(fusion::angular_arc_rad(30.0f, 0.0f, 30.0f, 2.0f), 2.0f * kDeg * 0.5f, 2e-6f);
  // Displacement of eq 5.1.10-5.1.12 is rho (u_t - u_t-1); the down step is
  // rho [(1 - cos ty,t) - (1 - cos ty,t-1)] as eq 5.1.12 prints it.
  const Vec3f a = fusion::arm_direction(20.0f, 40.0f), b = fusion::arm_direction(25.0f, 41.0f);
  const Vec3f d = fusion::polar_displacement(0.4f, a, b);
  EXPECT_NEAR(d.z, 0.4f * ((1.0f - std::cos(25.0f * kDeg)) - (1.0f - std::cos(20.0f * kDeg))), 1e-6f);
  EXPECT_NEAR(d.x,
              0.4f * (std::sin(25.0f * kDeg) * std::cos(41.0f * kDeg) - std::sin(20.0f * kDeg) * std::cos(40.0f * kDeg)),
              1e-6f);
}

TEST(Polar, KahanSumDoesNotDrift) {
  // 17.7 million steps of +-1e-4 m that cancel in pairs, plus a net 1 um per
  // pair: plain float summation around a 1 m offset loses all of it.
  fusion::KahanVec3 k;
  k.reset(Vec3f{1.0f, -1.0f, 0.5f});
  for (int i = 0; i < 8'850'000; ++i) {
    k.add(Vec3f{1.0e-4f + 1.0e-6f, 0.0f, 0.0f});
    k.add(Vec3f{-1.0e-4f, 0.0f, 0.0f});
  }
  EXPECT_NEAR(k.value().x, 1.0f + 8.85f, 2e-3f);
  EXPECT_NEAR(k.value().y, -1.0f, 1e-7f);
  k.add(Vec3f{std::nanf(""), 0.0f, 0.0f});  // ignored
  EXPECT_TRUE(mathf::finite(k.value()));
}

TEST(Polar, RadiusEstimatorLeastSquaresAndGate) {
  fusion::RadiusEstimator e;
  fusion::RadiusEstimator::Settings s;
  s.prior_m = 1.0f;
  s.min_info = 0.5f;
  s.gate_fraction = 0.2f;
  s.gate_after_info = 1.0f;
  e.init(s);
  EXPECT_FLOAT_EQ(e.rho_m(), 1.0f);
  EXPECT_FALSE(e.estimated());
  std::mt19937 rng(7);
  std::normal_distribution<float> n(0.0f, 0.01f);
  for (int i = 0; i < 200; ++i) {
    const float x = 0.1f + 0.001f * static_cast<float>(i);
    e.add(0.4f * x + n(rng), x);
  }
  EXPECT_TRUE(e.estimated());
  EXPECT_NEAR(e.rho_m(), 0.4f, 0.01f);
  // A burst of wrong samples (a hit: arc without depth) is gated out.
  for (int i = 0; i < 50; ++i) e.add(0.05f, 0.3f);
  EXPECT_NEAR(e.rho_m(), 0.4f, 0.01f);
  EXPECT_GE(e.gated(), 50u);
  e.add(std::nanf(""), 1.0f);
  EXPECT_EQ(e.rejected(), 1u);
}

// --- noiseless probe-sim runs with the truth angles ---

struct Errors {
  position_test::Rms3 a, b;
  float rho_a = 0.0f, rho_b = 0.0f;
};

Errors run_filter(const position_test::SimRun& r, fusion::DadKf::Settings s) {
  fusion::DadKf kf;
  EXPECT_EQ(kf.init(s), fusion::DadKf::Status::kOk);
  Errors e;
  for (size_t k = 0; k < r.samples.size(); ++k) {
    kf.update(position_test::input_at(r, k));
    const auto& o = kf.output();
    EXPECT_TRUE(o.valid) << k;
    e.a.add(o.pos_a_ned_m, r.truth[k].a_ned_m);
    e.b.add(o.pos_b_ned_m, r.truth[k].b_ned_m);
  }
  e.rho_a = kf.output().rho_a_m;
  e.rho_b = kf.output().rho_b_m;
  return e;
}

TEST(PolarNoiseless, MeasuredDepthRadiusAndPositions) {
  const auto r = position_test::simulate("case1", 9001, probe::sim::SimOptions::noiseless());
  fusion::DadKf::Settings s;
  s.mode = fusion::DadKf::Mode::kMeasuredDepth;
  const Errors e = run_filter(r, s);
  std::printf("noiseless case1, md: rho_A %.5f, RMS A %.2e %.2e %.2e B %.2e %.2e %.2e m\n", static_cast<double>(e.rho_a), e.a.rms(0),
              e.a.rms(1), e.a.rms(2), e.b.rms(0), e.b.rms(1), e.b.rms(2));
  EXPECT_NEAR(e.rho_a, 0.4f, 0.4f * 2e-3f);  // eq 5.1.7 from the md of the arc
  EXPECT_NEAR(e.rho_b, 1.0f, 2e-3f);
  EXPECT_LT(e.a.max_abs, 1.0e-3);
  EXPECT_LT(e.b.max_abs, 2.0e-3);
}

TEST(PolarNoiseless, StretchedDepthStillWorks) {
  // Drill-string stretch of 2.5 m per 1000 m: the md radius grows by 0.25 %.
  const auto r = position_test::simulate("case1", 9001, probe::sim::SimOptions::noiseless(), 2.5);
  fusion::DadKf::Settings s;
  const Errors e = run_filter(r, s);
  EXPECT_NEAR(e.rho_a, 0.4f * 1.0025f, 0.4f * 2e-3f);
  EXPECT_LT(e.a.max_abs, 3.0e-3);
  EXPECT_LT(e.b.max_abs, 4.0e-3);
}

TEST(PolarNoiseless, AccelerometerRadiusAndPositions) {
  const auto r = position_test::simulate("case1", 9001, probe::sim::SimOptions::noiseless());
  for (auto src : {fusion::DadKf::AccRadius::kDualAcc, fusion::DadKf::AccRadius::kSingleAccA,
                   fusion::DadKf::AccRadius::kSingleAccEach}) {
    fusion::DadKf::Settings s;
    s.mode = fusion::DadKf::Mode::kAccelerometers;
    s.acc_radius = src;
    const Errors e = run_filter(r, s);
    std::printf("noiseless case1, acc radius %d: rho_A %.5f rho_B %.5f, RMS A %.2e %.2e %.2e B %.2e %.2e %.2e m\n",
                static_cast<int>(src), static_cast<double>(e.rho_a), static_cast<double>(e.rho_b), e.a.rms(0), e.a.rms(1), e.a.rms(2), e.b.rms(0), e.b.rms(1),
                e.b.rms(2));
    EXPECT_NEAR(e.rho_a, 0.4f, 0.4f * 0.01f) << static_cast<int>(src);
    EXPECT_NEAR(e.rho_b, 1.0f, 0.01f) << static_cast<int>(src);
    EXPECT_LT(e.a.worst_rms(), 3.0e-3) << static_cast<int>(src);
    EXPECT_LT(e.b.worst_rms(), 5.0e-3) << static_cast<int>(src);
  }
}

TEST(PolarNoiseless, DoubleIntegrationIsExactWithoutErrors) {
  // With ideal sensors and the truth attitude, gravity removal leaves the
  // true acceleration: the baseline's metres of drift (Table 5.1.1) are the
  // sensors' and the attitude's, not the integrator's.
  const auto r = position_test::simulate("case1", 9001, probe::sim::SimOptions::noiseless());
  fusion::DoubleIntegrator di[2];
  position_test::Rms3 e[2];
  for (size_t k = 0; k < r.samples.size(); ++k) {
    const auto in = position_test::input_at(r, k);
    const fusion::RigAxes ax = fusion::rig_axes(in.inclination_deg, in.azimuth_deg);
    if (k == 0) {
      di[0].reset(0.4f * ax.x_s);
      di[1].reset(1.0f * ax.x_s);
      continue;
    }
    const float* f[2] = {in.accel_a_g, in.accel_b_g};
    for (int u = 0; u < 2; ++u) {
      di[u].update(fusion::kinematic_accel_ned_mps2(Vec3f{f[u][0], f[u][1], f[u][2]}, ax), in.dt_s);
      const Vec3f p = di[u].pos_ned_m();
      const float p3[3] = {p.x, p.y, p.z};
      e[u].add(p3, u == 0 ? r.truth[k].a_ned_m : r.truth[k].b_ned_m);
    }
  }
  std::printf("noiseless double integration: max |err| A %.2e B %.2e m\n", e[0].max_abs, e[1].max_abs);
  EXPECT_LT(e[0].max_abs, 0.01);
  EXPECT_LT(e[1].max_abs, 0.02);
}

}  // namespace
