// Semihosting calls (ARM "Semihosting for AArch32 and AArch64", v2.0): the
// operation number goes in r0, a pointer to its argument (block) in r1, and
// `bkpt 0xAB` (the Thumb/M-profile trap) hands control to the host; the result
// comes back in r0.
#include "cortexm/semihost.hpp"

#include <cstdint>

namespace cortexm::semihost {
namespace {

// Operation numbers.
constexpr uint32_t kSysWriteC = 0x03;
constexpr uint32_t kSysWrite0 = 0x04;
constexpr uint32_t kSysExit = 0x18;
constexpr uint32_t kSysExitExtended = 0x20;
constexpr uint32_t kSysElapsed = 0x30;
constexpr uint32_t kSysTickFreq = 0x31;
// SYS_EXIT reason codes (ADP_Stopped_*).
constexpr uint32_t kApplicationExit = 0x20026;
constexpr uint32_t kRunTimeErrorUnknown = 0x20023;

uint32_t call(uint32_t op, const void* arg) {
  register uint32_t r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  // "memory": the host reads (and for SYS_ELAPSED writes) the argument block.
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

}  // namespace

void write(const char* text) {
  if (text != nullptr) call(kSysWrite0, text);
}

void write_char(char c) { call(kSysWriteC, &c); }

void write_line(const char* text) {
  write(text);
  write_char('\n');
}

void exit(int code) {
  // SYS_EXIT_EXTENDED carries the exit status on AArch32; qemu turns it into
  // its own exit status. Plain SYS_EXIT on AArch32 passes the reason in r1
  // itself (not a block) and can only tell success from failure.
  const uint32_t block[2] = {kApplicationExit, static_cast<uint32_t>(code)};
  call(kSysExitExtended, block);
  call(kSysExit, reinterpret_cast<const void*>(
                     static_cast<uintptr_t>(code == 0 ? kApplicationExit : kRunTimeErrorUnknown)));
  // No host answered: stay here (the test's timeout reports it).
  for (;;) {
    asm volatile("wfi");
  }
}

bool elapsed(uint64_t& ticks, uint64_t& ticks_per_s) {
  uint32_t block[2] = {0, 0};  // low word first
  if (call(kSysElapsed, block) != 0) return false;
  const uint32_t freq = call(kSysTickFreq, nullptr);
  if (freq == 0xFFFF'FFFFu) return false;
  ticks = (static_cast<uint64_t>(block[1]) << 32) | block[0];
  ticks_per_s = freq;
  return true;
}

}  // namespace cortexm::semihost
