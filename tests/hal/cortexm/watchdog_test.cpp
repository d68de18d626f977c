// Watchdog on qemu's CMSDK APB watchdog (NMI on mps2): petted every 204.8 Hz
// tick for 1 s with a 50 ms timeout it must stay quiet; then the loop
// "hangs" (a plain busy loop, petting stopped) and the expiry must end the
// run through the NMI with exit status 7 about 50 ms after the last pet.
#include <cstdint>

#include "cortexm/fatal.hpp"
#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"
#include "cortexm/tick_scheduler.hpp"
#include "cortexm/watchdog.hpp"

namespace {

using cortexm::Text;
namespace semihost = cortexm::semihost;

constexpr uint32_t kTimeoutUs = 50'000;

cortexm::TickScheduler g_sched;
volatile int64_t g_last_pet_ns = 0;
volatile uint32_t g_spin = 0;

// Runs in the NMI, before the fatal exit: how long after the last pet?
void on_expiry() {
  const int64_t late_us = (g_sched.now_ns() - g_last_pet_ns) / 1000;
  Text<96> t;
  t.str("watchdog test: expiry ").dec(late_us).str(" us after the last pet");
  semihost::write_line(t.c_str());
  semihost::write_line(late_us >= kTimeoutUs && late_us < kTimeoutUs + 100
                           ? "watchdog test: expiry on time"
                           : "watchdog test: expiry NOT on time");
}

}  // namespace

int main() {
  cortexm::Watchdog wd;
  if (!wd.present()) {
    semihost::write_line("watchdog test: no CMSDK watchdog at 0x40008000");
    return 1;
  }
  semihost::write_line("watchdog test: CMSDK watchdog present at 0x40008000");
  if (wd.start(0) != hal::Status::kInvalidArgument ||
      wd.start(cortexm::Watchdog::kMaxTimeoutUs + 1) != hal::Status::kInvalidArgument) {
    semihost::write_line("watchdog test: bad timeouts not refused");
    return 1;
  }
  cortexm::Watchdog::set_expiry_hook(on_expiry);
  g_sched.start();
  // Polled ticks: under qemu's -icount sleep=off a WFI wake-up costs an
  // extra tick period (README.md), which would make "1 s" 2 s.
  g_sched.set_idle(cortexm::TickScheduler::Idle::kSpin);
  wd.start(kTimeoutUs);
  const uint32_t loaded = wd.remaining_counts();

  // Phase 1: 205 ticks (1 s, 20 timeouts) of petting.
  uint32_t min_left = 0xFFFF'FFFFu;
  for (int i = 0; i < 205; ++i) {
    g_sched.wait_for_tick();
    const uint32_t left = wd.remaining_counts();
    min_left = left < min_left ? left : min_left;
    wd.pet();
    g_last_pet_ns = g_sched.now_ns();
  }
  Text<96> t;
  t.str("watchdog test: petted 205 ticks, loaded ").dec(loaded).str(" counts, lowest left ").dec(min_left);
  semihost::write_line(t.c_str());
  semihost::write_line("watchdog test: alive after 1 s of petting");

  // Phase 2: a hung loop. Only the NMI gets us out.
  semihost::write_line("watchdog test: stopped petting");
  for (;;) {
    g_spin = g_spin + 1;
  }
}
