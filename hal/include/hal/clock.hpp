#pragma once
// Monotonic clock. Time is signed nanoseconds on an arbitrary epoch: the sim
// backend starts before zero so that simulated sample time 0 lines up with the
// first row of a sample CSV (see hal/sim/README.md).
#include <cstdint>

namespace hal {

class Clock {
 protected:
  // Not owned through this interface: a protected non-virtual destructor keeps
  // the MCU image free of deleting destructors (and so of operator delete).
  ~Clock() = default;

 public:
  /// Monotonic time in nanoseconds.
  virtual int64_t now_ns() = 0;
  /// Wait at least `us` microseconds (busy wait, sleep or simulated advance).
  virtual void delay_us(uint32_t us) = 0;
};

}  // namespace hal
