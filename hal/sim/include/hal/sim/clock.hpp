#pragma once
// Deterministic simulated clock: time moves only when someone waits.
#include <cstdint>

#include "hal/clock.hpp"

namespace hal::sim {

class SimClock final : public hal::Clock {
 public:
  explicit SimClock(int64_t start_ns = 0) : now_ns_(start_ns) {}
  int64_t now_ns() override { return now_ns_; }
  void delay_us(uint32_t us) override { now_ns_ += static_cast<int64_t>(us) * 1000; }
  /// Move time forward to `t_ns` (never backwards).
  void advance_to(int64_t t_ns) {
    if (t_ns > now_ns_) now_ns_ = t_ns;
  }
  void advance_ns(int64_t dt_ns) {
    if (dt_ns > 0) now_ns_ += dt_ns;
  }

 private:
  int64_t now_ns_;
};

}  // namespace hal::sim
