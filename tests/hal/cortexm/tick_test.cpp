// TickScheduler at 204.8 Hz under -icount shift=0,align=off,sleep=off,
// checked against an independent timer:
//  - reference: CMSDK APB timer 0 (mps2.c: 0x40000000, PCLK = SYSCLK,
//    25 MHz), free-running down from 2^32 - 1, read together with the clock;
//  - the time of tick n on the reference = timer0 + (counts() - tick_counts(n)),
//    i.e. corrected by how far SysTick has got into its period, so the checks
//    see the hardware ticks, not when the loop noticed them;
//  - 2048 ticks must be 250000000 reference counts (10 s), every interval
//    122070 or 122071 counts (5 of 16 long), every 16 ticks 1953125 counts,
//    and now_ns() must agree with the reference at every tick (a SysTick
//    period that went uncounted would put it 4.9 ms behind);
//  - a work section longer than a tick comes back as missed ticks.
// The 2048 ticks are waited for with Idle::kSpin: with WFI, qemu 7.2's
// sleep=off lets each wake-up cost one extra tick period that SysTick cannot
// report (README.md, "WFI and icount"); the WFI section below measures that.
#include <cstdint>

#include "check.hpp"
#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"
#include "cortexm/tick_scheduler.hpp"

namespace {

using cortexm::Text;
using cortexm::TickScheduler;
namespace semihost = cortexm::semihost;

using cortexm_test::check;
using cortexm_test::g_failures;

// Exactly two instructions per iteration (subs, bne).
__attribute__((noinline)) void spin(uint32_t iterations) {
  asm volatile(
      "1: subs %0, %0, #1\n\t"
      "bne 1b"
      : "+r"(iterations)::"cc");
}

constexpr uintptr_t kTimer0 = 0x4000'0000;
volatile uint32_t& timer0(uintptr_t offset) {
  return *reinterpret_cast<volatile uint32_t*>(kTimer0 + offset);
}
void timer0_start() {
  timer0(0x0) = 0;             // CTRL: stopped
  timer0(0x8) = 0xFFFF'FFFFu;  // RELOAD
  timer0(0x4) = 0xFFFF'FFFFu;  // VALUE
  timer0(0x0) = 1;             // CTRL.ENABLE
}

// One look at both clocks right after a wake-up.
struct Sample {
  uint64_t tick;      // ticks() (the tick just waited for)
  uint64_t counts;    // SysTick counts since start()
  uint32_t ref;       // timer0 (counts down)
  uint32_t ref_tick;  // timer0 at the tick itself
};

Sample sample(TickScheduler& s) {
  Sample x{};
  x.counts = s.counts();
  x.ref = timer0(0x4);
  x.tick = s.ticks();
  x.ref_tick = x.ref + static_cast<uint32_t>(x.counts - TickScheduler::tick_counts(x.tick));
  return x;
}

int64_t abs64(int64_t v) { return v < 0 ? -v : v; }

// Line up with a tick, then 2048 more (10 s), polled: every interval, every
// 16 ticks and now_ns() against the reference.
void check_spin_ticks(TickScheduler& sched) {
  Text<128> t;
  check(sched.wait_for_tick() == 1, "first wait: one tick");
  const Sample s0 = sample(sched);
  Sample prev = s0;
  uint32_t short_ticks = 0, long_ticks = 0, odd_intervals = 0, bad_windows = 0, waits = 0;
  uint32_t min_iv = 0xFFFF'FFFFu, max_iv = 0;
  uint64_t returned = 0;
  int64_t max_dev = 0;
  Sample window = s0;
  bool have_window = s0.tick % 16 == 0;
  while (returned < 2048) {
    returned += sched.wait_for_tick();
    ++waits;
    const Sample s = sample(sched);
    // The clock against the reference, at this moment.
    const int64_t dev = static_cast<int64_t>(s.counts - s0.counts) - static_cast<int64_t>(s0.ref - s.ref);
    if (abs64(dev) > max_dev) max_dev = abs64(dev);
    // Hardware tick intervals, per tick passed.
    const uint32_t iv = (prev.ref_tick - s.ref_tick);
    // The two clocks are read a few ns apart, so a sample may straddle a
    // count edge: +-1 count per interval, none in the long run.
    if (s.tick == prev.tick + 1) {
      const uint32_t want =
          static_cast<uint32_t>(TickScheduler::tick_counts(s.tick) - TickScheduler::tick_counts(prev.tick));
      if (want == TickScheduler::kShortTickCounts) {
        ++short_ticks;
      } else {
        ++long_ticks;
      }
      if (iv + 1 < want || iv > want + 1) ++odd_intervals;
      min_iv = iv < min_iv ? iv : min_iv;
      max_iv = iv > max_iv ? iv : max_iv;
    }
    if (s.tick % 16 == 0) {
      const uint32_t w = window.ref_tick - s.ref_tick;
      if (have_window && s.tick == window.tick + 16 && (w + 1 < 1'953'125 || w > 1'953'125 + 1)) {
        ++bad_windows;
      }
      window = s;
      have_window = true;
    }
    prev = s;
  }
  const uint64_t ticks_passed = prev.tick - s0.tick;
  const uint32_t ref_total = s0.ref_tick - prev.ref_tick;
  t.str("2048 ticks in ").dec(waits).str(" waits, reference ").dec(ref_total).str(" counts (");
  t.dec(static_cast<int64_t>(ref_total) * 40).str(" ns)");
  semihost::write_line(t.c_str());
  t.clear();
  t.str("intervals: ").dec(short_ticks).str(" short, ").dec(long_ticks).str(" long, ");
  t.dec(odd_intervals).str(" off by more than a count (reference ").dec(min_iv).str("..").dec(max_iv).chr(')');
  semihost::write_line(t.c_str());
  t.clear();
  t.str("now_ns() vs reference: at most ").dec(max_dev).str(" counts apart");
  semihost::write_line(t.c_str());
  check(ticks_passed == 2048, "wait_for_tick() returns add up to ticks()");
  check(ref_total == 250'000'000, "2048 ticks = 10 s exactly on the reference");
  check(odd_intervals == 0 && long_ticks + short_ticks == waits &&
            (waits < 2048 || long_ticks == 640),
        "every interval 122070 or 122071 counts (+-1), 5 of 16 long");
  check(bad_windows == 0, "every 16 ticks 1953125 counts (+-1, 78.125 ms)");
  check(max_dev <= 1, "now_ns() agrees with the reference within a count");
  check(TickScheduler::tick_counts(2048) == 250'000'000 && TickScheduler::tick_counts(16) == 1'953'125,
        "tick_counts(n) = floor(n * 1953125 / 16)");
}

// WFI (the default): each wait still returns 1 and counts a tick, but on
// qemu 7.2 with sleep=off the reference shows how much time really passed.
void check_wfi_ticks(TickScheduler& sched) {
  Text<128> t;
  sched.set_idle(TickScheduler::Idle::kWfi);
  sched.wait_for_tick();
  const Sample w0 = sample(sched);
  uint32_t wfi_sum = 0;
  for (int i = 0; i < 16; ++i) wfi_sum += sched.wait_for_tick();
  const Sample w1 = sample(sched);
  sched.set_idle(TickScheduler::Idle::kSpin);
  const uint32_t wfi_ref = w0.ref_tick - w1.ref_tick;
  t.str("WFI: 16 waits returned ").dec(wfi_sum).str(", ticks() +").dec(w1.tick - w0.tick);
  t.str(", reference ").dec(wfi_ref).str(" counts = ").fixed(static_cast<float>(wfi_ref) / 122070.3125f, 2);
  t.str(" tick periods");
  semihost::write_line(t.c_str());
  check(wfi_sum == 16 && w1.tick - w0.tick == 16, "WFI waits: one tick each");
}

// Work longer than a tick comes back as missed ticks; shorter work, masked
// interrupts and delay_us() do not lose one.
void check_overruns(TickScheduler& sched) {
  Text<128> t;
  // Overrun: 2.5 ticks of work after a tick. Ticks n+1 and n+2 pass during
  // it: the next wait returns 2 at once (1 missed), the one after waits for
  // n+3 and returns 1.
  sched.wait_for_tick();
  spin(6'103'515);  // 12.2 ms = 2.5 ticks at 1 ns per instruction
  const int64_t o0 = sched.now_ns();
  const uint32_t late = sched.wait_for_tick();
  const int64_t o1 = sched.now_ns();
  const uint32_t next = sched.wait_for_tick();
  t.str("after 2.5 ticks of work: wait_for_tick() = ").dec(late).str(" (missed ").dec(late - 1);
  t.str(") in ").dec(o1 - o0).str(" ns, then ").dec(next);
  semihost::write_line(t.c_str());
  check(late == 2 && o1 - o0 < 5000 && next == 1, "overrun reported as 1 missed tick");
  // Half a tick of work: no miss.
  sched.wait_for_tick();
  spin(1'220'703);
  check(sched.wait_for_tick() == 1, "half a tick of work: no miss");

  // With interrupts masked the wait still sees the tick (it consumes
  // COUNTFLAG itself).
  asm volatile("cpsid i" ::: "memory");
  const uint32_t masked = sched.wait_for_tick();
  asm volatile("cpsie i" ::: "memory");
  check(masked == 1, "wait_for_tick() with interrupts masked");

  const int64_t d0 = sched.now_ns();
  sched.delay_us(1500);
  const int64_t d1 = sched.now_ns();
  check(d1 - d0 >= 1'500'000 && d1 - d0 < 1'501'000, "delay_us(1500)");
}

}  // namespace

int main() {
  TickScheduler sched;
  timer0_start();
  sched.start();
  sched.set_idle(TickScheduler::Idle::kSpin);
  check_spin_ticks(sched);
  check_wfi_ticks(sched);
  check_overruns(sched);
  semihost::write_line(g_failures == 0 ? "tick_test: PASS" : "tick_test: FAIL");
  return g_failures == 0 ? 0 : 1;
}
