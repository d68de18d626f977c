// TickScheduler: SysTick at 204.8 Hz with a fractional reload (the period
// schedule and its RVR programming live in systick_clock.cpp, which owns the
// SysTick exception).
#include "cortexm/tick_scheduler.hpp"

#include "systick_core.hpp"

namespace cortexm {

namespace systick = detail::systick;

void TickScheduler::start() {
  // N / 2^4 counts per period: 1953125 / 16 = 122070.3125.
  systick::start(kCountsPer16Ticks, 4);
  last_tick_ = 0;
}

uint64_t TickScheduler::ticks() { return systick::periods(); }

uint64_t TickScheduler::tick_counts(uint64_t n) { return (n * kCountsPer16Ticks) >> 4; }

uint32_t TickScheduler::wait_for_tick() {
  uint32_t primask;
  asm volatile("mrs %0, primask" : "=r"(primask));
  if (idle_ == Idle::kSpin && (primask & 1u) == 0) {
    // Poll RAM until the exception counts a period (no MMIO in the loop, so
    // qemu runs it as fast as plain code), then take the exact path below.
    const uint32_t last = static_cast<uint32_t>(last_tick_);
    while (systick::periods_low32() == last) {
    }
  }
  for (;;) {
    // Check and sleep with interrupts masked: a tick between the check and
    // WFI would otherwise be slept through. WFI wakes on a pending interrupt
    // even when PRIMASK masks it (ARMv7-M B1.5.19); the exception then runs
    // when PRIMASK is restored (or, if the caller had interrupts masked,
    // periods() consumes COUNTFLAG itself on the next pass).
    const uint32_t masked = systick::mask_irqs();
    const uint64_t now = systick::periods();
    if (now != last_tick_) {
      const uint64_t n = now - last_tick_;
      last_tick_ = now;
      systick::restore_irqs(masked);
      return n > 0xFFFF'FFFFu ? 0xFFFF'FFFFu : static_cast<uint32_t>(n);
    }
    asm volatile("dsb\n\twfi" ::: "memory");
    systick::restore_irqs(masked);
  }
}

}  // namespace cortexm
