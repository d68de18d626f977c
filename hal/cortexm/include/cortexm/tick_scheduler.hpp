#pragma once
// The probe's 204.8 Hz loop tick on SysTick, and a hal::Clock on the same
// counter.
//
// 204.8 Hz of a 25 MHz SYSCLK is 122070.3125 counts, which SysTick's integer
// reload cannot hold, so the reload alternates: of every 16 periods 5 are
// 122071 counts and 11 are 122070 (spread evenly: period n ends at count
// floor(n * 1953125 / 16)), and 16 periods are exactly 1953125 counts =
// 78.125 ms. A tick is therefore up to 37.5 ns (under one count) early
// against the ideal n / 204.8 s and never drifts; tick-to-tick intervals are
// 4882800 or 4882840 ns (whole 40 ns counts), not 4882812.5.
//
// now_ns() is the counts of the completed periods plus the position in the
// current one, 40 ns per count: monotonic, exact to a count, never drifting
// against the tick.
//
// More: hal/cortexm/README.md "Header notes", tick_scheduler.hpp.
#include <cstdint>

#include "cortexm/systick_clock.hpp"

namespace cortexm {

class TickScheduler final : public SysTickTime {
 public:
  /// 16 ticks are exactly this many counts (78.125 ms).
  static constexpr uint32_t kCountsPer16Ticks = 1'953'125;
  // 16 ticks at 2048/10 Hz: 16 * 10 / 2048 s of 25 MHz counts, exactly.
  static_assert(uint64_t{kCoreClockHz} * 16 * 10 == uint64_t{kCountsPer16Ticks} * 2048);
  static constexpr uint32_t kShortTickCounts = kCountsPer16Ticks / 16;  ///< 122070
  static constexpr uint32_t kLongTickCounts = kShortTickCounts + 1;     ///< 122071

  /// (Re)start SysTick at 204.8 Hz; time and ticks restart at 0.
  void start();
  /// Ticks (completed periods) since start().
  uint64_t ticks();
  /// Counts at which tick `n` happened (floor(n * 1953125 / 16)).
  static uint64_t tick_counts(uint64_t n);
  /// Return at once if a tick has happened since the last call (or since
  /// start()); otherwise sleep (WFI) until one does. Returns the number of
  /// ticks since the last call: 1 when the loop kept up, n > 1 when it
  /// missed n - 1. Works with interrupts masked too (it consumes the tick
  /// itself then).
  uint32_t wait_for_tick();

  /// How wait_for_tick() idles. kWfi (default) sleeps: right on silicon.
  /// kSpin polls instead, for qemu, where an idle WFI lets virtual time jump
  /// over a tick period that SysTick cannot report (README.md, "WFI and
  /// icount"). With interrupts masked kSpin would never see a tick: it then
  /// behaves as kWfi.
  enum class Idle : uint8_t { kWfi, kSpin };
  void set_idle(Idle idle) { idle_ = idle; }

 private:
  uint64_t last_tick_ = 0;
  Idle idle_ = Idle::kWfi;
};

}  // namespace cortexm
