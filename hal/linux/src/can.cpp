#include "hal/linux/can.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace hal::linux_io {

namespace {

static_assert(sizeof(can_frame) == CAN_MTU && CAN_MTU == 16, "linux-hal.md §4: can_frame is 16 bytes");
static_assert(sizeof(canfd_frame) == CANFD_MTU && CANFD_MTU == 72, "linux-hal.md §4: canfd_frame is 72 bytes");

bool valid_fd_len(uint8_t len) {
  if (len <= 8) return true;
  switch (len) {
    case 12: case 16: case 20: case 24: case 32: case 48: case 64: return true;
    default: return false;
  }
}

int64_t mono_ns() {
  struct timespec ts {};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

std::unique_ptr<LinuxCanBus> LinuxCanBus::open(Sys& sys, const CanConfig& cfg, std::string& err) {
  const std::string& ifn = cfg.interface;
  if (ifn.empty() || ifn.size() >= IFNAMSIZ) {
    err = "CAN interface name '" + ifn + "' is empty or longer than " + std::to_string(IFNAMSIZ - 1);
    return nullptr;
  }
  const int raw = sys.socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW);
  if (raw < 0) {
    const int e = errno;
    err = ifn + ": socket(PF_CAN, SOCK_RAW, CAN_RAW): " + errno_text(e);
    if (e == EAFNOSUPPORT) err += " (this kernel has no SocketCAN: CONFIG_CAN / can-raw module missing)";
    return nullptr;
  }
  Fd fd(sys, raw);

  const unsigned index = sys.if_nametoindex(ifn.c_str());
  if (index == 0) {
    err = ifn + ": " + errno_text(errno);
    return nullptr;
  }
  // SIOCGIFMTU decides FD: send 72-byte frames only where the interface
  // reports 72 (§4 "CAN FD").
  struct ifreq ifr;
  std::memset(&ifr, 0, sizeof ifr);
  std::memcpy(ifr.ifr_name, ifn.c_str(), ifn.size());
  if (sys.ioctl(fd.get(), SIOCGIFMTU, &ifr) < 0) {
    err = ifn + ": SIOCGIFMTU: " + errno_text(errno);
    return nullptr;
  }
  const bool fd_mode = ifr.ifr_mtu == CANFD_MTU;
  if (fd_mode) {
    const int on = 1;
    if (sys.setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) {
      err = ifn + ": CAN_RAW_FD_FRAMES: " + errno_text(errno);
      return nullptr;
    }
  }
  if (!cfg.filters.empty()) {
    if (cfg.filters.size() > 512) {
      err = ifn + ": " + std::to_string(cfg.filters.size()) + " filters, the kernel takes at most 512";
      return nullptr;
    }
    std::vector<can_filter> f(cfg.filters.size());
    for (size_t i = 0; i < f.size(); ++i) {
      const CanFilterSpec& s = cfg.filters[i];
      const uint32_t id_mask = s.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
      f[i].can_id = (s.id & id_mask) | (s.extended ? CAN_EFF_FLAG : 0u) | (s.invert ? CAN_INV_FILTER : 0u);
      // EFF_FLAG in the mask makes the filter tell 11- from 29-bit ids apart;
      // RTR_FLAG in the mask keeps remote frames out.
      f[i].can_mask = (s.mask & id_mask) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    if (sys.setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_FILTER, f.data(),
                       static_cast<socklen_t>(f.size() * sizeof(can_filter))) < 0) {
      err = ifn + ": CAN_RAW_FILTER: " + errno_text(errno);
      return nullptr;
    }
  }
  struct sockaddr_can addr;
  std::memset(&addr, 0, sizeof addr);
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (sys.bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    err = ifn + ": bind: " + errno_text(errno);
    return nullptr;
  }
  return std::unique_ptr<LinuxCanBus>(new LinuxCanBus(sys, cfg, std::move(fd), fd_mode));
}

std::string LinuxCanBus::description() const {
  return cfg_.interface + (fd_ ? " (CAN FD" : " (classic CAN") + ", " +
         (cfg_.filters.empty() ? std::string("no filters") : std::to_string(cfg_.filters.size()) + " filters") + ")";
}

hal::Status LinuxCanBus::send(const hal::CanFrame& frame) {
  const uint32_t max_id = frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
  if (frame.id > max_id) return hal::Status::kInvalidArgument;
  if (frame.fd && !fd_) return hal::Status::kNotSupported;
  if (frame.fd ? !valid_fd_len(frame.len) : frame.len > CAN_MAX_DLEN) return hal::Status::kInvalidArgument;
  const canid_t id = frame.id | (frame.extended ? CAN_EFF_FLAG : 0u);

  canfd_frame buf;  // can_frame shares its layout (§4 "Layouts")
  std::memset(&buf, 0, sizeof buf);
  buf.can_id = id;
  buf.len = frame.len;
  std::memcpy(buf.data, frame.data.data(), frame.len);
  size_t size = CAN_MTU;
  if (frame.fd) {
    buf.flags = static_cast<uint8_t>(CANFD_FDF | (cfg_.fd_bitrate_switch ? CANFD_BRS : 0));
    size = CANFD_MTU;
  }
  for (;;) {
    const ssize_t n = sys_.write(fd_sock_.get(), &buf, size);
    if (n == static_cast<ssize_t>(size)) {
      ++counters_.sent;
      return hal::Status::kOk;
    }
    if (n < 0 && errno == EINTR) continue;
    last_errno_ = n < 0 ? errno : EIO;
    if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK)) {
      ++counters_.tx_dropped;  // the queue is full: the frame is not sent
    } else {
      ++counters_.errors;
    }
    return hal::Status::kBusError;
  }
}

hal::Status LinuxCanBus::receive(hal::CanFrame& frame, uint32_t timeout_us) {
  const int64_t deadline = mono_ns() + static_cast<int64_t>(timeout_us) * 1000;
  for (;;) {
    const int64_t left = deadline - mono_ns();
    struct pollfd p {};
    p.fd = fd_sock_.get();
    p.events = POLLIN;
    const int r = sys_.poll(&p, 1, left > 0 ? left : 0);
    if (r < 0) {
      if (errno == EINTR) continue;
      last_errno_ = errno;
      ++counters_.errors;
      return hal::Status::kIoError;
    }
    if (r == 0) return hal::Status::kTimeout;
    canfd_frame buf;
    std::memset(&buf, 0, sizeof buf);
    const ssize_t n = sys_.read(fd_sock_.get(), &buf, sizeof buf);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
        if (left <= 0) return hal::Status::kTimeout;
        continue;
      }
      last_errno_ = errno;
      ++counters_.errors;
      return hal::Status::kIoError;
    }
    const bool is_fd = n == CANFD_MTU;
    if ((n != CAN_MTU && !is_fd) || (buf.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) != 0 ||
        buf.len > (is_fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN)) {
      ++counters_.skipped;
      if (left <= 0) return hal::Status::kTimeout;
      continue;
    }
    frame = hal::CanFrame{};
    frame.extended = (buf.can_id & CAN_EFF_FLAG) != 0;
    frame.id = buf.can_id & (frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    frame.fd = is_fd;
    frame.len = buf.len;
    std::memcpy(frame.data.data(), buf.data, buf.len);
    ++counters_.received;
    return hal::Status::kOk;
  }
}

}  // namespace hal::linux_io
