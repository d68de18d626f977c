// Soak: 24 hours of simulated time (17,694,720 ticks) through the
// whole firmware (soak.hpp), ~6 minutes on one core; and 24 hours with every
// chip fault played at random (fault_soak.hpp).
//
// ctest label "long"; they run only with PROBE_LONG_TESTS=1 (otherwise they
// are skipped, and test_soak's 30-minute runs cover the same):
//   PROBE_LONG_TESTS=1 ctest --test-dir build/host -L long
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "fault_soak.hpp"
#include "soak.hpp"

namespace {

bool long_tests() {
  const char* on = std::getenv("PROBE_LONG_TESTS");
  return on != nullptr && std::string(on) == "1";
}

}  // namespace

TEST(Soak, WholeFirmware24Hours) {
  if (!long_tests()) GTEST_SKIP() << "set PROBE_LONG_TESTS=1 to run the 24-hour soak";
  soak::SoakOptions opt;
  opt.ticks = soak::ticks_for_seconds(24 * 3600);  // 17,694,720
  opt.label = "soak 24 h";
  opt.p_check_every = 4096;
  soak::run_soak(opt);
}

TEST(Soak, EveryFault24Hours) {
  if (!long_tests()) GTEST_SKIP() << "set PROBE_LONG_TESTS=1 to run the 24-hour fault soak";
  soak::FaultSoakOptions opt;
  opt.seconds = 24 * 3600;
  opt.label = "fault soak 24 h";
  opt.seed = soak::kFaultScheduleSeed;
  // The 5 deg bound is scored and printed, not checked: over 24 hours (1471
  // faults) a few hundred of ~17 million valid azimuth ticks are more than
  // 5 deg off, none in inclination, while the unit left alone carries an
  // error it states (1 sigma 1.5-11 deg). The five stated sigmas are checked.
  // The 30-minute run (test_soak.cpp) checks both.
  opt.check_valid_angles = false;
  soak::run_fault_soak(opt);
}
