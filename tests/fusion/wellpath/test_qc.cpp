// Single-station survey QC (wellpath.md §4): Gtotal, Btotal and dip against
// a reference, verdicts at and around the tolerances, and invalid inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "fusion/survey_qc.hpp"

namespace wp = fusion::wellpath;
using wp::QcVerdict;

namespace {

constexpr float kDeg = std::numbers::pi_v<float> / 180.0f;

/// Sensor vectors of a tool at rest: frame x north, y east, z up (so the
/// accelerometer reads +1 g·gravity on z), rotated by roll/pitch/yaw into
/// arbitrary sensor axes. Field of magnitude b at dip (down positive).
void make_survey(float g, float b, float dip_deg, float roll_deg, float pitch_deg, float yaw_deg,
                 float (&acc)[3], float (&mag)[3]) {
  const float a0[3] = {0.0f, 0.0f, g};
  const float m0[3] = {b * std::cos(dip_deg * kDeg), 0.0f, -b * std::sin(dip_deg * kDeg)};
  const float cr = std::cos(roll_deg * kDeg), sr = std::sin(roll_deg * kDeg);
  const float cp = std::cos(pitch_deg * kDeg), sp = std::sin(pitch_deg * kDeg);
  const float cy = std::cos(yaw_deg * kDeg), sy = std::sin(yaw_deg * kDeg);
  // R = Rz(yaw) Ry(pitch) Rx(roll), applied to both vectors.
  const float r[3][3] = {{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
                         {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
                         {-sp, cp * sr, cp * cr}};
  for (int i = 0; i < 3; ++i) {
    acc[i] = r[i][0] * a0[0] + r[i][1] * a0[1] + r[i][2] * a0[2];
    mag[i] = r[i][0] * m0[0] + r[i][1] * m0[1] + r[i][2] * m0[2];
  }
}

}  // namespace

TEST(WellpathSurveyQc, CalgaryReferenceSurveyPassesInAnyAttitude) {
  const wp::QcReference ref{};  // thesis site, DESIGN.md §4
  EXPECT_NEAR(ref.dip_deg, std::acos(16115.0 / 56125.0) * 180.0 / std::numbers::pi, 1e-3);
  for (float roll : {0.0f, 33.0f, 170.0f}) {
    for (float pitch : {0.0f, -60.0f, 89.0f}) {
      float a[3], m[3];
      make_survey(1.0f, 561.25f, ref.dip_deg, roll, pitch, 123.0f, a, m);
      const wp::QcResult r = wp::survey_qc(a, m, ref);
      EXPECT_EQ(r.verdict, QcVerdict::kPass) << roll << " " << pitch;
      EXPECT_EQ(r.failed, 0);
      EXPECT_NEAR(r.gtotal_g, 1.0f, 1e-6f);
      EXPECT_NEAR(r.btotal_mgauss, 561.25f, 1e-3f);
      EXPECT_NEAR(r.dip_deg, ref.dip_deg, 2e-4f);
    }
  }
}

TEST(WellpathSurveyQc, DipSignIsDownPositive) {
  // Southern hemisphere (wellpath.md §2, Bass Strait dip −70°): field points up.
  float a[3], m[3];
  make_survey(1.0f, 610.0f, -70.0f, 10.0f, 20.0f, 30.0f, a, m);
  const wp::QcResult r = wp::survey_qc(a, m, {1.0f, 610.0f, -70.0f});
  EXPECT_EQ(r.verdict, QcVerdict::kPass);
  EXPECT_NEAR(r.dip_deg, -70.0f, 2e-4f);
  // Near the magnetic pole the atan2 form keeps its digits.
  make_survey(1.0f, 600.0f, 89.99f, 0.0f, 0.0f, 0.0f, a, m);
  EXPECT_NEAR(wp::survey_qc(a, m).dip_deg, 89.99f, 1e-4f);
}

TEST(WellpathSurveyQc, VerdictsAtTheTolerances) {
  // Values chosen so the differences are exact in float: at the tolerance
  // passes (|Δ| ≤ tol), one ulp beyond fails.
  const wp::QcReference ref{1.0f, 561.25f, 73.25f};
  const wp::QcTolerance tol{0.00390625f, 3.0f, 0.25f};  // 2⁻⁸ g, 300 nT, 0.25°
  EXPECT_EQ(wp::survey_qc_values(1.0f + 0.00390625f, 564.25f, 73.5f, ref, tol).verdict, QcVerdict::kPass);
  EXPECT_EQ(wp::survey_qc_values(1.0f - 0.00390625f, 558.25f, 73.0f, ref, tol).verdict, QcVerdict::kPass);
  const wp::QcResult g = wp::survey_qc_values(std::nextafter(1.00390625f, 2.0f), 561.25f, 73.25f, ref, tol);
  EXPECT_EQ(g.verdict, QcVerdict::kFail);
  EXPECT_EQ(g.failed, wp::kQcGravity);
  const wp::QcResult b = wp::survey_qc_values(1.0f, std::nextafter(558.25f, 0.0f), 73.25f, ref, tol);
  EXPECT_EQ(b.failed, wp::kQcField);
  EXPECT_LT(b.field_error_mgauss, -3.0f);
  const wp::QcResult d = wp::survey_qc_values(1.0f, 561.25f, std::nextafter(73.5f, 90.0f), ref, tol);
  EXPECT_EQ(d.failed, wp::kQcDip);
  const wp::QcResult all = wp::survey_qc_values(1.1f, 600.0f, 70.0f, ref, tol);
  EXPECT_EQ(all.failed, wp::kQcGravity | wp::kQcField | wp::kQcDip);
  EXPECT_EQ(all.verdict, QcVerdict::kFail);
  EXPECT_STREQ(wp::to_string(all.verdict), "fail");
}

TEST(WellpathSurveyQc, DefaultTolerancesAroundTheEdgesFromVectors) {
  // wellpath.md §4 defaults: G ±3 mg, B ±300 nT (3 mgauss), dip ±0.25°;
  // surveys 10 % inside and 10 % outside each, built as sensor vectors.
  const wp::QcReference ref{1.0f, 500.0f, 72.0f};
  const wp::QcTolerance tol{};
  EXPECT_FLOAT_EQ(tol.gravity_g, 0.003f);
  EXPECT_FLOAT_EQ(tol.field_mgauss, 3.0f);
  EXPECT_FLOAT_EQ(tol.dip_deg, 0.25f);
  struct Case {
    float g, b, dip;
    uint8_t failed;
  };
  const Case cases[] = {
      {1.0027f, 500.0f, 72.0f, 0},         {1.0033f, 500.0f, 72.0f, wp::kQcGravity},
      {0.9973f, 500.0f, 72.0f, 0},         {0.9967f, 500.0f, 72.0f, wp::kQcGravity},
      {1.0f, 502.7f, 72.0f, 0},            {1.0f, 503.3f, 72.0f, wp::kQcField},
      {1.0f, 497.3f, 72.0f, 0},            {1.0f, 496.7f, 72.0f, wp::kQcField},
      {1.0f, 500.0f, 72.225f, 0},          {1.0f, 500.0f, 72.275f, wp::kQcDip},
      {1.0f, 500.0f, 71.775f, 0},          {1.0f, 500.0f, 71.725f, wp::kQcDip},
      {1.0033f, 503.3f, 72.275f, wp::kQcGravity | wp::kQcField | wp::kQcDip},
  };
  for (const Case& c : cases) {
    float a[3], m[3];
    make_survey(c.g, c.b, c.dip, 25.0f, 47.0f, 300.0f, a, m);
    const wp::QcResult r = wp::survey_qc(a, m, ref, tol);
    EXPECT_EQ(r.failed, c.failed) << c.g << " " << c.b << " " << c.dip;
    EXPECT_EQ(r.verdict, c.failed ? QcVerdict::kFail : QcVerdict::kPass);
    EXPECT_NEAR(r.gravity_error_g, c.g - ref.gravity_g, 1e-6f);
    EXPECT_NEAR(r.field_error_mgauss, c.b - ref.field_mgauss, 1e-3f);
    EXPECT_NEAR(r.dip_error_deg, c.dip - ref.dip_deg, 1e-3f);
  }
}

TEST(WellpathSurveyQc, InvalidInputsGiveInvalidNeverNaN) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float good_a[3] = {0.0f, 0.0f, 1.0f}, good_m[3] = {160.0f, 0.0f, -537.0f};
  const float zero[3] = {0.0f, 0.0f, 0.0f}, with_nan[3] = {0.0f, nan, 1.0f}, with_inf[3] = {inf, 0.0f, 1.0f};
  const auto check_invalid = [](const wp::QcResult& r) {
    EXPECT_EQ(r.verdict, QcVerdict::kInvalid);
    EXPECT_EQ(r.gtotal_g, 0.0f);
    EXPECT_EQ(r.dip_deg, 0.0f);
    EXPECT_EQ(r.failed, 0);
  };
  check_invalid(wp::survey_qc(zero, good_m));
  check_invalid(wp::survey_qc(good_a, zero));
  check_invalid(wp::survey_qc(with_nan, good_m));
  check_invalid(wp::survey_qc(good_a, with_inf));
  check_invalid(wp::survey_qc(good_a, good_m, {0.0f, 500.0f, 70.0f}));
  check_invalid(wp::survey_qc(good_a, good_m, {1.0f, nan, 70.0f}));
  check_invalid(wp::survey_qc(good_a, good_m, {1.0f, 500.0f, 95.0f}));
  check_invalid(wp::survey_qc(good_a, good_m, {}, {-0.001f, 3.0f, 0.25f}));
  check_invalid(wp::survey_qc(good_a, good_m, {}, {0.003f, inf, 0.25f}));
  check_invalid(wp::survey_qc_values(nan, 500.0f, 70.0f));
  EXPECT_STREQ(wp::to_string(QcVerdict::kInvalid), "invalid");

  // Absurd but finite vectors: no overflow, just a failure.
  const float huge[3] = {3e38f, -3e38f, 3e38f}, tiny[3] = {1e-40f, 0.0f, 1e-40f};
  for (const auto* v : {&huge, &tiny}) {
    const wp::QcResult r = wp::survey_qc(*v, good_m);
    EXPECT_EQ(r.verdict, QcVerdict::kFail);
    EXPECT_TRUE(std::isfinite(r.gtotal_g) && std::isfinite(r.dip_deg) && std::isfinite(r.gravity_error_g));
  }
  const wp::QcResult far = wp::survey_qc_values(3e38f, -3e38f, 0.0f, {1.0f, 3e38f, 0.0f});
  EXPECT_TRUE(std::isfinite(far.field_error_mgauss));
  EXPECT_EQ(far.verdict, QcVerdict::kFail);
}
