// probe-wellpath against public reference data (tests/data/wells):
//  - `--method mcm` reproduces every ISCWSA clearance-set well (listed N, E,
//    TVD, rounded to 1 cm) within 5 mm per component at every station;
//  - `--method asc --units ft` reproduces the Abughaban 2016 sample within
//    0.01 ft (published north) and 0.001 ft (the not-a-knot N/E/TVD columns).
// The files are found at run time; the worst error per well is printed.
// The float library path (the probe's) is measured on the same wells.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "fusion/wellpath.hpp"
#include "helpers.hpp"

namespace wp = fusion::wellpath;
namespace fs = std::filesystem;

namespace {

/// The listed values are decimals (12.53) and binary doubles are not: 1 nm
/// of slack keeps "exactly 5 mm off" from failing on representation alone.
constexpr double kListedTolM = 0.005 + 1e-9;

std::vector<fs::path> clearance_wells() {
  std::vector<fs::path> files;
  const fs::path dir = wptest::wells_dir() / "clearance_set";
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".csv") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

struct Worst {
  double component_m = 0;  ///< max over stations and N/E/TVD of |error|
  double distance_m = 0;   ///< max over stations of the 3D error
  double md_m = 0;         ///< where the component worst is
};

Worst compare(const wptest::Csv& got, const wptest::Csv& ref) {
  Worst w;
  const int gn = got.col("north_m"), ge = got.col("east_m"), gt = got.col("tvd_m");
  const int rn = ref.col("north_m"), re = ref.col("east_m"), rt = ref.col("tvd_m");
  for (std::size_t k = 0; k < ref.rows.size() && k < got.rows.size(); ++k) {
    const auto& g = got.rows[k];
    const auto& r = ref.rows[k];
    const double d[3] = {g[static_cast<std::size_t>(gn)] - r[static_cast<std::size_t>(rn)],
                         g[static_cast<std::size_t>(ge)] - r[static_cast<std::size_t>(re)],
                         g[static_cast<std::size_t>(gt)] - r[static_cast<std::size_t>(rt)]};
    const double c = std::max({std::fabs(d[0]), std::fabs(d[1]), std::fabs(d[2])});
    if (c > w.component_m) {
      w.component_m = c;
      w.md_m = r[0];
    }
    w.distance_m = std::max(w.distance_m, std::hypot(d[0], d[1], d[2]));
  }
  return w;
}

}  // namespace

TEST(WellpathReference, McmReproducesEveryClearanceSetWellWithin5mm) {
  const std::vector<fs::path> wells = clearance_wells();
  ASSERT_GE(wells.size(), 12u) << "ISCWSA clearance set not found in " << wptest::wells_dir()
                               << " (tests/data/wells)";
  wptest::TempDir tmp;
  double overall = 0;
  for (const fs::path& well : wells) {
    const fs::path out = tmp.file(well.filename().string());
    const wptest::RunResult r =
        wptest::run_tool({"--method", "mcm", "--in", well.string(), "--out", out.string()});
    ASSERT_EQ(r.code, 0) << well << ": " << r.err;
    EXPECT_TRUE(r.err.empty()) << r.err;
    const wptest::Csv ref = wptest::read_csv(well);
    const wptest::Csv got = wptest::read_csv(out);
    ASSERT_EQ(got.header, (std::vector<std::string>{"md_m", "inc_deg", "azi_deg", "north_m", "east_m", "tvd_m",
                                                    "dls_deg_30m"}));
    ASSERT_EQ(got.rows.size(), ref.rows.size()) << well;
    for (std::size_t k = 0; k < ref.rows.size(); ++k) ASSERT_EQ(got.rows[k][0], ref.rows[k][0]);
    const Worst w = compare(got, ref);
    std::printf("[ iscwsa   ] %-20s %3zu stations  worst |dN|,|dE|,|dTVD| %.4f mm at md %.0f m  (3D %.4f mm)\n",
                well.filename().c_str(), ref.rows.size(), w.component_m * 1e3, w.md_m, w.distance_m * 1e3);
    EXPECT_LE(w.component_m, kListedTolM) << well;
    overall = std::max(overall, w.component_m);
  }
  std::printf("[ iscwsa   ] all wells: worst component error %.4f mm\n", overall * 1e3);
}

TEST(WellpathReference, FloatProbePathStaysWithinMicrometresOfDouble) {
  // The probe computes each step's trigonometry in float (wellpath.hpp,
  // precision note). Float resolves a direction to ~6e-8, so over ~3 km of
  // hole its positions sit up to ~0.2 mm from the double path: within 5 mm
  // of the listed values plus that (the strict 5 mm is probe-wellpath's,
  // which computes in double).
  const std::vector<fs::path> wells = clearance_wells();
  ASSERT_GE(wells.size(), 12u);
  double worst_diff = 0, worst_listed = 0;
  for (const fs::path& well : wells) {
    const wptest::Csv ref = wptest::read_csv(well);
    std::vector<wp::Station> sf;
    std::vector<wp::StationD> sd;
    for (const auto& r : ref.rows) {
      sf.push_back({r[0], static_cast<float>(r[1]), static_cast<float>(r[2])});
      sd.push_back({r[0], r[1], r[2]});
    }
    const wp::Position tie{ref.rows[0][3], ref.rows[0][4], ref.rows[0][5]};
    std::vector<wp::PathPoint<float>> pf(sf.size());
    std::vector<wp::PathPoint<double>> pd(sd.size());
    ASSERT_EQ(wp::compute_path<float>(wp::Method::kMinimumCurvature, sf, tie, pf).status, wp::Status::kOk);
    ASSERT_EQ(wp::compute_path<double>(wp::Method::kMinimumCurvature, sd, tie, pd).status, wp::Status::kOk);
    double diff = 0, listed = 0;
    for (std::size_t k = 0; k < sf.size(); ++k) {
      const auto& f = pf[k].position;
      const auto& d = pd[k].position;
      diff = std::max({diff, std::fabs(f.north_m - d.north_m), std::fabs(f.east_m - d.east_m),
                       std::fabs(f.tvd_m - d.tvd_m)});
      listed = std::max({listed, std::fabs(f.north_m - ref.rows[k][3]), std::fabs(f.east_m - ref.rows[k][4]),
                         std::fabs(f.tvd_m - ref.rows[k][5])});
    }
    std::printf("[ float    ] %-20s float vs double %.2f um, float vs listed %.4f mm\n", well.filename().c_str(),
                diff * 1e6, listed * 1e3);
    worst_diff = std::max(worst_diff, diff);
    worst_listed = std::max(worst_listed, listed);
  }
  std::printf("[ float    ] all wells: float vs double %.1f um, float vs listed %.4f mm\n", worst_diff * 1e6,
              worst_listed * 1e3);
  EXPECT_LT(worst_diff, 0.3e-3);
  EXPECT_LE(worst_listed, kListedTolM + worst_diff);
}

TEST(WellpathReference, AscReproducesTheAbughabanSample) {
  const fs::path sample = wptest::wells_dir() / "asc_abughaban_sample_ft.csv";
  ASSERT_TRUE(fs::exists(sample)) << sample;
  wptest::TempDir tmp;
  const fs::path out = tmp.file("asc.csv");
  const wptest::RunResult r =
      wptest::run_tool({"--method", "asc", "--units", "ft", "--in", sample.string(), "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const wptest::Csv ref = wptest::read_csv(sample);
  const wptest::Csv got = wptest::read_csv(out);
  ASSERT_EQ(got.header, (std::vector<std::string>{"md_ft", "inc_deg", "azi_deg", "north_ft", "east_ft", "tvd_ft",
                                                  "dls_deg_100ft"}));
  ASSERT_EQ(got.rows.size(), ref.rows.size());
  double worst_pub = 0, worst_nak = 0;
  for (std::size_t k = 0; k < ref.rows.size(); ++k) {
    const auto& g = got.rows[k];
    const auto& f = ref.rows[k];
    worst_pub = std::max(worst_pub, std::fabs(g[3] - f[static_cast<std::size_t>(ref.col("north_ft_published"))]));
    worst_nak = std::max({worst_nak, std::fabs(g[3] - f[static_cast<std::size_t>(ref.col("north_ft_asc_notaknot"))]),
                          std::fabs(g[4] - f[static_cast<std::size_t>(ref.col("east_ft_asc_notaknot"))]),
                          std::fabs(g[5] - f[static_cast<std::size_t>(ref.col("tvd_ft_asc_notaknot"))])});
    // The sample builds 10° and turns 5° per 100 ft: DLS about 10.3°/100 ft.
    EXPECT_GT(g[6], 5.0);
    EXPECT_LT(g[6], 15.0);
  }
  std::printf("[ abughaban] probe-wellpath --method asc: north vs published %.4f ft, N/E/TVD vs not-a-knot %.5f ft\n",
              worst_pub, worst_nak);
  EXPECT_LE(worst_pub, 0.01);
  EXPECT_LE(worst_nak, 0.001);

  // Minimum curvature on the same stations ends ~0.5 ft short in north
  // (wellpath.md §3: 493.33 ft): the spline is doing something different.
  const fs::path mcm = tmp.file("mcm.csv");
  ASSERT_EQ(wptest::run_tool({"--method", "mcm", "--units", "ft", "--in", sample.string(), "--out", mcm.string()})
                .code,
            0);
  const wptest::Csv m = wptest::read_csv(mcm);
  EXPECT_NEAR(m.rows.back()[3], 493.33, 0.01);
}
