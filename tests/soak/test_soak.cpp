// Soak, reduced for CI: 30 minutes of simulated time through the
// whole firmware (soak.hpp), ~7 s on one core; and 30 minutes with every chip
// fault played at random (fault_soak.hpp), ~5 s. The 24-hour runs are
// test_soak_long.cpp (label "long").
#include <gtest/gtest.h>

#include "fault_soak.hpp"
#include "soak.hpp"

TEST(Soak, WholeFirmware30Minutes) {
  soak::SoakOptions opt;
  opt.ticks = soak::ticks_for_seconds(30 * 60);  // 368,640
  opt.label = "soak 30 min";
  soak::run_soak(opt);
}

// Every check of the fault soak (fault_soak.cpp): no hang, nothing
// non-finite, no valid angle without a valid unit, no angle flagged valid
// more than kValidErrorBoundDeg off the truth, few beyond five stated
// sigmas (kit.hpp's kMaxOver5SigmaFraction), faults counted and reported,
// both units back, nothing dropped, RSS flat.
TEST(Soak, EveryFault30MinutesValidAnglesWithin5Deg) {
  soak::FaultSoakOptions opt;
  opt.seconds = 30 * 60;
  opt.label = "fault soak 30 min";
  opt.seed = soak::kFaultScheduleSeed;
  soak::run_fault_soak(opt);
}
