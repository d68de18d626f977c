#pragma once
// hal::SpiDevice over Linux spidev (linux-hal.md §1, adis16448.md §4).
// Open sets SPI_MODE_3, 8 bits per word and the max speed and reads each
// back (a difference fails the open with one line). A 16-bit frame goes out
// as two bytes MSB-first; one hal transfer is one SPI_IOC_MESSAGE ioctl
// (frames: one spi_ioc_transfer per word, cs_change and the stall on all but
// the last; a burst: one transfer of 2N bytes); the next transfer starts no
// sooner than `stall_us` after the ioctl returned (timed on the hal::Clock);
// messages above spidev's bufsiz are split at frame boundaries, and a burst
// above it is kInvalidArgument. The details and their reasons:
// hal/linux/README.md "Decisions", SPI.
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
