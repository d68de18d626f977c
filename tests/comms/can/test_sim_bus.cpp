// hal/sim's multicast CAN bus: several members share frames, a member does
// not get its own frames back, the datagram is the exact struct can_frame,
// and anything else on the group is skipped. Each test uses its own port
// (ctest runs tests in parallel), derived from the process id.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <linux/can.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>

#include "hal/sim/can_multicast.hpp"

using hal::sim::CanMulticastAddress;
using hal::sim::CanMulticastBus;

namespace {

CanMulticastAddress unique_bus(int salt) {
  CanMulticastAddress a;
  a.group = "239.255.67.79";
  a.port = static_cast<uint16_t>(20000 + (getpid() * 7 + salt) % 20000);
  return a;
}

std::unique_ptr<CanMulticastBus> open_or_fail(const CanMulticastAddress& a) {
  std::string err;
  auto b = CanMulticastBus::open(a, err);
  EXPECT_NE(b, nullptr) << err;
  return b;
}

hal::CanFrame frame(uint32_t id, std::initializer_list<uint8_t> bytes, bool ext = false) {
  hal::CanFrame f;
  f.id = id;
  f.extended = ext;
  for (uint8_t b : bytes) f.data[f.len++] = b;
  return f;
}

// Send raw bytes to the group from a plain UDP socket (another "process").
void send_raw(const CanMulticastAddress& a, const void* data, size_t len) {
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(s, 0);
  in_addr lo{};
  lo.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::setsockopt(s, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo), 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(a.port);
  inet_pton(AF_INET, a.group.c_str(), &to.sin_addr);
  ASSERT_EQ(::sendto(s, data, len, 0, reinterpret_cast<sockaddr*>(&to), sizeof to), static_cast<ssize_t>(len));
  ::close(s);
}

}  // namespace

TEST(CanSimBus, SpecParsing) {
  CanMulticastAddress a;
  std::string err;
  ASSERT_TRUE(hal::sim::parse_can_sim_spec("sim", a, err));
  EXPECT_EQ(a.group, hal::sim::kDefaultCanGroup);
  EXPECT_EQ(a.port, hal::sim::kDefaultCanPort);
  ASSERT_TRUE(hal::sim::parse_can_sim_spec("sim:239.1.2.3:5000", a, err));
  EXPECT_EQ(a.group, "239.1.2.3");
  EXPECT_EQ(a.port, 5000);
  for (const char* bad : {"sim:", "sim:239.1.2.3", "sim:239.1.2.3:0", "sim:239.1.2.3:70000", "sim:10.0.0.1:5000",
                          "sim:239.1.2.3:-5", "sim:239.1.2.3:12ab", "vcan0"}) {
    EXPECT_FALSE(hal::sim::parse_can_sim_spec(bad, a, err)) << bad;
    EXPECT_FALSE(err.empty());
  }
  EXPECT_TRUE(hal::sim::is_can_sim_spec("sim:x"));
  EXPECT_FALSE(hal::sim::is_can_sim_spec("can0"));
}

TEST(CanSimBus, MembersShareFramesButNotTheirOwn) {
  const CanMulticastAddress a = unique_bus(1);
  auto x = open_or_fail(a), y = open_or_fail(a), z = open_or_fail(a);
  ASSERT_TRUE(x && y && z);
  const hal::CanFrame sent = frame(0x181, {1, 2, 3, 4, 5, 6, 7, 8});
  ASSERT_EQ(x->send(sent), hal::Status::kOk);
  for (auto* member : {y.get(), z.get()}) {
    hal::CanFrame got;
    ASSERT_EQ(member->receive(got, 500'000), hal::Status::kOk);
    EXPECT_EQ(got.id, 0x181u);
    EXPECT_EQ(got.len, 8);
    EXPECT_FALSE(got.extended);
    EXPECT_EQ(0, std::memcmp(got.data.data(), sent.data.data(), 8));
  }
  hal::CanFrame got;
  EXPECT_EQ(x->receive(got, 50'000), hal::Status::kTimeout) << "like SocketCAN: no own frames";
  EXPECT_EQ(x->counters().own_dropped, 1u);
  // 29-bit ids keep their flag.
  ASSERT_EQ(y->send(frame(0x1ABCDEF0, {0xAA}, true)), hal::Status::kOk);
  ASSERT_EQ(x->receive(got, 500'000), hal::Status::kOk);
  EXPECT_TRUE(got.extended);
  EXPECT_EQ(got.id, 0x1ABCDEF0u);
}

TEST(CanSimBus, TheDatagramIsTheLinuxCanFrame) {
  const CanMulticastAddress a = unique_bus(2);
  auto rx = open_or_fail(a);
  ASSERT_TRUE(rx);
  // What a SocketCAN program would write(): struct can_frame, 16 bytes.
  struct can_frame cf;
  std::memset(&cf, 0, sizeof cf);
  cf.can_id = 0x123;
  cf.len = 3;
  cf.data[0] = 0x11;
  cf.data[1] = 0x22;
  cf.data[2] = 0x33;
  send_raw(a, &cf, sizeof cf);
  hal::CanFrame got;
  ASSERT_EQ(rx->receive(got, 500'000), hal::Status::kOk);
  EXPECT_EQ(got.id, 0x123u);
  EXPECT_EQ(got.len, 3);
  EXPECT_EQ(got.data[2], 0x33);
  // The bus's own datagrams are that struct too: a second member reads one
  // as a plain UDP socket would.
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  const int one = 1;
  ::setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in bind_addr{};
  bind_addr.sin_family = AF_INET;
  bind_addr.sin_port = htons(a.port);
  inet_pton(AF_INET, a.group.c_str(), &bind_addr.sin_addr);
  ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&bind_addr), sizeof bind_addr), 0);
  ip_mreq mreq{};
  inet_pton(AF_INET, a.group.c_str(), &mreq.imr_multiaddr);
  mreq.imr_interface.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::setsockopt(s, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq), 0);
  timeval tv{0, 500'000};
  ::setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ASSERT_EQ(rx->send(frame(0x7FF, {0xDE, 0xAD})), hal::Status::kOk);
  uint8_t buf[100];
  const ssize_t n = ::recv(s, buf, sizeof buf, 0);
  ::close(s);
  ASSERT_EQ(n, 16);
  struct can_frame back;
  std::memcpy(&back, buf, sizeof back);
  EXPECT_EQ(back.can_id, 0x7FFu);
  EXPECT_EQ(back.len, 2);
  EXPECT_EQ(back.data[1], 0xAD);
  EXPECT_EQ(back.__pad, 0);
  EXPECT_EQ(back.__res0, 0);
}

TEST(CanSimBus, OddDatagramsErrorAndRemoteFramesAreSkipped) {
  const CanMulticastAddress a = unique_bus(3);
  auto rx = open_or_fail(a);
  ASSERT_TRUE(rx);
  const uint8_t junk[5] = {1, 2, 3, 4, 5};
  send_raw(a, junk, sizeof junk);
  struct can_frame rtr;
  std::memset(&rtr, 0, sizeof rtr);
  rtr.can_id = 0x100 | CAN_RTR_FLAG;
  send_raw(a, &rtr, sizeof rtr);
  struct can_frame err;
  std::memset(&err, 0, sizeof err);
  err.can_id = CAN_ERR_FLAG | 0x4;
  send_raw(a, &err, sizeof err);
  struct canfd_frame fd;
  std::memset(&fd, 0, sizeof fd);
  fd.can_id = 0x222;
  fd.len = 12;
  fd.data[11] = 0x5A;
  send_raw(a, &fd, sizeof fd);
  hal::CanFrame got;
  ASSERT_EQ(rx->receive(got, 500'000), hal::Status::kOk) << "the FD frame after three skipped datagrams";
  EXPECT_TRUE(got.fd);
  EXPECT_EQ(got.id, 0x222u);
  EXPECT_EQ(got.len, 12);
  EXPECT_EQ(got.data[11], 0x5A);
  EXPECT_EQ(rx->counters().skipped, 3u);
  // Sending what a classic bus cannot carry is refused.
  hal::CanFrame f = frame(0x800, {});
  EXPECT_EQ(rx->send(f), hal::Status::kInvalidArgument);
  f = frame(0x100, {});
  f.len = 9;
  EXPECT_EQ(rx->send(f), hal::Status::kInvalidArgument);
  f.len = 8;
  f.fd = true;
  EXPECT_EQ(rx->send(f), hal::Status::kNotSupported);
}

TEST(CanSimBus, ReceiveTimesOutOnTime) {
  auto rx = open_or_fail(unique_bus(4));
  ASSERT_TRUE(rx);
  hal::CanFrame got;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(rx->receive(got, 30'000), hal::Status::kTimeout);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(ms, 29.0);
  EXPECT_LT(ms, 500.0);
  EXPECT_EQ(rx->receive(got, 0), hal::Status::kTimeout) << "0: just look";
}
