#pragma once
// hal::SerialPort over termios raw mode, with the RS485 direction control
// chosen at open (linux-hal.md §3).
//
// Raw mode: O_RDWR|O_NOCTTY|O_CLOEXEC|O_NONBLOCK, cfmakeraw, then clear what
// cfmakeraw leaves alone (CRTSCTS, CSTOPB, IXOFF: §3 "Raw mode", verified on
// this machine) and set CLOCAL|CREAD so RTS is never flow control; 8N1;
// VMIN = VTIME = 0 and poll() for timeouts. The settings are read back after
// tcsetattr, which reports success if it applied ANY of them.
//
// Direction control (§3 "Fallback"), in this order under kAuto:
//   1. kernel RS485: TIOCGRS485, set ENABLED|RTS_ON_SEND (RTS_AFTER_SEND for
//      an active-low DE), TIOCSRS485, read back (serial_core sanitizes);
//   2. RTS toggling from user space: TIOCMBIS/TIOCMBIC on TIOCM_RTS around
//      write + tcdrain (turnaround late by scheduling latency), usable when
//      TIOCMGET works;
//   3. none: an auto-direction transceiver, or a pty (ptys answer ENOTTY to
//      TIOCGRS485 and TIOCMGET, §3 "Checked here").
// A DE line on a GPIO (kGpio) is used only when configured. Asking for one
// mode explicitly fails the open if the port cannot do it.
//
// Writes never block: the fd is O_NONBLOCK and write() reports what the
// kernel took (0 when its buffer is full). In the RTS and GPIO modes the
// first write asserts DE; set_direction(kReceive) waits for the queued bytes
// to leave the shift register (tcdrain: at most the bytes still queued, e.g.
// 64 B ≈ 5.6 ms at 115200) before dropping DE, because dropping it earlier
// truncates the frame on the wire. In the kernel and none modes
// set_direction() does nothing: the kernel (or the transceiver) turns around.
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
