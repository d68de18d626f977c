// Data-ready line of a simulated ADIS16448 (the reset line is inline in lines.hpp).
#include "hal/sim/lines.hpp"

namespace hal::sim {

Status SimDataReady::wait_edge(uint32_t timeout_us, int64_t& edge_ns) {
  const int64_t now = clock_.now_ns();
  const int64_t timeout_ns = static_cast<int64_t>(timeout_us) * 1000;
  const int64_t t = chip_.next_data_ready_after(now);
  if (t == Adis16448Sim::kNoEdge) {
    if (chip_.exhausted()) return Status::kEndOfStream;
    clock_.advance_ns(timeout_ns);
    return Status::kTimeout;
  }
  if (t - now > timeout_ns) {
    clock_.advance_ns(timeout_ns);
    return Status::kTimeout;
  }
  clock_.advance_to(t);
  chip_.advance(t);  // the edge's sample is in the registers from now on
  edge_ns = t;
  return Status::kOk;
}

}  // namespace hal::sim
