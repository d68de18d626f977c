// CMSDK APB watchdog (see watchdog.hpp). Register names from the CMSDK TRM;
// behaviour as modelled by qemu's hw/watchdog/cmsdk-apb-watchdog.c:
//  - every register except WDOGLOCK ignores writes while locked; writing
//    0x1ACCE551 to WDOGLOCK unlocks, anything else locks. We keep it locked
//    between calls so a stray store cannot disarm it;
//  - writing WDOGLOAD sets the reload value and restarts the count;
//  - WDOGINTCLR clears the interrupt and reloads the counter (the pet);
//  - WDOGMIS is the interrupt status masked by INTEN: the NMI handler
//    checks it to tell a watchdog NMI from any other.
#include "cortexm/watchdog.hpp"

#include "cortexm/fatal.hpp"

namespace cortexm {
namespace {

constexpr uintptr_t kWdogLoad = 0x000;
constexpr uintptr_t kWdogValue = 0x004;
constexpr uintptr_t kWdogControl = 0x008;
constexpr uintptr_t kWdogIntClr = 0x00C;
constexpr uintptr_t kWdogMis = 0x014;
constexpr uintptr_t kWdogLock = 0xC00;
constexpr uintptr_t kPid0 = 0xFE0;
constexpr uintptr_t kPid1 = 0xFE4;
constexpr uintptr_t kCid0 = 0xFF0;
constexpr uint32_t kUnlockKey = 0x1ACC'E551;
constexpr uint32_t kControlIntEn = 1u << 0;
constexpr uint32_t kControlResEn = 1u << 1;

// One watchdog per chip: the NMI handler needs its address without an object.
uintptr_t g_armed_base = 0;
Watchdog::ExpiryHook g_hook = nullptr;

}  // namespace

bool Watchdog::present() const {
  const uint32_t cid[4] = {reg(kCid0), reg(kCid0 + 4), reg(kCid0 + 8), reg(kCid0 + 12)};
  return (reg(kPid0) & 0xFF) == 0x24 && (reg(kPid1) & 0xFF) == 0xB8 && cid[0] == 0x0D &&
         cid[1] == 0xF0 && cid[2] == 0x05 && cid[3] == 0xB1;
}

void Watchdog::unlock() { reg(kWdogLock) = kUnlockKey; }
void Watchdog::lock() { reg(kWdogLock) = 0; }

hal::Status Watchdog::start(uint32_t timeout_us) {
  if (timeout_us == 0 || timeout_us > kMaxTimeoutUs) return hal::Status::kInvalidArgument;
  g_armed_base = base_;
  unlock();
  reg(kWdogControl) = 0;
  reg(kWdogLoad) = timeout_us * kCountsPerUs;
  reg(kWdogIntClr) = 1;
  // INTEN starts the counter (and, in newer qemu, reloads it from WDOGLOAD);
  // RESEN lets the second expiry reset the system.
  reg(kWdogControl) = kControlIntEn | kControlResEn;
  lock();
  return hal::Status::kOk;
}

void Watchdog::pet() {
  unlock();
  reg(kWdogIntClr) = 1;
  lock();
}

void Watchdog::stop() {
  unlock();
  reg(kWdogControl) = 0;
  reg(kWdogIntClr) = 1;
  lock();
}

uint32_t Watchdog::remaining_counts() const { return reg(kWdogValue); }

void Watchdog::set_expiry_hook(ExpiryHook hook) { g_hook = hook; }

}  // namespace cortexm

// Strong definition: replaces startup.cpp's weak NMI_Handler whenever the
// watchdog is linked. The NMI cannot be masked, so a loop hung with
// interrupts off is caught too.
extern "C" void NMI_Handler() {
  using namespace cortexm;
  if (g_armed_base != 0 &&
      (*reinterpret_cast<volatile uint32_t*>(g_armed_base + kWdogMis) & 1u) != 0) {
    if (g_hook != nullptr) g_hook();
    fatal("watchdog: expired", kExitWatchdog);
  }
  fatal("NMI not raised by the watchdog", kExitUnexpected);
}
