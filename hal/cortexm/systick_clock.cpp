// SysTick as a 64-bit monotonic clock, with a programmable period schedule.
//
// The counter runs down from RVR to 0; the 1 -> 0 step is the end of a
// period (it sets CSR.COUNTFLAG and pends the SysTick exception) and the next
// count reloads RVR. So in a period of L = RVR + 1 counts a value v is
// (L - v) mod L counts into its period (v = 0 is the first count of the new
// period), and the periods are counted by consuming COUNTFLAG: reading CSR
// returns and clears it, so each period end is counted exactly once, by
// whoever reads it first -- the SysTick exception (at the latest, once per
// period) or counts() (when it reads the clock right at a period end, before
// the exception runs).
//
// On qemu 7.2 (mps2-an386) the exception runs while the counter still
// reads 0, as the architecture says (measured). qemu's timer model reads 0
// once a deadline has passed until its timer event has run; without -icount
// a read may land in that gap (inferred, not observed), the counter reads 0
// with the flag not yet set, and the sample looks one period early. The
// monotonic clamp below absorbs it: time stands still for a moment instead
// of going back. (Treating v = 0 as the end of the old period, with
// the exception alone counting periods, goes back by a period when the clock
// is read in that count after the exception: seen under -icount shift=0.)
//
// Fractional periods (TickScheduler): period n must be L(n) counts long
// (systick_core.hpp). RVR is latched when the counter reloads, one count
// after the period end: qemu's armv7m_systick.c runs a ptimer whose tick
// (the period end) already computes the next deadline from the limit (RVR)
// of that moment, and RVR writes use ptimer_set_limit(..., reload = 0),
// which only affect the following reload; on silicon the reload happens one
// clock after the 1 -> 0 step, long before the exception's 12-cycle entry
// ends. So when period n - 1 ends and period n has begun with RVR = L(n) - 1,
// RVR is set to L(n + 1) - 1 for the reload after it. Whoever counts a
// period end does this (the exception or counts()), right after counting.
// It breaks only if a period end goes uncounted for a whole period
// (interrupts masked for 4.9 ms at 204.8 Hz): then a period is lost anyway.
#include "cortexm/systick_clock.hpp"

#include "cortexm/scs.hpp"
#include "systick_core.hpp"

namespace cortexm::detail::systick {
namespace {

constexpr uint32_t kCountFlag = 1u << 16;  // CSR.COUNTFLAG, cleared by reading CSR

// Completed periods and the last value counts() returned. Both change only
// with interrupts masked or in the SysTick exception (which masking keeps
// out); 64-bit accesses take two instructions, hence the masking.
volatile uint64_t g_periods = 0;
volatile uint64_t g_last = 0;
// The low word of g_periods, kept beside it for lock-free polling (one
// 32-bit load is never torn; reading half of the uint64 through a cast
// would break strict aliasing).
volatile uint32_t g_periods_low = 0;
// The schedule: N / 2^shift counts per period. Set by start() only.
uint32_t g_num = scs::kSystMax + 1;
unsigned g_shift = 0;

uint32_t period_length(uint64_t n) {
  return static_cast<uint32_t>(period_start_counts(n + 1) - period_start_counts(n));
}

// Consume COUNTFLAG; true if a period ended since the last read of CSR.
bool consume_period_end() {
  if ((scs::reg(scs::kSystCsr) & kCountFlag) == 0) return false;
  const uint64_t n = g_periods + 1;
  g_periods = n;
  g_periods_low = static_cast<uint32_t>(n);
  // Period n is running (its reload has happened); program the one after.
  scs::reg(scs::kSystRvr) = period_length(n + 1) - 1;
  return true;
}

}  // namespace

uint32_t mask_irqs() {
  uint32_t primask;
  asm volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
  return primask;
}

void restore_irqs(uint32_t primask) { asm volatile("msr primask, %0" ::"r"(primask) : "memory"); }

uint64_t period_start_counts(uint64_t n) {
  // n * N < 2^64 for n < 2^40 periods (2^40 * 4.9 ms is 170 years).
  return (n * g_num) >> g_shift;
}

void start(uint32_t num, unsigned shift) {
  scs::reg(scs::kSystCsr) = 0;
  const uint32_t primask = mask_irqs();
  g_num = num;
  g_shift = shift;
  g_periods = 0;
  g_periods_low = 0;
  g_last = 0;
  scs::reg(scs::kSystRvr) = period_length(0) - 1;
  // Any write clears the counter (and COUNTFLAG); the next count reloads
  // RVR without ending a period, so time starts at 0.
  scs::reg(scs::kSystCvr) = 0;
  scs::reg(scs::kSystCsr) = scs::kSystCsrClkSource | scs::kSystCsrTickInt | scs::kSystCsrEnable;
  // Period 0's length is latched by that first reload; only after it may RVR
  // take period 1's (one count: 40 ns).
  while (scs::reg(scs::kSystCvr) == 0) {
  }
  scs::reg(scs::kSystRvr) = period_length(1) - 1;
  restore_irqs(primask);
}

uint64_t counts() {
  const uint32_t primask = mask_irqs();
  uint32_t value = scs::reg(scs::kSystCvr);
  // `value` was read before CSR; if CSR reports a period end, it may be from
  // before it, so read again (now surely after it).
  if (consume_period_end()) value = scs::reg(scs::kSystCvr);
  const uint64_t n = g_periods;
  const uint32_t length = period_length(n);
  // v = 0 is the first count of the period; v >= length cannot happen unless
  // a period end went uncounted for a whole period (see the top).
  const uint32_t phase = (value == 0 || value >= length) ? 0 : length - value;
  uint64_t now = period_start_counts(n) + phase;
  if (now < g_last) {
    now = g_last;
  } else {
    g_last = now;
  }
  restore_irqs(primask);
  return now;
}

uint32_t periods_low32() {
  return g_periods_low;  // one LDR, so never torn
}

uint64_t periods() {
  const uint32_t primask = mask_irqs();
  consume_period_end();
  const uint64_t n = g_periods;
  restore_irqs(primask);
  return n;
}

}  // namespace cortexm::detail::systick

namespace cortexm {

uint64_t SysTickTime::counts() { return detail::systick::counts(); }

int64_t SysTickTime::now_ns() {
  // 2^63 ns is 292 years: the product cannot overflow in the probe's life.
  return static_cast<int64_t>(counts()) * kNsPerCount;
}

void SysTickTime::delay_us(uint32_t us) {
  const int64_t until = now_ns() + static_cast<int64_t>(us) * 1000;
  while (now_ns() < until) {
  }
}

void SysTickClock::start() { detail::systick::start(scs::kSystMax + 1, 0); }

}  // namespace cortexm

// Strong definition: replaces the weak default in the vector table when this
// file is linked (that is, when anything uses SysTickClock or TickScheduler).
// Runs once per period (at the 1 -> 0 step), so no period end goes unseen
// unless interrupts stay masked for a whole period (0.67 s for SysTickClock,
// 4.9 ms for TickScheduler).
extern "C" void SysTick_Handler() { cortexm::detail::systick::consume_period_end(); }
