// Vector table, reset handler and fault handlers for the Cortex-M4F on qemu's
// mps2-an386 (32 external interrupts). Linked into every image as objects
// (hal_cortexm_startup), so the vector table cannot be dropped from an archive.
#include <cstddef>
#include <cstdint>
#include <utility>

#include "cortexm/fatal.hpp"
#include "cortexm/format.hpp"
#include "cortexm/scs.hpp"
#include "cortexm/semihost.hpp"
#include "startup.hpp"

namespace scs = cortexm::scs;

int main();

extern "C" {
[[noreturn]] void Reset_Handler();
void Default_Handler();
void HardFault_Handler();
void cortexm_hard_fault_report(const uint32_t* frame, uint32_t exc_return);

// Handlers an image may override with a strong definition.
void NMI_Handler() __attribute__((weak, alias("Default_Handler")));
void MemManage_Handler() __attribute__((weak, alias("Default_Handler")));
void BusFault_Handler() __attribute__((weak, alias("Default_Handler")));
void UsageFault_Handler() __attribute__((weak, alias("Default_Handler")));
void SVC_Handler() __attribute__((weak, alias("Default_Handler")));
void DebugMon_Handler() __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler() __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));
}

namespace {

using Handler = void (*)();
constexpr size_t kExternalIrqs = 32;  // AN386 / qemu mps2 "num-irq"

// ARMv7-M vector table (B1.5.3): initial SP, then exceptions 1..15, then IRQs.
struct VectorTable {
  const void* initial_sp;
  Handler reset;
  Handler nmi;
  Handler hard_fault;
  Handler mem_manage;
  Handler bus_fault;
  Handler usage_fault;
  Handler reserved7_10[4];
  Handler svc;
  Handler debug_mon;
  Handler reserved13;
  Handler pend_sv;
  Handler systick;
  Handler irq[kExternalIrqs];
};

template <size_t... I>
constexpr VectorTable make_table(std::index_sequence<I...>) {
  return {&__stack_top__,
          Reset_Handler,
          NMI_Handler,
          HardFault_Handler,
          MemManage_Handler,
          BusFault_Handler,
          UsageFault_Handler,
          {nullptr, nullptr, nullptr, nullptr},
          SVC_Handler,
          DebugMon_Handler,
          nullptr,
          PendSV_Handler,
          SysTick_Handler,
          {(static_cast<void>(I), Default_Handler)...}};
}

}  // namespace

// Placed at address 0 by the linker script (qemu boots from VTOR = 0: initial
// SP from word 0, reset vector from word 1). `used`: nothing references it.
extern "C" __attribute__((section(".isr_vector"), used))
const VectorTable cortexm_vector_table = make_table(std::make_index_sequence<kExternalIrqs>{});

namespace {

// Everything before the FPU is enabled must not touch a floating-point
// register, and the copy loops must not become memcpy/memset calls (the
// library versions are fine today, but nothing here should depend on that):
// hence optimize("no-tree-loop-distribute-patterns") on the reset path.
__attribute__((always_inline)) inline void enable_fpu() {
  // CP10/CP11 full access (ARMv7-M B3.2.20). Reset leaves them off and the
  // first VFP instruction would fault (NOCP UsageFault -> HardFault).
  scs::reg(scs::kCpacr) = scs::reg(scs::kCpacr) | scs::kCpacrFpuFull;
  // The write must complete and the pipeline refetch before any VFP op.
  asm volatile("dsb\n\tisb" ::: "memory");
}

}  // namespace

extern "C" __attribute__((optimize("no-tree-loop-distribute-patterns"), noinline)) void
cortexm_paint_stack() {
  // Paint from the stack limit up to a little below this frame; the
  // frames above (reset handler, this function) are live.
  uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  constexpr size_t kMarginWords = 16;
  for (uint32_t* p = &__stack_limit__; p + kMarginWords < sp; ++p) *p = cortexm::kStackPaint;
}

extern "C" __attribute__((optimize("no-tree-loop-distribute-patterns"))) void Reset_Handler() {
  enable_fpu();

  // .data: initial values live in code memory after the text (LMA), qemu's
  // ELF loader puts them there as a flash programmer would.
  const uint32_t* src = &__data_load__;
  for (uint32_t* dst = &__data_start__; dst < &__data_end__;) *dst++ = *src++;
  for (uint32_t* dst = &__bss_start__; dst < &__bss_end__;) *dst++ = 0;
  cortexm_paint_stack();

  // Static constructors (no crt0: -nostartfiles, so nobody else runs them).
  for (const InitFn* f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (const InitFn* f = __init_array_start; f < __init_array_end; ++f) (*f)();

  // Firmware does not return from main; a test image does, with its verdict.
  // Static destructors are not run (atexit is a no-op, see runtime.cpp).
  cortexm::semihost::exit(main());
}

extern "C" void Default_Handler() {
  uint32_t ipsr;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  cortexm::Text<64> t;
  t.str("unexpected exception ").dec(ipsr & 0x1FFu);
  if ((ipsr & 0x1FFu) >= 16) t.str(" (IRQ ").dec((ipsr & 0x1FFu) - 16).chr(')');
  cortexm::fatal(t.c_str(), cortexm::kExitUnexpected);
}

// Find the stacked exception frame (r0-r3, r12, lr, pc, xPSR): EXC_RETURN
// bit 2 says whether the faulting code used MSP or PSP. Naked so no prologue
// moves the stack pointer before we read it.
extern "C" __attribute__((naked)) void HardFault_Handler() {
  asm volatile(
      "tst lr, #4\n\t"
      "ite eq\n\t"
      "mrseq r0, msp\n\t"
      "mrsne r0, psp\n\t"
      "mov r1, lr\n\t"
      "b cortexm_hard_fault_report\n\t");
}

extern "C" void cortexm_hard_fault_report(const uint32_t* frame, uint32_t exc_return) {
  cortexm::Text<160> t;
  t.str("HardFault pc=0x").hex(frame[6], 8);
  t.str(" lr=0x").hex(frame[5], 8);
  t.str(" CFSR=0x").hex(scs::reg(scs::kCfsr), 8);
  t.str(" HFSR=0x").hex(scs::reg(scs::kHfsr), 8);
  t.str(" MMFAR=0x").hex(scs::reg(scs::kMmfar), 8);
  t.str(" BFAR=0x").hex(scs::reg(scs::kBfar), 8);
  t.str(" EXC_RETURN=0x").hex(exc_return, 8);
  cortexm::fatal(t.c_str(), cortexm::kExitFault);
}
