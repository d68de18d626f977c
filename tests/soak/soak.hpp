#pragma once
// The soak harness: the whole firmware on the host for a given
// simulated time - simulated chips fed from a looped probe-sim case1 pass
// (seed 9011, not trained on) -> drivers -> ProbeLoop (calibration, sources,
// SLF, SL-KF, DAD-KF, survey) -> SurfaceLink into a counting serial port that
// decodes every frame. Checks with gtest assertions (see soak.cpp) and
// prints a one-line summary.
#include <cstdint>

namespace soak {

struct SoakOptions {
  uint64_t ticks = 0;                 ///< reported ticks (204.8 Hz)
  const char* label = "soak";         ///< in the summary line
  uint32_t p_check_every = 2048;      ///< DAD-KF covariance checks every N ticks (and on the last)
  uint64_t rss_bound_bytes = 1u << 20;
};

void run_soak(const SoakOptions& opt);

/// 204.8 Hz ticks in `seconds` of simulated time.
constexpr uint64_t ticks_for_seconds(uint64_t seconds) { return seconds * 2048u / 10u; }

}  // namespace soak
