// Soak: 24 hours of simulated time (17,694,720 ticks) through the
// whole firmware (soak.hpp), ~6 minutes on one core.
//
// ctest label "long"; it runs only with PROBE_LONG_TESTS=1 (otherwise it is
// skipped, and test_soak's Soak.WholeFirmware30Minutes covers 30 minutes):
//   PROBE_LONG_TESTS=1 ctest --test-dir build/host -L long
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "soak.hpp"

TEST(Soak, WholeFirmware24Hours) {
  const char* on = std::getenv("PROBE_LONG_TESTS");
  if (on == nullptr || std::string(on) != "1") GTEST_SKIP() << "set PROBE_LONG_TESTS=1 to run the 24-hour soak";
  soak::SoakOptions opt;
  opt.ticks = soak::ticks_for_seconds(24 * 3600);  // 17,694,720
  opt.label = "soak 24 h";
  opt.p_check_every = 4096;
  soak::run_soak(opt);
}
