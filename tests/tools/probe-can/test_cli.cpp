// probe-can's numeric options: a time that is not a finite decimal in range
// is one line and exit 2, at once (a NaN deadline once never came).
#include <gtest/gtest.h>

#include <string>

#include "test_common/run_tool.hpp"

namespace {

// Bounded by timeout(1): a value that slipped through would wait forever.
test_common::ToolResult run(const std::string& args) {
  return test_common::run_tool(std::string("timeout 10 ") + PROBE_CAN_BIN, args);
}

TEST(ProbeCanCli, TimesMustBeFiniteDecimalsInRange) {
  struct Case {
    const char* args;
    const char* needle;
  };
  for (const Case& c : {Case{"dump --timeout nan", "--timeout: 'nan' is not a decimal number in [0, 2.592e+06]"},
                        Case{"dump --timeout inf", "'inf' is not a decimal number"},
                        Case{"dump --timeout 0x10", "'0x10' is not a decimal number"},
                        Case{"dump --timeout 1e300", "1e300 is out of range [0, 2.592e+06]"},
                        Case{"dump --timeout -1", "-1 is out of range"},
                        Case{"dump --count 0x10", "'0x10' is not a whole number"},
                        Case{"send 601#0101 --wait-reply nan", "--wait-reply: 'nan' is not a decimal number in [0, 3600]"},
                        Case{"send 601#0101 --wait-reply 1e-45", "'1e-45' is not a decimal number"},
                        Case{"send 601#0101 --node 128", "128 is out of range [1, 127]"}}) {
    const auto r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.err;
    EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.args << ": " << r.err;
    EXPECT_LT(r.err.size(), 200u) << "a readable limit: " << r.err;
  }
}

}  // namespace
