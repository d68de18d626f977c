#pragma once
// hal::SerialPort over termios raw mode (8N1, VMIN = VTIME = 0, poll() for
// timeouts, the settings read back after tcsetattr), with the RS485
// direction control chosen at open (linux-hal.md §3). kAuto takes kernel
// RS485 (TIOCSRS485), else RTS toggled from user space around write +
// tcdrain, else none (an auto-direction transceiver, or a pty); a DE line on
// a GPIO is used only when configured, and a mode asked for explicitly fails
// the open if the port cannot do it. Writes never block (what the kernel
// took, 0 when its buffer is full); set_direction(kReceive) drains the
// queued bytes before it drops DE. The details and their reasons:
// hal/linux/README.md "Decisions", Serial.
#include <cstdint>
#include <memory>
#include <string>

#include "hal/linux/gpio_chip.hpp"
#include "hal/linux/sys.hpp"
#include "hal/serial.hpp"

namespace hal::linux_io {

enum class DirectionMode : uint8_t { kAuto, kKernelRs485, kRtsToggle, kGpio, kNone };

/// "auto", "kernel", "rts", "gpio", "none" (the config file's words).
const char* to_string(DirectionMode m);
bool parse_direction_mode(const std::string& s, DirectionMode& out);

struct SerialConfig {
  std::string path;
  uint32_t baud = 115200;
  DirectionMode direction = DirectionMode::kAuto;
  /// DE (driver enable) asserted by a LOW level (RTS low / GPIO low).
  bool de_active_low = false;
  /// Kernel RS485 only: RTS delays in MILLISECONDS (struct serial_rs485,
  /// §3); the kernel caps them at 100 ms.
  uint32_t rts_delay_before_send_ms = 0;
  uint32_t rts_delay_after_send_ms = 0;
};

struct SerialCounters {
  uint64_t bytes_written = 0;
  uint64_t bytes_read = 0;
  uint32_t writes_short = 0;  ///< the kernel took fewer bytes than offered (line slow)
  uint32_t errors = 0;
};

/// The supported rates (the comms config key's list: 9600 … 921600).
inline constexpr uint32_t kSupportedBauds[] = {9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600};
/// "9600, 19200, …, 921600" for error messages.
std::string supported_bauds_text();
/// The termios B constant for a rate; false for an unsupported one.
bool baud_to_speed(uint32_t baud, speed_t& out);

class LinuxSerialPort final : public hal::SerialPort {
 public:
  /// Opens and configures the port. `de_line` is required for kGpio and
  /// ignored otherwise. nullptr with one line in `err` on failure.
  static std::unique_ptr<LinuxSerialPort> open(Sys& sys, const SerialConfig& cfg,
                                               std::unique_ptr<GpioOutputLine> de_line, std::string& err);
  ~LinuxSerialPort() = default;

  hal::Status write(const uint8_t* data, size_t len, size_t& written) override;
  hal::Status read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) override;
  hal::Status set_direction(hal::SerialDirection dir) override;

  /// The mode in use (never kAuto).
  DirectionMode direction() const { return mode_; }
  /// One line for the start-up log: device, rate, framing, direction and why.
  const std::string& description() const { return description_; }
  const SerialCounters& counters() const { return counters_; }
  int last_errno() const { return last_errno_; }
  int fd() const { return fd_.get(); }

 private:
  LinuxSerialPort(Sys& sys, const SerialConfig& cfg, Fd fd) : sys_(sys), cfg_(cfg), fd_(std::move(fd)) {}
  bool try_kernel_rs485(std::string& why);
  bool try_rts(std::string& why);
  bool drive_de(bool transmit);

  Sys& sys_;
  SerialConfig cfg_;
  Fd fd_;
  std::unique_ptr<GpioOutputLine> de_line_;
  DirectionMode mode_ = DirectionMode::kNone;
  bool transmitting_ = false;
  std::string description_;
  SerialCounters counters_{};
  int last_errno_ = 0;
};

}  // namespace hal::linux_io
