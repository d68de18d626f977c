#pragma once
// hal::SpiDevice over Linux spidev (linux-hal.md §1, adis16448.md §4).
//
// Setup: SPI_MODE_3, 8 bits per word, max speed; each is read back and a
// difference fails the open with one line. A 16-bit frame travels as two
// bytes assembled MSB-first by hand (tx[0] = w >> 8, tx[1] = w & 0xFF), as
// the kernel ADIS core, ADI's driver and mav_imu do: 16-bit words would be
// native-endian in the buffer and many controllers refuse them (§1 "Byte
// order").
//
// One hal transfer = one SPI_IOC_MESSAGE ioctl (one atomic spi_sync):
// - frames (hold_cs false): one spi_ioc_transfer per word, len 2,
//   cs_change = 1 and delay_usecs = stall on every transfer but the last.
//   The last has cs_change = 0: there it would mean "leave CS asserted after
//   the message" (the last-transfer cs_change trap, §1), and delay_usecs = 0
//   because that delay runs before CS rises and buys no CS-high time; the
//   stall after the last frame is kept by the clock instead (below).
// - burst (hold_cs true): one transfer of 2N bytes, cs_change = 0.
// - speed_hz on every transfer = min(SpiTransfer::clock_hz, max speed):
//   the driver asks ≤ 2 MHz for registers and ≤ 1 MHz for bursts.
// - every struct is memset first (mav_imu set speed_hz before its memset and
//   ran its bursts at the default speed, §1).
// The stall after the message: the next transfer does not start before
// `stall_us` after the previous ioctl returned (CS is high by then), timed
// with the hal::Clock. Inside a message the gap between frames is
// delay_usecs plus the SPI core's default 10 µs CS-high (spidev never sets
// cs_change_delay, §1).
//
// Messages above the spidev buffer (`bufsiz`, 4096 B by default; read from
// /sys/module/spidev/parameters/bufsiz) are split into several ioctls at
// frame boundaries, with the stall kept between them. A burst cannot be split
// without dropping CS, so a burst above bufsiz is kInvalidArgument.
#include <linux/spi/spidev.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hal/clock.hpp"
#include "hal/linux/sys.hpp"
#include "hal/spi.hpp"

namespace hal::linux_io {

struct SpiConfig {
  std::string path;                  ///< /dev/spidevB.C
  uint8_t chip_select = 0;           ///< reported by chip_select(): 0 = IMU A, 1 = IMU B
  uint32_t max_speed_hz = 2'000'000; ///< SPI_IOC_WR_MAX_SPEED_HZ (ADIS16448 registers ≤ 2 MHz)
  /// spidev bufsiz in bytes; 0 reads /sys/module/spidev/parameters/bufsiz
  /// (4096 when it cannot be read).
  uint32_t bufsiz = 0;
};

struct SpiCounters {
  uint32_t transfers = 0;  ///< hal transfers completed
  uint32_t ioctls = 0;     ///< SPI_IOC_MESSAGE calls issued
  uint32_t errors = 0;     ///< failed ioctls
};

class LinuxSpiDevice final : public hal::SpiDevice {
 public:
  /// Opens and configures the device; nullptr with `err` = one line
  /// ("/dev/spidev0.0: No such file or directory") on failure.
  static std::unique_ptr<LinuxSpiDevice> open(Sys& sys, hal::Clock& clock, const SpiConfig& cfg,
                                              std::string& err);
  ~LinuxSpiDevice() = default;

  hal::Status transfer(const hal::SpiTransfer& t) override;
  uint8_t chip_select() const override { return cfg_.chip_select; }

  /// errno of the last failure (0 after a success) and its one-line text.
  int last_errno() const { return last_errno_; }
  const std::string& last_error() const { return last_error_; }
  const SpiCounters& counters() const { return counters_; }
  uint32_t bufsiz() const { return bufsiz_; }
  uint32_t max_speed_hz() const { return cfg_.max_speed_hz; }

  /// Largest number of transfers in one SPI_IOC_MESSAGE: the ioctl encodes
  /// the array size in _IOC_SIZEBITS (14) bits (SPI_MSGSIZE in spidev.h).
  static constexpr size_t kMaxTransfersPerMessage = ((1u << _IOC_SIZEBITS) - 1) / sizeof(spi_ioc_transfer);

 private:
  LinuxSpiDevice(Sys& sys, hal::Clock& clock, const SpiConfig& cfg, Fd fd, uint32_t bufsiz);
  hal::Status transfer_impl(const hal::SpiTransfer& t);
  void wait_stall();
  bool message(size_t n_xfers, size_t bytes, uint32_t stall_us);

  Sys& sys_;
  hal::Clock& clock_;
  SpiConfig cfg_;
  Fd fd_;
  uint32_t bufsiz_;
  // Preallocated at open: no allocation per transfer.
  std::vector<spi_ioc_transfer> xfers_;
  std::vector<uint8_t> tx_;
  std::vector<uint8_t> rx_;
  int64_t next_start_ns_ = 0;
  bool have_last_ = false;
  int last_errno_ = 0;
  std::string last_error_;
  SpiCounters counters_{};
};

}  // namespace hal::linux_io
