#pragma once
// hal::SerialPort on the CMSDK APB UART (ARM DDI0479 "Cortex-M System Design
// Kit" TRM; qemu hw/char/cmsdk-apb-uart.c), polled, no interrupts.
//
// The UART has a one-byte transmit and a one-byte receive buffer: write()
// hands over bytes while STATE.TXFULL is clear and returns how many it could
// (it never waits for the line), read() takes bytes while STATE.RXFULL is
// set. Without interrupts a byte that arrives while the previous one is
// still in DATA overwrites it (STATE.RXOVERRUN): callers must poll at least
// once per character time (87 us at 115200 baud) or move to the RX
// interrupt. Overruns are counted.
//
// mps2-an386 (hw/arm/mps2.c, AN385 layout): UART0..2 at 0x40004000,
// 0x40005000, 0x40006000 (then 0x40007000, 0x40009000), PCLK = SYSCLK =
// 25 MHz; UARTn is qemu's serial port n (`-serial ...`). qemu transmits a
// byte the moment DATA is written (no baud-rate timing), so TXFULL only
// stays set when TX is disabled or the host side is blocked.
#include <cstddef>
#include <cstdint>

#include "hal/clock.hpp"
#include "hal/serial.hpp"
#include "hal/status.hpp"

namespace cortexm {

class CmsdkUart final : public hal::SerialPort {
 public:
  static constexpr uintptr_t kUart0Base = 0x4000'4000;
  static constexpr uintptr_t kUart1Base = 0x4000'5000;
  static constexpr uintptr_t kUart2Base = 0x4000'6000;
  static constexpr uint32_t kPclkHz = 25'000'000;  ///< mps2 SYSCLK drives PCLK
  static constexpr uint32_t kMinBaudDiv = 16;      ///< TRM: BAUDDIV must be >= 16
  static constexpr uint32_t kMaxBaudDiv = 0xF'FFFF;  ///< 20-bit register

  // Register offsets and bits (TRM "APB UART" programmers model).
  static constexpr uintptr_t kData = 0x00;
  static constexpr uintptr_t kState = 0x04;
  static constexpr uintptr_t kCtrl = 0x08;
  static constexpr uintptr_t kIntStatus = 0x0C;
  static constexpr uintptr_t kBaudDiv = 0x10;
  static constexpr uint32_t kStateTxFull = 1u << 0;
  static constexpr uint32_t kStateRxFull = 1u << 1;
  static constexpr uint32_t kStateTxOverrun = 1u << 2;  ///< write 1 to clear
  static constexpr uint32_t kStateRxOverrun = 1u << 3;  ///< write 1 to clear
  static constexpr uint32_t kCtrlTxEn = 1u << 0;
  static constexpr uint32_t kCtrlRxEn = 1u << 1;

  /// Programs BAUDDIV = round(25 MHz / baud), clamped to [16, 2^20 - 1]
  /// (so at most 1.5625 Mbaud), and enables TX and RX with interrupts off.
  /// `clock` lets read() wait; null makes read() non-blocking.
  CmsdkUart(uintptr_t base, uint32_t baud, hal::Clock* clock = nullptr);
  CmsdkUart(const CmsdkUart&) = delete;
  CmsdkUart& operator=(const CmsdkUart&) = delete;

  /// Never blocks: writes while TXFULL is clear, `written` says how many.
  hal::Status write(const uint8_t* data, size_t len, size_t& written) override;
  /// Polls for the first byte until `timeout_us` has passed on the clock
  /// (no clock: one look), then takes whatever else is already there.
  /// kTimeout with got = 0 if nothing came.
  hal::Status read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) override;
  /// No-op, kOk. A real RS485 board drives the transceiver's DE/RE from a
  /// GPIO here (and must wait for the last stop bit before turning the line
  /// round); the CMSDK UART has no such pin and qemu's has no line at all.
  hal::Status set_direction(hal::SerialDirection dir) override;

  uint32_t bauddiv() const { return bauddiv_; }
  /// Actual line rate, PCLK / BAUDDIV.
  uint32_t baud() const { return kPclkHz / bauddiv_; }
  /// STATE.TXOVERRUN / RXOVERRUN events seen (each is cleared when counted).
  uint32_t tx_overruns() const { return tx_overruns_; }
  uint32_t rx_overruns() const { return rx_overruns_; }

 private:
  volatile uint32_t& reg(uintptr_t offset) const {
    return *reinterpret_cast<volatile uint32_t*>(base_ + offset);
  }
  void count_overruns();

  uintptr_t base_;
  hal::Clock* clock_;
  uint32_t bauddiv_;
  uint32_t tx_overruns_ = 0;
  uint32_t rx_overruns_ = 0;
};

}  // namespace cortexm
