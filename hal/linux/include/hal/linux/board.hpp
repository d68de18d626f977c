#pragma once
// LinuxBoard: everything `probe-fw --hal linux --config probe.toml` needs,
// opened from a BoardConfig and owned in one place. Pointers handed out are
// firmware-ready (hal:: interfaces; null where a unit or device is absent)
// and live as long as the board.
//
// open() touches the devices in a fixed order (SPI A, B; GPIO lines; serial;
// CAN) and stops at the first failure with ONE line naming the config key:
//   "spi.a: /dev/spidev0.0: No such file or directory"
//   "gpio.data_ready.b: gpiochip0 line 22: Device or resource busy"
//   "can.interface: can0: socket(PF_CAN, SOCK_RAW, CAN_RAW): Address family ..."
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hal/linux/can.hpp"
#include "hal/linux/clock.hpp"
#include "hal/linux/config.hpp"
#include "hal/linux/gpio.hpp"
#include "hal/linux/gpio_chip.hpp"
#include "hal/linux/serial.hpp"
#include "hal/linux/spi.hpp"
#include "hal/linux/sys.hpp"

namespace hal::linux_io {

/// One IMU's hardware, member for member as firmware::ImuPorts (hal does not
/// include firmware headers): `{p.spi, p.data_ready, p.reset}`.
struct UnitPorts {
  hal::SpiDevice* spi = nullptr;
  hal::DataReadyInput* data_ready = nullptr;
  hal::OutputLine* reset = nullptr;  ///< null: no reset line (software reset)
};

class LinuxBoard {
 public:
  /// Opens every device named in `cfg` with the real system calls and libgpiod.
  static std::unique_ptr<LinuxBoard> open(const BoardConfig& cfg, std::string& err);
  /// The same through injected seams (tests); `clock` null: the board's
  /// CLOCK_MONOTONIC clock, else the one every device times itself on.
  static std::unique_ptr<LinuxBoard> open(const BoardConfig& cfg, Sys& sys, GpioProvider& gpio, std::string& err,
                                          hal::Clock* clock = nullptr);

  LinuxBoard(const LinuxBoard&) = delete;
  LinuxBoard& operator=(const LinuxBoard&) = delete;
  ~LinuxBoard() = default;

  hal::Clock& clock() { return *clock_in_use_; }
  /// Ports of unit 0 (A) or 1 (B); all null for an unfitted unit.
  UnitPorts ports(int unit);
  hal::SpiDevice* spi(int unit) { return spi_[unit].get(); }
  hal::DataReadyInput* data_ready(int unit) { return drdy_[unit].get(); }
  hal::OutputLine* reset(int unit) { return reset_[unit].get(); }
  hal::SerialPort* serial() { return serial_.get(); }
  hal::CanBus* can() { return can_.get(); }  ///< null without a [can] section

  /// Concrete backends, for counters and descriptions.
  LinuxSpiDevice* spi_device(int unit) { return spi_[unit].get(); }
  LinuxDataReady* data_ready_line(int unit) { return drdy_[unit].get(); }
  LinuxSerialPort* serial_port() { return serial_.get(); }
  LinuxCanBus* can_bus() { return can_.get(); }
  const BoardConfig& config() const { return cfg_; }

  /// Start-up log lines: one per device opened, e.g.
  /// "serial: /dev/ttyS1 115200 8N1 raw, direction: kernel RS485 (...)".
  std::vector<std::string> describe() const;

 private:
  LinuxBoard(const BoardConfig& cfg, hal::Clock* clock) : cfg_(cfg), clock_in_use_(clock != nullptr ? clock : &clock_) {}
  static std::unique_ptr<LinuxBoard> open_impl(const BoardConfig& cfg, Sys& sys, GpioProvider& gpio,
                                               std::string& err, hal::Clock* clock);
  std::shared_ptr<GpioChip> chip(GpioProvider& gpio, const std::string& name, const std::string& key,
                                 std::string& err);

  BoardConfig cfg_;
  LinuxClock clock_;
  hal::Clock* clock_in_use_;
  std::map<std::string, std::shared_ptr<GpioChip>> chips_;
  std::unique_ptr<LinuxSpiDevice> spi_[kBoardUnits];
  std::unique_ptr<LinuxDataReady> drdy_[kBoardUnits];
  std::unique_ptr<LinuxOutputLine> reset_[kBoardUnits];
  std::unique_ptr<LinuxSerialPort> serial_;
  std::unique_ptr<LinuxCanBus> can_;
};

}  // namespace hal::linux_io
