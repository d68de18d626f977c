#pragma once
// The one SysTick, shared by SysTickClock (periods of 2^24 counts) and
// TickScheduler (periods of 1953125/16 counts, 204.8 Hz). Private to
// hal_cortexm: systick_clock.cpp implements it and owns SysTick_Handler.
//
// A period schedule is "N / 2^S counts per period": period n is
//   L(n) = floor((n+1)*N / 2^S) - floor(n*N / 2^S) counts long,
// so n whole periods are exactly floor(n*N / 2^S) counts. N = 2^24, S = 0 is
// the plain 24-bit wrap; N = 1953125, S = 4 is 122070.3125 counts on average
// (5 of every 16 periods 122071 long, the rest 122070).
#include <cstdint>

namespace cortexm::detail::systick {

/// (Re)start SysTick with the schedule N / 2^shift; time and periods restart
/// at 0. Every period length must lie in [2, 2^24].
void start(uint32_t num, unsigned shift);
/// Elapsed counts since start() (monotonic).
uint64_t counts();
/// Completed periods (ticks) since start(). Consumes a pending period end,
/// so it also counts with interrupts masked.
uint64_t periods();
/// Low 32 bits of the completed periods, without masking or consuming
/// COUNTFLAG (one 32-bit load: for polling until the exception counts one).
uint32_t periods_low32();
/// Counts at the end of `n` whole periods.
uint64_t period_start_counts(uint64_t n);

/// PRIMASK helpers (shared with the scheduler's wait).
uint32_t mask_irqs();
void restore_irqs(uint32_t primask);

}  // namespace cortexm::detail::systick
