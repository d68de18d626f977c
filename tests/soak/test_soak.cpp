// Soak, reduced for CI: 30 minutes of simulated time through the
// whole firmware (soak.hpp), ~7 s on one core. The 24-hour run is
// test_soak_long.cpp (label "long").
#include <gtest/gtest.h>

#include "soak.hpp"

TEST(Soak, WholeFirmware30Minutes) {
  soak::SoakOptions opt;
  opt.ticks = soak::ticks_for_seconds(30 * 60);  // 368,640
  opt.label = "soak 30 min";
  soak::run_soak(opt);
}
