// The two-level well-path filter on hand-made stations: the global level
// trusts the undisturbed unit, the fused azimuth is circular, and no input
// makes anything non-finite.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fusion/wellpath_anfis.hpp"

namespace {

using fusion::WellpathAnfis;
using fusion::WellpathStationInput;

constexpr float kB = 561.25f, kBh = 161.15f;

WellpathStationInput station(double md, float azi_a, float azi_b, float field_a = kB, float horiz_a = kBh,
                             float field_b = kB, float horiz_b = kBh) {
  WellpathStationInput s;
  s.md_m = md;
  s.unit[0] = {90.0f, azi_a, field_a, horiz_a, true};
  s.unit[1] = {90.0f, azi_b, field_b, horiz_b, true};
  return s;
}

bool finite_out(const fusion::WellpathAnfisOutput& o) {
  bool ok = std::isfinite(o.position.north_m) && std::isfinite(o.position.east_m) && std::isfinite(o.position.tvd_m) &&
            std::isfinite(o.weight_a) && std::isfinite(o.station.azi_deg) && std::isfinite(o.station.inc_deg) &&
            std::isfinite(o.features.d_ddtgfs_mgauss) && std::isfinite(o.features.d_ddgfhi_mgauss) &&
            std::isfinite(o.features.azi_diff_deg);
  for (size_t u = 0; u < 2; ++u) {
    ok = ok && std::isfinite(o.ddtgfs_mgauss[u]) && std::isfinite(o.ddgfhi_mgauss[u]) && std::isfinite(o.azi_deg[u]) &&
         std::isfinite(o.correction_deg[u]);
  }
  return ok;
}

TEST(WellpathAnfis, ModelsAreCompiledIn) {
  uint32_t flags = 0;
  (void)WellpathAnfis::global_weight_a({}, flags);
  (void)WellpathAnfis::local_correction_deg(0, 50.0f, 90.0f, flags);
  EXPECT_EQ(flags & (fusion::kWpGlobalUntrained | fusion::kWpLocalUntrained), 0u)
      << "anfis/generated/wellpath_*.hpp missing: run the wellpath_* lines of anfis/models/manifest.txt";
}

TEST(WellpathAnfis, EquationsFiveTwoSevenAndEight) {
  EXPECT_FLOAT_EQ(WellpathAnfis::ddtgfs_mgauss(600.0f, kB), 600.0f - kB);
  EXPECT_FLOAT_EQ(WellpathAnfis::ddtgfs_mgauss(500.0f, kB), kB - 500.0f);  // |.|: both directions
  EXPECT_FLOAT_EQ(WellpathAnfis::ddgfhi_mgauss(150.0f, kBh), kBh - 150.0f);
  EXPECT_EQ(WellpathAnfis::ddtgfs_mgauss(std::numeric_limits<float>::quiet_NaN(), kB), 0.0f);
}

// A magnet at IMU A (field65: DDTGFS_A ~ 10 mgauss, DDGFHI_A ~ 40, 35 deg of
// azimuth): the global filter hands the station to IMU B.
TEST(WellpathAnfis, GlobalWeighsImuBWhenImuAIsDisturbed) {
  WellpathAnfis f;
  f.init({});
  ASSERT_EQ(f.update(station(0.0, 50.0f, 50.0f)), fusion::wellpath::Status::kOk);
  ASSERT_EQ(f.update(station(1.0, 85.0f, 50.2f, kB + 12.0f, kBh + 45.0f)), fusion::wellpath::Status::kOk);
  const auto& o = f.output();
  EXPECT_LT(o.weight_a, 0.1f);
  EXPECT_GT(o.features.d_ddtgfs_mgauss, 10.0f);
  // The fused azimuth follows B (plus its local correction, up to ~2 deg
  // with the session-7 tables: 2.5 deg from B measured), not A 35 deg away.
  EXPECT_LT(std::fabs(fusion::circular_diff_deg(o.station.azi_deg, 50.2f)), 3.0f);
  EXPECT_GT(std::fabs(fusion::circular_diff_deg(o.station.azi_deg, 85.0f)), 30.0f);
  // The mirror case: B disturbed, A trusted.
  WellpathAnfis g;
  g.init({});
  g.update(station(0.0, 50.0f, 50.0f));
  g.update(station(1.0, 50.2f, 85.0f, kB, kBh, kB + 12.0f, kBh + 45.0f));
  EXPECT_GT(g.output().weight_a, 0.8f);
}

TEST(WellpathAnfis, CleanUnitsShareTheWeight) {
  WellpathAnfis f;
  f.init({});
  f.update(station(0.0, 50.0f, 50.1f));
  EXPECT_GT(f.output().weight_a, 0.3f);
  EXPECT_LT(f.output().weight_a, 0.7f);
}

TEST(WellpathAnfis, FusedAzimuthIsCircular) {
  EXPECT_NEAR(fusion::circular_diff_deg(WellpathAnfis::fuse_azimuth_deg(359.0f, 1.0f, 0.5f), 0.0f), 0.0f, 1e-4f);
  EXPECT_NEAR(WellpathAnfis::fuse_azimuth_deg(10.0f, 20.0f, 1.0f), 10.0f, 1e-4f);
  EXPECT_NEAR(WellpathAnfis::fuse_azimuth_deg(10.0f, 20.0f, 0.0f), 20.0f, 1e-4f);
  EXPECT_NEAR(WellpathAnfis::teaching_weight_a(30.0f, 0.1f), 0.0f, 0.01f);
  EXPECT_NEAR(WellpathAnfis::teaching_weight_a(0.1f, 0.1f), 0.5f, 1e-6f);
}

// A straight clean path: the position is the md along the heading.
TEST(WellpathAnfis, StraightPathGoesWhereTheAzimuthPoints) {
  WellpathAnfis f;
  WellpathAnfis::Settings s;
  s.local_models = false;
  f.init(s);
  for (int k = 0; k <= 20; ++k) ASSERT_EQ(f.update(station(k, 90.0f, 90.0f)), fusion::wellpath::Status::kOk);
  EXPECT_NEAR(f.output().position.east_m, 20.0, 0.01);
  EXPECT_NEAR(f.output().position.north_m, 0.0, 0.01);
  EXPECT_EQ(f.output().stations, 21u);
}

TEST(WellpathAnfis, NeverNaNForGarbage) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float bad[] = {nan, inf, -inf, 1e30f, -1e30f, 0.0f, -5.0f, 720.0f, 3.4e38f};
  WellpathAnfis f;
  WellpathAnfis::Settings s;
  s.ref_field_mgauss = {nan, -1.0f};
  s.ref_horizontal_mgauss = {inf, 1e9f};
  s.tie_on.north_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(f.init(s), WellpathAnfis::Status::kSettingsAdjusted);
  double md = 0.0;
  for (float x : bad) {
    for (float y : bad) {
      WellpathStationInput in = station(md, x, y, x, y, y, x);
      in.unit[0].inc_deg = y;
      f.update(in);
      EXPECT_TRUE(finite_out(f.output())) << x << " " << y;
      md += 1.0;
    }
  }
  // Bad depths: refused, path unchanged, flagged.
  const auto before = f.output().position;
  EXPECT_NE(f.update(station(std::numeric_limits<double>::quiet_NaN(), 10.0f, 10.0f)),
            fusion::wellpath::Status::kOk);
  EXPECT_NE(f.update(station(0.0, 10.0f, 10.0f)), fusion::wellpath::Status::kOk);  // not increasing
  EXPECT_NE(f.output().flags & fusion::kWpBadStation, 0u);
  EXPECT_EQ(f.output().position.north_m, before.north_m);
  // Neither unit valid: refused.
  WellpathStationInput none;
  none.md_m = md + 1.0;
  EXPECT_NE(f.update(none), fusion::wellpath::Status::kOk);
  EXPECT_NE(f.output().flags & fusion::kWpNoUnits, 0u);
  EXPECT_TRUE(finite_out(f.output()));
  // Direct model calls with garbage.
  for (float x : bad) {
    uint32_t flags = 0;
    const float w = WellpathAnfis::global_weight_a({x, x, x}, flags);
    EXPECT_TRUE(w >= 0.0f && w <= 1.0f);
    const float c = WellpathAnfis::local_correction_deg(1, x, x, flags);
    EXPECT_TRUE(std::fabs(c) <= WellpathAnfis::kMaxCorrection_deg);
    EXPECT_TRUE(std::isfinite(WellpathAnfis::fuse_azimuth_deg(x, 3.0f, x)));
    EXPECT_TRUE(std::isfinite(WellpathAnfis::teaching_weight_a(x, x)));
  }
}

// The local level only where its training data lie: the training runs'
// headings cover 50 deg (field65 and wellpath_field_a) and never 130 deg
// (anfis/generated/wellpath_local_*_coverage.hpp), all within 1.5 deg of
// horizontal.
TEST(WellpathAnfis, LocalLevelStandsDownOutsideItsTrainingCoverage) {
  for (size_t u = 0; u < 2; ++u) {
    EXPECT_TRUE(WellpathAnfis::local_covered(u, 50.0f, 90.0f)) << u;
    EXPECT_TRUE(WellpathAnfis::local_covered(u, 410.0f, 90.0f)) << u;   // 50 once round
    EXPECT_TRUE(WellpathAnfis::local_covered(u, -310.0f, 90.0f)) << u;  // 50 the other way
    EXPECT_FALSE(WellpathAnfis::local_covered(u, 130.0f, 90.0f)) << u;
    EXPECT_FALSE(WellpathAnfis::local_covered(u, 50.0f, 60.0f)) << u;   // no inclined run trained it
    EXPECT_FALSE(WellpathAnfis::local_covered(u, std::numeric_limits<float>::quiet_NaN(), 90.0f)) << u;
  }
  EXPECT_FALSE(WellpathAnfis::local_covered(2, 50.0f, 90.0f));

  // Inside: the model's correction, no flag.
  WellpathAnfis in;
  in.init({});
  ASSERT_EQ(in.update(station(0.0, 50.0f, 50.0f)), fusion::wellpath::Status::kOk);
  uint32_t model_flags = 0;
  for (size_t u = 0; u < 2; ++u) {
    const float c = WellpathAnfis::local_correction_deg(u, 50.0f, 90.0f, model_flags);
    EXPECT_NE(c, 0.0f) << u;
    EXPECT_EQ(in.output().correction_deg[u], c) << u;
  }
  EXPECT_EQ(in.output().flags & fusion::kWpLocalOutside, 0u);

  // Outside (both units at 130 deg): zero correction, each unit flagged, the
  // station's azimuths as surveyed.
  WellpathAnfis out;
  out.init({});
  ASSERT_EQ(out.update(station(0.0, 130.0f, 130.2f)), fusion::wellpath::Status::kOk);
  EXPECT_EQ(out.output().flags & fusion::kWpLocalOutside, fusion::kWpLocalOutside);
  EXPECT_EQ(out.output().correction_deg[0], 0.0f);
  EXPECT_EQ(out.output().correction_deg[1], 0.0f);
  EXPECT_FLOAT_EQ(out.output().azi_deg[0], 130.0f);
  EXPECT_FLOAT_EQ(out.output().azi_deg[1], 130.2f);
  // Only the unit outside stands down.
  ASSERT_EQ(out.update(station(1.0, 50.0f, 130.0f)), fusion::wellpath::Status::kOk);
  EXPECT_EQ(out.output().flags & fusion::kWpLocalOutside, fusion::kWpLocalOutsideB);
  EXPECT_NE(out.output().correction_deg[0], 0.0f);
  EXPECT_EQ(out.output().correction_deg[1], 0.0f);

  // Without the coverage test the model extrapolates there: a correction
  // nobody taught it, which is what the stand-down keeps out.
  WellpathAnfis::Settings everywhere;
  everywhere.local_coverage = false;
  WellpathAnfis ev;
  ev.init(everywhere);
  ASSERT_EQ(ev.update(station(0.0, 130.0f, 130.0f)), fusion::wellpath::Status::kOk);
  EXPECT_EQ(ev.output().flags & fusion::kWpLocalOutside, 0u);
  EXPECT_NE(ev.output().correction_deg[0], 0.0f);
  EXPECT_NE(ev.output().correction_deg[1], 0.0f);
}

TEST(WellpathAnfis, AveragerIsCircularAndSkipsGarbage) {
  fusion::WellpathStationAverager a;
  a.reset(5.0);
  a.add(0, 90.0f, 359.0f, 560.0f, 160.0f);
  a.add(0, 90.0f, 1.0f, 562.0f, 162.0f);
  a.add(0, std::numeric_limits<float>::quiet_NaN(), 1.0f, 562.0f, 162.0f);
  a.add(7, 90.0f, 1.0f, 562.0f, 162.0f);
  const auto s = a.get();
  EXPECT_EQ(a.count(0), 2u);
  EXPECT_TRUE(s.unit[0].valid);
  EXPECT_FALSE(s.unit[1].valid);
  EXPECT_NEAR(std::fabs(fusion::circular_diff_deg(s.unit[0].azi_deg, 0.0f)), 0.0f, 1e-3f);
  EXPECT_NEAR(s.unit[0].field_mgauss, 561.0f, 1e-3f);
  EXPECT_EQ(s.md_m, 5.0);
}

}  // namespace
