// SysTick as a 64-bit monotonic clock.
//
// The counter runs down from kSystMax to 0; the 1 -> 0 step is the end of a
// period (it sets CSR.COUNTFLAG and pends the SysTick exception) and the next
// count reloads kSystMax. So a value v is (P - v) mod P counts into its
// period of P = 2^24 counts (v = 0 is the first count of the new period),
// and the periods are counted by consuming COUNTFLAG: reading CSR returns and
// clears it, so each period end is counted exactly once, by whoever reads it
// first -- the SysTick exception (at the latest, once per period) or counts()
// (when it reads the clock right at a period end, before the exception runs).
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
#include "cortexm/systick_clock.hpp"

#include "cortexm/scs.hpp"

namespace cortexm {
namespace {

constexpr uint64_t kPeriodCounts = uint64_t{scs::kSystMax} + 1;
constexpr uint32_t kCountFlag = 1u << 16;  // CSR.COUNTFLAG, cleared by reading CSR

// Completed periods and the last value counts() returned. Both change only
// with interrupts masked or in the SysTick exception (which masking keeps
// out); 64-bit accesses take two instructions, hence the masking.
volatile uint64_t g_periods = 0;
volatile uint64_t g_last = 0;

uint32_t mask_irqs() {
  uint32_t primask;
  asm volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
  return primask;
}

void restore_irqs(uint32_t primask) { asm volatile("msr primask, %0" ::"r"(primask) : "memory"); }

// Consume COUNTFLAG; true if a period ended since the last read of CSR.
bool consume_period_end() {
  if ((scs::reg(scs::kSystCsr) & kCountFlag) == 0) return false;
  g_periods = g_periods + 1;
  return true;
}

}  // namespace

void SysTickClock::start() {
  scs::reg(scs::kSystCsr) = 0;
  scs::reg(scs::kSystRvr) = scs::kSystMax;
  // Any write clears the counter (and COUNTFLAG); the next count reloads
  // kSystMax without ending a period, so time starts at 0.
  scs::reg(scs::kSystCvr) = 0;
  const uint32_t primask = mask_irqs();
  g_periods = 0;
  g_last = 0;
  scs::reg(scs::kSystCsr) = scs::kSystCsrClkSource | scs::kSystCsrTickInt | scs::kSystCsrEnable;
  restore_irqs(primask);
}

uint64_t SysTickClock::counts() {
  const uint32_t primask = mask_irqs();
  uint32_t value = scs::reg(scs::kSystCvr);
  // `value` was read before CSR; if CSR reports a period end, it may be from
  // before it, so read again (now surely after it).
  if (consume_period_end()) value = scs::reg(scs::kSystCvr);
  const uint64_t phase = (kPeriodCounts - value) % kPeriodCounts;
  uint64_t now = g_periods * kPeriodCounts + phase;
  if (now < g_last) {
    now = g_last;
  } else {
    g_last = now;
  }
  restore_irqs(primask);
  return now;
}

int64_t SysTickClock::now_ns() {
  // 2^63 ns is 292 years: the product cannot overflow in the probe's life.
  return static_cast<int64_t>(counts()) * kNsPerCount;
}

void SysTickClock::delay_us(uint32_t us) {
  const int64_t until = now_ns() + static_cast<int64_t>(us) * 1000;
  while (now_ns() < until) {
  }
}

}  // namespace cortexm

// Strong definition: replaces the weak default in the vector table when this
// file is linked (that is, when anything uses SysTickClock).
// Runs once per period (at the 1 -> 0 step), so no period end goes unseen
// unless interrupts stay masked for a whole period (0.67 s).
extern "C" void SysTick_Handler() { cortexm::consume_period_end(); }
