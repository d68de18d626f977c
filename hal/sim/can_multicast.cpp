#include "hal/sim/can_multicast.hpp"

#include <arpa/inet.h>
#include <linux/can.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace hal::sim {

static_assert(sizeof(struct can_frame) == 16, "linux/can.h classic frame (linux-hal.md §4)");
static_assert(sizeof(struct canfd_frame) == 72, "linux/can.h FD frame");

namespace {

std::string errno_line(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

bool is_can_sim_spec(const std::string& spec) { return spec == "sim" || spec.rfind("sim:", 0) == 0; }

bool parse_can_sim_spec(const std::string& spec, CanMulticastAddress& out, std::string& err) {
  CanMulticastAddress a;
  if (spec == "sim") {
    out = a;
    return true;
  }
  const std::string bad = "CAN bus '" + spec + "': expected sim or sim:GROUP:PORT (e.g. sim:" +
                          kDefaultCanGroup + ":" + std::to_string(kDefaultCanPort) + ")";
  if (spec.rfind("sim:", 0) != 0) {
    err = bad;
    return false;
  }
  const std::string rest = spec.substr(4);
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= rest.size()) {
    err = bad;
    return false;
  }
  a.group = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1);
  char* end = nullptr;
  errno = 0;
  const unsigned long p = std::strtoul(port.c_str(), &end, 10);
  if (errno != 0 || end == port.c_str() || *end != '\0' || p == 0 || p > 65535 || port[0] == '-' ||
      port[0] == '+') {
    err = "CAN bus '" + spec + "': port must be 1..65535";
    return false;
  }
  a.port = static_cast<uint16_t>(p);
  in_addr g{};
  if (inet_pton(AF_INET, a.group.c_str(), &g) != 1 || !IN_MULTICAST(ntohl(g.s_addr))) {
    err = "CAN bus '" + spec + "': " + a.group + " is not an IPv4 multicast group (224.0.0.0/4)";
    return false;
  }
  out = a;
  return true;
}

std::unique_ptr<CanMulticastBus> CanMulticastBus::open(const CanMulticastAddress& a, std::string& err) {
  in_addr group{}, lo{};
  if (inet_pton(AF_INET, a.group.c_str(), &group) != 1 || !IN_MULTICAST(ntohl(group.s_addr))) {
    err = "CAN sim bus: " + a.group + " is not an IPv4 multicast group";
    return nullptr;
  }
  lo.s_addr = htonl(INADDR_LOOPBACK);
  const std::string where = "CAN sim bus " + a.group + ":" + std::to_string(a.port);

  const int rx = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (rx < 0) {
    err = where + ": " + errno_line("socket");
    return nullptr;
  }
  auto fail = [&](const char* what, int tx) -> std::unique_ptr<CanMulticastBus> {
    err = where + ": " + errno_line(what);
    ::close(rx);
    if (tx >= 0) ::close(tx);
    return nullptr;
  };
  const int one = 1;
  // Every process on the bus binds the same group and port.
  if (::setsockopt(rx, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) return fail("SO_REUSEADDR", -1);
  sockaddr_in bind_addr{};
  bind_addr.sin_family = AF_INET;
  bind_addr.sin_port = htons(a.port);
  bind_addr.sin_addr = group;  // bound to the group: other groups on this port stay out
  if (::bind(rx, reinterpret_cast<const sockaddr*>(&bind_addr), sizeof bind_addr) != 0) return fail("bind", -1);
  ip_mreq mreq{};
  mreq.imr_multiaddr = group;
  mreq.imr_interface = lo;
  if (::setsockopt(rx, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0)
    return fail("IP_ADD_MEMBERSHIP on 127.0.0.1", -1);

  const int tx = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (tx < 0) return fail("socket", -1);
  if (::setsockopt(tx, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo) != 0) return fail("IP_MULTICAST_IF", tx);
  const unsigned char loop = 1, ttl = 0;
  if (::setsockopt(tx, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0)
    return fail("IP_MULTICAST_LOOP", tx);
  if (::setsockopt(tx, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0) return fail("IP_MULTICAST_TTL", tx);
  // An explicit bind on 127.0.0.1 gives the send socket its own port now, so
  // our looped-back datagrams can be recognised from the first one.
  sockaddr_in tx_addr{};
  tx_addr.sin_family = AF_INET;
  tx_addr.sin_addr = lo;
  tx_addr.sin_port = 0;
  if (::bind(tx, reinterpret_cast<const sockaddr*>(&tx_addr), sizeof tx_addr) != 0) return fail("bind (send)", tx);
  socklen_t len = sizeof tx_addr;
  if (::getsockname(tx, reinterpret_cast<sockaddr*>(&tx_addr), &len) != 0) return fail("getsockname", tx);
  return std::unique_ptr<CanMulticastBus>(new CanMulticastBus(rx, tx, a, ntohs(tx_addr.sin_port)));
}

CanMulticastBus::~CanMulticastBus() {
  ::close(rx_fd_);
  ::close(tx_fd_);
}

std::string CanMulticastBus::description() const {
  return "sim:" + addr_.group + ":" + std::to_string(addr_.port);
}

hal::Status CanMulticastBus::send(const hal::CanFrame& f) {
  if (f.fd) return hal::Status::kNotSupported;
  if (f.len > CAN_MAX_DLEN) return hal::Status::kInvalidArgument;
  if (f.extended ? f.id > CAN_EFF_MASK : f.id > CAN_SFF_MASK) return hal::Status::kInvalidArgument;
  struct can_frame cf;
  std::memset(&cf, 0, sizeof cf);  // padding and reserved bytes are 0 on the wire
  cf.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0u);
  cf.len = f.len;
  std::memcpy(cf.data, f.data.data(), f.len);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(addr_.port);
  inet_pton(AF_INET, addr_.group.c_str(), &to.sin_addr);
  const ssize_t n = ::sendto(tx_fd_, &cf, sizeof cf, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  if (n != static_cast<ssize_t>(sizeof cf)) {
    ++counters_.errors;
    return hal::Status::kBusError;
  }
  ++counters_.sent;
  return hal::Status::kOk;
}

hal::Status CanMulticastBus::receive(hal::CanFrame& out, uint32_t timeout_us) {
  const int64_t deadline = mono_ns() + static_cast<int64_t>(timeout_us) * 1000;
  while (true) {
    union {
      struct can_frame c;
      struct canfd_frame fd;
      uint8_t raw[sizeof(struct canfd_frame) + 1];
    } buf;
    sockaddr_in from{};
    socklen_t from_len = sizeof from;
    const ssize_t n = ::recvfrom(rx_fd_, &buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &from_len);
    if (n < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        ++counters_.errors;
        return hal::Status::kIoError;
      }
      const int64_t left = deadline - mono_ns();
      if (left <= 0) return hal::Status::kTimeout;
      pollfd p{rx_fd_, POLLIN, 0};
      const timespec ts{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
      if (::ppoll(&p, 1, &ts, nullptr) < 0 && errno != EINTR) {
        ++counters_.errors;
        return hal::Status::kIoError;
      }
      continue;
    }
    if (from.sin_port == htons(tx_port_) && from.sin_addr.s_addr == htonl(INADDR_LOOPBACK)) {
      ++counters_.own_dropped;
      continue;
    }
    uint32_t id = 0;
    uint8_t len = 0;
    const uint8_t* data = nullptr;
    bool fd = false;
    if (n == static_cast<ssize_t>(sizeof(struct can_frame))) {
      id = buf.c.can_id;
      len = buf.c.len;
      data = buf.c.data;
      if (len > CAN_MAX_DLEN) len = CAN_MAX_DLEN;  // as the kernel: DLC 9..15 means 8 bytes
    } else if (n == static_cast<ssize_t>(sizeof(struct canfd_frame))) {
      id = buf.fd.can_id;
      len = buf.fd.len;
      data = buf.fd.data;
      fd = true;
      if (len > CANFD_MAX_DLEN) {
        ++counters_.skipped;
        continue;
      }
    } else {
      ++counters_.skipped;
      continue;
    }
    if ((id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) != 0) {
      ++counters_.skipped;
      continue;
    }
    out = hal::CanFrame{};
    out.extended = (id & CAN_EFF_FLAG) != 0;
    out.id = id & (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    out.len = len;
    out.fd = fd;
    std::memcpy(out.data.data(), data, len);
    ++counters_.received;
    return hal::Status::kOk;
  }
}

}  // namespace hal::sim
