#pragma once
// The board's monotonic clock: CLOCK_MONOTONIC in nanoseconds. The data-ready
// lines' kernel event timestamps are on the same clock (CLOCK_MONOTONIC since
// Linux 5.7, linux-hal.md §2), so an edge time and now_ns() compare directly.
#include <cstdint>

#include "hal/clock.hpp"

namespace hal::linux_io {

class LinuxClock final : public hal::Clock {
 public:
  int64_t now_ns() override;
  /// Sleeps until an absolute CLOCK_MONOTONIC deadline with clock_nanosleep
  /// (TIMER_ABSTIME), so a signal (EINTR) resumes the same deadline instead
  /// of restarting, or shortening, the wait.
  void delay_us(uint32_t us) override;
};

}  // namespace hal::linux_io
