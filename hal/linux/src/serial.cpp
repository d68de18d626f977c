#include "hal/linux/serial.hpp"

#include <fcntl.h>
#include <linux/serial.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace hal::linux_io {

const char* to_string(DirectionMode m) {
  switch (m) {
    case DirectionMode::kAuto: return "auto";
    case DirectionMode::kKernelRs485: return "kernel";
    case DirectionMode::kRtsToggle: return "rts";
    case DirectionMode::kGpio: return "gpio";
    case DirectionMode::kNone: return "none";
  }
  return "?";
}

bool parse_direction_mode(const std::string& s, DirectionMode& out) {
  for (DirectionMode m : {DirectionMode::kAuto, DirectionMode::kKernelRs485, DirectionMode::kRtsToggle,
                          DirectionMode::kGpio, DirectionMode::kNone}) {
    if (s == to_string(m)) {
      out = m;
      return true;
    }
  }
  return false;
}

std::string supported_bauds_text() {
  std::string s;
  for (uint32_t b : kSupportedBauds) {
    if (!s.empty()) s += ", ";
    s += std::to_string(b);
  }
  return s;
}

bool baud_to_speed(uint32_t baud, speed_t& out) {
  switch (baud) {
    case 9600: out = B9600; return true;
    case 19200: out = B19200; return true;
    case 38400: out = B38400; return true;
    case 57600: out = B57600; return true;
    case 115200: out = B115200; return true;
    case 230400: out = B230400; return true;
    case 460800: out = B460800; return true;
    case 921600: out = B921600; return true;
    default: return false;
  }
}

std::unique_ptr<LinuxSerialPort> LinuxSerialPort::open(Sys& sys, const SerialConfig& cfg,
                                                       std::unique_ptr<GpioOutputLine> de_line, std::string& err) {
  speed_t speed = B0;
  if (!baud_to_speed(cfg.baud, speed)) {
    err = cfg.path + ": baud " + std::to_string(cfg.baud) + " is not supported (" + supported_bauds_text() + ")";
    return nullptr;
  }
  if (cfg.direction == DirectionMode::kGpio && !de_line) {
    err = cfg.path + ": direction gpio needs a DE line";
    return nullptr;
  }
  // O_NONBLOCK: the firmware loop must never block on a slow line; O_NOCTTY:
  // a serial port must not become our controlling terminal (§3 "Raw mode").
  const int raw = sys.open(cfg.path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  if (raw < 0) {
    err = cfg.path + ": " + errno_text(errno);
    return nullptr;
  }
  Fd fd(sys, raw);

  struct termios t;
  std::memset(&t, 0, sizeof t);
  if (sys.tcgetattr(fd.get(), &t) < 0) {
    err = cfg.path + ": tcgetattr: " + errno_text(errno) + " (not a terminal?)";
    return nullptr;
  }
  ::cfmakeraw(&t);
  // cfmakeraw leaves CRTSCTS, CSTOPB and IXOFF as they were (§3, verified):
  // RTS drives DE here, so hardware flow control must be off.
  t.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB | PARENB | CSIZE);
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  t.c_iflag &= ~static_cast<tcflag_t>(IXOFF | IXON | IXANY);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  ::cfsetispeed(&t, speed);
  ::cfsetospeed(&t, speed);
  if (sys.tcsetattr(fd.get(), TCSANOW, &t) < 0) {
    err = cfg.path + ": tcsetattr: " + errno_text(errno);
    return nullptr;
  }
  struct termios rb;
  std::memset(&rb, 0, sizeof rb);
  if (sys.tcgetattr(fd.get(), &rb) < 0) {
    err = cfg.path + ": tcgetattr: " + errno_text(errno);
    return nullptr;
  }
  const tcflag_t must_clear_c = CRTSCTS | CSTOPB | PARENB;
  const tcflag_t must_clear_l = ICANON | ECHO | ISIG | IEXTEN;
  if (::cfgetospeed(&rb) != speed || ::cfgetispeed(&rb) != speed || (rb.c_cflag & CSIZE) != CS8 ||
      (rb.c_cflag & must_clear_c) != 0 || (rb.c_lflag & must_clear_l) != 0 || (rb.c_oflag & OPOST) != 0 ||
      (rb.c_cflag & (CLOCAL | CREAD)) != (CLOCAL | CREAD) || rb.c_cc[VMIN] != 0 || rb.c_cc[VTIME] != 0) {
    err = cfg.path + ": tcsetattr did not apply raw " + std::to_string(cfg.baud) + " 8N1 (read back differs)";
    return nullptr;
  }
  sys.tcflush(fd.get(), TCIOFLUSH);

  std::unique_ptr<LinuxSerialPort> port(new LinuxSerialPort(sys, cfg, std::move(fd)));
  // try_kernel_rs485 leaves its own description in description_ on success.
  std::string why_kernel;
  std::string why_rts;
  std::string dir;
  const char* polarity = cfg.de_active_low ? ", DE active low" : "";
  switch (cfg.direction) {
    case DirectionMode::kKernelRs485:
      if (!port->try_kernel_rs485(why_kernel)) {
        err = cfg.path + ": kernel RS485 unavailable: " + why_kernel;
        return nullptr;
      }
      dir = port->description_;
      break;
    case DirectionMode::kRtsToggle:
      if (!port->try_rts(why_rts)) {
        err = cfg.path + ": RTS direction control unavailable: " + why_rts;
        return nullptr;
      }
      dir = std::string("RTS toggled by the driver (configured") + polarity + ")";
      break;
    case DirectionMode::kGpio:
      port->de_line_ = std::move(de_line);
      port->mode_ = DirectionMode::kGpio;
      if (!port->drive_de(false)) {
        err = cfg.path + ": DE line: " + errno_text(port->last_errno_);
        return nullptr;
      }
      dir = std::string("GPIO DE line (configured") + polarity + ")";
      break;
    case DirectionMode::kNone:
      port->mode_ = DirectionMode::kNone;
      dir = "none (configured: auto-direction transceiver)";
      break;
    case DirectionMode::kAuto:
      if (port->try_kernel_rs485(why_kernel)) {
        dir = port->description_;
      } else if (port->try_rts(why_rts)) {
        dir = "RTS toggled by the driver (kernel RS485: " + why_kernel + polarity + ")";
      } else {
        port->mode_ = DirectionMode::kNone;
        dir = "none (" + why_kernel + "; " + why_rts + "): auto-direction transceiver or pty";
      }
      break;
  }
  port->description_ = cfg.path + " " + std::to_string(cfg.baud) + " 8N1 raw, direction: " + dir;
  return port;
}

bool LinuxSerialPort::try_kernel_rs485(std::string& why) {
  struct serial_rs485 rs;
  std::memset(&rs, 0, sizeof rs);
  if (sys_.ioctl(fd_.get(), TIOCGRS485, &rs) < 0) {
    why = "TIOCGRS485: " + errno_text(errno);
    return false;
  }
  // DE follows RTS: "RTS_ON_SEND" is RTS's logical level while sending; an
  // active-low DE wants the opposite levels (§3 serial_rs485 flags).
  const uint32_t on = cfg_.de_active_low ? SER_RS485_RTS_AFTER_SEND : SER_RS485_RTS_ON_SEND;
  const uint32_t off = cfg_.de_active_low ? SER_RS485_RTS_ON_SEND : SER_RS485_RTS_AFTER_SEND;
  rs.flags |= SER_RS485_ENABLED | on;
  rs.flags &= ~(off | static_cast<uint32_t>(SER_RS485_RX_DURING_TX));
  rs.delay_rts_before_send = cfg_.rts_delay_before_send_ms;
  rs.delay_rts_after_send = cfg_.rts_delay_after_send_ms;
  if (sys_.ioctl(fd_.get(), TIOCSRS485, &rs) < 0) {
    why = "TIOCSRS485: " + errno_text(errno);
    return false;
  }
  // Read back: serial_core sanitizes the flags and caps or zeroes the delays.
  struct serial_rs485 rb;
  std::memset(&rb, 0, sizeof rb);
  if (sys_.ioctl(fd_.get(), TIOCGRS485, &rb) < 0) {
    why = "TIOCGRS485 (read back): " + errno_text(errno);
    return false;
  }
  if ((rb.flags & SER_RS485_ENABLED) == 0 || (rb.flags & on) == 0 || (rb.flags & off) != 0) {
    char buf[80];
    std::snprintf(buf, sizeof buf, "TIOCSRS485 not applied (flags read back 0x%02X)", rb.flags);
    why = buf;
    return false;
  }
  mode_ = DirectionMode::kKernelRs485;
  description_ = std::string("kernel RS485 (RTS ") + (cfg_.de_active_low ? "low" : "high") +
                 " while sending, delays " + std::to_string(rb.delay_rts_before_send) + "/" +
                 std::to_string(rb.delay_rts_after_send) + " ms)";
  return true;
}

bool LinuxSerialPort::try_rts(std::string& why) {
  int bits = 0;
  if (sys_.ioctl(fd_.get(), TIOCMGET, &bits) < 0) {
    why = "TIOCMGET: " + errno_text(errno);
    return false;
  }
  mode_ = DirectionMode::kRtsToggle;
  if (!drive_de(false)) {
    mode_ = DirectionMode::kNone;
    why = "TIOCMBIC/TIOCMBIS: " + errno_text(last_errno_);
    return false;
  }
  return true;
}

bool LinuxSerialPort::drive_de(bool transmit) {
  const bool high = transmit != cfg_.de_active_low;
  if (mode_ == DirectionMode::kRtsToggle) {
    // TIOCM_RTS set = RTS asserted (the kernel's logical 1, as RTS_ON_SEND).
    int bits = TIOCM_RTS;
    if (sys_.ioctl(fd_.get(), high ? TIOCMBIS : TIOCMBIC, &bits) < 0) {
      last_errno_ = errno;
      ++counters_.errors;
      return false;
    }
  } else if (mode_ == DirectionMode::kGpio) {
    if (de_line_->set_value(high ? 1 : 0) < 0) {
      last_errno_ = errno;
      ++counters_.errors;
      return false;
    }
  }
  transmitting_ = transmit;
  return true;
}

hal::Status LinuxSerialPort::set_direction(hal::SerialDirection dir) {
  if (mode_ != DirectionMode::kRtsToggle && mode_ != DirectionMode::kGpio) return hal::Status::kOk;
  const bool tx = dir == hal::SerialDirection::kTransmit;
  if (tx == transmitting_) return hal::Status::kOk;
  if (!tx) {
    // Let the last byte leave before dropping DE (§3 "RTS toggle").
    while (sys_.tcdrain(fd_.get()) < 0) {
      if (errno != EINTR) {
        last_errno_ = errno;
        ++counters_.errors;
        return hal::Status::kIoError;
      }
    }
  }
  return drive_de(tx) ? hal::Status::kOk : hal::Status::kIoError;
}

hal::Status LinuxSerialPort::write(const uint8_t* data, size_t len, size_t& written) {
  written = 0;
  if (len == 0) return hal::Status::kOk;
  if (data == nullptr) return hal::Status::kInvalidArgument;
  if ((mode_ == DirectionMode::kRtsToggle || mode_ == DirectionMode::kGpio) && !transmitting_ && !drive_de(true))
    return hal::Status::kIoError;
  for (;;) {
    const ssize_t n = sys_.write(fd_.get(), data, len);
    if (n >= 0) {
      written = static_cast<size_t>(n);
      counters_.bytes_written += written;
      if (written < len) ++counters_.writes_short;
      return hal::Status::kOk;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) {
      // The kernel's buffer is full: accept nothing now, the caller keeps
      // its bytes queued (comms::TxQueue::drain).
      ++counters_.writes_short;
      return hal::Status::kOk;
    }
    last_errno_ = errno;
    ++counters_.errors;
    return hal::Status::kIoError;
  }
}

hal::Status LinuxSerialPort::read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) {
  got = 0;
  if (cap == 0) return hal::Status::kOk;
  if (data == nullptr) return hal::Status::kInvalidArgument;
  int64_t left_ns = static_cast<int64_t>(timeout_us) * 1000;
  struct timespec start {};
  ::clock_gettime(CLOCK_MONOTONIC, &start);
  const int64_t start_ns = static_cast<int64_t>(start.tv_sec) * 1'000'000'000 + start.tv_nsec;
  for (;;) {
    struct pollfd p {};
    p.fd = fd_.get();
    p.events = POLLIN;
    const int r = sys_.poll(&p, 1, left_ns);
    if (r < 0 && errno != EINTR) {
      last_errno_ = errno;
      ++counters_.errors;
      return hal::Status::kIoError;
    }
    if (r > 0) {
      if ((p.revents & POLLIN) == 0) {
        // POLLHUP/POLLERR without data: the other end went away (pty peer
        // closed, USB adapter unplugged).
        last_errno_ = (p.revents & POLLHUP) != 0 ? EPIPE : EIO;
        ++counters_.errors;
        return hal::Status::kIoError;
      }
      const ssize_t n = sys_.read(fd_.get(), data, cap);
      if (n > 0) {
        got = static_cast<size_t>(n);
        counters_.bytes_read += got;
        return hal::Status::kOk;
      }
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        last_errno_ = errno;
        ++counters_.errors;
        return hal::Status::kIoError;
      }
    }
    struct timespec now {};
    ::clock_gettime(CLOCK_MONOTONIC, &now);
    const int64_t now_ns = static_cast<int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
    left_ns = static_cast<int64_t>(timeout_us) * 1000 - (now_ns - start_ns);
    if (r == 0 || left_ns <= 0) return hal::Status::kTimeout;
  }
}

}  // namespace hal::linux_io
