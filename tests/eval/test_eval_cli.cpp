// probe-eval as the checks outside our tests run it: the JSON contract of
// DESIGN.md §6, clear one-line errors, never NaN.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "test_common/run_tool.hpp"

namespace {

using Result = test_common::ToolResult;
using test_common::slurp;

std::string tmp(const std::string& name) { return test_common::temp_path("eval_" + name); }
Result run(const std::string& bin, const std::string& args) { return test_common::run_tool(bin, args); }
size_t lines(const std::string& s) { return test_common::count_lines(s); }

class EvalCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    samples_ = tmp("verify1_s.csv");
    truth_ = tmp("verify1_t.csv");
    const Result r = run(PROBE_SIM_BIN, "--scenario verify1 --seed 9101 --samples " + samples_ + " --truth " + truth_);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  static std::string samples_, truth_;
};
std::string EvalCli::samples_, EvalCli::truth_;

TEST_F(EvalCli, JsonHasEveryContractKeyAndNoNaN) {
  const Result r = run(PROBE_EVAL_BIN, "--samples " + samples_ + " --truth " + truth_ + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(lines(r.out), 1u);
  for (const char* key :
       {"\"scenario\":", "\"seed\":", "\"ticks\":", "\"duration_s\":", "\"azimuth_rms_deg\":",
        "\"azimuth_max_abs_deg\":", "\"inclination_rms_deg\":", "\"position_rms_m\":", "\"wellpath\":",
        "\"health\":", "\"mag_a\":", "\"mag_b\":", "\"gyro_a\":", "\"gyro_b\":", "\"acc_tangential\":",
        "\"acc_ratio_a\":", "\"acc_ratio_b\":", "\"kf_a\":", "\"kf_b\":", "\"slf\":", "\"slkf\":",
        "\"acc_a\":", "\"acc_b\":", "\"dadkf_md\":", "\"dadkf_acc\":", "\"double_integration\":",
        "\"horizontal_rms_m\":", "\"horizontal_max_m\":", "\"mcm\":", "\"spline\":", "\"anfis\":",
        "\"crc_errors\":", "\"dropped_samples\":", "\"overruns\":", "\"nan_outputs\":"}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key << " missing in " << r.out;
  }
  EXPECT_EQ(r.out.find("nan"), r.out.find("nan_outputs")) << r.out;  // the only "nan" is the key
  EXPECT_EQ(r.out.find("inf"), std::string::npos);
  EXPECT_NE(r.out.find("\"ticks\":"), std::string::npos);
}

TEST_F(EvalCli, ScenarioModeNamesScenarioAndSeed) {
  const Result r = run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"scenario\":\"verify1\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"seed\":9101"), std::string::npos) << r.out;
}

TEST_F(EvalCli, TruncatedInconsistentAndBrokenInputsGiveOneLine) {
  const std::string s = slurp(samples_), t = slurp(truth_);
  // A sample file cut in the middle of a row.
  const std::string cut = tmp("cut.csv");
  std::ofstream(cut) << s.substr(0, s.size() / 2);
  // A truth file of another length.
  const std::string short_truth = tmp("short_truth.csv");
  std::ofstream(short_truth) << t.substr(0, t.find('\n', t.size() / 3) + 1);
  // A sample file with a missing column in the header.
  const std::string no_col = tmp("no_col.csv");
  std::ofstream(no_col) << "t_s,a_gx_dps\n0,1\n";
  // Time going backwards.
  const std::string header = s.substr(0, s.find('\n') + 1);
  const size_t r1 = s.find('\n') + 1, r2 = s.find('\n', r1) + 1, r3 = s.find('\n', r2) + 1;
  const std::string back = tmp("back.csv");
  std::ofstream(back) << header << s.substr(r2, r3 - r2) << s.substr(r1, r2 - r1);

  struct Case {
    std::string args, expect;
  } cases[] = {
      {"--samples " + cut + " --truth " + truth_, "columns"},
      {"--samples " + samples_ + " --truth " + short_truth, "rows but"},
      {"--samples " + no_col + " --truth " + truth_, "header column"},
      {"--samples " + back + " --truth " + truth_, "time does not increase"},
      {"--samples " + samples_, "--truth"},
      {"--scenario nosuch --seed 1", "nosuch"},
      {"--scenario case1", "--seed"},
      {"", "--scenario"},
  };
  for (const Case& c : cases) {
    const Result r = run(PROBE_EVAL_BIN, c.args + " --json");
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_EQ(lines(r.err), 1u) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args;
  }
}

}  // namespace
