#pragma once
// Symbols the linker script (mps2_an386.ld) defines, and startup constants.
// Private to hal_cortexm.
#include <cstdint>

extern "C" {
// .data: load address in code memory, run address range in RAM.
extern const uint32_t __data_load__;
extern uint32_t __data_start__;
extern uint32_t __data_end__;
// .bss
extern uint32_t __bss_start__;
extern uint32_t __bss_end__;
// Main stack: [__stack_limit__, __stack_top__), full descending.
extern uint32_t __stack_limit__;
extern uint32_t __stack_top__;
// Static constructors.
using InitFn = void (*)();
extern const InitFn __preinit_array_start[];
extern const InitFn __preinit_array_end[];
extern const InitFn __init_array_start[];
extern const InitFn __init_array_end[];
}

namespace cortexm {
/// What unused stack words hold (see stack.hpp).
inline constexpr uint32_t kStackPaint = 0x5AC3'A55Au;
}  // namespace cortexm
