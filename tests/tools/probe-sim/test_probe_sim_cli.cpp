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
