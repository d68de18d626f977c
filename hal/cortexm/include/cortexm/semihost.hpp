#pragma once
// ARM semihosting (the "bkpt 0xAB" calls a debugger or qemu answers), the only
// console and the only way out of the image under qemu. Needs qemu's
// `-semihosting-config enable=on,target=native`; without a host listening, a
// semihosting call is a breakpoint the core cannot take (HardFault or lockup).
#include <cstdint>

namespace cortexm::semihost {

/// Write a NUL-terminated string to the host console (SYS_WRITE0).
void write(const char* text);
/// Write one character (SYS_WRITEC).
void write_char(char c);
/// Write `text` and a newline.
void write_line(const char* text);
/// Stop the emulator with `code` as its exit status (SYS_EXIT_EXTENDED; falls
/// back to SYS_EXIT, which can only say "success" or "failure").
[[noreturn]] void exit(int code);
/// Host wall-clock time since the emulator started, in host ticks, and the
/// tick rate (SYS_ELAPSED / SYS_TICKFREQ). For checking the emulated clocks
/// against the host; returns false if the host does not implement them.
bool elapsed(uint64_t& ticks, uint64_t& ticks_per_s);

}  // namespace cortexm::semihost
