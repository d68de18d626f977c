#pragma once
// The GPIO seam. Every libgpiod call sits behind these three small classes,
// and only src/gpiod_v1.cpp includes <gpiod.h>: Debian 12 ships the v1 API
// (libgpiod 1.6), and a port to v2 (linux-hal.md §2 "v2 changes") replaces
// that one file. Tests fake these classes (gpio-mockup/gpio-sim are absent:
// §2 "Testing without hardware").
//
// Convention: like the Sys seam, failures return -1 / nullptr with errno set.
// Values are ELECTRICAL levels (0 low, 1 high); active-low mapping is done by
// the hal:: lines above this seam, where it can be tested.
#include <cstdint>
#include <memory>
#include <string>

namespace hal::linux_io {

/// One edge event as the kernel reported it.
struct GpioEdgeEvent {
  int64_t ts_ns = 0;   ///< kernel timestamp (CLOCK_MONOTONIC since Linux 5.7)
  bool rising = true;
};

/// A line requested for rising-edge events.
class GpioEventLine {
 public:
  virtual ~GpioEventLine() = default;
  /// 1 when at least one event is queued, 0 on timeout, -1 on error (errno).
  /// timeout_ns 0 polls without waiting.
  virtual int wait(int64_t timeout_ns) = 0;
  /// Read up to `max` queued events; call only after wait() returned 1
  /// (the v1 event fd is blocking). Returns the count, or -1 (errno).
  virtual int read(GpioEdgeEvent* out, unsigned max) = 0;
};

/// A line requested as an output.
class GpioOutputLine {
 public:
  virtual ~GpioOutputLine() = default;
  /// Drive the electrical level (0 or 1). 0, or -1 with errno.
  virtual int set_value(int value) = 0;
};

/// An open GPIO chip. Lines keep the chip alive (it closes after its last line).
class GpioChip {
 public:
  virtual ~GpioChip() = default;
  virtual std::unique_ptr<GpioEventLine> request_rising_edge(unsigned offset, const char* consumer) = 0;
  /// `initial` is the electrical level driven from the moment of the request.
  virtual std::unique_ptr<GpioOutputLine> request_output(unsigned offset, const char* consumer, int initial) = 0;
};

/// Opens chips by name, path, label or number ("gpiochip0", "/dev/gpiochip0").
class GpioProvider {
 public:
  virtual ~GpioProvider() = default;
  virtual std::shared_ptr<GpioChip> open_chip(const std::string& name) = 0;
};

/// libgpiod v1 (the only implementation touching gpiod.h).
GpioProvider& gpiod_v1_provider();

}  // namespace hal::linux_io
