#pragma once
// hal::CanBus over SocketCAN raw sockets (linux-hal.md §4).
//
// socket(PF_CAN, SOCK_RAW, CAN_RAW) → if_nametoindex → bind. CAN FD is used
// when the interface's MTU says so (SIOCGIFMTU == CANFD_MTU, 72): then
// CAN_RAW_FD_FRAMES is enabled and read() returns 16- or 72-byte frames,
// dispatched on the length. On a classic interface FD frames are
// kNotSupported. Filters go to CAN_RAW_FILTER (kernel rule: rx_id & mask ==
// can_id & mask; none configured = receive everything, the socket default).
// Error and RTR frames are not hal::CanFrames: they are counted and skipped.
// On a kernel without CAN (this machine) socket() fails with EAFNOSUPPORT
// and open() says so in one line.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hal/can.hpp"
#include "hal/linux/sys.hpp"

namespace hal::linux_io {

struct CanFilterSpec {
  uint32_t id = 0;
  uint32_t mask = 0;
  bool extended = false;  ///< match 29-bit ids (sets CAN_EFF_FLAG in id and mask)
  bool invert = false;    ///< CAN_INV_FILTER
};

struct CanConfig {
  std::string interface;               ///< "can0", "vcan0"
  std::vector<CanFilterSpec> filters;  ///< empty: receive everything
  bool fd_bitrate_switch = true;       ///< CANFD_BRS on FD frames sent
};

struct CanCounters {
  uint32_t sent = 0;
  uint32_t received = 0;
  uint32_t tx_dropped = 0;      ///< socket queue full (ENOBUFS/EAGAIN)
  uint32_t skipped = 0;         ///< error/RTR frames and odd lengths not delivered
  uint32_t errors = 0;
};

class LinuxCanBus final : public hal::CanBus {
 public:
  static std::unique_ptr<LinuxCanBus> open(Sys& sys, const CanConfig& cfg, std::string& err);
  ~LinuxCanBus() = default;

  hal::Status send(const hal::CanFrame& frame) override;
  hal::Status receive(hal::CanFrame& frame, uint32_t timeout_us) override;
  bool fd_capable() const override { return fd_; }

  int last_errno() const { return last_errno_; }
  const CanCounters& counters() const { return counters_; }
  /// "can0 (CAN FD, 2 filters)" for the start-up log.
  std::string description() const;

 private:
  LinuxCanBus(Sys& sys, const CanConfig& cfg, Fd fd, bool fd_mode)
      : sys_(sys), cfg_(cfg), fd_sock_(std::move(fd)), fd_(fd_mode) {}

  Sys& sys_;
  CanConfig cfg_;
  Fd fd_sock_;
  bool fd_;
  int last_errno_ = 0;
  CanCounters counters_{};
};

}  // namespace hal::linux_io
