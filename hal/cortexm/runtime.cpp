// What newlib and libstdc++ expect from the platform, defined so that nothing
// allocates and nothing fails silently:
//  - newlib syscalls (_sbrk, _write, ...): each prints which one was reached
//    and exits non-zero. Nothing on the probe path calls them; if a library
//    function that needs one sneaks in, the test run says so. (nosys.specs
//    would instead return ENOSYS quietly.) _exit is real: it stops qemu.
//  - C++ runtime: __cxa_pure_virtual and abort fail loudly; atexit and
//    __cxa_atexit record nothing (firmware never leaves main, and static
//    destructors are not run on exit).
//  - operator delete: a class with a virtual destructor has a deleting
//    destructor in its vtable that references the global operator delete,
//    and libstdc++'s would drag in free() and malloc. (The hal:: interfaces
//    avoid this with protected non-virtual destructors; a library class may
//    not.) Ours trap instead, and are dropped by --gc-sections when nothing
//    references them. They are reachable only by deleting something that was
//    new-ed, and operator new is not defined at all (linking it fails the
//    image's symbol check). The check accepts a delete symbol only at the
//    address of one of the cortexm_delete_trap_* functions below.
// No newlib header is included: their declarations of these names differ in
// exception specifications, and we only need the ABI (all 32-bit ints).
#include <cstddef>
#include <cstdint>
#include <new>

#include "cortexm/fatal.hpp"
#include "cortexm/semihost.hpp"

namespace cortexm {

void fatal(const char* what, int code) {
  semihost::write("FATAL: ");
  semihost::write_line(what);
  semihost::exit(code);
}

}  // namespace cortexm

namespace {
[[noreturn]] void syscall(const char* name) {
  cortexm::semihost::write("FATAL: newlib syscall ");
  cortexm::semihost::write(name);
  cortexm::semihost::write_line(" is not provided on the Cortex-M image");
  cortexm::semihost::exit(cortexm::kExitSyscall);
}
}  // namespace

extern "C" {

// newlib syscalls (libgloss names). The signatures only need to match in
// register use; arguments are ignored.
void* _sbrk(ptrdiff_t) { syscall("_sbrk (heap)"); }
int _write(int, const void*, size_t) { syscall("_write"); }
int _read(int, void*, size_t) { syscall("_read"); }
int _open(const char*, int, ...) { syscall("_open"); }
int _close(int) { syscall("_close"); }
int _lseek(int, int, int) { syscall("_lseek"); }
int _fstat(int, void*) { syscall("_fstat"); }
int _isatty(int) { syscall("_isatty"); }
int _kill(int, int) { syscall("_kill"); }
int _getpid() { syscall("_getpid"); }
int _gettimeofday(void*, void*) { syscall("_gettimeofday"); }
int _times(void*) { syscall("_times"); }
int _unlink(const char*) { syscall("_unlink"); }
int _link(const char*, const char*) { syscall("_link"); }
[[noreturn]] void _exit(int code) { cortexm::semihost::exit(code); }

[[noreturn]] void abort() { cortexm::fatal("abort()", cortexm::kExitAbort); }
[[noreturn]] void __cxa_pure_virtual() {
  cortexm::fatal("pure virtual function called", cortexm::kExitAbort);
}
int atexit(void (*)()) { return 0; }
int __cxa_atexit(void (*)(void*), void*, void*) { return 0; }
void* __dso_handle = nullptr;

// Not [[noreturn]]: an alias may not promise less than its target, and
// operator delete is not noreturn.
void cortexm_delete_trap(void*) {
  cortexm::fatal("operator delete called (no heap)", cortexm::kExitHeap);
}
void cortexm_delete_trap_sized(void*, size_t) {
  cortexm::fatal("operator delete called (no heap)", cortexm::kExitHeap);
}
void cortexm_delete_trap_aligned(void*, std::align_val_t) {
  cortexm::fatal("operator delete called (no heap)", cortexm::kExitHeap);
}
void cortexm_delete_trap_sized_aligned(void*, size_t, std::align_val_t) {
  cortexm::fatal("operator delete called (no heap)", cortexm::kExitHeap);
}

}  // extern "C"

// Aliases, so the symbol check can tell these from libstdc++'s by address.
void operator delete(void* p) noexcept __attribute__((alias("cortexm_delete_trap")));
void operator delete(void* p, size_t n) noexcept __attribute__((alias("cortexm_delete_trap_sized")));
void operator delete(void* p, std::align_val_t a) noexcept
    __attribute__((alias("cortexm_delete_trap_aligned")));
void operator delete(void* p, size_t n, std::align_val_t a) noexcept
    __attribute__((alias("cortexm_delete_trap_sized_aligned")));
