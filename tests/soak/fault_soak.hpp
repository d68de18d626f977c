#pragma once
// The fault soak: the whole firmware on the soak's board (kit.hpp) while a
// seeded schedule (fault_schedule.hpp) plays every chip fault at random on
// either unit or both, and clears it. Checks with gtest assertions (see
// fault_soak.cpp) and prints the schedule's summary and a one-line result.
#include <cstdint>

namespace soak {

struct FaultSoakOptions {
  uint64_t seconds = 0;                 ///< simulated time
  const char* label = "fault soak";     ///< in the summary line
  uint32_t seed = 0;                    ///< the fault schedule's std::mt19937 seed
  uint64_t rss_bound_bytes = 1u << 20;  ///< as the healthy soak's
  /// Fail on an angle flagged valid more than kValidErrorBoundDeg off the
  /// truth (off: those are counted and the worst printed, every other check
  /// stays). The five stated sigmas (kit.hpp's kMaxOver5SigmaFraction) are
  /// checked either way.
  bool check_valid_angles = true;
};

/// The schedule's seed the soak tests use (any fixed value: the schedule is
/// then the same on every run and machine).
inline constexpr uint32_t kFaultScheduleSeed = 20261224u;


void run_fault_soak(const FaultSoakOptions& opt);

}  // namespace soak
