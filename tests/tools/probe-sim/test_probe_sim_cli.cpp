// probe-sim as a user runs it: a run that cannot write all its files leaves
// none of them, and never the old ones truncated.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "test_common/run_tool.hpp"

namespace {

namespace fs = std::filesystem;
using test_common::run_tool;
using test_common::slurp;

std::string scenario_file() {
  const std::string path = test_common::temp_path("short.toml");
  std::ofstream(path) << "[scenario]\nkind = \"rig\"\nduration_s = 1.0\n";
  return path;
}

TEST(ProbeSimCli, AFailedRunLeavesNoSamplesHeader) {
  const std::string samples = test_common::temp_path("s.csv");
  const std::string args = "--scenario " + scenario_file() + " --samples " + samples;
  // The truth cannot be created: the samples (and their params) are not left
  // behind with a header that looks like an empty run.
  auto r = run_tool(PROBE_SIM_BIN, args + " --truth /nonexistent-dir/t.csv");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("/nonexistent-dir/t.csv"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(samples));
  EXPECT_FALSE(fs::exists(samples + ".params.toml"));
  // Yesterday's samples survive a failed run untouched.
  std::ofstream(samples) << "yesterday\n";
  r = run_tool(PROBE_SIM_BIN, args + " --truth /nonexistent-dir/t.csv");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(slurp(samples), "yesterday\n");
  for (const auto& e : fs::directory_iterator(fs::path(samples).parent_path())) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << "left behind: " << name;
  }
  // A good run replaces them.
  const std::string truth = test_common::temp_path("t.csv");
  r = run_tool(PROBE_SIM_BIN, args + " --truth " + truth);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(samples).rfind("t_s,a_gx_dps", 0), 0u);
  EXPECT_EQ(test_common::count_lines(slurp(samples)), 1u + 205u);
  EXPECT_TRUE(fs::exists(samples + ".params.toml"));
}

}  // namespace

namespace {

// A family's run writes the draw as its params file: that file run as a
// scenario with the same seed gives the same samples and truth, byte for byte.
TEST(ProbeSimCli, AFamilyRunIsReproducedByItsParamsFile) {
  const std::string s1 = test_common::temp_path("fam1_s.csv"), t1 = test_common::temp_path("fam1_t.csv");
  const std::string s2 = test_common::temp_path("fam2_s.csv"), t2 = test_common::temp_path("fam2_t.csv");
  auto r = run_tool(PROBE_SIM_BIN, "--family tool_magnetic --seed 42 --samples " + s1 + " --truth " + t1);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_tool(PROBE_SIM_BIN, "--scenario " + s1 + ".params.toml --seed 42 --samples " + s2 + " --truth " + t2);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string samples = slurp(s1);
  EXPECT_GT(samples.size(), 100000u);
  EXPECT_EQ(samples, slurp(s2));
  EXPECT_EQ(slurp(t1), slurp(t2));
  EXPECT_NE(slurp(s1 + ".params.toml").find("# Source scenario: family tool_magnetic seed 42"), std::string::npos);
  // Another seed, another scenario.
  r = run_tool(PROBE_SIM_BIN, "--family tool_magnetic --seed 43 --samples " + s2 + " --truth " + t2);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(t1), slurp(t2));
}

TEST(ProbeSimCli, ListFamiliesNamesTheSplit) {
  const auto r = run_tool(PROBE_SIM_BIN, "--list-families");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("tool_rotary    tool training"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rig_passing    rig  held-out"), std::string::npos) << r.out;
  EXPECT_EQ(test_common::count_lines(r.out), 7u) << r.out;
}

TEST(ProbeSimCli, BadFamilyArgumentsGiveOneLine) {
  const std::string s = test_common::temp_path("famx_s.csv"), t = test_common::temp_path("famx_t.csv");
  for (const std::string& args : {std::string("--family nosuch --seed 1"), std::string("--family tool_rotary --scenario case1")}) {
    const auto r = run_tool(PROBE_SIM_BIN, args + " --samples " + s + " --truth " + t);
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
    EXPECT_FALSE(fs::exists(s)) << args;
  }
}

}  // namespace
