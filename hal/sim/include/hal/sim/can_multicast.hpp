#pragma once
// A simulated CAN bus shared by several processes on one host: every frame
// is the exact bytes of Linux's `struct can_frame` (16 bytes, linux/can.h
// layout, native endian, as a SocketCAN read() returns it) sent as one UDP
// datagram to a multicast group on the loopback interface
// (shared/reference/linux-hal.md §4 "Without AF_CAN"). 72-byte datagrams
// (`struct canfd_frame`) are received as FD frames; this bus sends classic
// frames only (fd_capable() false), like a classic SocketCAN interface.
//
//   - Membership and IP_MULTICAST_IF on 127.0.0.1, IP_MULTICAST_LOOP = 1 and
//     TTL 0: nothing leaves the host; every member, this process included,
//     gets each datagram.
//   - Like SocketCAN (CAN_RAW_LOOPBACK on, CAN_RAW_RECV_OWN_MSGS off), a
//     member does not receive its own frames: they are recognised by the
//     sender's source port (a separate send socket) and dropped.
//   - Datagrams of any other size, and error/RTR frames, are counted
//     (`skipped`) and not delivered.
// Host only (sockets); the probe path sees hal::CanBus.
#include <cstdint>
#include <memory>
#include <string>

#include "hal/can.hpp"

namespace hal::sim {

/// Default group and port of `--can sim` / `--bus sim`: 239.255.67.78 is in
/// the administratively scoped (site-local) block, "C" = 67, "N" = 78.
inline constexpr const char* kDefaultCanGroup = "239.255.67.78";
inline constexpr uint16_t kDefaultCanPort = 42867;

struct CanMulticastAddress {
  std::string group = kDefaultCanGroup;
  uint16_t port = kDefaultCanPort;
};

/// "sim" (the default group and port) or "sim:GROUP:PORT". False with one
/// line in `err` for anything else, a group outside 224.0.0.0/4 or port 0.
bool parse_can_sim_spec(const std::string& spec, CanMulticastAddress& out, std::string& err);
/// True when `spec` names the simulated bus ("sim" or "sim:...").
bool is_can_sim_spec(const std::string& spec);

struct CanMulticastCounters {
  uint32_t sent = 0;
  uint32_t received = 0;
  uint32_t own_dropped = 0;  ///< our own frames looped back (not delivered)
  uint32_t skipped = 0;      ///< wrong size, error or RTR frames
  uint32_t errors = 0;       ///< sendto/recv failures
};

class CanMulticastBus final : public hal::CanBus {
 public:
  static std::unique_ptr<CanMulticastBus> open(const CanMulticastAddress& addr, std::string& err);
  ~CanMulticastBus();
  CanMulticastBus(const CanMulticastBus&) = delete;
  CanMulticastBus& operator=(const CanMulticastBus&) = delete;

  /// kInvalidArgument for len > 8 or an id out of range; kNotSupported for FD.
  hal::Status send(const hal::CanFrame& frame) override;
  /// Waits up to `timeout_us` (0: just look) for a frame from another member.
  hal::Status receive(hal::CanFrame& frame, uint32_t timeout_us) override;
  bool fd_capable() const override { return false; }

  const CanMulticastCounters& counters() const { return counters_; }
  /// "sim:239.255.67.78:42867" for logs and probe-can's interface column.
  std::string description() const;

 private:
  CanMulticastBus(int rx, int tx, const CanMulticastAddress& a, uint16_t tx_port)
      : rx_fd_(rx), tx_fd_(tx), addr_(a), tx_port_(tx_port) {}
  int rx_fd_;
  int tx_fd_;
  CanMulticastAddress addr_;
  uint16_t tx_port_;  ///< our send socket's port: datagrams from it are ours
  CanMulticastCounters counters_{};
};

}  // namespace hal::sim
