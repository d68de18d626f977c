// newlib's errno for the image: one int instead of its reentrancy structure.
//
// newlib's libm wrappers (expf, asinf, fmodf, sqrtf through hypotf) set errno
// through __errno(), and newlib's own __errno returns a member of
// `impure_data`, the whole reentrancy structure: 1 KiB of .data, so 1 KiB of
// flash for its initial values and 1 KiB of RAM. Defined here, the linker
// never pulls newlib's errno.o and impure.o into the image. Nothing in the
// image reads errno (the firmware checks its inputs and results itself, and
// -fno-math-errno keeps sqrt inline), so its value goes nowhere either way.
extern "C" int* __errno() {
  static int value;
  return &value;
}
