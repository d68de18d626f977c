// probe-samples as a user runs it: pack, info, one-line errors, exit 2.
#include <gtest/gtest.h>

#include "pack_util.hpp"

namespace {

using namespace packtest;
using Result = test_common::ToolResult;

Result run(const std::string& args) { return test_common::run_tool(PROBE_SAMPLES_BIN, args); }

TEST(ProbeSamplesCli, Help) {
  const Result r = run("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("pack"), std::string::npos);
  EXPECT_NE(r.out.find("info"), std::string::npos);
}

TEST(ProbeSamplesCli, BadArgumentsExitTwoWithOneLine) {
  for (const char* args : {"", "--bogus", "pack", "pack --in x.csv", "info", "frobnicate a"}) {
    SCOPED_TRACE(args);
    const Result r = run(args);
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
    EXPECT_EQ(r.err.rfind("probe-samples: ", 0), 0u) << r.err;
  }
}

TEST(ProbeSamplesCli, PackThenInfo) {
  const std::string csv = temp("s.csv"), pack = temp("s.psmp");
  const auto rows = via_csv(make_rows({}), csv);
  const Result p = run("pack --in " + csv + " --out " + pack);
  ASSERT_EQ(p.code, 0) << p.err;
  EXPECT_NE(p.out.find("300 rows, units A B, md_m present, 101 bytes per row, 30336 bytes"), std::string::npos)
      << p.out;
  // The tool writes exactly what the library writes.
  EXPECT_EQ(file_bytes(pack), pack_bytes(rows, temp("lib.psmp")));
  const Result i = run("info " + pack);
  ASSERT_EQ(i.code, 0) << i.err;
  EXPECT_NE(i.out.find("rows          300\n"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find("units         A B\n"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find("time          0 .. 1.45996094 s"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find("md_m          present in 200 rows"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find("unit B rows   270\n"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find("crc           ok"), std::string::npos) << i.out;
}

TEST(ProbeSamplesCli, SingleUnitWithoutMd) {
  RowOptions o;
  o.unit_b = false;
  auto rows = make_rows(o);
  for (auto& r : rows) r.md_m.reset();
  const std::string csv = temp("a.csv"), pack = temp("a.psmp");
  via_csv(rows, csv);
  ASSERT_EQ(run("pack --in " + csv + " --out " + pack).code, 0);
  const Result i = run("info " + pack);
  ASSERT_EQ(i.code, 0) << i.err;
  EXPECT_NE(i.out.find("units         A\n"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find("61 bytes per row"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find("md_m          absent"), std::string::npos) << i.out;
}

TEST(ProbeSamplesCli, BadFilesExitTwoWithOneLine) {
  const std::string csv = temp("s.csv"), pack = temp("s.psmp");
  const auto rows = via_csv(make_rows({}), csv);
  auto bytes = pack_bytes(rows, pack);
  const std::string cut = temp("cut.psmp"), flip = temp("flip.psmp"), badcsv = temp("bad.csv");
  write_bytes(cut, std::vector<uint8_t>(bytes.begin(), bytes.begin() + 36 + 101 * 10 + 5));
  bytes[36 + 101 * 3] ^= 0x01;
  write_bytes(flip, bytes);
  write_bytes(badcsv, {'t', '_', 's', '\n'});
  struct Case {
    std::string args, want;
  } cases[] = {
      {"info " + temp("missing.psmp"), "cannot open"},
      {"info " + csv, "not a sample pack"},
      {"info " + cut, "file ends inside row 10 of 300 (5 of 101 bytes)"},
      {"info " + flip, "row 3 of 300: row CRC-32 mismatch"},
      {"pack --in " + temp("missing.csv") + " --out " + temp("o.psmp"), "cannot open"},
      {"pack --in " + badcsv + " --out " + temp("o.psmp"), "header column"},
      {"pack --in " + csv + " --out " + csv, "same file"},
      {"pack --in " + csv + " --out /nonexistent-dir/o.psmp", "cannot create"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const Result r = run(c.args);
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(c.want), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  // A failed pack leaves no output behind.
  EXPECT_TRUE(file_bytes(temp("o.psmp")).empty());
}

}  // namespace
