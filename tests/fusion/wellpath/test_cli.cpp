// probe-wellpath's command line (DESIGN.md §6): the real binary, its input
// conventions (tie-on, units, column order) and its one-line errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "helpers.hpp"

namespace {

namespace fs = std::filesystem;
using wptest::RunResult;
using wptest::run_tool;

/// Runs with --in FILE --out OUT and the method; returns the result.
RunResult run_on(const wptest::TempDir& t, const std::string& text, const std::vector<std::string>& extra = {},
                 const std::string& method = "mcm") {
  const fs::path in = t.write("in.csv", text);
  std::vector<std::string> args = {"--method", method, "--in", in.string(), "--out", t.file("out.csv").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return run_tool(args);
}

/// One clear line on stderr, the given exit code, no output file.
void expect_error(const wptest::TempDir& t, const RunResult& r, int code, const std::string& words) {
  EXPECT_EQ(r.code, code) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("probe-wellpath: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(words), std::string::npos) << "want '" << words << "' in: " << r.err;
  EXPECT_FALSE(fs::exists(t.file("out.csv"))) << "output written despite: " << r.err;
}

}  // namespace

TEST(WellpathCli, HelpAndUsage) {
  const RunResult help = run_tool({"--help"});
  EXPECT_EQ(help.code, 0);
  for (const char* w : {"--method", "--in", "--out", "--units", "tie-on"})
    EXPECT_NE(help.out.find(w), std::string::npos) << w;
  wptest::TempDir t;
  expect_error(t, run_tool({}), 2, "--method");
  expect_error(t, run_tool({"--method", "spline", "--in", "x", "--out", t.file("out.csv").string()}), 2, "spline");
  expect_error(t, run_tool({"--method", "mcm", "--in", "x", "--out", t.file("out.csv").string(), "--units", "yd"}),
               2, "yd");
  expect_error(t, run_tool({"--method", "mcm", "--in", "x", "--out", t.file("out.csv").string(), "--bogus"}), 2,
               "bogus");
}

TEST(WellpathCli, FileErrorsAreOneLineAndNonZero) {
  wptest::TempDir t;
  const std::string H = "md_m,inc_deg,azi_deg\n";
  expect_error(t, run_tool({"--method", "mcm", "--in", t.file("missing.csv").string(), "--out",
                            t.file("out.csv").string()}),
               1, "cannot open");
  expect_error(t, run_on(t, ""), 1, "empty file");
  expect_error(t, run_on(t, "\n# only a comment\n\n"), 1, "empty file");
  expect_error(t, run_on(t, H), 1, "no survey stations");
  expect_error(t, run_on(t, "md_m,inc_deg\n0,0\n"), 1, "missing column azi_deg");
  expect_error(t, run_on(t, "inc_deg,azi_deg\n0,0\n"), 1, "missing column md_m");
  expect_error(t, run_on(t, "md_ft,inc_deg,azi_deg\n0,0,0\n"), 1, "--units ft");
  expect_error(t, run_on(t, "md_m,inc_deg,azi_deg\n0,0,0\n", {"--units", "ft"}), 1, "--units m");
  expect_error(t, run_on(t, "md_m,inc_deg,azi_deg,inc_deg\n0,0,0,0\n"), 1, "appears twice");
  expect_error(t, run_on(t, H + "0,0,0\n30,1,10\n30,2,10\n"), 1, "duplicate depth");
  expect_error(t, run_on(t, H + "0,0,0\n30,1,10\n29.5,2,10\n"), 1, "not increasing");
  expect_error(t, run_on(t, H + "0,0,0\n0.00001,1,10\n"), 1, "0.1 mm");
  expect_error(t, run_on(t, H + "0,0,0\n30,180.5,10\n"), 1, "outside [0, 180]");
  expect_error(t, run_on(t, H + "0,-1,0\n"), 1, "outside [0, 180]");
  expect_error(t, run_on(t, H + "0,0,0\n30,1,400\n"), 1, "azi_deg 400");
  expect_error(t, run_on(t, H + "0,0,0\n30,abc,10\n"), 1, "bad number 'abc'");
  expect_error(t, run_on(t, H + "0,0,0\n30,nan,10\n"), 1, "bad number 'nan'");
  expect_error(t, run_on(t, H + "0,0,0\n30,1.2.3,10\n"), 1, "bad number '1.2.3'");
  expect_error(t, run_on(t, H + "0,0,0\n30,1e999,10\n"), 1, "bad number");
  expect_error(t, run_on(t, H + "0,0,0\n,1,10\n"), 1, "empty md_m");
  expect_error(t, run_on(t, H + "0,0,0\n30,1\n"), 1, "expected 3 columns");
  expect_error(t, run_on(t, H + "0,0,0\n30,1,2,3\n"), 1, "expected 3 columns");
  expect_error(t, run_on(t, H + "0,0,0\n1e6,1,2\n"), 1, "beyond");
  expect_error(t, run_on(t, H + "-30,0,0\n0,1,2\n"), 1, "in.csv:2: md_m -30 is negative (measured depth is >= 0)");
  expect_error(t, run_on(t, "md_ft,inc_deg,azi_deg\n-1e-3,0,0\n", {"--units", "ft"}), 1, "md_ft -0.001 is negative");
  expect_error(t, run_on(t, "md_m,inc_deg,azi_deg,north_m,east_m\n0,0,0,1,2\n"), 1, "tie-on needs all of");
  expect_error(t, run_on(t, "md_m,inc_deg,azi_deg,north_m,east_m,tvd_m\n0,0,0,1,,3\n"), 1, "east_m is empty");
  // Line numbers point at the culprit.
  expect_error(t, run_on(t, "# survey\n" + H + "0,0,0\n30,1,10\n60,200,10\n"), 1, "in.csv:5:");
  // The hole turns back on itself: MCM undefined (named line), others fine.
  expect_error(t, run_on(t, H + "0,0,0\n10,180,0\n"), 1, "in.csv:3: the survey turns back");
  EXPECT_EQ(run_on(t, H + "0,0,0\n10,180,0\n", {}, "tangential").code, 0);
  // An output that cannot be created.
  const fs::path in = t.write("ok.csv", H + "0,0,0\n");
  const RunResult r = run_tool({"--method", "mcm", "--in", in.string(), "--out", (t.file("no") / "dir.csv").string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cannot create"), std::string::npos) << r.err;
}

TEST(WellpathCli, DefaultTieOnIsVerticalFromMdZero) {
  // No north/east/tvd columns: the first station is at N = E = 0, TVD = MD.
  wptest::TempDir t;
  ASSERT_EQ(run_on(t, "md_m,inc_deg,azi_deg\n900,0,0\n930,3,130\n").code, 0);
  const wptest::Csv c = wptest::read_csv(t.file("out.csv"));
  ASSERT_EQ(c.rows.size(), 2u);
  EXPECT_EQ(c.rows[0][3], 0.0);
  EXPECT_EQ(c.rows[0][4], 0.0);
  EXPECT_EQ(c.rows[0][5], 900.0);
  EXPECT_EQ(c.rows[0][6], 0.0);                  // no interval ends at the first station
  EXPECT_NEAR(c.rows[1][6], 3.0, 1e-9);          // 3° over 30 m
  EXPECT_NEAR(c.rows[1][5], 929.99, 0.005);      // ISCWSA 10_well's second station
}

TEST(WellpathCli, TieOnColumnsOrderCommentsAndCrlf) {
  wptest::TempDir t;
  // Columns in any order, extra columns ignored, CRLF, comments and blank
  // lines skipped; tie-on position from the first row, later rows' position
  // cells ignored (may be empty). Input cells are echoed unchanged.
  const std::string text =
      "# a comment\r\nazi_deg,comment,tvd_m,md_m,north_m,inc_deg,east_m\r\n"
      "130.0,tie,500.5,900.0,-10,0.0,20\r\n\r\n"
      "130,x,,930,,3.00,\r\n";
  const RunResult r = run_on(t, text);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string out = wptest::slurp(t.file("out.csv"));
  EXPECT_EQ(out.rfind("md_m,inc_deg,azi_deg,north_m,east_m,tvd_m,dls_deg_30m\n900.0,0.0,130.0,-10.000000000,"
                      "20.000000000,500.500000000,0.000000\n930,3.00,130,",
                      0),
            0u)
      << out;
  const wptest::Csv c = wptest::parse_csv(out);
  EXPECT_NEAR(c.rows[1][3], -10 - 0.5, 0.01);
  EXPECT_NEAR(c.rows[1][4], 20 + 0.6, 0.01);
  EXPECT_NEAR(c.rows[1][5], 500.5 + 29.99, 0.01);
}

TEST(WellpathCli, StdoutAndFeetAndEveryMethod) {
  wptest::TempDir t;
  const fs::path in = t.write("s.csv", "md_ft,inc_deg,azi_deg\n0,0,0\n100,10,5\n200,20,10\n300,30,15\n");
  for (const char* m : {"mcm", "tangential", "radius", "asc"}) {
    const RunResult r = run_tool({"--method", m, "--units", "ft", "--in", in.string(), "--out", "-"});
    ASSERT_EQ(r.code, 0) << m << ": " << r.err;
    const wptest::Csv c = wptest::parse_csv(r.out);
    ASSERT_EQ(c.header.back(), "dls_deg_100ft");
    ASSERT_EQ(c.rows.size(), 4u);
    // 10° per 100 ft build and 5° turn: a dogleg of ~10.1°/100 ft.
    if (std::string(m) != "asc") {
      EXPECT_NEAR(c.rows[1][6], 10.0, 0.2) << m;
    }
    // Feet in, feet out: the first station is at TVD 0 ft, the last at
    // ~100 (cos 5° + cos 15° + cos 25°) ≈ 286.8 ft.
    EXPECT_NEAR(c.rows[3][5], 286.5, 1.0) << m;
  }
  // Metres and feet describe the same hole.
  const fs::path in_m = t.write("m.csv", "md_m,inc_deg,azi_deg\n0,0,0\n30.48,10,5\n60.96,20,10\n91.44,30,15\n");
  const RunResult ft = run_tool({"--method", "mcm", "--units", "ft", "--in", in.string(), "--out", "-"});
  const RunResult mm = run_tool({"--method", "mcm", "--in", in_m.string(), "--out", "-"});
  const wptest::Csv a = wptest::parse_csv(ft.out), b = wptest::parse_csv(mm.out);
  for (int col = 3; col <= 5; ++col) EXPECT_NEAR(a.rows[3][static_cast<std::size_t>(col)] * 0.3048, b.rows[3][static_cast<std::size_t>(col)], 1e-9);
  EXPECT_NEAR(a.rows[3][6] * 30.0 / 30.48, b.rows[3][6], 1e-6);
}
