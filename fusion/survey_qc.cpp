// Single-station survey QC: ../shared/reference/wellpath.md §4.
#include "fusion/survey_qc.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace fusion::wellpath {

namespace {

constexpr float kRadToDeg = 180.0f / std::numbers::pi_v<float>;

bool finite3(const float (&v)[3]) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

/// v / max|v_i| into `unit_scaled` and max|v_i| into `scale` (0 for a zero
/// vector): the squares of the scaled components cannot overflow.
void scaled(const float (&v)[3], float (&unit_scaled)[3], float& scale) {
  scale = std::fmax(std::fabs(v[0]), std::fmax(std::fabs(v[1]), std::fabs(v[2])));
  for (int i = 0; i < 3; ++i) unit_scaled[i] = scale > 0.0f ? v[i] / scale : 0.0f;
}

float norm(const float (&v)[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

bool usable(const QcReference& ref, const QcTolerance& tol) {
  return std::isfinite(ref.gravity_g) && ref.gravity_g > 0.0f && std::isfinite(ref.field_mgauss) &&
         ref.field_mgauss > 0.0f && std::isfinite(ref.dip_deg) && std::fabs(ref.dip_deg) <= 90.0f &&
         std::isfinite(tol.gravity_g) && tol.gravity_g >= 0.0f && std::isfinite(tol.field_mgauss) &&
         tol.field_mgauss >= 0.0f && std::isfinite(tol.dip_deg) && tol.dip_deg >= 0.0f;
}

}  // namespace

const char* to_string(QcVerdict v) {
  switch (v) {
    case QcVerdict::kPass: return "pass";
    case QcVerdict::kFail: return "fail";
    case QcVerdict::kInvalid: return "invalid";
  }
  return "unknown";
}

QcResult survey_qc_values(float gtotal_g, float btotal_mgauss, float dip_deg, const QcReference& ref,
                          const QcTolerance& tol) {
  QcResult r{};
  if (!usable(ref, tol) || !std::isfinite(gtotal_g) || !std::isfinite(btotal_mgauss) ||
      !std::isfinite(dip_deg))
    return r;  // kInvalid, all zeros
  r.gtotal_g = gtotal_g;
  r.btotal_mgauss = btotal_mgauss;
  r.dip_deg = dip_deg;
  r.gravity_error_g = gtotal_g - ref.gravity_g;
  r.field_error_mgauss = btotal_mgauss - ref.field_mgauss;
  r.dip_error_deg = dip_deg - ref.dip_deg;
  // Differences of finite floats can overflow (1e38 − (−1e38)): such a value
  // is far outside any tolerance, so report it as the largest float.
  const auto fix = [](float& e) {
    if (!std::isfinite(e)) e = std::copysign(std::numeric_limits<float>::max(), e);
  };
  fix(r.gravity_error_g);
  fix(r.field_error_mgauss);
  fix(r.dip_error_deg);
  if (!(std::fabs(r.gravity_error_g) <= tol.gravity_g)) r.failed |= kQcGravity;
  if (!(std::fabs(r.field_error_mgauss) <= tol.field_mgauss)) r.failed |= kQcField;
  if (!(std::fabs(r.dip_error_deg) <= tol.dip_deg)) r.failed |= kQcDip;
  r.verdict = r.failed ? QcVerdict::kFail : QcVerdict::kPass;
  return r;
}

QcResult survey_qc(const float (&accel_g)[3], const float (&mag_mgauss)[3], const QcReference& ref,
                   const QcTolerance& tol) {
  if (!finite3(accel_g) || !finite3(mag_mgauss)) return QcResult{};
  float a[3], b[3], sa = 0.0f, sb = 0.0f;
  scaled(accel_g, a, sa);
  scaled(mag_mgauss, b, sb);
  if (!(sa > 0.0f) || !(sb > 0.0f)) return QcResult{};  // no direction: dip undefined
  const float na = norm(a), nb = norm(b);  // in [1, √3]
  // Magnitudes: scale·|scaled| may exceed FLT_MAX only for absurd inputs.
  float gtotal_g = sa * na;
  float btotal_mgauss = sb * nb;
  if (!std::isfinite(gtotal_g)) gtotal_g = std::numeric_limits<float>::max();
  if (!std::isfinite(btotal_mgauss)) btotal_mgauss = std::numeric_limits<float>::max();
  // g = −a points down; dip = atan2(g·B, |g × B|), positive when B points down.
  const float dot = -(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
  const float cx = a[1] * b[2] - a[2] * b[1];
  const float cy = a[2] * b[0] - a[0] * b[2];
  const float cz = a[0] * b[1] - a[1] * b[0];
  const float dip_deg = std::atan2(dot, std::sqrt(cx * cx + cy * cy + cz * cz)) * kRadToDeg;
  return survey_qc_values(gtotal_g, btotal_mgauss, dip_deg, ref, tol);
}

}  // namespace fusion::wellpath
