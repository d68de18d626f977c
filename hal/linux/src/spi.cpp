#include "hal/linux/spi.hpp"

#include <fcntl.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace hal::linux_io {

namespace {

constexpr uint32_t kDefaultBufsiz = 4096;  // spidev's default (linux-hal.md §1)
constexpr const char* kBufsizPath = "/sys/module/spidev/parameters/bufsiz";

uint32_t read_bufsiz(Sys& sys) {
  const int fd = sys.open(kBufsizPath, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return kDefaultBufsiz;
  char buf[32] = {};
  const ssize_t n = sys.read(fd, buf, sizeof buf - 1);
  sys.close(fd);
  if (n <= 0) return kDefaultBufsiz;
  uint32_t v = 0;
  for (ssize_t i = 0; i < n && buf[i] >= '0' && buf[i] <= '9'; ++i) v = v * 10 + static_cast<uint32_t>(buf[i] - '0');
  return v >= 2 ? v : kDefaultBufsiz;
}

std::string ioctl_fail(const std::string& path, const char* what, int e) {
  return path + ": " + what + ": " + errno_text(e);
}

}  // namespace

std::unique_ptr<LinuxSpiDevice> LinuxSpiDevice::open(Sys& sys, hal::Clock& clock, const SpiConfig& cfg,
                                                     std::string& err) {
  const int raw = sys.open(cfg.path.c_str(), O_RDWR | O_CLOEXEC);
  if (raw < 0) {
    err = cfg.path + ": " + errno_text(errno);
    return nullptr;
  }
  Fd fd(sys, raw);

  // Mode 3 (CPOL=1, CPHA=1), MSB first, 8-bit words; write, then read back:
  // a controller or DT overlay that cannot do it must fail here, not corrupt
  // every frame later (linux-hal.md §1 "Setup").
  uint8_t mode = SPI_MODE_3;
  if (sys.ioctl(fd.get(), SPI_IOC_WR_MODE, &mode) < 0) {
    err = ioctl_fail(cfg.path, "SPI_IOC_WR_MODE", errno);
    return nullptr;
  }
  uint8_t mode_rb = 0;
  if (sys.ioctl(fd.get(), SPI_IOC_RD_MODE, &mode_rb) < 0) {
    err = ioctl_fail(cfg.path, "SPI_IOC_RD_MODE", errno);
    return nullptr;
  }
  if (mode_rb != SPI_MODE_3) {
    char buf[96];
    std::snprintf(buf, sizeof buf, ": SPI mode read back 0x%02X, wanted 0x%02X (SPI_MODE_3)", mode_rb,
                  static_cast<unsigned>(SPI_MODE_3));
    err = cfg.path + buf;
    return nullptr;
  }
  uint8_t bits = 8;
  if (sys.ioctl(fd.get(), SPI_IOC_WR_BITS_PER_WORD, &bits) < 0) {
    err = ioctl_fail(cfg.path, "SPI_IOC_WR_BITS_PER_WORD", errno);
    return nullptr;
  }
  uint8_t bits_rb = 0;
  if (sys.ioctl(fd.get(), SPI_IOC_RD_BITS_PER_WORD, &bits_rb) < 0) {
    err = ioctl_fail(cfg.path, "SPI_IOC_RD_BITS_PER_WORD", errno);
    return nullptr;
  }
  if (bits_rb != 8) {
    err = cfg.path + ": bits per word read back " + std::to_string(bits_rb) + ", wanted 8";
    return nullptr;
  }
  uint32_t speed = cfg.max_speed_hz;
  if (sys.ioctl(fd.get(), SPI_IOC_WR_MAX_SPEED_HZ, &speed) < 0) {
    err = ioctl_fail(cfg.path, "SPI_IOC_WR_MAX_SPEED_HZ", errno);
    return nullptr;
  }
  uint32_t speed_rb = 0;
  if (sys.ioctl(fd.get(), SPI_IOC_RD_MAX_SPEED_HZ, &speed_rb) < 0) {
    err = ioctl_fail(cfg.path, "SPI_IOC_RD_MAX_SPEED_HZ", errno);
    return nullptr;
  }
  if (speed_rb != cfg.max_speed_hz) {
    err = cfg.path + ": max speed read back " + std::to_string(speed_rb) + " Hz, wanted " +
          std::to_string(cfg.max_speed_hz) + " Hz";
    return nullptr;
  }
  const uint32_t bufsiz = cfg.bufsiz != 0 ? cfg.bufsiz : read_bufsiz(sys);
  return std::unique_ptr<LinuxSpiDevice>(new LinuxSpiDevice(sys, clock, cfg, std::move(fd), bufsiz));
}

LinuxSpiDevice::LinuxSpiDevice(Sys& sys, hal::Clock& clock, const SpiConfig& cfg, Fd fd, uint32_t bufsiz)
    : sys_(sys), clock_(clock), cfg_(cfg), fd_(std::move(fd)), bufsiz_(bufsiz) {
  const size_t max_words = std::min<size_t>(bufsiz_ / 2, kMaxTransfersPerMessage);
  xfers_.resize(max_words);
  tx_.resize(bufsiz_);
  rx_.resize(bufsiz_);
}

void LinuxSpiDevice::wait_stall() {
  if (!have_last_) return;
  const int64_t now = clock_.now_ns();
  if (now >= next_start_ns_) return;
  const int64_t wait_ns = next_start_ns_ - now;
  clock_.delay_us(static_cast<uint32_t>((wait_ns + 999) / 1000));
}

bool LinuxSpiDevice::message(size_t n_xfers, size_t bytes, uint32_t stall_us) {
  wait_stall();
  const int rc = sys_.ioctl(fd_.get(), SPI_IOC_MESSAGE(n_xfers), xfers_.data());
  const int e = errno;
  // The stall runs from the moment CS is known to be high again: the ioctl
  // has returned, so spi_sync finished and deasserted CS.
  next_start_ns_ = clock_.now_ns() + static_cast<int64_t>(stall_us) * 1000;
  have_last_ = true;
  ++counters_.ioctls;
  if (rc < 0 || static_cast<size_t>(rc) != bytes) {
    ++counters_.errors;
    last_errno_ = rc < 0 ? e : EIO;
    last_error_ = cfg_.path + ": SPI_IOC_MESSAGE(" + std::to_string(n_xfers) + "): " +
                  (rc < 0 ? errno_text(e) : "short transfer (" + std::to_string(rc) + " of " +
                                                std::to_string(bytes) + " bytes)");
    return false;
  }
  return true;
}

hal::Status LinuxSpiDevice::transfer(const hal::SpiTransfer& t) {
  // The error path builds std::strings: nothing may escape a hal:: call.
  try {
    return transfer_impl(t);
  } catch (...) {
    last_errno_ = ENOMEM;
    return hal::Status::kBusError;
  }
}

hal::Status LinuxSpiDevice::transfer_impl(const hal::SpiTransfer& t) {
  if (t.words == 0) return hal::Status::kOk;
  const uint32_t speed = (t.clock_hz == 0 || t.clock_hz > cfg_.max_speed_hz) ? cfg_.max_speed_hz : t.clock_hz;
  // delay_usecs is 16 bits wide.
  const uint16_t delay = static_cast<uint16_t>(std::min<uint32_t>(t.stall_us, 0xFFFF));

  if (t.hold_cs) {
    const size_t bytes = t.words * 2;
    if (bytes > bufsiz_) {
      last_errno_ = EMSGSIZE;
      last_error_ = cfg_.path + ": burst of " + std::to_string(bytes) + " bytes exceeds spidev bufsiz " +
                    std::to_string(bufsiz_) + " and cannot be split without dropping CS";
      return hal::Status::kInvalidArgument;
    }
    for (size_t i = 0; i < t.words; ++i) {
      const uint16_t w = t.mosi != nullptr ? t.mosi[i] : 0;
      tx_[2 * i] = static_cast<uint8_t>(w >> 8);
      tx_[2 * i + 1] = static_cast<uint8_t>(w & 0xFF);
    }
    spi_ioc_transfer& x = xfers_[0];
    std::memset(&x, 0, sizeof x);
    x.tx_buf = reinterpret_cast<uintptr_t>(tx_.data());
    x.rx_buf = reinterpret_cast<uintptr_t>(rx_.data());
    x.len = static_cast<uint32_t>(bytes);
    x.speed_hz = speed;
    x.bits_per_word = 8;
    x.cs_change = 0;
    x.delay_usecs = 0;
    if (!message(1, bytes, t.stall_us)) return hal::Status::kBusError;
    if (t.miso != nullptr) {
      for (size_t i = 0; i < t.words; ++i)
        t.miso[i] = static_cast<uint16_t>((rx_[2 * i] << 8) | rx_[2 * i + 1]);
    }
  } else {
    const size_t per_msg = xfers_.size();
    for (size_t base = 0; base < t.words; base += per_msg) {
      const size_t n = std::min(per_msg, t.words - base);
      std::memset(xfers_.data(), 0, n * sizeof(spi_ioc_transfer));
      for (size_t i = 0; i < n; ++i) {
        const uint16_t w = t.mosi != nullptr ? t.mosi[base + i] : 0;
        tx_[2 * i] = static_cast<uint8_t>(w >> 8);
        tx_[2 * i + 1] = static_cast<uint8_t>(w & 0xFF);
        spi_ioc_transfer& x = xfers_[i];
        x.tx_buf = reinterpret_cast<uintptr_t>(tx_.data() + 2 * i);
        x.rx_buf = reinterpret_cast<uintptr_t>(rx_.data() + 2 * i);
        x.len = 2;
        x.speed_hz = speed;
        x.bits_per_word = 8;
        const bool last = i + 1 == n;
        x.cs_change = last ? 0 : 1;
        x.delay_usecs = last ? 0 : delay;
      }
      if (!message(n, 2 * n, t.stall_us)) return hal::Status::kBusError;
      if (t.miso != nullptr) {
        for (size_t i = 0; i < n; ++i)
          t.miso[base + i] = static_cast<uint16_t>((rx_[2 * i] << 8) | rx_[2 * i + 1]);
      }
    }
  }
  ++counters_.transfers;
  last_errno_ = 0;
  return hal::Status::kOk;
}

}  // namespace hal::linux_io
