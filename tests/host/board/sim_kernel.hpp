#pragma once
// A simulated board behind the Linux system calls: the hal::linux_io::Sys and
// GpioProvider seams answered by the register-level simulated ADIS16448s of
// a fw_host::SimBoard. `probe-fw --hal linux` code (LinuxBoard, spidev, the
// GPIO lines, termios) runs unchanged above it, so a test runs the board's
// whole path on a sample CSV: every spidev message is decoded back into the
// hal transfers the simulated chips take, every data-ready wait is the
// simulated chip's, and the clock is the simulated board's.
//
// Paths: the SPI device of unit u is `spi_path[u]`; data-ready and reset are
// lines `drdy_line[u]` and `reset_line[u]` of any chip; the serial device
// takes every write (`serial_out`) and reads `serial_in` (commands).
// When the sample rows run out the kernel sets `*stop_flag` (the board's
// SIGINT), so a run ends.
#include <linux/spi/spidev.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fw_host/sim_board.hpp"
#include "hal/linux/gpio_chip.hpp"
#include "hal/linux/sys.hpp"

namespace simk {

class Kernel final : public hal::linux_io::Sys, public hal::linux_io::GpioProvider {
 public:
  explicit Kernel(fw_host::SimBoard& board) : board_(board) {}

  std::string spi_path[2] = {"/dev/spidev0.0", "/dev/spidev0.1"};
  unsigned drdy_line[2] = {17, 22};
  unsigned reset_line[2] = {27, 23};
  std::string serial_path = "/dev/ttyS1";
  std::vector<uint8_t> serial_out;
  std::deque<uint8_t> serial_in;
  volatile int* stop_flag = nullptr;
  size_t spi_messages = 0;
  size_t resets = 0;

  // ---- Sys ----------------------------------------------------------------
  int open(const char* path, int) override {
    const std::string p = path;
    for (int u = 0; u < 2; ++u) {
      if (p == spi_path[u]) return remember(kSpi0 + u);
    }
    if (p == serial_path) return remember(kSerial);
    return fail(ENOENT);  // sysfs (spidev bufsiz): the default is used
  }
  int close(int fd) override {
    fds_.erase(fd);
    return 0;
  }
  int ioctl(int fd, unsigned long req, void* arg) override {
    const auto it = fds_.find(fd);
    if (it == fds_.end()) return fail(EBADF);
    const int what = it->second;
    if (what == kSerial) return fail(ENOTTY);  // no kernel RS485 here
    const int unit = what - kSpi0;
    if (_IOC_TYPE(req) == SPI_IOC_MAGIC && _IOC_NR(req) == 0 && _IOC_DIR(req) == _IOC_WRITE) {
      return message(unit, static_cast<const spi_ioc_transfer*>(arg), _IOC_SIZE(req) / sizeof(spi_ioc_transfer));
    }
    switch (req) {
      case SPI_IOC_WR_MODE: mode_ = *static_cast<uint8_t*>(arg); return 0;
      case SPI_IOC_RD_MODE: *static_cast<uint8_t*>(arg) = mode_; return 0;
      case SPI_IOC_WR_BITS_PER_WORD: bits_ = *static_cast<uint8_t*>(arg); return 0;
      case SPI_IOC_RD_BITS_PER_WORD: *static_cast<uint8_t*>(arg) = bits_; return 0;
      case SPI_IOC_WR_MAX_SPEED_HZ: speed_ = *static_cast<uint32_t*>(arg); return 0;
      case SPI_IOC_RD_MAX_SPEED_HZ: *static_cast<uint32_t*>(arg) = speed_; return 0;
      default: return fail(ENOTTY);
    }
  }
  ssize_t read(int, void* buf, size_t len) override {
    if (serial_in.empty()) return fail(EAGAIN);
    size_t n = 0;
    auto* b = static_cast<uint8_t*>(buf);
    while (n < len && !serial_in.empty()) {
      b[n++] = serial_in.front();
      serial_in.pop_front();
    }
    return static_cast<ssize_t>(n);
  }
  ssize_t write(int, const void* buf, size_t len) override {
    const auto* b = static_cast<const uint8_t*>(buf);
    serial_out.insert(serial_out.end(), b, b + len);
    return static_cast<ssize_t>(len);
  }
  int poll(struct pollfd* fds, nfds_t nfds, int64_t) override {
    int ready = 0;
    for (nfds_t i = 0; i < nfds; ++i) {
      fds[i].revents = 0;
      const auto it = fds_.find(fds[i].fd);
      if (it != fds_.end() && it->second == kSerial) {
        if ((fds[i].events & POLLIN) != 0 && !serial_in.empty()) fds[i].revents |= POLLIN;
        if ((fds[i].events & POLLOUT) != 0) fds[i].revents |= POLLOUT;
      }
      ready += fds[i].revents != 0;
    }
    return ready;
  }
  int socket(int, int, int) override { return fail(EAFNOSUPPORT); }
  int bind(int, const struct sockaddr*, socklen_t) override { return fail(EBADF); }
  int setsockopt(int, int, int, const void*, socklen_t) override { return fail(EBADF); }
  unsigned if_nametoindex(const char*) override {
    errno = ENODEV;
    return 0;
  }
  int tcgetattr(int, struct termios* t) override {
    *t = term_;
    return 0;
  }
  int tcsetattr(int, int, const struct termios* t) override {
    term_ = *t;
    return 0;
  }
  int tcflush(int, int) override { return 0; }
  int tcdrain(int) override { return 0; }

  // ---- GpioProvider -------------------------------------------------------
  std::shared_ptr<hal::linux_io::GpioChip> open_chip(const std::string&) override {
    return std::make_shared<Chip>(*this);
  }

 private:
  enum : int { kSpi0 = 0, kSpi1 = 1, kSerial = 2 };

  class EventLine final : public hal::linux_io::GpioEventLine {
   public:
    EventLine(Kernel& k, int unit) : k_(k), unit_(unit) {}
    int wait(int64_t timeout_ns) override {
      if (pending_) return 1;
      if (timeout_ns <= 0) return 0;  // nothing queued: the simulated chip has no stale edges
      hal::DataReadyInput* d = k_.board_.data_ready(unit_);
      if (d == nullptr) return 0;
      int64_t edge = 0;
      const hal::Status s = d->wait_edge(static_cast<uint32_t>((timeout_ns + 999) / 1000), edge);
      if (s == hal::Status::kOk) {
        pending_ = true;
        edge_ns_ = edge;
        return 1;
      }
      if (s == hal::Status::kEndOfStream && k_.stop_flag != nullptr) *k_.stop_flag = 1;
      return 0;
    }
    int read(hal::linux_io::GpioEdgeEvent* out, unsigned max) override {
      if (!pending_ || max == 0) return 0;
      out[0].ts_ns = edge_ns_;
      out[0].rising = true;
      pending_ = false;
      return 1;
    }

   private:
    Kernel& k_;
    int unit_;
    bool pending_ = false;
    int64_t edge_ns_ = 0;
  };
  class OutputLine final : public hal::linux_io::GpioOutputLine {
   public:
    OutputLine(Kernel& k, hal::OutputLine* sim) : k_(k), sim_(sim) {}
    int set_value(int value) override {
      // RST is active low: a low level resets the chip.
      if (sim_ != nullptr) sim_->set(value == 0);
      if (value == 0) ++k_.resets;
      return 0;
    }

   private:
    Kernel& k_;
    hal::OutputLine* sim_;
  };
  class Chip final : public hal::linux_io::GpioChip {
   public:
    explicit Chip(Kernel& k) : k_(k) {}
    std::unique_ptr<hal::linux_io::GpioEventLine> request_rising_edge(unsigned offset, const char*) override {
      for (int u = 0; u < 2; ++u) {
        if (offset == k_.drdy_line[u]) return std::make_unique<EventLine>(k_, u);
      }
      errno = EINVAL;
      return nullptr;
    }
    std::unique_ptr<hal::linux_io::GpioOutputLine> request_output(unsigned offset, const char*, int) override {
      for (int u = 0; u < 2; ++u) {
        if (offset == k_.reset_line[u]) return std::make_unique<OutputLine>(k_, k_.board_.reset(u));
      }
      return std::make_unique<OutputLine>(k_, nullptr);  // a DE line
    }

   private:
    Kernel& k_;
  };

  static int fail(int e) {
    errno = e;
    return -1;
  }
  int remember(int what) {
    const int fd = next_fd_++;
    fds_[fd] = what;
    return fd;
  }
  /// One SPI_IOC_MESSAGE: each spi_ioc_transfer is one hal transfer of the
  /// simulated chip (a 2-byte frame, or a burst with CS held), the bytes
  /// MSB first as the spidev backend sends them; delay_usecs plus the core's
  /// 10 us CS-high is the frame's stall.
  int message(int unit, const spi_ioc_transfer* x, size_t n) {
    ++spi_messages;
    hal::SpiDevice& dev = board_.bus().device(static_cast<uint8_t>(unit));
    int total = 0;
    for (size_t i = 0; i < n; ++i) {
      const size_t words = x[i].len / 2;
      std::vector<uint16_t> mosi(words), miso(words);
      const auto* tx = reinterpret_cast<const uint8_t*>(static_cast<uintptr_t>(x[i].tx_buf));
      for (size_t w = 0; w < words; ++w) {
        mosi[w] = tx != nullptr ? static_cast<uint16_t>(tx[2 * w] << 8 | tx[2 * w + 1]) : 0;
      }
      hal::SpiTransfer t;
      t.mosi = mosi.data();
      t.miso = miso.data();
      t.words = words;
      t.clock_hz = x[i].speed_hz != 0 ? x[i].speed_hz : speed_;
      t.hold_cs = words > 1;
      t.stall_us = i + 1 < n ? x[i].delay_usecs + 10u : 0u;
      if (dev.transfer(t) != hal::Status::kOk) return fail(EIO);
      auto* rx = reinterpret_cast<uint8_t*>(static_cast<uintptr_t>(x[i].rx_buf));
      for (size_t w = 0; rx != nullptr && w < words; ++w) {
        rx[2 * w] = static_cast<uint8_t>(miso[w] >> 8);
        rx[2 * w + 1] = static_cast<uint8_t>(miso[w] & 0xFF);
      }
      total += static_cast<int>(x[i].len);
    }
    return total;
  }

  fw_host::SimBoard& board_;
  std::map<int, int> fds_;
  int next_fd_ = 20;
  uint8_t mode_ = 0, bits_ = 8;
  uint32_t speed_ = 2'000'000;
  struct termios term_ {};
};

}  // namespace simk
