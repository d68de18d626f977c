#pragma once
// Fatal errors on the MCU: print one line and stop with a distinct exit status,
// so a crash under qemu fails its test at once instead of hanging to timeout.
namespace cortexm {

/// Exit status of the image (what qemu returns through semihosting).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,    ///< main reported a failed check
  kExitFault = 2,      ///< HardFault (or a configurable fault escalated to it)
  kExitUnexpected = 3, ///< an exception or IRQ nobody installed a handler for
  kExitAbort = 4,      ///< abort(), pure virtual call
  kExitSyscall = 5,    ///< a newlib syscall stub was reached
  kExitHeap = 6,       ///< operator delete reached (the image has no heap)
  kExitWatchdog = 7,   ///< the watchdog expired (cortexm::Watchdog not petted)
};

/// Print "FATAL: <what>" and exit with `code`.
[[noreturn]] void fatal(const char* what, int code);

}  // namespace cortexm
