#pragma once
// hal::Clock on the Cortex-M SysTick timer: monotonic int64 nanoseconds since
// start(), from the 24-bit down-counter plus a count of its periods (2^24
// counts, 0.67 s) that the SysTick exception keeps up to date.
//
// Clock source: the processor clock (CSR.CLKSOURCE = 1). On qemu's mps2 boards
// that is SYSCLK, 25 MHz (hw/arm/mps2.c; measured against the host clock, see
// README.md), so one count is exactly 40 ns. Under `-icount shift=N` qemu's
// virtual time (which drives SysTick) advances 2^N ns per instruction, so at
// shift=0 now_ns() differences are instruction counts with 40-instruction
// granularity.
#include <cstdint>

#include "hal/clock.hpp"

namespace cortexm {

/// The time both SysTick users tell (SysTickClock, TickScheduler): counts of
/// the one SysTick since start(), 40 ns each. They differ only in the period
/// schedule their start() sets.
class SysTickTime : public hal::Clock {
 public:
  static constexpr uint32_t kCoreClockHz = 25'000'000;  ///< mps2 SYSCLK
  static constexpr int64_t kNsPerCount = 1'000'000'000 / kCoreClockHz;
  static_assert(1'000'000'000 % kCoreClockHz == 0, "counts convert to ns exactly");

  int64_t now_ns() final;
  /// Busy-waits on the clock (the periods keep running meanwhile).
  void delay_us(uint32_t us) final;
  /// Raw elapsed SysTick counts since start() (for benchmarks: no ns rounding).
  uint64_t counts();

 protected:
  ~SysTickTime() = default;
};

class SysTickClock final : public SysTickTime {
 public:
  /// (Re)start SysTick at full period with its exception enabled; time
  /// restarts at 0. Only one SysTickClock may be started (there is one SysTick).
  void start();
};

}  // namespace cortexm
