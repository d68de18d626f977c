// LinuxCanBus against the fake kernel (byte-exact frames, FD from the MTU,
// filters), and against the real kernel when it has SocketCAN and vcan0.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include "fake_sys.hpp"
#include "hal/linux/can.hpp"

using hal::linux_io::CanConfig;
using hal::linux_io::LinuxCanBus;

namespace {

void put_u32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
  // Native-endian (linux-hal.md §4 "Layouts"); the host is little-endian.
  for (int i = 0; i < 4; ++i) b[at + static_cast<size_t>(i)] = static_cast<uint8_t>(v >> (8 * i));
}

/// The 16-byte struct can_frame built by hand: id u32, len, pad, res0, len8_dlc, data[8].
std::vector<uint8_t> classic_bytes(uint32_t can_id, std::vector<uint8_t> data) {
  std::vector<uint8_t> b(16, 0);
  put_u32(b, 0, can_id);
  b[4] = static_cast<uint8_t>(data.size());
  for (size_t i = 0; i < data.size(); ++i) b[8 + i] = data[i];
  return b;
}

/// The 72-byte struct canfd_frame: id u32, len, flags, res0, res1, data[64].
std::vector<uint8_t> fd_bytes(uint32_t can_id, uint8_t flags, std::vector<uint8_t> data) {
  std::vector<uint8_t> b(72, 0);
  put_u32(b, 0, can_id);
  b[4] = static_cast<uint8_t>(data.size());
  b[5] = flags;
  for (size_t i = 0; i < data.size(); ++i) b[8 + i] = data[i];
  return b;
}

struct Rig {
  fake::Sys sys;
  std::unique_ptr<LinuxCanBus> bus;
  std::string err;
  CanConfig cfg;
  Rig() {
    sys.ifindex["can0"] = 3;
    cfg.interface = "can0";
  }
  bool open() {
    bus = LinuxCanBus::open(sys, cfg, err);
    return bus != nullptr;
  }
  const fake::Call* find(const std::string& name, unsigned long req = ~0ul) const {
    for (const auto& c : sys.calls)
      if (c.name == name && (req == ~0ul || c.request == req)) return &c;
    return nullptr;
  }
};

constexpr unsigned long opt(int level, int name) {
  return static_cast<unsigned long>(level) << 16 | static_cast<unsigned long>(name);
}

}  // namespace

TEST(LinuxCanFake, OpenOnAClassicInterface) {
  Rig r;
  ASSERT_TRUE(r.open()) << r.err;
  EXPECT_FALSE(r.bus->fd_capable());
  std::vector<std::string> names;
  for (const auto& c : r.sys.calls) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"socket", "if_nametoindex", "ioctl", "bind"}));
  const auto* s = r.find("socket");
  EXPECT_EQ(s->request, static_cast<unsigned long>(PF_CAN));
  EXPECT_EQ(s->bytes[0] & 0x0F, SOCK_RAW);
  EXPECT_EQ(s->bytes[1], CAN_RAW);
  EXPECT_EQ(r.find("ioctl")->request, static_cast<unsigned long>(SIOCGIFMTU));
  EXPECT_EQ(r.sys.bound.can_family, AF_CAN);
  EXPECT_EQ(r.sys.bound.can_ifindex, 3);
  EXPECT_EQ(r.find("setsockopt"), nullptr);  // no FD, no filters: socket defaults
  EXPECT_EQ(r.bus->description(), "can0 (classic CAN, no filters)");
}

TEST(LinuxCanFake, FdIsEnabledWhenTheMtuIsCanfdMtu) {
  Rig r;
  r.sys.if_mtu = CANFD_MTU;
  ASSERT_TRUE(r.open()) << r.err;
  EXPECT_TRUE(r.bus->fd_capable());
  const auto* c = r.find("setsockopt", opt(SOL_CAN_RAW, CAN_RAW_FD_FRAMES));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->bytes, (std::vector<uint8_t>{1, 0, 0, 0}));  // int 1
}

TEST(LinuxCanFake, FiltersAreWrittenByteExact) {
  Rig r;
  r.cfg.filters.push_back({0x100, 0x700, false, false});
  r.cfg.filters.push_back({0x18FF0000, 0x1FFF0000, true, false});
  r.cfg.filters.push_back({0x123, 0x7FF, false, true});
  ASSERT_TRUE(r.open()) << r.err;
  const auto* c = r.find("setsockopt", opt(SOL_CAN_RAW, CAN_RAW_FILTER));
  ASSERT_NE(c, nullptr);
  std::vector<uint8_t> want(24, 0);
  // can_id, can_mask per filter; EFF and RTR flags in every mask so 11- and
  // 29-bit ids are told apart and remote frames are kept out.
  put_u32(want, 0, 0x100);
  put_u32(want, 4, 0x700 | 0x80000000u | 0x40000000u);
  put_u32(want, 8, 0x18FF0000u | 0x80000000u);
  put_u32(want, 12, 0x1FFF0000u | 0x80000000u | 0x40000000u);
  put_u32(want, 16, 0x123 | 0x20000000u);  // CAN_INV_FILTER
  put_u32(want, 20, 0x7FF | 0x80000000u | 0x40000000u);
  EXPECT_EQ(c->bytes, want);
  EXPECT_EQ(r.bus->description(), "can0 (classic CAN, 3 filters)");
}

TEST(LinuxCanFake, ClassicFramesAreSentByteExact) {
  Rig r;
  ASSERT_TRUE(r.open()) << r.err;
  hal::CanFrame f;
  f.id = 0x123;
  f.len = 3;
  f.data[0] = 0x11;
  f.data[1] = 0x22;
  f.data[2] = 0x33;
  ASSERT_EQ(r.bus->send(f), hal::Status::kOk);
  f.id = 0x18FF1234;
  f.extended = true;
  f.len = 8;
  for (uint8_t i = 0; i < 8; ++i) f.data[i] = static_cast<uint8_t>(0xF0 + i);
  ASSERT_EQ(r.bus->send(f), hal::Status::kOk);
  ASSERT_EQ(r.sys.writes.size(), 2u);
  EXPECT_EQ(r.sys.writes[0], classic_bytes(0x123, {0x11, 0x22, 0x33}));
  EXPECT_EQ(r.sys.writes[1], classic_bytes(0x18FF1234u | 0x80000000u, {0xF0, 0xF1, 0xF2, 0xF3, 0xF4, 0xF5, 0xF6, 0xF7}));
}

TEST(LinuxCanFake, FdFramesAreSent72BytesWithFdfAndBrs) {
  Rig r;
  r.sys.if_mtu = CANFD_MTU;
  ASSERT_TRUE(r.open()) << r.err;
  hal::CanFrame f;
  f.id = 0x42;
  f.fd = true;
  f.len = 12;
  std::vector<uint8_t> data;
  for (uint8_t i = 0; i < 12; ++i) {
    f.data[i] = i;
    data.push_back(i);
  }
  ASSERT_EQ(r.bus->send(f), hal::Status::kOk);
  ASSERT_EQ(r.sys.writes.size(), 1u);
  EXPECT_EQ(r.sys.writes[0], fd_bytes(0x42, CANFD_FDF | CANFD_BRS, data));
}

TEST(LinuxCanFake, BadFramesAreRejectedBeforeTheSocket) {
  Rig r;
  ASSERT_TRUE(r.open()) << r.err;
  hal::CanFrame f;
  f.fd = true;
  f.len = 8;
  EXPECT_EQ(r.bus->send(f), hal::Status::kNotSupported);  // classic interface
  f.fd = false;
  f.len = 9;
  EXPECT_EQ(r.bus->send(f), hal::Status::kInvalidArgument);
  f.len = 1;
  f.id = 0x800;  // 12 bits, not extended
  EXPECT_EQ(r.bus->send(f), hal::Status::kInvalidArgument);
  EXPECT_TRUE(r.sys.writes.empty());

  Rig fd;
  fd.sys.if_mtu = CANFD_MTU;
  ASSERT_TRUE(fd.open());
  hal::CanFrame g;
  g.fd = true;
  g.len = 13;  // not a CAN FD length
  EXPECT_EQ(fd.bus->send(g), hal::Status::kInvalidArgument);
}

TEST(LinuxCanFake, ReceivesClassicAndFdFramesAndSkipsRtrAndErrorFrames) {
  Rig r;
  r.sys.if_mtu = CANFD_MTU;
  ASSERT_TRUE(r.open()) << r.err;
  r.sys.rx_packets.push_back(classic_bytes(0x7FF | 0x40000000u, {}));          // RTR: skipped
  r.sys.rx_packets.push_back(classic_bytes(0x00000004u | 0x20000000u, {0, 0})); // error frame: skipped
  r.sys.rx_packets.push_back(classic_bytes(0x321, {9, 8, 7}));
  std::vector<uint8_t> big(64);
  for (size_t i = 0; i < 64; ++i) big[i] = static_cast<uint8_t>(i * 3);
  r.sys.rx_packets.push_back(fd_bytes(0x1ABCDEF0u | 0x80000000u, CANFD_FDF | CANFD_BRS, big));

  hal::CanFrame f;
  ASSERT_EQ(r.bus->receive(f, 1000), hal::Status::kOk);
  EXPECT_EQ(f.id, 0x321u);
  EXPECT_FALSE(f.extended);
  EXPECT_FALSE(f.fd);
  EXPECT_EQ(f.len, 3);
  EXPECT_EQ(f.data[0], 9);
  EXPECT_EQ(f.data[2], 7);
  EXPECT_EQ(f.data[3], 0);
  EXPECT_EQ(r.bus->counters().skipped, 2u);

  ASSERT_EQ(r.bus->receive(f, 1000), hal::Status::kOk);
  EXPECT_EQ(f.id, 0x1ABCDEF0u);
  EXPECT_TRUE(f.extended);
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(f.len, 64);
  EXPECT_TRUE(std::equal(big.begin(), big.end(), f.data.begin()));

  EXPECT_EQ(r.bus->receive(f, 2500), hal::Status::kTimeout);
  // The timeout reached poll in nanoseconds, not rounded to milliseconds.
  const auto& last = r.sys.calls.back();
  EXPECT_EQ(last.name, "poll");
  EXPECT_LE(last.request, 2'500'000u);
  EXPECT_GT(last.request, 0u);
}

TEST(LinuxCanFake, NoSocketCanIsReportedClearly) {
  Rig r;
  r.sys.socket_errno = EAFNOSUPPORT;
  EXPECT_FALSE(r.open());
  EXPECT_EQ(r.err,
            "can0: socket(PF_CAN, SOCK_RAW, CAN_RAW): Address family not supported by protocol (this kernel has no "
            "SocketCAN: CONFIG_CAN / can-raw module missing)");
}

TEST(LinuxCanFake, MissingInterfaceIsReportedClearly) {
  Rig r;
  r.cfg.interface = "can7";
  EXPECT_FALSE(r.open());
  EXPECT_EQ(r.err, "can7: No such device");
  EXPECT_EQ(r.sys.closed.size(), 1u);
}

TEST(LinuxCanKernel, VcanRoundTripOrSkip) {
  const int s = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    const int e = errno;
    if (e == EAFNOSUPPORT) GTEST_SKIP() << "socket(PF_CAN) fails with EAFNOSUPPORT: this kernel has no SocketCAN";
    GTEST_SKIP() << "socket(PF_CAN) fails: " << hal::linux_io::errno_text(e);
  }
  ::close(s);
  if (::if_nametoindex("vcan0") == 0)
    GTEST_SKIP() << "SocketCAN present but no vcan0 (ip link add dev vcan0 type vcan; ip link set up vcan0)";
  CanConfig cfg;
  cfg.interface = "vcan0";
  std::string err;
  auto tx = LinuxCanBus::open(hal::linux_io::Sys::real(), cfg, err);
  ASSERT_TRUE(tx) << err;
  auto rx = LinuxCanBus::open(hal::linux_io::Sys::real(), cfg, err);
  ASSERT_TRUE(rx) << err;
  hal::CanFrame f;
  f.id = 0x123;
  f.len = 2;
  f.data[0] = 0x11;
  f.data[1] = 0x22;
  ASSERT_EQ(tx->send(f), hal::Status::kOk);
  hal::CanFrame g;
  ASSERT_EQ(rx->receive(g, 1'000'000), hal::Status::kOk);
  EXPECT_EQ(g.id, 0x123u);
  EXPECT_EQ(g.len, 2);
  EXPECT_EQ(g.data[1], 0x22);
}
