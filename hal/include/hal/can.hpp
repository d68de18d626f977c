#pragma once
// CAN tool bus. The frame mirrors Linux's struct can_frame / canfd_frame
// fields so the Linux backend copies it without translation.
#include <array>
#include <cstdint>

#include "hal/status.hpp"

namespace hal {

struct CanFrame {
  uint32_t id = 0;        ///< 11-bit, or 29-bit when `extended`
  uint8_t len = 0;        ///< 0..8 classic, 0..64 FD
  bool extended = false;
  bool fd = false;
  std::array<uint8_t, 64> data{};
};

class CanBus {
 protected:
  // Not owned through this interface: a protected non-virtual destructor keeps
  // the MCU image free of deleting destructors (and so of operator delete).
  ~CanBus() = default;

 public:
  virtual Status send(const CanFrame& frame) = 0;
  virtual Status receive(CanFrame& frame, uint32_t timeout_us) = 0;
  virtual bool fd_capable() const = 0;
};

}  // namespace hal
