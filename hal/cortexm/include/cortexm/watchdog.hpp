#pragma once
// The CMSDK APB watchdog (ARM DDI0479 TRM; qemu hw/watchdog/
// cmsdk-apb-watchdog.c). qemu 7.2's mps2-an385/an386 instantiate it at
// 0x40008000, clocked from SYSCLK (25 MHz), with its interrupt wired to the
// NMI (hw/arm/mps2.c: qdev_get_gpio_in_named(armv7m, "NMI", 0)).
//
// The counter runs down from WDOGLOAD; the first time it reaches 0 it raises
// WDOGINT (here: NMI) and reloads, the second time (interrupt still not
// cleared) it asserts WDOGRES, which resets the system (qemu: its
// -watchdog-action, default reset). pet() clears the interrupt, which also
// reloads the counter (TRM: writing WDOGINTCLR).
//
// Expiry: this file's NMI_Handler (replacing startup.cpp's weak default when
// the watchdog is linked) calls the optional hook, then
// fatal("watchdog: expired", kExitWatchdog): under qemu a hung loop ends its
// test in `timeout_us` with exit status 7 instead of hanging to the timeout.
// On a real probe the handler would log and let the reset come instead.
#include <cstdint>

#include "hal/status.hpp"

namespace cortexm {

class Watchdog {
 public:
  static constexpr uintptr_t kMps2Base = 0x4000'8000;
  static constexpr uint32_t kClockHz = 25'000'000;  ///< WDOGCLK = SYSCLK on mps2
  static constexpr uint32_t kCountsPerUs = kClockHz / 1'000'000;
  /// Longest timeout: WDOGLOAD is 32 bits (171.8 s at 25 MHz).
  static constexpr uint32_t kMaxTimeoutUs = 0xFFFF'FFFFu / kCountsPerUs;

  explicit Watchdog(uintptr_t base = kMps2Base) : base_(base) {}

  /// True if the CMSDK watchdog answers at `base` (its peripheral ID: PID0
  /// 0x24, PID1 0xB8, CID 0D F0 05 B1). An unimplemented region reads 0.
  bool present() const;
  /// Arm: NMI after `timeout_us` without pet(), reset after twice that.
  /// kInvalidArgument if timeout_us is 0 or above kMaxTimeoutUs.
  hal::Status start(uint32_t timeout_us);
  /// Restart the timeout (WDOGINTCLR).
  void pet();
  /// Disarm (INTEN and RESEN off).
  void stop();
  /// Counts left before the next expiry (WDOGVALUE).
  uint32_t remaining_counts() const;

  /// Called from the NMI handler on expiry, before the fatal exit (for
  /// diagnostics; runs in NMI context, which no PRIMASK keeps out).
  using ExpiryHook = void (*)();
  static void set_expiry_hook(ExpiryHook hook);

 private:
  volatile uint32_t& reg(uintptr_t offset) const {
    return *reinterpret_cast<volatile uint32_t*>(base_ + offset);
  }
  void unlock();
  void lock();

  uintptr_t base_;
};

}  // namespace cortexm
