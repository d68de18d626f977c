#pragma once
// The ARM CMSDK AHB GPIO (ARM DDI0479 "Cortex-M System Design Kit" TRM,
// "AHB GPIO"): 16 pins a port, polled. CmsdkOutputLine is a hal::OutputLine
// (reset lines, chip selects), CmsdkDataReady a hal::DataReadyInput (the
// pin's rising-edge latch in INTSTATUS, polled; the NVIC line stays off).
//
// mps2-an386: GPIO0..3 at 0x40010000, 0x40011000, 0x40012000, 0x40013000.
// qemu 7.2 does NOT model them: hw/arm/mps2.c maps each as an
// "unimplemented device" (reads 0, writes ignored; `info mtree` shows
// cmsdk-ahb-gpio at priority -1000). The port base is therefore a
// parameter: the qemu self-test runs these classes on a RAM-backed register
// block whose pins a test model drives (tests/gpio_test.cpp).
//
// Levels: DATAOUT is written before OUTENSET, so an output starts at its
// inactive level instead of glitching through 0 (a reset pulse). Output
// updates are a read-modify-write of DATAOUT: no interrupt handler may
// change pins of the same port meanwhile (none does).
#include <cstdint>

#include "hal/clock.hpp"
#include "hal/gpio.hpp"
#include "hal/status.hpp"

namespace cortexm {

class CmsdkGpio {
 public:
  static constexpr uintptr_t kGpio0Base = 0x4001'0000;
  static constexpr uintptr_t kGpio1Base = 0x4001'1000;
  static constexpr uintptr_t kGpio2Base = 0x4001'2000;
  static constexpr uintptr_t kGpio3Base = 0x4001'3000;
  static constexpr uint8_t kPins = 16;

  // Register offsets (TRM "AHB GPIO" programmers model). Each SET/CLR pair
  // reads back the same register; INTSTATUS reads, INTCLEAR (same offset)
  // is write-1-to-clear.
  static constexpr uintptr_t kData = 0x000;
  static constexpr uintptr_t kDataOut = 0x004;
  static constexpr uintptr_t kOutEnSet = 0x010;
  static constexpr uintptr_t kOutEnClr = 0x014;
  static constexpr uintptr_t kAltFuncClr = 0x01C;
  static constexpr uintptr_t kIntEnSet = 0x020;
  static constexpr uintptr_t kIntEnClr = 0x024;
  static constexpr uintptr_t kIntTypeSet = 0x028;  ///< 1: edge
  static constexpr uintptr_t kIntTypeClr = 0x02C;  ///< 0: level
  static constexpr uintptr_t kIntPolSet = 0x030;   ///< 1: rising edge / high level
  static constexpr uintptr_t kIntPolClr = 0x034;
  static constexpr uintptr_t kIntStatus = 0x038;   ///< read: latched; write: INTCLEAR
  static constexpr uintptr_t kIntClear = 0x038;

  explicit CmsdkGpio(uintptr_t base) : base_(base) {}

  /// Pin `pin` an output at `level` (DATAOUT first, then OUTENSET).
  void make_output(uint8_t pin, bool level);
  void write(uint8_t pin, bool level);
  /// Input pin with a rising-edge latch (INTTYPE edge, INTPOL rising,
  /// INTEN set); the latch starts clear.
  void make_rising_edge_input(uint8_t pin);
  bool read(uint8_t pin) const { return (reg(kData) & bit(pin)) != 0; }
  bool edge_latched(uint8_t pin) const { return (reg(kIntStatus) & bit(pin)) != 0; }
  void clear_edge(uint8_t pin) { reg(kIntClear) = bit(pin); }
  uintptr_t base() const { return base_; }

 private:
  static uint32_t bit(uint8_t pin) { return 1u << (pin & 15u); }
  volatile uint32_t& reg(uintptr_t offset) const {
    return *reinterpret_cast<volatile uint32_t*>(base_ + offset);
  }
  uintptr_t base_;
};

/// A GPIO output; "active" maps to low when `active_low` (ADIS16448 RST,
/// SPI chip selects). Starts inactive.
class CmsdkOutputLine final : public hal::OutputLine {
 public:
  CmsdkOutputLine(CmsdkGpio& port, uint8_t pin, bool active_low);
  /// kInvalidArgument for a pin >= 16.
  hal::Status set(bool active) override;

 private:
  CmsdkGpio& port_;
  uint8_t pin_;
  bool active_low_;
};

/// A data-ready input: waits for the next rising edge, timestamped on
/// `clock` when the poll sees it (latency: one poll, ~1 us on the M4).
class CmsdkDataReady final : public hal::DataReadyInput {
 public:
  CmsdkDataReady(CmsdkGpio& port, uint8_t pin, hal::Clock& clock);
  /// Clears the latch (earlier edges are not queued), then polls it until
  /// `timeout_us` has passed: kOk with `edge_ns`, or kTimeout.
  hal::Status wait_edge(uint32_t timeout_us, int64_t& edge_ns) override;

 private:
  CmsdkGpio& port_;
  uint8_t pin_;
  hal::Clock& clock_;
};

}  // namespace cortexm
