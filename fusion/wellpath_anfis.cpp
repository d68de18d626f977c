#include "fusion/wellpath_anfis.hpp"
#include "mathf/trig.hpp"

#include <cmath>

#include "anfis/sugeno.hpp"

// The trained tables (anfis/generated/, probe-train from the wellpath_* lines
// of anfis/models/manifest.txt). Absent tables leave the level untrained
// (zero correction, equal weights) so a retraining from scratch can build.
#if __has_include("wellpath_global.hpp")
#include "wellpath_global.hpp"
#define PROBE_HAVE_WELLPATH_GLOBAL 1
#endif
#if __has_include("wellpath_local_a.hpp") && __has_include("wellpath_local_b.hpp")
#include "wellpath_local_a.hpp"
#include "wellpath_local_b.hpp"
#define PROBE_HAVE_WELLPATH_LOCAL 1
#endif
// Where the local models' training data lie (probe-train --coverage-cells).
// Without them the local level is used wherever its tables are.
#if __has_include("wellpath_local_a_coverage.hpp") && __has_include("wellpath_local_b_coverage.hpp")
#include "wellpath_local_a_coverage.hpp"
#include "wellpath_local_b_coverage.hpp"
#define PROBE_HAVE_WELLPATH_COVERAGE 1
#endif

namespace fusion {

using mathf::sincos_rad;

namespace {

float clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }

#if defined(PROBE_HAVE_WELLPATH_GLOBAL) || defined(PROBE_HAVE_WELLPATH_LOCAL)
void model_flags(uint8_t anfis_flags, bool from_rules, uint32_t& flags) {
  if ((anfis_flags & anfis::kClamped) != 0u) flags |= kWpModelClamped;
  if (!from_rules) flags |= kWpModelFallback;
}
#endif

bool finite_d(double x) { return std::isfinite(x); }

}  // namespace

float WellpathAnfis::ddtgfs_mgauss(float field_mgauss, float ref_mgauss) {
  // eq 5.2.7: | |B_s| - B |.
  if (!finite(field_mgauss) || !finite(ref_mgauss)) return 0.0f;
  const float d = std::fabs(field_mgauss - ref_mgauss);
  return finite(d) ? d : 0.0f;
}

float WellpathAnfis::ddgfhi_mgauss(float horizontal_mgauss, float ref_mgauss) {
  // eq 5.2.8 with the tilt-compensated horizontal field (DESIGN.md §10).
  return ddtgfs_mgauss(horizontal_mgauss, ref_mgauss);
}

WellpathGlobalFeatures WellpathAnfis::global_features(const std::array<float, kWellpathUnits>& ddtgfs,
                                                      const std::array<float, kWellpathUnits>& ddgfhi,
                                                      float azi_a_deg, float azi_b_deg) {
  // §5.2.3: "the differences between the two sensors are used as input
  // values"; the sign says which unit is the more disturbed one.
  WellpathGlobalFeatures f;
  const float dt = ddtgfs[0] - ddtgfs[1];
  const float dh = ddgfhi[0] - ddgfhi[1];
  f.d_ddtgfs_mgauss = finite(dt) ? dt : 0.0f;
  f.d_ddgfhi_mgauss = finite(dh) ? dh : 0.0f;
  f.azi_diff_deg = std::fabs(circular_diff_deg(azi_a_deg, azi_b_deg));  // 0 for non-finite
  return f;
}

float WellpathAnfis::global_weight_a(const WellpathGlobalFeatures& f, uint32_t& flags) {
#ifdef PROBE_HAVE_WELLPATH_GLOBAL
  const anfis::Output o = anfis::models::wellpath_global.evaluate({f.d_ddtgfs_mgauss, f.d_ddgfhi_mgauss, f.azi_diff_deg});
  model_flags(o.flags, o.from_rules(), flags);
  // A weight: the linear consequents can overshoot [0, 1] between rules.
  const float w = finite(o.y) ? o.y : 0.5f;
  return clampf(w, 0.0f, 1.0f);
#else
  (void)f;
  flags |= kWpGlobalUntrained;
  return 0.5f;
#endif
}

float WellpathAnfis::local_correction_deg(std::size_t unit, float azi_deg, float inc_deg, uint32_t& flags) {
  if (unit >= kWellpathUnits) return 0.0f;
#ifdef PROBE_HAVE_WELLPATH_LOCAL
  const std::array<float, 2> x = {wrap360_deg(azi_deg), finite(inc_deg) ? inc_deg : 90.0f};
  const anfis::Output o =
      unit == 0 ? anfis::models::wellpath_local_a.evaluate(x) : anfis::models::wellpath_local_b.evaluate(x);
  model_flags(o.flags, o.from_rules(), flags);
  const float c = finite(o.y) ? o.y : 0.0f;
  return clampf(c, -kMaxCorrection_deg, kMaxCorrection_deg);
#else
  (void)azi_deg;
  (void)inc_deg;
  flags |= kWpLocalUntrained;
  return 0.0f;
#endif
}

bool WellpathAnfis::local_covered(std::size_t unit, float azi_deg, float inc_deg) {
  if (unit >= kWellpathUnits || !finite(azi_deg) || !finite(inc_deg)) return false;
#ifdef PROBE_HAVE_WELLPATH_COVERAGE
  const std::array<float, 2> x = {wrap360_deg(azi_deg), inc_deg};
  return unit == 0 ? anfis::models::wellpath_local_a_coverage.covered(x)
                   : anfis::models::wellpath_local_b_coverage.covered(x);
#else
  return true;
#endif
}

float WellpathAnfis::teaching_weight_a(float err_a_deg, float err_b_deg) {
  const float s2 = kTeachingFloor_deg * kTeachingFloor_deg;
  // An azimuth error is at most 180 deg; the clamp also keeps e^2 finite.
  const float ea = finite(err_a_deg) ? clampf(std::fabs(err_a_deg), 0.0f, 180.0f) : 180.0f;
  const float eb = finite(err_b_deg) ? clampf(std::fabs(err_b_deg), 0.0f, 180.0f) : 180.0f;
  return (eb * eb + s2) / (ea * ea + eb * eb + 2.0f * s2);
}

float WellpathAnfis::fuse_azimuth_deg(float azi_a_deg, float azi_b_deg, float weight_a) {
  // Circular (DESIGN.md §3): the weighted mean of the unit vectors, written
  // as A plus the weighted share of the circular difference, which is the
  // same direction for two angles and never undefined (opposite azimuths
  // with w = 0.5 give A + 90, a finite, flagged-by-the-difference case).
  const float w = finite(weight_a) ? clampf(weight_a, 0.0f, 1.0f) : 0.5f;
  const float a = wrap360_deg(azi_a_deg);
  const float d = circular_diff_deg(azi_b_deg, a);
  const float ra = deg_to_rad(d);
  // Direction of w_A (1, 0) + w_B (cos d, sin d) relative to A.
  float s = 0.0f, c = 0.0f;
  sincos_rad(ra, s, c);
  const float x = w + (1.0f - w) * c;
  const float y = (1.0f - w) * s;
  const float m = (x == 0.0f && y == 0.0f) ? 0.5f * d : rad_to_deg(std::atan2(y, x));
  return wrap360_deg(a + m);
}

WellpathAnfis::Status WellpathAnfis::init(const Settings& settings) {
  const Settings def;
  s_ = settings;
  bool adjusted = false;
  for (std::size_t u = 0; u < kWellpathUnits; ++u) {
    if (!finite(s_.ref_field_mgauss[u]) || s_.ref_field_mgauss[u] <= 0.0f || s_.ref_field_mgauss[u] > 1.0e5f) {
      s_.ref_field_mgauss[u] = def.ref_field_mgauss[u];
      adjusted = true;
    }
    if (!finite(s_.ref_horizontal_mgauss[u]) || s_.ref_horizontal_mgauss[u] < 0.0f ||
        s_.ref_horizontal_mgauss[u] > s_.ref_field_mgauss[u]) {
      s_.ref_horizontal_mgauss[u] = def.ref_horizontal_mgauss[u];
      adjusted = true;
    }
  }
  auto fix = [&adjusted](double& v) {
    if (!finite_d(v) || std::fabs(v) > wellpath::kMaxDepth_m) {
      v = 0.0;
      adjusted = true;
    }
  };
  fix(s_.tie_on.north_m);
  fix(s_.tie_on.east_m);
  fix(s_.tie_on.tvd_m);
  out_ = WellpathAnfisOutput{};
  out_.position = s_.tie_on;
  have_prev_ = false;
  prev_md_m_ = 0.0;
  prev_fused_ = wellpath::Station{};
  return adjusted ? Status::kSettingsAdjusted : Status::kOk;
}

wellpath::Status WellpathAnfis::update(const WellpathStationInput& in) {
  uint32_t flags = 0;
  // A unit counts only with finite, in-range angles and field values.
  std::array<bool, kWellpathUnits> ok{};
  for (std::size_t u = 0; u < kWellpathUnits; ++u) {
    const WellpathUnitStation& s = in.unit[u];
    ok[u] = s.valid && finite(s.azi_deg) && finite(s.inc_deg) && s.inc_deg >= 0.0f && s.inc_deg <= 180.0f &&
            finite(s.field_mgauss) && finite(s.horizontal_mgauss);
  }
  if (!ok[0]) flags |= kWpUnitAMissing;
  if (!ok[1]) flags |= kWpUnitBMissing;
  const bool md_ok = finite_d(in.md_m) && std::fabs(in.md_m) <= wellpath::kMaxDepth_m &&
                     (!have_prev_ || in.md_m >= prev_md_m_ + wellpath::kMinInterval_m);
  if (!ok[0] && !ok[1]) flags |= kWpNoUnits;
  if (!md_ok) flags |= kWpBadStation;
  if ((flags & (kWpNoUnits | kWpBadStation)) != 0u) {
    out_.flags = flags;
    out_.path_status = !md_ok ? (finite_d(in.md_m) ? wellpath::Status::kDepthNotIncreasing
                                                   : wellpath::Status::kBadStation)
                              : wellpath::Status::kBadStation;
    return out_.path_status;
  }

  // Local level (§5.2.2): each unit's heading corrected by its own model.
  std::array<float, kWellpathUnits> azi{}, inc{};
  for (std::size_t u = 0; u < kWellpathUnits; ++u) {
    out_.correction_deg[u] = 0.0f;
    if (!ok[u]) {
      azi[u] = inc[u] = 0.0f;
      out_.ddtgfs_mgauss[u] = out_.ddgfhi_mgauss[u] = 0.0f;
      continue;
    }
    float c = 0.0f;
    if (s_.local_models) {
      // Outside the headings and inclinations its training runs took, the
      // local model only extrapolates: zero correction, flagged.
      if (s_.local_coverage && !local_covered(u, in.unit[u].azi_deg, in.unit[u].inc_deg)) {
        flags |= u == 0 ? kWpLocalOutsideA : kWpLocalOutsideB;
      } else {
        c = local_correction_deg(u, in.unit[u].azi_deg, in.unit[u].inc_deg, flags);
      }
    }
    out_.correction_deg[u] = c;
    azi[u] = wrap360_deg(in.unit[u].azi_deg + c);
    inc[u] = in.unit[u].inc_deg;
    // eq 5.2.7-5.2.8 on the unit's own survey.
    out_.ddtgfs_mgauss[u] = ddtgfs_mgauss(in.unit[u].field_mgauss, s_.ref_field_mgauss[u]);
    out_.ddgfhi_mgauss[u] = ddgfhi_mgauss(in.unit[u].horizontal_mgauss, s_.ref_horizontal_mgauss[u]);
  }

  // Global level (§5.2.3): the weight of A against B.
  float w_a = 0.5f;
  out_.features = WellpathGlobalFeatures{};
  if (ok[0] && ok[1]) {
    out_.features =
        global_features(out_.ddtgfs_mgauss, out_.ddgfhi_mgauss, in.unit[0].azi_deg, in.unit[1].azi_deg);
    w_a = s_.global_model ? global_weight_a(out_.features, flags) : 0.5f;
  } else {
    w_a = ok[0] ? 1.0f : 0.0f;
  }
  wellpath::Station fused;
  fused.md_m = in.md_m;
  fused.azi_deg = ok[0] && ok[1] ? fuse_azimuth_deg(azi[0], azi[1], w_a) : (ok[0] ? azi[0] : azi[1]);
  fused.inc_deg = ok[0] && ok[1] ? w_a * inc[0] + (1.0f - w_a) * inc[1] : (ok[0] ? inc[0] : inc[1]);
  fused.inc_deg = clampf(fused.inc_deg, 0.0f, 180.0f);

  wellpath::Position pos = s_.tie_on;
  wellpath::Status st = wellpath::Status::kOk;
  if (have_prev_) {
    wellpath::Step<float> step{};
    st = wellpath::step(wellpath::Method::kMinimumCurvature, prev_fused_, fused, step);
    if (st != wellpath::Status::kOk) {
      out_.flags = flags | kWpBadStation;
      out_.path_status = st;
      return st;
    }
    pos = out_.position;
    pos.north_m += step.d_north_m;
    pos.east_m += step.d_east_m;
    pos.tvd_m += step.d_tvd_m;
  }
  out_.position = pos;
  out_.station = fused;
  out_.weight_a = w_a;
  out_.azi_deg = azi;
  out_.inc_deg = inc;
  out_.flags = flags;
  out_.path_status = st;
  ++out_.stations;
  prev_fused_ = fused;
  prev_md_m_ = in.md_m;
  have_prev_ = true;
  return st;
}

void WellpathStationAverager::reset(double md_m) {
  md_m_ = md_m;
  for (std::size_t u = 0; u < kWellpathUnits; ++u) {
    azi_[u].reset();
    inc_[u].reset();
    field_[u].reset();
    horizontal_[u].reset();
  }
}

void WellpathStationAverager::add(std::size_t unit, float inc_deg, float azi_deg, float field_mgauss,
                                  float horizontal_mgauss) {
  if (unit >= kWellpathUnits) return;
  if (!finite(inc_deg) || !finite(azi_deg) || !finite(field_mgauss) || !finite(horizontal_mgauss)) return;
  azi_[unit].add(azi_deg);
  inc_[unit].add(inc_deg);
  field_[unit].add(field_mgauss);
  horizontal_[unit].add(horizontal_mgauss);
}

WellpathStationInput WellpathStationAverager::get() const {
  WellpathStationInput s;
  s.md_m = md_m_;
  for (std::size_t u = 0; u < kWellpathUnits; ++u) {
    WellpathUnitStation& o = s.unit[u];
    o.valid = inc_[u].count() > 0;
    if (!o.valid) continue;
    o.azi_deg = azi_[u].mean_deg();
    o.inc_deg = clampf(inc_[u].mean(), 0.0f, 180.0f);
    o.field_mgauss = field_[u].mean();
    o.horizontal_mgauss = horizontal_[u].mean();
  }
  return s;
}

}  // namespace fusion
