// Station-to-station methods (wellpath.md §1): minimum curvature with its
// small-dogleg limit, balanced tangential, radius of curvature and its
// degenerate cases, circular azimuths, guards. Float (probe) and double.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "arc.hpp"
#include "fusion/wellpath.hpp"

namespace wp = fusion::wellpath;
using wp::Method;
using wp::Status;

namespace {

template <typename T>
class WellpathStep : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(WellpathStep, Scalars);

constexpr Method kStepMethods[] = {Method::kMinimumCurvature, Method::kBalancedTangential,
                                   Method::kRadiusOfCurvature};

template <typename T>
wp::BasicStation<T> st(double md, double inc, double azi) {
  return {md, static_cast<T>(inc), static_cast<T>(azi)};
}

template <typename T>
double tol_for(double f, double d) {
  return std::is_same_v<T, float> ? f : d;
}

/// Reference step in long double, straight from wellpath.md §1 (acos-free
/// haversine β, exact RF): the yardstick for the float path.
wptest::Vec3 mcm_reference(double md1, double i1d, double a1d, double md2, double i2d, double a2d) {
  using L = long double;
  const L k = std::numbers::pi_v<L> / 180;
  const L i1 = i1d * k, i2 = i2d * k, a1 = a1d * k, a2 = a2d * k;
  const L s = std::sqrt(std::pow(std::sin((i2 - i1) / 2), 2) +
                        std::sin(i1) * std::sin(i2) * std::pow(std::sin((a2 - a1) / 2), 2));
  const L beta = 2 * std::asin(std::min<L>(1, s));
  const L rf = beta < 1e-9L ? 1 + beta * beta / 12 : 2 / beta * std::tan(beta / 2);
  const L h = (md2 - md1) / 2 * rf;
  return {static_cast<double>(h * (std::sin(i1) * std::cos(a1) + std::sin(i2) * std::cos(a2))),
          static_cast<double>(h * (std::sin(i1) * std::sin(a1) + std::sin(i2) * std::sin(a2))),
          static_cast<double>(h * (std::cos(i1) + std::cos(i2)))};
}

/// Tangent of the radius-of-curvature model at fraction u of the interval:
/// inclination linear in MD (constant build), azimuth linear in horizontal
/// departure (a circle in plan view: the hole lies on a vertical cylinder).
wptest::Vec3 roc_model_tangent(double i1, double a1, double i2, double a2, double u) {
  const double k = std::numbers::pi / 180;
  const double inc = i1 + u * (i2 - i1);
  const double c1 = std::cos(i1 * k), c2 = std::cos(i2 * k);
  const double h = std::fabs(c1 - c2) > 1e-12 ? (c1 - std::cos(inc * k)) / (c1 - c2) : u;
  return wptest::tangent_of(inc, a1 + h * std::remainder(a2 - a1, 360.0));
}

}  // namespace

TYPED_TEST(WellpathStep, StraightHoleIsExactForEveryMethod) {
  using T = TypeParam;
  for (Method m : kStepMethods) {
    wp::Step<T> s;
    ASSERT_EQ(wp::step(m, st<T>(100, 0, 0), st<T>(130, 0, 0), s), Status::kOk);
    EXPECT_EQ(s.d_north_m, T(0));
    EXPECT_EQ(s.d_east_m, T(0));
    EXPECT_EQ(s.d_tvd_m, T(30));
    EXPECT_EQ(s.dls_deg_30m, T(0));
    // Inclined straight hole: Δ = ΔMD · t.
    ASSERT_EQ(wp::step(m, st<T>(1000, 45, 30), st<T>(1030, 45, 30), s), Status::kOk) << wp::to_string(m);
    const wptest::Vec3 t = wptest::tangent_of(45, 30);
    const double tol = tol_for<T>(2e-5, 1e-12);
    EXPECT_NEAR(s.d_north_m, 30 * t[0], tol);
    EXPECT_NEAR(s.d_east_m, 30 * t[1], tol);
    EXPECT_NEAR(s.d_tvd_m, 30 * t[2], tol);
    EXPECT_EQ(s.dogleg_deg, T(0));
  }
}

TYPED_TEST(WellpathStep, RatioFactorSeriesAndQuotientAgree) {
  using T = TypeParam;
  EXPECT_EQ(wp::ratio_factor(T(0)), T(1));
  // Continuity across the series/quotient switch at 1e-3 rad.
  const T below = wp::ratio_factor(std::nextafter(T(1e-3), T(0)));
  const T above = wp::ratio_factor(std::nextafter(T(1e-3), T(1)));
  EXPECT_NEAR(below, above, tol_for<T>(2.5e-7, 1e-15));
  // Known values: RF(β) = tan(β/2)/(β/2).
  for (double b : {1e-6, 1e-4, 5e-4, 2e-3, 0.01, 0.1, 0.226, 1.0, 2.0, 3.0}) {
    const double want = std::tan(b / 2) / (b / 2);
    EXPECT_NEAR(wp::ratio_factor(static_cast<T>(b)), want, tol_for<T>(4e-7, 1e-14) * want) << b;
  }
  // Up to 180° and beyond: finite.
  EXPECT_TRUE(std::isfinite(wp::ratio_factor(std::numbers::pi_v<T>)));
  EXPECT_TRUE(std::isfinite(wp::ratio_factor(T(1e30))));
  EXPECT_EQ(wp::ratio_factor(std::numeric_limits<T>::quiet_NaN()), T(1));
}

TYPED_TEST(WellpathStep, DrillingFormulasWorkedExample) {
  // wellpath.md §1: 15°/20° → 25°/45° over 100 (ft) gives β 12.95°,
  // RF 1.00428, N 27.22, E 19.45, TVD 94.01. The maths is unit-free except
  // DLS, so feet go in as metres here.
  using T = TypeParam;
  wp::Step<T> s;
  ASSERT_EQ(wp::step(Method::kMinimumCurvature, st<T>(0, 15, 20), st<T>(100, 25, 45), s), Status::kOk);
  EXPECT_NEAR(s.dogleg_deg, 12.95, 0.005);
  EXPECT_NEAR(wp::ratio_factor(static_cast<T>(static_cast<double>(s.dogleg_deg) * std::numbers::pi / 180)), 1.00428, 5e-6);
  EXPECT_NEAR(s.d_north_m, 27.22, 0.005);
  EXPECT_NEAR(s.d_east_m, 19.45, 0.005);
  EXPECT_NEAR(s.d_tvd_m, 94.01, 0.005);
  EXPECT_NEAR(s.dls_deg_30m, 12.95 * 30 / 100, 0.002);
}

TYPED_TEST(WellpathStep, TinyDoglegsStayFiniteAndCorrect) {
  // wellpath.md §1 firmware caution: acos(1 − 2⁻²⁴) = 3.45e-4 rad, so the
  // acos form cannot see doglegs below ~0.02° in float. Here 1e-6° must give
  // the right β (to 0.1 %) and the right position (to float resolution).
  using T = TypeParam;
  struct Case {
    double i1, a1, i2, a2;
  };
  const Case cases[] = {
      {30, 40, 30 + 1e-6, 40},       // build only
      {90, 200, 90, 200 + 1e-6},     // turn only, horizontal
      {1e-6, 0, 2e-6, 0},            // leaving vertical
      {0, 0, 1e-6, 123},             // out of vertical, any azimuth
      {60, 359.9999995, 60, 0.0000005},  // tiny turn across north
      {45, 10, 45, 10},              // no dogleg at all
  };
  for (const Case& c : cases) {
    const auto a = st<T>(2000, c.i1, c.a1), b = st<T>(2030, c.i2, c.a2);
    // Expected from the stations as the scalar type holds them.
    const double i1 = static_cast<double>(a.inc_deg), i2 = static_cast<double>(b.inc_deg);
    const double a1 = static_cast<double>(a.azi_deg), a2 = static_cast<double>(b.azi_deg);
    const wptest::Vec3 ref = mcm_reference(2000, i1, a1, 2030, i2, a2);
    const double s = std::sqrt(std::pow(std::sin((i2 - i1) * std::numbers::pi / 360), 2) +
                               std::sin(i1 * std::numbers::pi / 180) * std::sin(i2 * std::numbers::pi / 180) *
                                   std::pow(std::sin(std::remainder(a2 - a1, 360.0) * std::numbers::pi / 360), 2));
    const double beta_deg = 2 * std::asin(s) * 180 / std::numbers::pi;
    wp::Step<T> out;
    ASSERT_EQ(wp::step(Method::kMinimumCurvature, a, b, out), Status::kOk);
    ASSERT_TRUE(std::isfinite(out.d_north_m) && std::isfinite(out.d_east_m) && std::isfinite(out.d_tvd_m));
    EXPECT_NEAR(out.dogleg_deg, beta_deg, 1e-3 * beta_deg + 1e-30) << c.i1 << " " << c.a1;
    const double tol = tol_for<T>(1e-5, 1e-12);
    EXPECT_NEAR(out.d_north_m, ref[0], tol);
    EXPECT_NEAR(out.d_east_m, ref[1], tol);
    EXPECT_NEAR(out.d_tvd_m, ref[2], tol);
    EXPECT_NEAR(out.dls_deg_30m, beta_deg, 1e-3 * beta_deg + 1e-30);
    EXPECT_NEAR(wp::dogleg_rad(a, b), beta_deg * std::numbers::pi / 180, 1e-3 * beta_deg * std::numbers::pi / 180 + 1e-30);
  }
}

TYPED_TEST(WellpathStep, LongStraightFloatHoleAccumulatesInDouble) {
  // 10 km of 0.3 m steps in float maths: the position still lands on the mm.
  using T = TypeParam;
  wp::BasicSurveyPath<T> path;
  ASSERT_EQ(path.reset(st<T>(0, 0, 0), {}), Status::kOk);
  for (int k = 1; k <= 33'334; ++k) ASSERT_EQ(path.add(st<T>(k * 0.3, 0, 0)), Status::kOk);
  EXPECT_NEAR(path.position().tvd_m, 33'334 * 0.3, 1e-6);
  EXPECT_EQ(path.position().north_m, 0.0);
}

TYPED_TEST(WellpathStep, AzimuthsAreCircular) {
  using T = TypeParam;
  EXPECT_NEAR(wp::azimuth_difference_deg(T(359), T(1)), 2, 1e-4);
  EXPECT_NEAR(wp::azimuth_difference_deg(T(1), T(359)), -2, 1e-4);
  EXPECT_EQ(wp::azimuth_difference_deg(T(0), T(180)), T(180));
  EXPECT_EQ(wp::azimuth_difference_deg(T(180), T(0)), T(180));  // (−180, 180]
  EXPECT_NEAR(wp::azimuth_difference_deg(T(-10), T(370)), 20, 1e-4);
  EXPECT_EQ(wp::wrap_azimuth_deg(T(360)), T(0));
  EXPECT_EQ(wp::wrap_azimuth_deg(T(-1)), T(359));
  EXPECT_EQ(wp::wrap_azimuth_deg(T(720.5)), T(0.5));
  const T w = wp::wrap_azimuth_deg(T(-1e-9));
  EXPECT_TRUE(w >= T(0) && w < T(360)) << w;
  EXPECT_EQ(wp::wrap_azimuth_deg(std::numeric_limits<T>::infinity()), T(0));

  // 359° → 1° is a 2° turn for every method: compare with the same pair
  // turned through north by 180° (179° → 181°), mirrored in N and E.
  for (Method m : kStepMethods) {
    wp::Step<T> across, mirror;
    ASSERT_EQ(wp::step(m, st<T>(500, 88, 359), st<T>(530, 90, 1), across), Status::kOk);
    ASSERT_EQ(wp::step(m, st<T>(500, 88, 179), st<T>(530, 90, 181), mirror), Status::kOk);
    const double tol = tol_for<T>(3e-5, 1e-11);
    EXPECT_NEAR(across.d_north_m, -mirror.d_north_m, tol) << wp::to_string(m);
    EXPECT_NEAR(across.d_east_m, -mirror.d_east_m, tol) << wp::to_string(m);
    EXPECT_NEAR(across.d_tvd_m, mirror.d_tvd_m, tol) << wp::to_string(m);
    EXPECT_GT(across.d_north_m, T(29.9));  // heading north, not a loop south
    EXPECT_NEAR(across.dogleg_deg, std::hypot(2.0, 2.0 * std::sin(89 * std::numbers::pi / 180)), 0.01);
    // Azimuths written as −1° or 361° are the same station.
    wp::Step<T> neg;
    ASSERT_EQ(wp::step(m, st<T>(500, 88, -1), st<T>(530, 90, 361), neg), Status::kOk);
    EXPECT_NEAR(neg.d_north_m, across.d_north_m, tol);
    EXPECT_NEAR(neg.d_east_m, across.d_east_m, tol);
  }
}

TYPED_TEST(WellpathStep, MethodsOnACircularArc) {
  // MCM is exact on a constant-curvature arc; balanced tangential errs by
  // exactly ΔMD·(sin(β/2)/(β/2) − cos(β/2)) per step along the chord, so its
  // total error is bounded by the sum; radius of curvature follows its own
  // model (constant build, constant plan-view turn), not the arc, and its
  // error is bounded by
  // Σ ∫|t_roc(s) − t_arc(s)| ds over the intervals. Irregular spacing on purpose.
  using T = TypeParam;
  const wptest::Arc arc(20, 300, {0.3, 0.9, -0.2}, 573.0);  // ~3°/30 m
  std::vector<wp::BasicStation<T>> stations;
  std::vector<double> s_m;
  for (int k = 0; k <= 20; ++k) s_m.push_back(30.0 * k + (k % 3 == 1 ? 7.0 : 0.0) - (k % 5 == 2 ? 4.0 : 0.0));
  for (double s : s_m) stations.push_back(arc.station<T>(s));

  double tangential_bound = 0, radius_bound = 0;
  for (std::size_t k = 1; k < s_m.size(); ++k) {
    const double h = s_m[k] - s_m[k - 1], half = h / arc.radius_m / 2;
    tangential_bound += h * (std::sin(half) / half - std::cos(half));
    const auto a = arc.station<double>(s_m[k - 1]), b = arc.station<double>(s_m[k]);
    constexpr int kSamples = 400;
    for (int j = 0; j < kSamples; ++j) {
      const double u = (j + 0.5) / kSamples;
      const wptest::Vec3 tr = roc_model_tangent(a.inc_deg, a.azi_deg, b.inc_deg, b.azi_deg, u);
      const wptest::Vec3 ta = arc.tangent(s_m[k - 1] + u * h);
      radius_bound += h / kSamples * std::hypot(tr[0] - ta[0], tr[1] - ta[1], tr[2] - ta[2]);
    }
  }
  double worst[3] = {0, 0, 0};
  for (int mi = 0; mi < 3; ++mi) {
    std::vector<wp::PathPoint<T>> out(stations.size());
    const wp::PathResult r = wp::compute_path<T>(kStepMethods[mi], stations, {}, out);
    ASSERT_EQ(r.status, Status::kOk);
    for (std::size_t k = 0; k < stations.size(); ++k) {
      const wptest::Vec3 want = arc.position(s_m[k]);
      const auto& p = out[k].position;
      worst[mi] = std::max(worst[mi], std::hypot(p.north_m - want[0], p.east_m - want[1], p.tvd_m - want[2]));
      if (mi == 0 && k > 0) {
        EXPECT_NEAR(out[k].dls_deg_30m, arc.dls_deg_30m(), tol_for<T>(2e-4, 1e-9));
      }
    }
  }
  std::printf("[ arc      ] %s: worst error mcm %.3g m, tangential %.3g m (bound %.3g), radius %.3g m (bound %.3g)\n",
              std::is_same_v<T, float> ? "float" : "double", worst[0], worst[1], tangential_bound, worst[2],
              radius_bound);
  EXPECT_LT(worst[0], tol_for<T>(2e-4, 1e-9));    // exact up to rounding
  EXPECT_LE(worst[1], tangential_bound + 1e-4);    // bounded ...
  EXPECT_GT(worst[1], 0.5 * tangential_bound);     // ... and not trivially
  EXPECT_LE(worst[2], radius_bound + 1e-4);
  EXPECT_GT(worst[2], 0.1 * radius_bound);
}

TYPED_TEST(WellpathStep, RadiusOfCurvatureIsExactForConstantBuildAndTurn) {
  // The method's own model (wellpath.md §1, "confirmed by numerical
  // integration"): constant build in MD, constant turn along the plan-view
  // arc. Its step must equal the numerical integral of that curve's tangent
  // (Simpson, 2000 panels), including turns across north and through 90°.
  using T = TypeParam;
  struct Case {
    double i1, a1, i2, a2, h;
  };
  const Case cases[] = {{10, 20, 25, 80, 30},   {85, 350, 95, 20, 30},  {40, 100, 40, 60, 45},
                        {60, 10, 30, 10, 30},   {5, 200, 120, 300, 90}, {170, 0, 179, 40, 30},
                        {89, 359.5, 91, 0.5, 1}};
  for (const Case& c : cases) {
    wp::Step<T> s;
    ASSERT_EQ(wp::step(Method::kRadiusOfCurvature, st<T>(100, c.i1, c.a1), st<T>(100 + c.h, c.i2, c.a2), s),
              Status::kOk);
    constexpr int kPanels = 2000;
    wptest::Vec3 sum{};
    for (int j = 0; j <= kPanels; ++j) {
      const double u = double(j) / kPanels, w = (j == 0 || j == kPanels) ? 1 : (j % 2 ? 4 : 2);
      const wptest::Vec3 t = roc_model_tangent(c.i1, c.a1, c.i2, c.a2, u);
      for (int k = 0; k < 3; ++k) sum[k] += w * t[k] * c.h / (3.0 * kPanels);
    }
    const double tol = tol_for<T>(3e-6 * c.h, 1e-10);
    EXPECT_NEAR(s.d_north_m, sum[0], tol) << c.i1 << "/" << c.a1 << " → " << c.i2 << "/" << c.a2;
    EXPECT_NEAR(s.d_east_m, sum[1], tol) << c.i1 << "/" << c.a1 << " → " << c.i2 << "/" << c.a2;
    EXPECT_NEAR(s.d_tvd_m, sum[2], tol) << c.i1 << "/" << c.a1 << " → " << c.i2 << "/" << c.a2;
  }
}

TYPED_TEST(WellpathStep, RadiusOfCurvatureDegenerateCasesAreItsLimits) {
  using T = TypeParam;
  const double tol = tol_for<T>(3e-5, 1e-10);
  wp::Step<T> roc, mcm;
  // ΔA = 0: an arc in a vertical plane has constant build: RoC = MCM (exact).
  ASSERT_EQ(wp::step(Method::kRadiusOfCurvature, st<T>(0, 10, 75), st<T>(30, 13, 75), roc), Status::kOk);
  ASSERT_EQ(wp::step(Method::kMinimumCurvature, st<T>(0, 10, 75), st<T>(30, 13, 75), mcm), Status::kOk);
  EXPECT_NEAR(roc.d_north_m, mcm.d_north_m, tol);
  EXPECT_NEAR(roc.d_east_m, mcm.d_east_m, tol);
  EXPECT_NEAR(roc.d_tvd_m, mcm.d_tvd_m, tol);
  // ΔI = 0 at 90°: a horizontal circle has constant turn: RoC = MCM (exact).
  ASSERT_EQ(wp::step(Method::kRadiusOfCurvature, st<T>(0, 90, 350), st<T>(30, 90, 5), roc), Status::kOk);
  ASSERT_EQ(wp::step(Method::kMinimumCurvature, st<T>(0, 90, 350), st<T>(30, 90, 5), mcm), Status::kOk);
  EXPECT_NEAR(roc.d_north_m, mcm.d_north_m, tol);
  EXPECT_NEAR(roc.d_east_m, mcm.d_east_m, tol);
  EXPECT_NEAR(roc.d_tvd_m, 0, tol);
  // ΔI = ΔA = 0: a straight line.
  ASSERT_EQ(wp::step(Method::kRadiusOfCurvature, st<T>(0, 33, 210), st<T>(30, 33, 210), roc), Status::kOk);
  const wptest::Vec3 t = wptest::tangent_of(33, 210);
  EXPECT_NEAR(roc.d_north_m, 30 * t[0], tol);
  EXPECT_NEAR(roc.d_east_m, 30 * t[1], tol);
  EXPECT_NEAR(roc.d_tvd_m, 30 * t[2], tol);
  // Approaching the limits continuously (no jump from the series switch).
  for (double d : {1e-7, 1e-5, 1e-3, 1e-1}) {
    wp::Step<T> near_i, near_a;
    ASSERT_EQ(wp::step(Method::kRadiusOfCurvature, st<T>(0, 33, 210), st<T>(30, 33 + d, 210), near_i), Status::kOk);
    ASSERT_EQ(wp::step(Method::kRadiusOfCurvature, st<T>(0, 33, 210), st<T>(30, 33, 210 + d), near_a), Status::kOk);
    const wptest::Vec3 ref_i = mcm_reference(0, 33, 210, 30, 33 + d, 210);
    EXPECT_NEAR(near_i.d_tvd_m, ref_i[2], tol + 1e-6 * d);
    EXPECT_NEAR(near_a.d_north_m, 30 * t[0], tol + 0.3 * d);
  }
  // Leaving vertical (inc 0, azimuth meaningless) towards 130°: the vertical
  // station takes the other's azimuth, so the path is the build-only arc.
  ASSERT_EQ(wp::step(Method::kRadiusOfCurvature, st<T>(900, 0, 180), st<T>(930, 3, 130), roc), Status::kOk);
  ASSERT_EQ(wp::step(Method::kMinimumCurvature, st<T>(900, 0, 180), st<T>(930, 3, 130), mcm), Status::kOk);
  EXPECT_NEAR(roc.d_north_m, mcm.d_north_m, tol);
  EXPECT_NEAR(roc.d_east_m, mcm.d_east_m, tol);
}

TYPED_TEST(WellpathStep, GuardsRejectBadStationsWithoutNaN) {
  using T = TypeParam;
  const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  const auto good = st<T>(100, 10, 10);
  struct Bad {
    wp::BasicStation<T> s;
    Status want;
  };
  const Bad bad[] = {
      {{130, nan, 10}, Status::kBadStation},
      {{130, 10, nan}, Status::kBadStation},
      {{130, 10, inf}, Status::kBadStation},
      {{std::nan(""), 10, 10}, Status::kBadStation},
      {{130, T(-0.001), 10}, Status::kBadStation},
      {{130, T(180.01), 10}, Status::kBadStation},
      {{2e5, 10, 10}, Status::kBadStation},
      {{100, 10, 10}, Status::kDepthNotIncreasing},
      {{99, 10, 10}, Status::kDepthNotIncreasing},
      {{100.00005, 10, 10}, Status::kDepthNotIncreasing},
  };
  for (Method m : kStepMethods) {
    for (const Bad& b : bad) {
      wp::Step<T> s;
      s.d_north_m = T(42);
      EXPECT_EQ(wp::step(m, good, b.s, s), b.want) << wp::to_string(m) << " md " << b.s.md_m;
      EXPECT_EQ(s.d_north_m, T(0));
      EXPECT_EQ(s.d_tvd_m, T(0));
    }
    wp::Step<T> s;
    EXPECT_EQ(wp::step(Method::kAdvancedSplineCurve, good, st<T>(130, 10, 10), s), Status::kUnsupportedMethod);
  }
  // Inclination 0 → 180 (the hole turns back on itself): MCM's arc plane is
  // undefined; the other methods give a finite answer.
  wp::Step<T> s;
  EXPECT_EQ(wp::step(Method::kMinimumCurvature, st<T>(0, 0, 0), st<T>(10, 180, 0), s), Status::kDoglegUndefined);
  EXPECT_EQ(wp::step(Method::kMinimumCurvature, st<T>(0, 90, 0), st<T>(10, 90, 180), s), Status::kDoglegUndefined);
  EXPECT_EQ(wp::step(Method::kMinimumCurvature, st<T>(0, 90, 0), st<T>(10, 90, 179.5), s), Status::kOk);
  EXPECT_EQ(wp::step(Method::kBalancedTangential, st<T>(0, 0, 0), st<T>(10, 180, 0), s), Status::kOk);
  EXPECT_EQ(wp::step(Method::kRadiusOfCurvature, st<T>(0, 0, 0), st<T>(10, 180, 0), s), Status::kOk);
  EXPECT_NEAR(s.d_tvd_m, 0, 1e-5);
  EXPECT_NEAR(std::hypot(s.d_north_m, s.d_east_m), 20 / std::numbers::pi, 1e-4);  // a semicircle
}

TYPED_TEST(WellpathStep, NoNaNOrInfFromAnyInput) {
  // Edge values and random ones: whatever the status, the output is finite.
  using T = TypeParam;
  const double mds[] = {0, 1e-12, 1e-4, 1.0001e-4, 30, 1e5, -1e5, 1e5 + 1, 1e300, -0.0};
  const double incs[] = {0, 1e-30, 1e-7, 90, 179.9999, 180, 180.0001, -1e-30, 1e30};
  const double azis[] = {0, 359.9999999, 360, -360, 1e30, -1e-30, 180, 1e-40};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const auto any = [&](const double* v, std::size_t n) { return v[static_cast<std::size_t>(u(rng) * static_cast<double>(n)) % n]; };
  int ok = 0;
  for (int k = 0; k < 20000; ++k) {
    const bool edge = k % 2 == 0;
    const auto a = edge ? st<T>(any(mds, 10), any(incs, 9), any(azis, 8)) : st<T>(u(rng) * 100, u(rng) * 180, u(rng) * 720 - 360);
    const auto b = edge ? st<T>(any(mds, 10), any(incs, 9), any(azis, 8)) : st<T>(u(rng) * 100 + 100 * u(rng), u(rng) * 180, u(rng) * 720 - 360);
    for (Method m : kStepMethods) {
      wp::Step<T> s;
      const Status r = wp::step(m, a, b, s);
      ok += r == Status::kOk;
      ASSERT_TRUE(std::isfinite(s.d_north_m) && std::isfinite(s.d_east_m) && std::isfinite(s.d_tvd_m) &&
                  std::isfinite(s.dls_deg_30m) && std::isfinite(s.dogleg_deg))
          << "md " << a.md_m << "→" << b.md_m << " inc " << a.inc_deg << "→" << b.inc_deg;
      if (r == Status::kOk) {
        // A step never goes further than the hole is long.
        const double len = std::hypot(double(s.d_north_m), double(s.d_east_m), double(s.d_tvd_m));
        ASSERT_LE(len, (b.md_m - a.md_m) * (1 + 1e-5)) << wp::to_string(m);
      }
    }
    EXPECT_TRUE(std::isfinite(wp::dogleg_rad(a, b)));
  }
  EXPECT_GT(ok, 20000);  // the random half is mostly valid
}

TYPED_TEST(WellpathStep, PathAndIncrementalTrackerAgree) {
  using T = TypeParam;
  const wptest::Arc arc(50, 10, {0, 1, 0.2}, 300.0);
  std::vector<wp::BasicStation<T>> stations;
  for (int k = 0; k <= 12; ++k) stations.push_back(arc.station<T>(1000 + 30.0 * k));
  const wp::Position tie{10, -20, 950};
  std::vector<wp::PathPoint<T>> out(stations.size());
  ASSERT_EQ(wp::compute_path<T>(Method::kMinimumCurvature, stations, tie, out).status, Status::kOk);

  wp::BasicSurveyPath<T> path;
  EXPECT_EQ(path.add(stations[1]), Status::kNoStations);  // not started
  ASSERT_EQ(path.reset(stations[0], tie), Status::kOk);
  for (std::size_t k = 1; k < stations.size(); ++k) {
    ASSERT_EQ(path.add(stations[k]), Status::kOk);
    // A rejected station leaves the path where it was.
    EXPECT_EQ(path.add(stations[k]), Status::kDepthNotIncreasing);
    EXPECT_EQ(path.add({stations[k].md_m + 1, std::numeric_limits<T>::quiet_NaN(), 0}), Status::kBadStation);
    EXPECT_EQ(path.position().north_m, out[k].position.north_m);
    EXPECT_EQ(path.position().east_m, out[k].position.east_m);
    EXPECT_EQ(path.position().tvd_m, out[k].position.tvd_m);
    EXPECT_EQ(path.dls_deg_30m(), out[k].dls_deg_30m);
  }
  EXPECT_EQ(path.accepted(), stations.size());
  EXPECT_EQ(path.rejected(), 1 + 2 * (stations.size() - 1));
  EXPECT_EQ(out[0].position.tvd_m, 950.0);
  EXPECT_EQ(out[0].dls_deg_30m, T(0));

  wp::BasicSurveyPath<T> asc(Method::kAdvancedSplineCurve);
  EXPECT_EQ(asc.reset(stations[0], tie), Status::kUnsupportedMethod);
  EXPECT_EQ(path.reset(stations[0], {std::nan(""), 0, 0}), Status::kBadTieOn);
  EXPECT_FALSE(path.started());
}

TYPED_TEST(WellpathStep, PathChecksItsInputs) {
  using T = TypeParam;
  std::vector<wp::BasicStation<T>> s = {st<T>(0, 0, 0), st<T>(30, 1, 0), st<T>(60, 2, 0)};
  std::vector<wp::PathPoint<T>> out(3), small(2);
  EXPECT_EQ(wp::compute_path<T>(Method::kMinimumCurvature, {}, {}, out).status, Status::kNoStations);
  EXPECT_EQ(wp::compute_path<T>(Method::kMinimumCurvature, s, {}, small).status, Status::kBufferTooSmall);
  EXPECT_EQ(wp::compute_path<T>(Method::kMinimumCurvature, s, {0, std::nan(""), 0}, out).status, Status::kBadTieOn);
  std::vector<T> scratch(wp::asc_scratch_size(3) - 1);
  EXPECT_EQ(wp::compute_path<T>(Method::kAdvancedSplineCurve, s, {}, out, scratch).status, Status::kBufferTooSmall);
  s[2].md_m = 30;
  const wp::PathResult r = wp::compute_path<T>(Method::kRadiusOfCurvature, s, {}, out);
  EXPECT_EQ(r.status, Status::kDepthNotIncreasing);
  EXPECT_EQ(r.station, 2u);
  s[2] = st<T>(60, 200, 0);
  EXPECT_EQ(wp::compute_path<T>(Method::kAdvancedSplineCurve, s, {}, out, std::span<T>(scratch.data(), 0)).status,
            Status::kBadStation);
  EXPECT_STREQ(wp::to_string(Status::kDoglegUndefined), "dogleg-undefined");
  EXPECT_STREQ(wp::to_string(Method::kAdvancedSplineCurve), "asc");
}
