// Well path from survey stations. Formulas: ../shared/reference/wellpath.md
// §1 (minimum curvature, balanced tangential, radius of curvature) and §3
// (ASC spline, thesis eq 5.2.1–5.2.6). See wellpath.hpp for the contract.
#include "fusion/wellpath.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "fusion/angles.hpp"
#include "mathf/trig.hpp"

namespace fusion::wellpath {

using mathf::sin_rad;
using mathf::cos_rad;
using mathf::tan_rad;

namespace {

template <typename T>
constexpr T kDegToRad = std::numbers::pi_v<T> / T(180);
template <typename T>
constexpr T kRadToDeg = T(180) / std::numbers::pi_v<T>;

template <typename T>
bool finite(T x) {
  return std::isfinite(x);
}

bool position_valid(const Position& p) {
  const auto ok = [](double v) { return std::isfinite(v) && std::fabs(v) <= 10.0 * kMaxDepth_m; };
  return ok(p.north_m) && ok(p.east_m) && ok(p.tvd_m);
}

/// sin, cos and tan in T: float goes to mathf/trig.hpp (newlib's sinf,
/// cosf and tanf, with their 4.3 KB of range reduction, leave the M4 image),
/// double (host tools, the mcm/asc references) keeps std.
float sin_of(float x) { return sin_rad(x); }
float cos_of(float x) { return cos_rad(x); }
float tan_of(float x) { return tan_rad(x); }
double sin_of(double x) { return std::sin(x); }
double cos_of(double x) { return std::cos(x); }
double tan_of(double x) { return std::tan(x); }

/// sin(x)/x, with its series near 0 (radius of curvature's limits,
/// wellpath.md §1 "when ΔI or ΔA is zero, use the limit"). |x| ≤ π/2 here.
template <typename T>
T sinc(T x) {
  const T ax = std::fabs(x);
  if (ax < T(1e-3)) {
    const T x2 = x * x;
    return T(1) - x2 / T(6) + x2 * x2 / T(120);  // next term x⁶/5040 < 1e-21
  }
  return sin_of(x) / x;
}

/// Trig of one station, angles in radians. sin I is clamped at 0: in float,
/// 180° → 3.14159274 rad > π gives sin = −8.7e-8, and √ of a negative is NaN.
template <typename T>
struct StationTrig {
  T inc_rad, azi_rad, sin_inc, cos_inc, sin_azi, cos_azi;
};

template <typename T>
StationTrig<T> trig_of(const BasicStation<T>& s) {
  StationTrig<T> t{};
  t.inc_rad = s.inc_deg * kDegToRad<T>;
  t.azi_rad = wrap_azimuth_deg(s.azi_deg) * kDegToRad<T>;
  t.sin_inc = std::max(T(0), sin_of(t.inc_rad));
  t.cos_inc = cos_of(t.inc_rad);
  t.sin_azi = sin_of(t.azi_rad);
  t.cos_azi = cos_of(t.azi_rad);
  return t;
}

/// sin(β/2) and cos(β/2) from the two stations (see dogleg_rad in the header).
template <typename T>
void half_dogleg(const BasicStation<T>& a, const StationTrig<T>& ta, const BasicStation<T>& b,
                 const StationTrig<T>& tb, T& sin_half, T& cos_half) {
  const T d_inc_rad = (b.inc_deg - a.inc_deg) * kDegToRad<T>;
  const T d_azi_rad = azimuth_difference_deg(a.azi_deg, b.azi_deg) * kDegToRad<T>;
  const T mean_inc_rad = T(0.5) * (ta.inc_rad + tb.inc_rad);
  // √(sin I1 sin I2) as a product of roots: no underflow for tiny inclinations.
  const T root = std::sqrt(ta.sin_inc) * std::sqrt(tb.sin_inc);
  sin_half = std::hypot(sin_of(T(0.5) * d_inc_rad), root * sin_of(T(0.5) * d_azi_rad));
  cos_half = std::hypot(cos_of(mean_inc_rad), root * cos_of(T(0.5) * d_azi_rad));
}

}  // namespace

const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kBadStation: return "bad-station";
    case Status::kDepthNotIncreasing: return "depth-not-increasing";
    case Status::kDoglegUndefined: return "dogleg-undefined";
    case Status::kBadTieOn: return "bad-tie-on";
    case Status::kUnsupportedMethod: return "unsupported-method";
    case Status::kBufferTooSmall: return "buffer-too-small";
    case Status::kNoStations: return "no-stations";
    case Status::kNumerical: return "numerical";
  }
  return "unknown";
}

const char* to_string(Method m) {
  switch (m) {
    case Method::kMinimumCurvature: return "mcm";
    case Method::kBalancedTangential: return "tangential";
    case Method::kRadiusOfCurvature: return "radius";
    case Method::kAdvancedSplineCurve: return "asc";
  }
  return "unknown";
}

template <typename T>
T wrap_azimuth_deg(T azi_deg) {
  if (!finite(azi_deg)) return T(0);
  T r = std::fmod(azi_deg, T(360));
  if (r < T(0)) r += T(360);
  if (r >= T(360)) r -= T(360);  // −tiny + 360 rounds to 360
  return r;
}

template <typename T>
T azimuth_difference_deg(T from_deg, T to_deg) {
  T d = wrap_azimuth_deg(to_deg) - wrap_azimuth_deg(from_deg);  // (−360, 360)
  if (d > T(180)) d -= T(360);
  if (d <= T(-180)) d += T(360);
  return d;
}

/// The float path (the probe's survey stations) uses fast_atan2: 3.2e-7
/// relative on the half dogleg, about 3 float ulps, and newlib's atan2f
/// leaves the M4 image; the double path (host tools) keeps std::atan2.
template <typename T>
T atan2_of(T y, T x) {
  if constexpr (std::is_same_v<T, float>) {
    return fast_atan2(y, x);
  } else {
    return std::atan2(y, x);
  }
}

template <typename T>
bool station_valid(const BasicStation<T>& s) {
  return std::isfinite(s.md_m) && std::fabs(s.md_m) <= kMaxDepth_m && finite(s.inc_deg) &&
         s.inc_deg >= T(0) && s.inc_deg <= T(180) && finite(s.azi_deg);
}

template <typename T>
T dogleg_rad(const BasicStation<T>& a, const BasicStation<T>& b) {
  if (!station_valid(a) || !station_valid(b)) return T(0);
  T sin_half{}, cos_half{};
  half_dogleg(a, trig_of(a), b, trig_of(b), sin_half, cos_half);
  return T(2) * atan2_of(sin_half, cos_half);
}

template <typename T>
T ratio_factor(T dogleg_rad) {
  if (!finite(dogleg_rad)) return T(1);
  const T beta = std::fabs(dogleg_rad);
  if (beta < T(1e-3)) {
    // wellpath.md §1: RF = 1 + β²/12 + β⁴/120 + …; next term 17β⁶/20160 < 1e-21.
    const T b2 = beta * beta;
    return T(1) + b2 / T(12) + b2 * b2 / T(120);
  }
  const T beta_max = std::numbers::pi_v<T> - T(2e-3);
  const T half = T(0.5) * std::min(beta, beta_max);
  return tan_of(half) / half;
}

template <typename T>
Status step(Method method, const BasicStation<T>& a, const BasicStation<T>& b, Step<T>& out) {
  out = Step<T>{};
  if (method == Method::kAdvancedSplineCurve) return Status::kUnsupportedMethod;
  if (!station_valid(a) || !station_valid(b)) return Status::kBadStation;
  const double d_md_exact_m = b.md_m - a.md_m;
  if (!(d_md_exact_m >= kMinInterval_m)) return Status::kDepthNotIncreasing;
  // Bounded by 2·kMaxDepth_m, so the conversion to T is finite.
  const T d_md_m = static_cast<T>(d_md_exact_m);

  const StationTrig<T> ta = trig_of(a);
  const StationTrig<T> tb = trig_of(b);
  T sin_half{}, cos_half{};
  half_dogleg(a, ta, b, tb, sin_half, cos_half);
  const T beta_rad = T(2) * atan2_of(sin_half, cos_half);
  const T dogleg_deg = beta_rad * kRadToDeg<T>;

  Step<T> s{};
  // Displacement per metre of MD, in T; scaled by the exact ΔMD in double
  // below (ΔMD rounded to float would bias every step the same way:
  // 0.3 m → 0.300000012 m, 0.4 mm per 10 km of 0.3 m steps).
  T per_m[3] = {T(0), T(0), T(0)};
  switch (method) {
    case Method::kMinimumCurvature:
    case Method::kBalancedTangential: {
      T rf = T(1);
      if (method == Method::kMinimumCurvature) {
        // cos(β/2) = |t1 + t2|/2: near zero the chord direction is undefined.
        if (cos_half < static_cast<T>(kAntiparallelCos)) return Status::kDoglegUndefined;
        rf = ratio_factor(beta_rad);
      }
      // wellpath.md §1: Δ = ΔMD/2 · (t1 + t2) · RF.
      const T k = T(0.5) * rf;
      per_m[0] = k * (ta.sin_inc * ta.cos_azi + tb.sin_inc * tb.cos_azi);
      per_m[1] = k * (ta.sin_inc * ta.sin_azi + tb.sin_inc * tb.sin_azi);
      per_m[2] = k * (ta.cos_inc + tb.cos_inc);
      break;
    }
    case Method::kRadiusOfCurvature: {
      // wellpath.md §1. The model: inclination changes at a constant rate
      // in MD, and the plan view is a circular arc (azimuth changes at a
      // constant rate along the horizontal departure), i.e. the hole lies on
      // a vertical cylinder. Its formulas, rewritten with sum-to-product
      // identities so that the ΔI = 0 and ΔA = 0 limits are the same
      // formula (no 0/0):
      //   (sin I2 − sin I1)/ΔI = cos Ī · sinc(ΔI/2)
      //   (cos I1 − cos I2)/ΔI = sin Ī · sinc(ΔI/2)
      //   (sin A2 − sin A1)/ΔA = cos Ā · sinc(ΔA/2)
      //   (cos A1 − cos A2)/ΔA = sin Ā · sinc(ΔA/2)
      // with Ī, Ā the mid angles and ΔA the circular (shortest) turn, so a
      // 359° → 1° pair turns 2°, not −358°. At a vertical station (inc 0 or
      // 180) the azimuth is meaningless: it takes the other station's, as
      // otherwise the method would spread a spurious turn over the interval.
      T azi_a = a.azi_deg;
      T azi_b = b.azi_deg;
      const bool vert_a = a.inc_deg == T(0) || a.inc_deg == T(180);
      const bool vert_b = b.inc_deg == T(0) || b.inc_deg == T(180);
      if (vert_a && !vert_b) azi_a = azi_b;
      if (vert_b && !vert_a) azi_b = azi_a;
      const T d_inc_rad = (b.inc_deg - a.inc_deg) * kDegToRad<T>;
      const T d_azi_rad = azimuth_difference_deg(azi_a, azi_b) * kDegToRad<T>;
      const T mid_inc_rad = T(0.5) * (ta.inc_rad + tb.inc_rad);
      const T mid_azi_rad = wrap_azimuth_deg(azi_a) * kDegToRad<T> + T(0.5) * d_azi_rad;
      const T build = sinc(T(0.5) * d_inc_rad);
      const T horiz = sin_of(mid_inc_rad) * build * sinc(T(0.5) * d_azi_rad);
      per_m[0] = horiz * cos_of(mid_azi_rad);
      per_m[1] = horiz * sin_of(mid_azi_rad);
      per_m[2] = cos_of(mid_inc_rad) * build;
      break;
    }
    case Method::kAdvancedSplineCurve:
      return Status::kUnsupportedMethod;
  }
  if (!finite(per_m[0]) || !finite(per_m[1]) || !finite(per_m[2])) return Status::kNumerical;
  s.d_north_m = d_md_exact_m * static_cast<double>(per_m[0]);
  s.d_east_m = d_md_exact_m * static_cast<double>(per_m[1]);
  s.d_tvd_m = d_md_exact_m * static_cast<double>(per_m[2]);
  s.dogleg_deg = dogleg_deg;
  s.dls_deg_30m = dogleg_deg * (static_cast<T>(kDlsLength_m) / d_md_m);
  if (!finite(s.dls_deg_30m)) return Status::kNumerical;
  out = s;
  return Status::kOk;
}

namespace {

/// Validates stations (finite, in range, increasing) and the buffers.
template <typename T>
PathResult check_path_inputs(std::span<const BasicStation<T>> stations, const Position& tie_on,
                             std::size_t out_size) {
  if (stations.empty()) return {Status::kNoStations, 0};
  if (out_size < stations.size()) return {Status::kBufferTooSmall, 0};
  if (!position_valid(tie_on)) return {Status::kBadTieOn, 0};
  for (std::size_t i = 0; i < stations.size(); ++i) {
    if (!station_valid(stations[i])) return {Status::kBadStation, i};
    if (i > 0 && !(stations[i].md_m - stations[i - 1].md_m >= kMinInterval_m))
      return {Status::kDepthNotIncreasing, i};
  }
  return {Status::kOk, 0};
}

/// Unit tangent λ = (sin I cos A, sin I sin A, cos I) in (N, E, TVD) order
/// (eq 5.2.3, which lists E, N, TVD).
template <typename T>
void tangent(const BasicStation<T>& s, T (&l)[3]) {
  const StationTrig<T> t = trig_of(s);
  l[0] = t.sin_inc * t.cos_azi;
  l[1] = t.sin_inc * t.sin_azi;
  l[2] = t.cos_inc;
}

/// The ASC spline over the stations (thesis §5.2.2, wellpath.md §3), in
/// the caller's scratch (7n scalars): tangents lam[c][i] (3n), spline second
/// derivatives z[c][i] (3n) for the three components c at stations i, and
/// the solver's modified super-diagonal cp[i] (n).
template <typename T>
struct AscSpline {
  std::span<const BasicStation<T>> st;
  std::size_t n;
  T* lam[3];
  T* z[3];
  T* cp;

  T h(std::size_t i) const { return static_cast<T>(st[i + 1].md_m - st[i].md_m); }  // eq 5.2.2
  /// Divided difference of component c over interval i.
  T slope(std::size_t i, int c) const { return (lam[c][i + 1] - lam[c][i]) / h(i); }

  /// Curvature at station i: κ = |λ × λ′| (λ is unit at the stations), with
  /// λ′ the spline's first derivative there; as a dogleg severity.
  T curvature_dls(std::size_t i) const {
    if (n < 2) return T(0);
    T d[3];
    for (int c = 0; c < 3; ++c) {
      if (i + 1 < n) {
        const T hi = h(i);  // left end of interval i: B of eq 5.2.4
        d[c] = slope(i, c) - hi * z[c][i + 1] / T(6) - hi * z[c][i] / T(3);
      } else {
        const T hi = h(i - 1);  // right end of the last interval
        d[c] = slope(i - 1, c) + hi * z[c][i] / T(3) + hi * z[c][i - 1] / T(6);
      }
    }
    const T cx = lam[1][i] * d[2] - lam[2][i] * d[1];
    const T cy = lam[2][i] * d[0] - lam[0][i] * d[2];
    const T cz = lam[0][i] * d[1] - lam[1][i] * d[0];
    const T kappa = std::sqrt(cx * cx + cy * cy + cz * cz);  // rad per metre
    return kappa * kRadToDeg<T> * static_cast<T>(kDlsLength_m);
  }
};

/// The spline's tangents (eq 5.2.3), second derivatives and cp zeroed.
template <typename T>
AscSpline<T> asc_spline(std::span<const BasicStation<T>> st, std::span<T> scratch) {
  const std::size_t n = st.size();
  AscSpline<T> sp{st, n, {scratch.data(), scratch.data() + n, scratch.data() + 2 * n},
                  {scratch.data() + 3 * n, scratch.data() + 4 * n, scratch.data() + 5 * n}, scratch.data() + 6 * n};
  for (std::size_t i = 0; i < n; ++i) {
    T l[3];
    tangent(st[i], l);  // eq 5.2.3
    for (int c = 0; c < 3; ++c) {
      sp.lam[c][i] = l[c];
      sp.z[c][i] = T(0);
    }
    sp.cp[i] = T(0);
  }
  return sp;
}

/// The second derivatives z with not-a-knot ends (wellpath.md §3).
template <typename T>
PathResult solve_second_derivatives(AscSpline<T>& sp) {
  const std::size_t n = sp.n;
  T* const* z = sp.z;
  T* cp = sp.cp;
  if (n == 3) {
    // Not-a-knot with three stations: both end conditions say z is linear
    // over the two intervals, and with the one interior equation
    // h0 z0 + 2(h0+h1) z1 + h1 z2 = r1 the unique solution is one parabola,
    // z constant = r1 / (3(h0 + h1)).
    for (int c = 0; c < 3; ++c) {
      const T r1 = T(6) * (sp.slope(1, c) - sp.slope(0, c));
      const T zc = r1 / (T(3) * (sp.h(0) + sp.h(1)));
      z[c][0] = z[c][1] = z[c][2] = zc;
    }
  } else if (n >= 4) {
    // Unknowns z1 … z(n−2), at least two. Interior rows (wellpath.md §3):
    //   h(i−1) z(i−1) + 2(h(i−1) + h(i)) z(i) + h(i) z(i+1) = r(i),
    //   r(i) = 6[(λ(i+1) − λ(i))/h(i) − (λ(i) − λ(i−1))/h(i−1)].
    // Not-a-knot: z0 = z1 − h0 (z2 − z1)/h1 substituted into row 1 gives
    //   (h0 + 2h1) z1 + (h1 − h0) z2 = h1 r1/(h0 + h1),
    // and the mirror at the far end (a = h(n−3), b = h(n−2)):
    //   (a − b) z(n−3) + (2a + b) z(n−2) = a r(n−2)/(a + b).
    // Every row is strictly diagonally dominant (|h1 − h0| < h0 + 2h1), so
    // the Thomas algorithm needs no pivoting; one factorisation serves the
    // three components.
    const std::size_t last = n - 2;
    T prev_cp = T(0);
    for (std::size_t i = 1; i <= last; ++i) {
      T sub = sp.h(i - 1), diag = T(2) * (sp.h(i - 1) + sp.h(i)), sup = sp.h(i), scale = T(1);
      if (i == 1) {
        sub = T(0);
        diag = sp.h(0) + T(2) * sp.h(1);
        sup = sp.h(1) - sp.h(0);
        scale = sp.h(1) / (sp.h(0) + sp.h(1));
      } else if (i == last) {
        const T a = sp.h(n - 3), b = sp.h(n - 2);
        sub = a - b;
        diag = T(2) * a + b;
        sup = T(0);
        scale = a / (a + b);
      }
      const T w = diag - sub * prev_cp;
      if (!(w > T(0))) return {Status::kNumerical, i};
      cp[i] = sup / w;
      for (int c = 0; c < 3; ++c) {
        const T r = scale * T(6) * (sp.slope(i, c) - sp.slope(i - 1, c));
        const T prev_d = (i == 1) ? T(0) : z[c][i - 1];
        z[c][i] = (r - sub * prev_d) / w;  // forward-eliminated right-hand side
      }
      prev_cp = cp[i];
    }
    for (int c = 0; c < 3; ++c) {
      for (std::size_t i = last; i-- > 1;) z[c][i] -= cp[i] * z[c][i + 1];
      // Not-a-knot ends (wellpath.md §3).
      z[c][0] = z[c][1] - sp.h(0) * (z[c][2] - z[c][1]) / sp.h(1);
      z[c][n - 1] = z[c][n - 2] + sp.h(n - 2) * (z[c][n - 2] - z[c][n - 3]) / sp.h(n - 3);
    }
  }
  // n == 1: a point. n == 2: z = 0, the tangent interpolated linearly.
  return {Status::kOk, 0};
}

/// The positions along the spline from the tie-on (eq 5.2.1-5.2.6), with
/// the dogleg severity at each station.
template <typename T>
PathResult integrate_asc(const AscSpline<T>& sp, const Position& tie_on, std::span<PathPoint<T>> out) {
  const std::size_t n = sp.n;
  T* const* lam = sp.lam;
  T* const* z = sp.z;
  Position p = tie_on;
  out[0] = PathPoint<T>{p, sp.curvature_dls(0)};
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const T li = sp.h(i);
    T d[3];
    for (int c = 0; c < 3; ++c) {
      // eq 5.2.3–5.2.6, and eq 5.2.1 in Horner form:
      //   Δ = l·A + l²/2·B + l³/3·C + l⁴/4·D
      const T A = lam[c][i];
      const T B = sp.slope(i, c) - li * z[c][i + 1] / T(6) - li * z[c][i] / T(3);
      const T C = z[c][i] / T(2);
      const T D = (z[c][i + 1] - z[c][i]) / (T(6) * li);
      // The outer factor l is applied in double (exact ΔMD), as in step().
      d[c] = A + li * (B / T(2) + li * (C / T(3) + li * D / T(4)));
    }
    const T dls = sp.curvature_dls(i + 1);
    if (!finite(d[0]) || !finite(d[1]) || !finite(d[2]) || !finite(dls))
      return {Status::kNumerical, i + 1};
    const double l_exact_m = sp.st[i + 1].md_m - sp.st[i].md_m;
    p.north_m += l_exact_m * static_cast<double>(d[0]);
    p.east_m += l_exact_m * static_cast<double>(d[1]);
    p.tvd_m += l_exact_m * static_cast<double>(d[2]);
    out[i + 1] = PathPoint<T>{p, dls};
  }
  if (!finite(out[0].dls_deg_30m)) return {Status::kNumerical, 0};
  return {Status::kOk, 0};
}

/// ASC (thesis §5.2.2, wellpath.md §3): the spline, its second
/// derivatives, then the path along it.
template <typename T>
PathResult asc_path(std::span<const BasicStation<T>> st, const Position& tie_on,
                    std::span<PathPoint<T>> out, std::span<T> scratch) {
  if (scratch.size() < asc_scratch_size(st.size())) return {Status::kBufferTooSmall, 0};
  AscSpline<T> sp = asc_spline(st, scratch);
  const PathResult solved = solve_second_derivatives(sp);
  if (solved.status != Status::kOk) return solved;
  return integrate_asc(sp, tie_on, out);
}

}  // namespace

template <typename T>
PathResult compute_path(Method method, std::span<const BasicStation<T>> stations,
                        const Position& tie_on, std::span<PathPoint<T>> out, std::span<T> scratch) {
  const PathResult check = check_path_inputs(stations, tie_on, out.size());
  if (check.status != Status::kOk) return check;
  if (method == Method::kAdvancedSplineCurve) return asc_path(stations, tie_on, out, scratch);

  Position p = tie_on;
  out[0] = PathPoint<T>{p, T(0)};
  for (std::size_t i = 1; i < stations.size(); ++i) {
    Step<T> s{};
    const Status st = step(method, stations[i - 1], stations[i], s);
    if (st != Status::kOk) return {st, i};
    p.north_m += s.d_north_m;
    p.east_m += s.d_east_m;
    p.tvd_m += s.d_tvd_m;
    out[i] = PathPoint<T>{p, s.dls_deg_30m};
  }
  return {Status::kOk, 0};
}

template <typename T>
Status BasicSurveyPath<T>::reset(const BasicStation<T>& tie_station, const Position& tie_position) {
  started_ = false;
  accepted_ = 0;
  dls_deg_30m_ = T(0);
  if (method_ == Method::kAdvancedSplineCurve) return last_status_ = Status::kUnsupportedMethod;
  if (!station_valid(tie_station)) return last_status_ = Status::kBadStation;
  if (!position_valid(tie_position)) return last_status_ = Status::kBadTieOn;
  last_ = tie_station;
  position_ = tie_position;
  started_ = true;
  accepted_ = 1;
  return last_status_ = Status::kOk;
}

template <typename T>
Status BasicSurveyPath<T>::add(const BasicStation<T>& station) {
  if (!started_) {
    ++rejected_;
    return last_status_ = Status::kNoStations;
  }
  Step<T> s{};
  const Status st = step(method_, last_, station, s);
  if (st != Status::kOk) {
    ++rejected_;
    return last_status_ = st;
  }
  position_.north_m += s.d_north_m;
  position_.east_m += s.d_east_m;
  position_.tvd_m += s.d_tvd_m;
  last_ = station;
  dls_deg_30m_ = s.dls_deg_30m;
  ++accepted_;
  return last_status_ = Status::kOk;
}

// Explicit instantiations: float for the probe, double for host tools.
#define FUSION_WELLPATH_INSTANTIATE(T)                                                         \
  template T wrap_azimuth_deg<T>(T);                                                           \
  template T azimuth_difference_deg<T>(T, T);                                                  \
  template bool station_valid<T>(const BasicStation<T>&);                                      \
  template T dogleg_rad<T>(const BasicStation<T>&, const BasicStation<T>&);                    \
  template T ratio_factor<T>(T);                                                               \
  template Status step<T>(Method, const BasicStation<T>&, const BasicStation<T>&, Step<T>&);   \
  template PathResult compute_path<T>(Method, std::span<const BasicStation<T>>, const Position&, \
                                      std::span<PathPoint<T>>, std::span<T>);                  \
  template class BasicSurveyPath<T>;

FUSION_WELLPATH_INSTANTIATE(float)
FUSION_WELLPATH_INSTANTIATE(double)
#undef FUSION_WELLPATH_INSTANTIATE

}  // namespace fusion::wellpath
