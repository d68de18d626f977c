// probe-sim's scenario loader on files that are not scenarios (F6): a file
// without newlines or one of megabytes is refused after one line's worth of
// reading, in one line naming the file and the line, quoting none of it.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "probe_sim/scenario.hpp"
#include "test_common/run_tool.hpp"

namespace {

using probe::sim::load_scenario_file;
using probe::sim::ScenarioError;

std::string refusal(const std::string& path) {
  try {
    load_scenario_file(path);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(BoundedScenario, AFileWithoutNewlinesIsRefusedAtItsFirstLine) {
  const std::string path = test_common::temp_path("flat.toml");
  std::ofstream(path) << std::string(200'000, 'x');
  const std::string err = refusal(path);
  EXPECT_EQ(err, path + ":1: a line longer than 65536 bytes (not a scenario file)");
  EXPECT_EQ(err.find("xxxxxxxxxx"), std::string::npos);
}

TEST(BoundedScenario, ALongLineAfterGoodOnesNamesItsLine) {
  const std::string path = test_common::temp_path("long_line.toml");
  std::ofstream(path) << "[scenario]\nkind = \"rig\"\ndescription = \"" << std::string(70'000, 'a') << "\"\n";
  EXPECT_EQ(refusal(path), path + ":3: a line longer than 65536 bytes (not a scenario file)");
}

TEST(BoundedScenario, AFileOverOneMebibyteIsRefused) {
  const std::string path = test_common::temp_path("big.toml");
  {
    std::ofstream f(path);
    f << "[scenario]\n";
    for (int i = 0; i < 40'000; ++i) f << "# a comment line of some thirty bytes\n";
  }
  const std::string err = refusal(path);
  EXPECT_EQ(err.rfind(path + ":", 0), 0u) << err;
  EXPECT_NE(err.find(": the file is longer than 1048576 bytes (not a scenario file)"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos);
}

TEST(BoundedScenario, AMissingFileIsOneLine) {
  EXPECT_EQ(refusal("/nonexistent/x.toml"), "/nonexistent/x.toml: No such file or directory");
}

TEST(BoundedScenario, ProbeSimRefusesInOneLine) {
  const std::string path = test_common::temp_path("flat_cli.toml");
  std::ofstream(path) << std::string(100'000, 'x');
  const auto r = test_common::run_tool(PROBE_SIM_BIN, "--scenario " + path + " --samples " +
                                                          test_common::temp_path("s.csv") + " --truth " +
                                                          test_common::temp_path("t.csv"));
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find(path + ":1: a line longer than 65536 bytes"), std::string::npos) << r.err;
  EXPECT_LT(r.err.size(), path.size() + 200);
}

}  // namespace
