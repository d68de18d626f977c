#pragma once
// Digital lines: the data-ready input and the reset output of each IMU.
#include <cstdint>

#include "hal/status.hpp"

namespace hal {

class DataReadyInput {
 protected:
  // Not owned through this interface: a protected non-virtual destructor keeps
  // the MCU image free of deleting destructors (and so of operator delete).
  ~DataReadyInput() = default;

 public:
  /// Wait for the next rising edge, at most `timeout_us`. On kOk, `edge_ns`
  /// holds the edge's timestamp on the hal::Clock timebase. Edges that came
  /// and went before the call are not queued: this returns the next one.
  virtual Status wait_edge(uint32_t timeout_us, int64_t& edge_ns) = 0;
};

class OutputLine {
 protected:
  // Not owned through this interface: a protected non-virtual destructor keeps
  // the MCU image free of deleting destructors (and so of operator delete).
  ~OutputLine() = default;

 public:
  /// Drive the line: `active` true asserts it (the ADIS16448 RST is active
  /// low; the backend maps "active" to the electrical level).
  virtual Status set(bool active) = 0;
};

}  // namespace hal
