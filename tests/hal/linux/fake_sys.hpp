#pragma once
// A fake kernel at the hal::linux_io::Sys seam: records every call with the
// bytes it carried and answers from a script. Enough of spidev, termios,
// RS485 ioctls and SocketCAN to drive the backends byte for byte.
#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/serial.h>
#include <linux/spi/spidev.h>
#include <net/if.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "hal/clock.hpp"
#include "hal/linux/sys.hpp"

namespace fake {

/// A clock that only moves when asked to wait (or when a test advances it).
class Clock final : public hal::Clock {
 public:
  int64_t now_ns() override { return t_ns; }
  void delay_us(uint32_t us) override {
    delays_us.push_back(us);
    t_ns += static_cast<int64_t>(us) * 1000;
  }
  int64_t t_ns = 1'000'000'000;
  std::vector<uint32_t> delays_us;
};

/// One SPI_IOC_MESSAGE as the kernel would have seen it.
struct SpiMessage {
  std::vector<spi_ioc_transfer> xfers;    ///< the array, pointers included
  std::vector<std::vector<uint8_t>> tx;   ///< bytes behind each tx_buf
  int64_t t_ns = 0;                       ///< fake clock at the ioctl
};

struct Call {
  std::string name;           ///< "open", "ioctl", "write", ...
  int fd = -1;
  unsigned long request = 0;  ///< ioctl request / setsockopt option
  std::string path;           ///< open
  std::vector<uint8_t> bytes; ///< write data, ioctl argument or setsockopt value
};

inline bool is_spi_message(unsigned long req) {
  return _IOC_TYPE(req) == SPI_IOC_MAGIC && _IOC_NR(req) == 0 && _IOC_DIR(req) == _IOC_WRITE;
}

class Sys final : public hal::linux_io::Sys {
 public:
  explicit Sys(fake::Clock* clock = nullptr) : clock_(clock) {}

  // ---- script -------------------------------------------------------------
  std::map<std::string, int> open_errno;        ///< path → errno for open()
  std::map<std::string, std::string> files;     ///< path → contents (sysfs)
  std::map<unsigned long, int> ioctl_errno;     ///< request → errno
  std::function<int(unsigned long, void*)> ioctl_hook;  ///< runs first; return ≥ -1 to answer, -2 to pass
  // spidev state
  uint8_t spi_mode = 0, spi_bits = 0;
  uint32_t spi_speed = 500'000;
  int spi_mode_readback_override = -1;          ///< ≥0: RD_MODE answers this
  int64_t spi_speed_readback_override = -1;
  std::deque<uint8_t> miso;                     ///< bytes the device shifts out, in order
  std::vector<SpiMessage> spi_messages;
  // termios / RS485
  struct termios term {};
  serial_rs485 rs485{};
  uint32_t rs485_sanitize_clear = 0;            ///< flags the "kernel" drops on TIOCSRS485
  int modem_bits = 0;
  size_t write_accept = SIZE_MAX;               ///< bytes one write() takes (0 → EAGAIN)
  // SocketCAN
  int socket_errno = 0;
  std::map<std::string, unsigned> ifindex;
  int if_mtu = CAN_MTU;
  std::deque<std::vector<uint8_t>> rx_packets;  ///< what read() returns, one per call
  sockaddr_can bound{};
  // poll: readable when rx_packets non-empty, else timeout (0)
  int poll_errno = 0;

  // ---- record -------------------------------------------------------------
  std::vector<Call> calls;
  std::vector<std::vector<uint8_t>> writes;
  int next_fd = 10;
  std::vector<int> closed;

  size_t count(const std::string& name) const {
    size_t n = 0;
    for (const auto& c : calls) n += c.name == name;
    return n;
  }
  std::vector<unsigned long> ioctl_requests() const {
    std::vector<unsigned long> r;
    for (const auto& c : calls)
      if (c.name == "ioctl") r.push_back(c.request);
    return r;
  }

  // ---- Sys ----------------------------------------------------------------
  int open(const char* path, int flags) override {
    Call c{"open", -1, static_cast<unsigned long>(flags), path, {}};
    calls.push_back(c);
    auto e = open_errno.find(path);
    if (e != open_errno.end()) return fail(e->second);
    if (std::string(path).rfind("/sys/", 0) == 0 && files.count(path) == 0) return fail(ENOENT);
    const int fd = next_fd++;
    if (files.count(path) != 0) file_fd_[fd] = path;
    return fd;
  }
  int close(int fd) override {
    calls.push_back({"close", fd, 0, {}, {}});
    closed.push_back(fd);
    return 0;
  }
  int ioctl(int fd, unsigned long req, void* arg) override {
    Call c{"ioctl", fd, req, {}, {}};
    calls.push_back(c);
    if (ioctl_hook) {
      const int r = ioctl_hook(req, arg);
      if (r >= -1) return r;
    }
    auto e = ioctl_errno.find(req);
    if (e != ioctl_errno.end()) return fail(e->second);
    if (is_spi_message(req)) return spi_message(req, arg);
    switch (req) {
      case SPI_IOC_WR_MODE: spi_mode = *static_cast<uint8_t*>(arg); return 0;
      case SPI_IOC_RD_MODE:
        *static_cast<uint8_t*>(arg) =
            spi_mode_readback_override >= 0 ? static_cast<uint8_t>(spi_mode_readback_override) : spi_mode;
        return 0;
      case SPI_IOC_WR_BITS_PER_WORD: spi_bits = *static_cast<uint8_t*>(arg); return 0;
      case SPI_IOC_RD_BITS_PER_WORD: *static_cast<uint8_t*>(arg) = spi_bits; return 0;
      case SPI_IOC_WR_MAX_SPEED_HZ: spi_speed = *static_cast<uint32_t*>(arg); return 0;
      case SPI_IOC_RD_MAX_SPEED_HZ:
        *static_cast<uint32_t*>(arg) = spi_speed_readback_override >= 0
                                           ? static_cast<uint32_t>(spi_speed_readback_override)
                                           : spi_speed;
        return 0;
      case TIOCGRS485: std::memcpy(arg, &rs485, sizeof rs485); return 0;
      case TIOCSRS485: {
        calls.back().bytes.assign(static_cast<uint8_t*>(arg), static_cast<uint8_t*>(arg) + sizeof(serial_rs485));
        std::memcpy(&rs485, arg, sizeof rs485);
        rs485.flags &= ~rs485_sanitize_clear;
        return 0;
      }
      case TIOCMGET: *static_cast<int*>(arg) = modem_bits; return 0;
      case TIOCMBIS: modem_bits |= *static_cast<int*>(arg); return 0;
      case TIOCMBIC: modem_bits &= ~*static_cast<int*>(arg); return 0;
      case SIOCGIFMTU: static_cast<ifreq*>(arg)->ifr_mtu = if_mtu; return 0;
      default: return fail(ENOTTY);
    }
  }
  ssize_t read(int fd, void* buf, size_t len) override {
    calls.push_back({"read", fd, 0, {}, {}});
    auto f = file_fd_.find(fd);
    if (f != file_fd_.end()) {
      const std::string& s = files[f->second];
      const size_t n = std::min(len, s.size());
      std::memcpy(buf, s.data(), n);
      return static_cast<ssize_t>(n);
    }
    if (rx_packets.empty()) return fail(EAGAIN);
    std::vector<uint8_t> p = rx_packets.front();
    rx_packets.pop_front();
    const size_t n = std::min(len, p.size());
    std::memcpy(buf, p.data(), n);
    return static_cast<ssize_t>(n);
  }
  ssize_t write(int fd, const void* buf, size_t len) override {
    const size_t n = std::min(len, write_accept);
    if (n == 0) {
      calls.push_back({"write", fd, 0, {}, {}});
      return fail(EAGAIN);
    }
    const auto* b = static_cast<const uint8_t*>(buf);
    calls.push_back({"write", fd, 0, {}, std::vector<uint8_t>(b, b + n)});
    writes.emplace_back(b, b + n);
    return static_cast<ssize_t>(n);
  }
  int poll(struct pollfd* fds, nfds_t, int64_t timeout_ns) override {
    calls.push_back({"poll", fds[0].fd, static_cast<unsigned long>(timeout_ns), {}, {}});
    if (poll_errno != 0) return fail(poll_errno);
    if (rx_packets.empty()) return 0;
    fds[0].revents = POLLIN;
    return 1;
  }
  int socket(int domain, int type, int protocol) override {
    calls.push_back({"socket", -1, static_cast<unsigned long>(domain), {},
                     {static_cast<uint8_t>(type & 0xFF), static_cast<uint8_t>(protocol)}});
    if (socket_errno != 0) return fail(socket_errno);
    return next_fd++;
  }
  int bind(int fd, const struct sockaddr* addr, socklen_t len) override {
    const auto* b = reinterpret_cast<const uint8_t*>(addr);
    calls.push_back({"bind", fd, 0, {}, std::vector<uint8_t>(b, b + len)});
    std::memcpy(&bound, addr, std::min<size_t>(len, sizeof bound));
    return 0;
  }
  int setsockopt(int fd, int level, int name, const void* value, socklen_t len) override {
    const auto* b = static_cast<const uint8_t*>(value);
    calls.push_back({"setsockopt", fd, static_cast<unsigned long>(level) << 16 | static_cast<unsigned long>(name),
                     {}, std::vector<uint8_t>(b, b + len)});
    return 0;
  }
  unsigned if_nametoindex(const char* name) override {
    calls.push_back({"if_nametoindex", -1, 0, name, {}});
    auto it = ifindex.find(name);
    if (it == ifindex.end()) {
      errno = ENODEV;
      return 0;
    }
    return it->second;
  }
  int tcgetattr(int fd, struct termios* t) override {
    calls.push_back({"tcgetattr", fd, 0, {}, {}});
    *t = term;
    return 0;
  }
  int tcsetattr(int fd, int, const struct termios* t) override {
    calls.push_back({"tcsetattr", fd, 0, {}, {}});
    term = *t;
    return 0;
  }
  int tcflush(int fd, int) override {
    calls.push_back({"tcflush", fd, 0, {}, {}});
    return 0;
  }
  int tcdrain(int fd) override {
    calls.push_back({"tcdrain", fd, 0, {}, {}});
    return 0;
  }

 private:
  static int fail(int e) {
    errno = e;
    return -1;
  }
  int spi_message(unsigned long req, void* arg) {
    const size_t n = _IOC_SIZE(req) / sizeof(spi_ioc_transfer);
    const auto* x = static_cast<const spi_ioc_transfer*>(arg);
    SpiMessage m;
    m.t_ns = clock_ != nullptr ? clock_->t_ns : 0;
    int total = 0;
    for (size_t i = 0; i < n; ++i) {
      m.xfers.push_back(x[i]);
      const auto* tx = reinterpret_cast<const uint8_t*>(static_cast<uintptr_t>(x[i].tx_buf));
      m.tx.emplace_back(tx, tx + x[i].len);
      auto* rx = reinterpret_cast<uint8_t*>(static_cast<uintptr_t>(x[i].rx_buf));
      for (uint32_t k = 0; k < x[i].len; ++k) {
        uint8_t b = 0;
        if (!miso.empty()) {
          b = miso.front();
          miso.pop_front();
        }
        if (rx != nullptr) rx[k] = b;
      }
      total += static_cast<int>(x[i].len);
    }
    spi_messages.push_back(std::move(m));
    // A transfer takes time on the wire: move the clock a little, so the
    // stall bookkeeping is tested against a clock that moves.
    if (clock_ != nullptr) clock_->t_ns += 20'000;
    return total;
  }

  fake::Clock* clock_;
  std::map<int, std::string> file_fd_;
};

}  // namespace fake
