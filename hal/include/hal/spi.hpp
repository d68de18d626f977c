#pragma once
// One SPI peripheral behind its own chip select. Frames are 16 bits,
// full duplex, mode 3, MSB first (ADIS16448). A transfer is a list of words;
// with `hold_cs` the chip select stays asserted for all of them (a burst),
// otherwise every word is its own chip-select assertion (a frame). After every
// deassertion the bus leaves at least `stall_us` before the next assertion to
// this device: the ADIS16448 needs a stall between frames (adis16448.md §4).
#include <cstddef>
#include <cstdint>

#include "hal/status.hpp"

namespace hal {

struct SpiTransfer {
  const uint16_t* mosi = nullptr;  ///< words shifted out, `words` long
  uint16_t* miso = nullptr;        ///< words shifted in, `words` long
  size_t words = 0;
  uint32_t clock_hz = 1'000'000;   ///< SCLK for this transfer
  uint32_t stall_us = 0;           ///< minimum CS-high time after each assertion
  bool hold_cs = false;            ///< true: one assertion for all words (burst)
};

class SpiDevice {
 protected:
  // Not owned through this interface: a protected non-virtual destructor keeps
  // the MCU image free of deleting destructors (and so of operator delete).
  ~SpiDevice() = default;

 public:
  /// Run one transfer. On error `miso` content is unspecified.
  virtual Status transfer(const SpiTransfer& t) = 0;
  /// Chip-select index of this device on its bus (0 = IMU A, 1 = IMU B).
  virtual uint8_t chip_select() const = 0;
};

}  // namespace hal
