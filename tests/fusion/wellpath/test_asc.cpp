// ASC spline (thesis §5.2.2, eq 5.2.1–5.2.6; wellpath.md §3, not-a-knot
// ends) through the library, in float and double: small station counts,
// exactness where a cubic spline must be exact, the circular arc, and the
// Abughaban sample.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "arc.hpp"
#include "fusion/wellpath.hpp"
#include "helpers.hpp"

namespace wp = fusion::wellpath;
using wp::Method;
using wp::Status;

namespace {

template <typename T>
class WellpathAsc : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(WellpathAsc, Scalars);

template <typename T>
std::vector<wp::PathPoint<T>> run(Method m, const std::vector<wp::BasicStation<T>>& s, wp::Position tie = {}) {
  std::vector<wp::PathPoint<T>> out(s.size());
  std::vector<T> scratch(wp::asc_scratch_size(s.size()), std::numeric_limits<T>::quiet_NaN());
  const wp::PathResult r = wp::compute_path<T>(m, s, tie, out, scratch);
  EXPECT_EQ(r.status, Status::kOk) << wp::to_string(r.status) << " at " << r.station;
  return out;
}

template <typename T>
double tol_for(double f, double d) {
  return std::is_same_v<T, float> ? f : d;
}

}  // namespace

TYPED_TEST(WellpathAsc, OneAndTwoStations) {
  using T = TypeParam;
  const wp::Position tie{1, 2, 3};
  auto one = run<T>(Method::kAdvancedSplineCurve, {{500, T(10), T(20)}}, tie);
  EXPECT_EQ(one[0].position.north_m, 1.0);
  EXPECT_EQ(one[0].dls_deg_30m, T(0));
  // Two stations: the tangent is interpolated linearly, which integrates to
  // balanced tangential.
  const std::vector<wp::BasicStation<T>> two = {{500, T(10), T(20)}, {540, T(14), T(31)}};
  auto asc = run<T>(Method::kAdvancedSplineCurve, two, tie);
  auto tan = run<T>(Method::kBalancedTangential, two, tie);
  const double tol = tol_for<T>(2e-5, 1e-11);
  EXPECT_NEAR(asc[1].position.north_m, tan[1].position.north_m, tol);
  EXPECT_NEAR(asc[1].position.east_m, tan[1].position.east_m, tol);
  EXPECT_NEAR(asc[1].position.tvd_m, tan[1].position.tvd_m, tol);
}

TYPED_TEST(WellpathAsc, ThreeStationsAreOneParabola) {
  // With three stations not-a-knot leaves one quadratic per component; its
  // integral over [s0, s2] has a closed form (checked here independently).
  using T = TypeParam;
  const std::vector<wp::BasicStation<T>> s = {{100, T(5), T(40)}, {130, T(11), T(52)}, {175, T(20), T(60)}};
  auto asc = run<T>(Method::kAdvancedSplineCurve, s);
  const double x0 = 100, x1 = 130, x2 = 175;
  for (int c = 0; c < 3; ++c) {
    double y[3];
    for (int k = 0; k < 3; ++k) {
      const wptest::Vec3 t = wptest::tangent_of(double(s[k].inc_deg), double(s[k].azi_deg));
      y[k] = t[c];
    }
    // Newton form p(x) = y0 + f01 (x − x0) + f012 (x − x0)(x − x1).
    const double f01 = (y[1] - y[0]) / (x1 - x0), f12 = (y[2] - y[1]) / (x2 - x1);
    const double f012 = (f12 - f01) / (x2 - x0);
    const auto integral = [&](double x) {  // ∫_{x0}^{x} p
      const double u = x - x0;
      return y[0] * u + f01 * u * u / 2 + f012 * (u * u * u / 3 - (x1 - x0) * u * u / 2);
    };
    const double got1 = c == 0 ? asc[1].position.north_m : c == 1 ? asc[1].position.east_m : asc[1].position.tvd_m;
    const double got2 = c == 0 ? asc[2].position.north_m : c == 1 ? asc[2].position.east_m : asc[2].position.tvd_m;
    EXPECT_NEAR(got1, integral(x1), tol_for<T>(2e-5, 1e-10)) << c;  // tie-on at the origin
    EXPECT_NEAR(got2, integral(x2), tol_for<T>(2e-5, 1e-10)) << c;
  }
}

TYPED_TEST(WellpathAsc, StraightHoleIsExact) {
  using T = TypeParam;
  std::vector<wp::BasicStation<T>> s;
  for (double md : {0.0, 12.0, 30.0, 95.0, 100.0, 180.0, 181.0}) s.push_back({md, T(37), T(355)});
  auto asc = run<T>(Method::kAdvancedSplineCurve, s);
  const wptest::Vec3 t = wptest::tangent_of(37, 355);
  for (std::size_t k = 0; k < s.size(); ++k) {
    // Float resolves the tangent to ~2 ulp (1.3e-7 relative) over the leg.
    const double tol = tol_for<T>(2.5e-7 * s[k].md_m + 1e-6, 1e-11);
    EXPECT_NEAR(asc[k].position.north_m, s[k].md_m * t[0], tol);
    EXPECT_NEAR(asc[k].position.east_m, s[k].md_m * t[1], tol);
    EXPECT_NEAR(asc[k].position.tvd_m, s[k].md_m * t[2], tol);
    EXPECT_NEAR(asc[k].dls_deg_30m, 0, tol_for<T>(1e-4, 1e-9));
  }
}

TYPED_TEST(WellpathAsc, CircularArcIsCloseAndCurvatureRight) {
  // A circle is not a cubic in MD, but with stations every ~30 m at 3°/30 m
  // the spline of the tangent is within micrometres, far better than
  // balanced tangential, and its curvature is the circle's.
  using T = TypeParam;
  const wptest::Arc arc(20, 300, {0.3, 0.9, -0.2}, 573.0);
  std::vector<wp::BasicStation<T>> s;
  std::vector<double> md;
  for (int k = 0; k <= 20; ++k) md.push_back(30.0 * k + (k % 3 == 1 ? 7.0 : 0.0));
  for (double m : md) s.push_back(arc.station<T>(m));
  auto asc = run<T>(Method::kAdvancedSplineCurve, s);
  auto tan = run<T>(Method::kBalancedTangential, s);
  double worst_asc = 0, worst_tan = 0, worst_dls = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const wptest::Vec3 want = arc.position(md[k]);
    const auto e = [&](const wp::Position& p) {
      return std::hypot(p.north_m - want[0], p.east_m - want[1], p.tvd_m - want[2]);
    };
    worst_asc = std::max(worst_asc, e(asc[k].position));
    worst_tan = std::max(worst_tan, e(tan[k].position));
    worst_dls = std::max(worst_dls, std::fabs(double(asc[k].dls_deg_30m) - arc.dls_deg_30m()));
  }
  std::printf("[ arc      ] asc %s: worst %.3g m (tangential %.3g m), DLS off by %.3g deg/30m\n",
              std::is_same_v<T, float> ? "float" : "double", worst_asc, worst_tan, worst_dls);
  EXPECT_LT(worst_asc, 1e-3);
  EXPECT_LT(worst_asc, 0.1 * worst_tan);
  EXPECT_LT(worst_dls, 0.01 * arc.dls_deg_30m());
}

TYPED_TEST(WellpathAsc, AbughabanSampleThroughTheLibrary) {
  // asc_abughaban_sample_ft.csv: feet in, feet out (the maths is unit-free;
  // only the DLS scaling assumes metres, unused here). North within 0.01 ft
  // of the published values, N/E/TVD within 0.001 ft of the not-a-knot
  // columns (rounded to 1e-4 ft).
  using T = TypeParam;
  const wptest::Csv ref = wptest::read_csv(wptest::wells_dir() / "asc_abughaban_sample_ft.csv");
  ASSERT_EQ(ref.rows.size(), 10u) << "missing " << (wptest::wells_dir() / "asc_abughaban_sample_ft.csv");
  std::vector<wp::BasicStation<T>> s;
  for (const auto& r : ref.rows) s.push_back({r[0], static_cast<T>(r[1]), static_cast<T>(r[2])});
  auto asc = run<T>(Method::kAdvancedSplineCurve, s, {0, 0, ref.rows[0][0]});
  double worst_pub = 0, worst_nak = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const auto& p = asc[k].position;
    const auto& r = ref.rows[k];
    worst_pub = std::max(worst_pub, std::fabs(p.north_m - r[static_cast<std::size_t>(ref.col("north_ft_published"))]));
    worst_nak = std::max({worst_nak, std::fabs(p.north_m - r[4]), std::fabs(p.east_m - r[5]), std::fabs(p.tvd_m - r[6])});
  }
  std::printf("[ abughaban] library %s: north vs published %.5f ft, N/E/TVD vs not-a-knot %.5f ft\n",
              std::is_same_v<T, float> ? "float" : "double", worst_pub, worst_nak);
  EXPECT_LE(worst_pub, 0.01);
  EXPECT_LE(worst_nak, 0.001);
}

TYPED_TEST(WellpathAsc, NeverNaNOnAwkwardSpacing) {
  // Station intervals from 0.1 mm to 10 km in one survey, vertical and
  // upside-down stations: finite everywhere.
  using T = TypeParam;
  const std::vector<wp::BasicStation<T>> s = {{0, T(0), T(0)},          {1e-4, T(90), T(0)},
                                              {1e4, T(180), T(359.99)}, {1e4 + 2e-4, T(0), T(1)},
                                              {2e4, T(45), T(-30)},     {2e4 + 1, T(45), T(330)}};
  std::vector<wp::PathPoint<T>> out(s.size());
  std::vector<T> scratch(wp::asc_scratch_size(s.size()));
  const wp::PathResult r = wp::compute_path<T>(Method::kAdvancedSplineCurve, s, {}, out, scratch);
  ASSERT_EQ(r.status, Status::kOk);
  for (const auto& p : out) {
    EXPECT_TRUE(std::isfinite(p.position.north_m) && std::isfinite(p.position.east_m) &&
                std::isfinite(p.position.tvd_m) && std::isfinite(p.dls_deg_30m));
  }
}
