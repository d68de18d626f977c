// SysTickClock against qemu: monotonic across period ends (the 24-bit
// counter's reloads), the clock rate against the host's clock, and the
// instruction/time relation under -icount. Run twice by ctest: with
// -icount shift=10 (clock_test_icount.expected) and without -icount
// (clock_test_host.expected); each run checks the lines that apply to it.
#include <cstdint>

#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"
#include "cortexm/systick_clock.hpp"

namespace {

using cortexm::Text;
namespace semihost = cortexm::semihost;

// Exactly two instructions per iteration (subs, bne).
__attribute__((noinline)) void spin(uint32_t iterations) {
  asm volatile(
      "1: subs %0, %0, #1\n\t"
      "bne 1b"
      : "+r"(iterations)::"cc");
}

}  // namespace

int main() {
  cortexm::SysTickClock clock;
  clock.start();
  Text<96> t;

  // Two period ends (2^24 counts = 671 ms each) with reads as fast as we can.
  bool monotonic = true;
  int64_t prev = clock.now_ns();
  const int64_t until = 2 * 671'088'640 + 100'000'000;
  while (prev < until) {
    const int64_t now = clock.now_ns();
    monotonic = monotonic && now >= prev;
    prev = now;
  }
  semihost::write_line(monotonic ? "monotonic across period ends: ok" : "monotonic across period ends: FAIL");

  // Clock rate: SysTick time against the host's (SYS_ELAPSED). Without
  // -icount qemu's virtual clock follows the host's, so they agree only if
  // SysTick really counts at kCoreClockHz.
  uint64_t h0 = 0, h1 = 0, hz = 0;
  const bool have_host = semihost::elapsed(h0, hz);
  const int64_t s0 = clock.now_ns();
  spin(10'000'000);
  const int64_t s1 = clock.now_ns();
  semihost::elapsed(h1, hz);
  if (have_host && hz != 0 && h1 > h0) {
    const float host_ns = static_cast<float>(h1 - h0) * (1e9f / static_cast<float>(hz));
    const float ratio = static_cast<float>(s1 - s0) / host_ns;
    t.str("systick/host time ratio ").fixed(ratio, 3);
    semihost::write_line(t.c_str());
    semihost::write_line(ratio > 0.9f && ratio < 1.1f ? "systick vs host clock: ok"
                                                       : "systick vs host clock: differs");
  } else {
    semihost::write_line("systick vs host clock: no SYS_ELAPSED");
  }

  // Instructions: 20M executed in spin(); ns per instruction is 2^shift
  // under -icount (plus a few instructions of call and clock overhead).
  t.clear();
  t.str("ns per instruction ").fixed(static_cast<float>(s1 - s0) / 20e6f, 0);
  semihost::write_line(t.c_str());
  return monotonic ? 0 : 1;
}
