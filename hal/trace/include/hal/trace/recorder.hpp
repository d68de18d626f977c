#pragma once
// Recording decorators: wrap the real (or simulated) HAL objects, forward
// every call unchanged and write what happened to a trace. Host-only.
//
// A transfer without hold_cs of N words is N chip-select assertions; the
// decorator forwards it word by word so that each assertion is recorded with
// the clock reading from just before it, i.e. its true start time.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "hal/clock.hpp"
#include "hal/gpio.hpp"
#include "hal/serial.hpp"
#include "hal/spi.hpp"
#include "hal/storage.hpp"
#include "hal/trace/format.hpp"

namespace hal::trace {

/// Owns the trace writer; the decorators share one recorder so that records
/// from all devices and lines land in one file in the order they happened.
/// Thread-safe: decorators may be called from different threads.
class TraceRecorder {
 public:
  explicit TraceRecorder(hal::Clock& clock) : clock_(clock) {}

  /// Start a trace at `path`. `header.start_ns` is filled from the clock and
  /// `created_unix_s` from the wall clock when left at 0.
  bool open(const std::string& path, TraceHeader header, TraceError& err);
  /// Same, to any sink (tests inject failing sinks, memory sinks; the host
  /// writes through a temporary that is renamed when the trace closes);
  /// `name` is what errors call it.
  bool open(std::unique_ptr<ByteSink> sink, TraceHeader header, TraceError& err, const std::string& name = {});
  bool is_open() const;
  /// Finish the file (footer). False if any record was lost; `err` says how
  /// many. Recording after close counts records as dropped.
  bool close(TraceError& err);
  void flush();

  hal::Clock& clock() { return clock_; }
  /// Counters for the health report: never reset, safe to call any time.
  WriteStats stats() const;

  // What the decorators call. Never throw: a record that cannot be built
  // (out of memory) is counted as dropped, the bus call itself is unaffected.
  void record(const TraceRecord& r) noexcept;
  void record_spi(int64_t t_ns, uint8_t cs, const hal::SpiTransfer& t, size_t first, size_t words,
                  Status status) noexcept;
  /// A record a decorator could not build (out of memory): counted as dropped.
  void record_lost() noexcept { ++lost_unbuilt_; }

 private:
  hal::Clock& clock_;
  mutable std::mutex mu_;
  TraceWriter writer_;
  std::atomic<uint64_t> lost_unbuilt_{0};  ///< records that failed before reaching the writer
};

/// What every decorator holds: the object it wraps, the recorder, and the
/// index replay will ask for (a line's or a port's; 0 where there is one).
template <class Interface>
class RecordingDecorator : public Interface {
 public:
  RecordingDecorator(Interface& inner, TraceRecorder& rec) : inner_(inner), rec_(rec) {}
  RecordingDecorator(Interface& inner, uint8_t index, TraceRecorder& rec)
      : inner_(inner), rec_(rec), index_(index) {}

 protected:
  ~RecordingDecorator() = default;
  Interface& inner_;
  TraceRecorder& rec_;
  uint8_t index_ = 0;
};

class RecordingSpiDevice final : public RecordingDecorator<hal::SpiDevice> {
 public:
  using RecordingDecorator::RecordingDecorator;
  /// Forwards `t` (word by word without hold_cs). A malformed transfer (no
  /// words, null buffers) is refused with kInvalidArgument before it reaches
  /// the bus: a record cannot describe it, and replay refuses it the same way.
  /// A word that fails ends the transfer: the failing assertion is recorded
  /// with its status and the later words are not sent.
  Status transfer(const hal::SpiTransfer& t) override;
  uint8_t chip_select() const override { return inner_.chip_select(); }
};

/// Index: the line (0 = IMU A's DIO1, 1 = IMU B's).
class RecordingDataReady final : public RecordingDecorator<hal::DataReadyInput> {
 public:
  using RecordingDecorator::RecordingDecorator;
  Status wait_edge(uint32_t timeout_us, int64_t& edge_ns) override;
};

/// Index: the line (0 = IMU A's RST, 1 = IMU B's).
class RecordingOutputLine final : public RecordingDecorator<hal::OutputLine> {
 public:
  using RecordingDecorator::RecordingDecorator;
  Status set(bool active) override;
};

/// The surface link's serial port: every read is recorded (time, buffer
/// size, timeout, status and the bytes it returned, also an empty one, so a
/// replay meets the reads in the same order as the SPI traffic). Writes and
/// direction changes are forwarded only: they are the firmware's output.
/// Index: the port (0 = the RS485/TTL surface link).
class RecordingSerialPort final : public RecordingDecorator<hal::SerialPort> {
 public:
  using RecordingDecorator::RecordingDecorator;
  Status write(const uint8_t* data, size_t len, size_t& written) override { return inner_.write(data, len, written); }
  /// A read asking for more than kMaxSerialReadBytes is cut to that (a record
  /// cannot hold more, and the link asks for 64).
  Status read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) override;
  Status set_direction(hal::SerialDirection dir) override { return inner_.set_direction(dir); }
};

/// The probe's non-volatile storage: every read is recorded (the storage's
/// size, offset, length, status and the bytes returned), so a replay loads
/// the calibration the live run loaded. Writes are forwarded only: they are
/// the firmware's output, which the replay produces again.
class RecordingNvStorage final : public RecordingDecorator<hal::NvStorage> {
 public:
  using RecordingDecorator::RecordingDecorator;
  size_t size() const override { return inner_.size(); }
  /// A read a record cannot describe (offset past 4 GiB, more than
  /// kMaxStorageReadBytes, null buffer) is refused with kInvalidArgument
  /// before it reaches the storage; replay refuses it the same way.
  Status read(size_t offset, uint8_t* data, size_t len) override;
  Status write(size_t offset, const uint8_t* data, size_t len) override { return inner_.write(offset, data, len); }
};

}  // namespace hal::trace
