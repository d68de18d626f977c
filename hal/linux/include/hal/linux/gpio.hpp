#pragma once
// Data-ready input and reset output over the GPIO seam (gpio_chip.hpp,
// libgpiod v1 underneath: linux-hal.md §2). wait_edge() returns the NEXT
// rising edge after the call (edges queued before it are drained and counted
// as stale) with the kernel's timestamp, which is replaced by the read time
// and counted when it is clearly not on CLOCK_MONOTONIC (a kernel before
// 5.7). Consecutive edges more than 1.5 periods apart count the periods in
// between as missed (the v1 queue drops the newest event on overflow). The
// details and their reasons: hal/linux/README.md "Decisions", Data-ready.
#include <cstdint>
#include <memory>
#include <string>

#include "hal/clock.hpp"
#include "hal/gpio.hpp"
#include "hal/linux/gpio_chip.hpp"

namespace hal::linux_io {

struct DataReadyCounters {
  uint32_t edges = 0;               ///< edges returned by wait_edge
  uint32_t stale_edges = 0;         ///< edges that arrived before the call (drained, discarded)
  uint32_t missed_edges = 0;        ///< edges inferred lost from timestamp gaps
  uint32_t queue_full = 0;          ///< a drain found the kernel queue full (newer edges were dropped)
  uint32_t timeouts = 0;
  uint32_t timestamp_fallbacks = 0; ///< kernel timestamp not on CLOCK_MONOTONIC: read time used
  uint32_t errors = 0;
};

class LinuxDataReady final : public hal::DataReadyInput {
 public:
  /// The v1 lineevent kfifo depth (drivers/gpio/gpiolib-cdev.c, v1 ABI).
  static constexpr unsigned kKernelQueueDepth = 16;
  /// 1/204.8 Hz, as firmware::kPeriodNs (hal must not include firmware).
  static constexpr int64_t kDefaultPeriodNs = 4'882'813;

  /// `nominal_period_ns` 0 disables gap counting.
  LinuxDataReady(std::unique_ptr<GpioEventLine> line, hal::Clock& clock, std::string name,
                 int64_t nominal_period_ns = kDefaultPeriodNs);
  ~LinuxDataReady() = default;

  hal::Status wait_edge(uint32_t timeout_us, int64_t& edge_ns) override;

  const DataReadyCounters& counters() const { return counters_; }
  int last_errno() const { return last_errno_; }
  const std::string& name() const { return name_; }

 private:
  bool drain();
  void account(int64_t ts_ns);
  int64_t checked_ts(int64_t ts_ns);

  std::unique_ptr<GpioEventLine> line_;
  hal::Clock& clock_;
  std::string name_;
  int64_t period_ns_;
  int64_t last_ts_ = 0;
  bool have_last_ = false;
  DataReadyCounters counters_{};
  int last_errno_ = 0;
};

/// An output line with active-low mapping (the ADIS16448 RST is active low,
/// adis16448.md §4): set(true) drives the line LOW.
class LinuxOutputLine final : public hal::OutputLine {
 public:
  LinuxOutputLine(std::unique_ptr<GpioOutputLine> line, bool active_low, std::string name)
      : line_(std::move(line)), active_low_(active_low), name_(std::move(name)) {}
  ~LinuxOutputLine() = default;

  hal::Status set(bool active) override;

  /// Electrical level for a logical state (what the request's initial value
  /// must be for "inactive": high for an active-low line).
  static int level(bool active, bool active_low) { return (active != active_low) ? 1 : 0; }
  int last_errno() const { return last_errno_; }
  bool active() const { return active_; }

 private:
  std::unique_ptr<GpioOutputLine> line_;
  bool active_low_;
  std::string name_;
  bool active_ = false;
  int last_errno_ = 0;
};

/// Opening helpers: nullptr with `err` = "gpiochip0 line 17: Device or
/// resource busy" on failure. The output is requested already inactive
/// (RST high), so opening the board never resets an IMU by accident.
std::unique_ptr<LinuxDataReady> open_data_ready(GpioChip& chip, const std::string& chip_name, unsigned offset,
                                                hal::Clock& clock, std::string& err,
                                                int64_t nominal_period_ns = LinuxDataReady::kDefaultPeriodNs);
std::unique_ptr<LinuxOutputLine> open_output_line(GpioChip& chip, const std::string& chip_name, unsigned offset,
                                                  const char* consumer, bool active_low, std::string& err);

}  // namespace hal::linux_io
