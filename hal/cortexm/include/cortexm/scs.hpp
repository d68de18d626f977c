#pragma once
// Cortex-M4 System Control Space registers used by hal_cortexm (addresses and
// bits from the ARMv7-M Architecture Reference Manual, B3.2). Only what this
// backend touches; no vendor CMSIS headers, so nothing here depends on a chip.
#include <cstdint>

namespace cortexm::scs {

/// A 32-bit memory-mapped register at a fixed address.
inline volatile uint32_t& reg(uintptr_t addr) { return *reinterpret_cast<volatile uint32_t*>(addr); }

// SysTick (B3.3): 24-bit down-counter.
inline constexpr uintptr_t kSystCsr = 0xE000E010;  ///< control and status
inline constexpr uintptr_t kSystRvr = 0xE000E014;  ///< reload value
inline constexpr uintptr_t kSystCvr = 0xE000E018;  ///< current value (write clears)
inline constexpr uint32_t kSystCsrEnable = 1u << 0;
inline constexpr uint32_t kSystCsrTickInt = 1u << 1;   ///< exception on reaching 0
inline constexpr uint32_t kSystCsrClkSource = 1u << 2; ///< 1 = processor clock
inline constexpr uint32_t kSystMax = 0x00FF'FFFF;       ///< 24-bit counter

// System Control Block (B3.2.2).
inline constexpr uintptr_t kIcsr = 0xE000ED04;   ///< interrupt control and state
inline constexpr uintptr_t kCpacr = 0xE000ED88;  ///< coprocessor access control
inline constexpr uintptr_t kCfsr = 0xE000ED28;   ///< configurable fault status
inline constexpr uintptr_t kHfsr = 0xE000ED2C;   ///< HardFault status
inline constexpr uintptr_t kMmfar = 0xE000ED34;  ///< MemManage fault address
inline constexpr uintptr_t kBfar = 0xE000ED38;   ///< BusFault address
inline constexpr uint32_t kIcsrPendStSet = 1u << 26;  ///< SysTick exception pending
/// CPACR CP10 and CP11 (the FPU) full access: bits 23:20.
inline constexpr uint32_t kCpacrFpuFull = 0xFu << 20;

}  // namespace cortexm::scs
