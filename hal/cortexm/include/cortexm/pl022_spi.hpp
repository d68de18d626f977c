#pragma once
// hal::SpiDevice on the ARM PrimeCell PL022 SSP (ARM DDI0194 "PrimeCell
// Synchronous Serial Port (PL022) TRM"), polled, master, Motorola SPI
// frame format, 16-bit frames, mode 3 (SSPCR0.SPO = 1, SPH = 1).
//
// Chip selects are GPIO lines (any hal::OutputLine, "active" = selected):
// the PL022's own SSPFSSOUT serves one device, and on the MPS2 boards it is
// not routed to the shield headers. Pl022Bus owns the controller,
// Pl022Device is one chip select on it.
//
// mps2-an386 (qemu 7.2 hw/arm/mps2.c): PL022 at 0x40020000 (APB SPI),
// 0x40021000 (LCD), 0x40025000 (ADC), 0x40026000 (shield 0), 0x40027000
// (shield 1); SSPCLK = 25 MHz. qemu shifts a frame the moment SSPDR is
// written while SSPCR1.SSE is set (no line timing, clock ignored); with
// SSE clear the words stay in the TX FIFO (SSPSR.BSY set, RNE never set).
#include <cstddef>
#include <cstdint>

#include "hal/clock.hpp"
#include "hal/gpio.hpp"
#include "hal/spi.hpp"
#include "hal/status.hpp"

namespace cortexm {

class Pl022Bus {
 public:
  static constexpr uintptr_t kSpiApbBase = 0x4002'0000;
  static constexpr uintptr_t kSpiLcdBase = 0x4002'1000;
  static constexpr uintptr_t kSpiAdcBase = 0x4002'5000;
  static constexpr uintptr_t kSpiShield0Base = 0x4002'6000;
  static constexpr uintptr_t kSpiShield1Base = 0x4002'7000;
  static constexpr uint32_t kSspClkHz = 25'000'000;  ///< mps2: SSPCLK = PCLK

  // Register offsets and bits (TRM "Summary of PrimeCell SSP registers").
  static constexpr uintptr_t kSspCr0 = 0x000;
  static constexpr uintptr_t kSspCr1 = 0x004;
  static constexpr uintptr_t kSspDr = 0x008;
  static constexpr uintptr_t kSspSr = 0x00C;
  static constexpr uintptr_t kSspCpsr = 0x010;
  static constexpr uintptr_t kSspImsc = 0x014;
  static constexpr uint32_t kCr0Dss16 = 0xF;      ///< DSS: 16-bit data
  static constexpr uint32_t kCr0Spo = 1u << 6;    ///< SPO: SCLK idles high (CPOL 1)
  static constexpr uint32_t kCr0Sph = 1u << 7;    ///< SPH: sample on the second edge (CPHA 1)
  static constexpr uint32_t kCr1Lbm = 1u << 0;    ///< LBM: TX shifts straight into RX
  static constexpr uint32_t kCr1Sse = 1u << 1;    ///< SSE: port enabled
  static constexpr uint32_t kSrTfe = 1u << 0;     ///< TX FIFO empty
  static constexpr uint32_t kSrTnf = 1u << 1;     ///< TX FIFO not full
  static constexpr uint32_t kSrRne = 1u << 2;     ///< RX FIFO not empty
  static constexpr uint32_t kSrBsy = 1u << 4;     ///< shifting, or TX FIFO not empty
  static constexpr size_t kFifoWords = 8;         ///< TRM: 8 entries each way

  /// Enables the port (interrupts masked, master, mode 3, 16 bits) at
  /// `base`. `clock` times the chip-select stalls and bounds every wait.
  Pl022Bus(uintptr_t base, hal::Clock& clock, uint32_t sspclk_hz = kSspClkHz);
  Pl022Bus(const Pl022Bus&) = delete;
  Pl022Bus& operator=(const Pl022Bus&) = delete;

  /// SSPCR1.LBM: the self-test loops TX into RX (no pins driven).
  void set_loopback(bool on);
  /// One transfer behind `cs` (SpiDevice::transfer's contract); `released_ns`
  /// is that device's last deassertion time, read for the stall and updated.
  hal::Status transfer(const hal::SpiTransfer& t, hal::OutputLine& cs, int64_t& released_ns);

  /// SCLK = SSPCLK / (CPSDVSR x (1 + SCR)), the fastest not above `max_hz`
  /// (CPSDVSR even, 2..254; SCR 0..255). False for max_hz = 0.
  static bool divider(uint32_t sspclk_hz, uint32_t max_hz, uint32_t& cpsdvsr, uint32_t& scr);
  /// SCLK of the last transfer, Hz.
  uint32_t sclk_hz() const { return sclk_hz_; }
  /// Waits that ran out (a stuck SSPSR.BSY or an RX FIFO that never filled).
  uint32_t timeouts() const { return timeouts_; }

 private:
  volatile uint32_t& reg(uintptr_t offset) const {
    return *reinterpret_cast<volatile uint32_t*>(base_ + offset);
  }
  bool set_clock(uint32_t max_hz);
  bool wait_sr(uint32_t mask, uint32_t want, uint32_t timeout_us);
  hal::Status make_idle();
  hal::Status shift(const hal::SpiTransfer& t, size_t from, size_t count, uint32_t word_timeout_us);
  void wait_stall(int64_t released_ns, uint32_t stall_us);

  uintptr_t base_;
  hal::Clock& clock_;
  uint32_t sspclk_hz_;
  uint32_t cr1_;
  uint32_t max_hz_ = 0;  ///< the request the divider was last set for
  uint32_t sclk_hz_ = 0;
  uint32_t timeouts_ = 0;
};

/// One chip select on a Pl022Bus.
class Pl022Device final : public hal::SpiDevice {
 public:
  Pl022Device(Pl022Bus& bus, hal::OutputLine& cs, uint8_t index) : bus_(bus), cs_(cs), index_(index) {}
  hal::Status transfer(const hal::SpiTransfer& t) override { return bus_.transfer(t, cs_, released_ns_); }
  uint8_t chip_select() const override { return index_; }

 private:
  Pl022Bus& bus_;
  hal::OutputLine& cs_;
  uint8_t index_;
  int64_t released_ns_ = INT64_MIN;  ///< never asserted: no stall owed
};

}  // namespace cortexm
