#pragma once
// Stack usage: the reset handler paints the unused stack with a pattern; the
// high-water mark is how much of it has ever been overwritten.
#include <cstddef>

namespace cortexm {

/// Size of the stack reserved by the linker script (__stack_size__).
size_t stack_size_bytes();
/// Deepest stack use since reset, in bytes (scans for the paint pattern).
size_t stack_high_water_bytes();

}  // namespace cortexm
