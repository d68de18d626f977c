#pragma once
// Replay of a recorded trace behind the HAL interfaces. Host-only.
//
// The driver runs against ReplayBus's devices, lines and clock exactly as it
// ran against the hardware. Every call is matched, strictly in recorded order
// across all devices and lines, against the next record; MISO, data-ready
// outcomes and statuses come from the recording. The first call that does not
// match returns hal::Status::kDiverged and leaves a Divergence report; from
// then on every call returns kDiverged (what the driver does next no longer
// corresponds to anything recorded). Past the last record every call returns
// kEndOfStream.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hal/clock.hpp"
#include "hal/gpio.hpp"
#include "hal/serial.hpp"
#include "hal/spi.hpp"
#include "hal/storage.hpp"
#include "hal/trace/format.hpp"

namespace hal::trace {

/// A HAL call, either as recorded (expected) or as the driver made it (got).
struct CallDescription {
  enum class Kind : uint8_t { kNone, kSpi, kDataReady, kOutput, kDepth, kSerialRead, kStorageRead };
  Kind kind = Kind::kNone;
  uint8_t index = 0;              ///< chip select or line
  std::vector<uint16_t> mosi;     ///< kSpi
  bool hold_cs = false;           ///< kSpi
  uint32_t clock_hz = 0;          ///< kSpi
  uint32_t stall_us = 0;          ///< kSpi
  uint32_t timeout_us = 0;        ///< kDataReady, kSerialRead
  bool active = false;            ///< kOutput
  int64_t sample_ns = 0;          ///< kDepth: the sample time asked about
  uint32_t cap = 0;               ///< kSerialRead: buffer size; kStorageRead: bytes asked for
  uint64_t offset = 0;            ///< kStorageRead: byte offset
};

struct Divergence {
  uint64_t record_index = 0;  ///< 0-based index of the record that did not match
  int64_t t_ns = 0;           ///< that record's time
  CallDescription expected;
  CallDescription got;
  /// "replay diverged at record 1234 (t=1.234567 s): expected cs0 mosi
  /// 3E00,0000… got cs0 mosi 5600". SPI timing fields (hold, clock, stall)
  /// and timeouts are shown only where they differ.
  std::string message() const;
};

struct ReplayOptions {
  /// Report a changed SCLK rate or stall as divergence (they change what the
  /// chip does: the ADIS16448 has limits on both).
  bool match_clock_and_stall = true;
  /// Report a changed data-ready timeout as divergence (a recorded timeout
  /// outcome only means something for the timeout that was asked for).
  bool match_timeouts = true;
  /// Replay a truncated trace (a recorder that lost power) up to the last
  /// whole record before the cut, which then reads as the end of the trace.
  /// Those records were never checked against the CRC (the footer is
  /// missing): salvage_warning() says so. A corrupt trace is still refused.
  bool salvage_truncated = false;
};

/// Longest step between the clock times of consecutive records (and from the
/// header's start_ns to the first): a live loop touches its bus every few
/// milliseconds, so a longer jump is a damaged time, which would make the
/// replayed clock leap (a false overrun of years). Record times never go
/// back. open() refuses a trace that breaks either, naming the record.
inline constexpr int64_t kMaxRecordGapNs = 60'000'000'000;

class ReplayBus {
 public:
  explicit ReplayBus(ReplayOptions options = {});
  ReplayBus(const ReplayBus&) = delete;
  ReplayBus& operator=(const ReplayBus&) = delete;

  /// Load a trace. The whole file is verified (CRC, record count) before the
  /// first record is replayed, then streamed again: memory stays constant
  /// however long the trace.
  bool open(const std::string& path, TraceError& err);
  bool open_memory(std::vector<uint8_t> bytes, TraceError& err);

  const TraceHeader& header() const { return reader_.header(); }

  hal::SpiDevice& device(uint8_t cs) { return devices_[cs]; }
  hal::DataReadyInput& data_ready(uint8_t line) { return data_ready_[line]; }
  hal::OutputLine& output_line(uint8_t line) { return outputs_[line]; }
  /// A serial port whose reads answer from the trace's serial-read records
  /// for `port` (format version 2: the surface link's input). Its writes are
  /// the replayed firmware's output: they go to set_serial_output's port when
  /// one is set (its `written` and status are returned), else they are
  /// accepted whole and dropped. set_direction is forwarded the same way.
  hal::SerialPort& serial_port(uint8_t port) { return serials_[port]; }
  void set_serial_output(uint8_t port, hal::SerialPort* out) { serials_[port].out = out; }
  /// One measured-depth query (firmware::DepthInput::md_at for the sample at
  /// `sample_ns`), matched against the next record like every HAL call: a
  /// depth record for the same sample time. kOk with `valid`/`md_m` as
  /// recorded, kDiverged when the next record is anything else.
  Status depth(int64_t sample_ns, bool& valid, double& md_m) noexcept;

  /// The probe's non-volatile storage as the recorded run read it (format
  /// version 3): each read is matched against the next record like every
  /// HAL call (a storage-read record with the same offset and length) and
  /// returns the recorded bytes and status. size() is the recorded storage's
  /// size (0 when the trace holds no storage read). Writes are the replayed
  /// firmware's output: accepted and dropped.
  hal::NvStorage& storage() { return storage_; }
  /// The first storage read the trace holds (found in the verification
  /// pass), so a replay can compare it with another calibration before the
  /// loop reaches it; empty when there is none (a version 1 or 2 trace).
  const std::optional<StorageReadRecord>& first_storage_read() const { return first_storage_read_; }
  uint64_t storage_read_records() const { return storage_reads_; }

  /// What the verification pass counted: a replay must serve the depth
  /// queries and serial reads a trace holds (else its records are left over
  /// and the next SPI call meets one of them).
  uint64_t depth_records() const { return depth_records_; }
  uint64_t serial_read_records(uint8_t port) const { return serial_reads_[port]; }
  /// Starts at the header's start_ns; jumps forward to each record's time
  /// (never backwards); delay_us advances it.
  hal::Clock& clock() { return clock_; }

  uint64_t record_count() const { return record_count_; }
  uint64_t records_consumed() const { return consumed_; }
  /// Every record was matched (a driver that stops early leaves records).
  bool finished() const { return consumed_ == record_count_ && !diverged(); }
  bool diverged() const { return divergence_.has_value(); }
  const std::optional<Divergence>& divergence() const { return divergence_; }
  /// Non-empty when a truncated trace was opened with salvage_truncated:
  /// "x.trc: truncated: ... (replaying the N records before it, not CRC-checked)".
  const std::string& salvage_warning() const { return salvage_warning_; }
  /// An SPI transfer asked for a record after the last one: a salvaged trace
  /// whose recorder lost power inside a tick (between one unit's burst and
  /// the other's). That tick is partial: the live run never had it.
  bool cut_inside_a_tick() const { return spi_past_end_; }
  /// Set when the file became unreadable between verification and replay.
  const std::optional<TraceError>& read_error() const { return read_error_; }

 private:
  class Device final : public hal::SpiDevice {
   public:
    Status transfer(const hal::SpiTransfer& t) override { return bus->spi(cs, t); }
    uint8_t chip_select() const override { return cs; }
    ReplayBus* bus = nullptr;
    uint8_t cs = 0;
  };
  class DataReady final : public hal::DataReadyInput {
   public:
    Status wait_edge(uint32_t timeout_us, int64_t& edge_ns) override { return bus->wait(line, timeout_us, edge_ns); }
    ReplayBus* bus = nullptr;
    uint8_t line = 0;
  };
  class Output final : public hal::OutputLine {
   public:
    Status set(bool active) override { return bus->set_line(line, active); }
    ReplayBus* bus = nullptr;
    uint8_t line = 0;
  };
  class Serial final : public hal::SerialPort {
   public:
    Status write(const uint8_t* data, size_t len, size_t& written) override {
      if (out != nullptr) return out->write(data, len, written);
      written = len;
      return Status::kOk;
    }
    Status read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) override {
      return bus->serial_read(port, data, cap, got, timeout_us);
    }
    Status set_direction(hal::SerialDirection dir) override {
      return out != nullptr ? out->set_direction(dir) : Status::kOk;
    }
    ReplayBus* bus = nullptr;
    hal::SerialPort* out = nullptr;
    uint8_t port = 0;
  };
  class Storage final : public hal::NvStorage {
   public:
    size_t size() const override { return bus->storage_bytes_; }
    Status read(size_t offset, uint8_t* data, size_t len) override { return bus->storage_read(offset, data, len); }
    Status write(size_t, const uint8_t*, size_t) override { return Status::kOk; }
    ReplayBus* bus = nullptr;
  };
  class ReplayClock final : public hal::Clock {
   public:
    int64_t now_ns() override { return now; }
    void delay_us(uint32_t us) override { now += static_cast<int64_t>(us) * 1000; }
    void advance_to(int64_t t) {
      if (t > now) now = t;
    }
    int64_t now = 0;
  };

  Status spi(uint8_t cs, const hal::SpiTransfer& t) noexcept;
  Status wait(uint8_t line, uint32_t timeout_us, int64_t& edge_ns) noexcept;
  Status set_line(uint8_t line, bool active) noexcept;
  Status serial_read(uint8_t port, uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) noexcept;
  Status storage_read(size_t offset, uint8_t* data, size_t len) noexcept;
  bool verify(TraceReader& reader, TraceError& err);
  /// kMaxRecordGapNs and monotonic times; `clock_ns` is the time so far.
  bool check_time(const TraceRecord& rec, uint64_t index, int64_t& clock_ns, TraceError& err) const;
  Status spi_assertion(uint8_t cs, const hal::SpiTransfer& t, size_t first, size_t words);
  /// The record the next call must match; nullptr past the end or on error
  /// (`blocked` then says what to return).
  const TraceRecord* peek(Status& blocked);
  void consume();
  Status diverge(const TraceRecord& expected, CallDescription got);
  void start();

  ReplayOptions options_;
  std::vector<uint8_t> bytes_;  ///< open_memory's trace (the reader points into it)
  std::string path_;
  TraceReader reader_;
  /// The record read but not yet consumed, when have_next_. Kept (not reset)
  /// between records so the reader reuses its vectors: no allocation per
  /// SPI transfer once the first long one is read.
  TraceRecord next_{};
  bool have_next_ = false;
  bool at_end_ = false;
  bool spi_past_end_ = false;
  uint64_t record_count_ = 0;
  uint64_t consumed_ = 0;
  std::optional<Divergence> divergence_;
  std::optional<TraceError> read_error_;
  ReplayClock clock_;
  std::array<Device, 256> devices_{};
  std::array<DataReady, 256> data_ready_{};
  std::array<Output, 256> outputs_{};
  std::array<Serial, 256> serials_{};
  uint64_t depth_records_ = 0;
  std::string salvage_warning_;
  std::array<uint64_t, 256> serial_reads_{};
  Storage storage_;
  uint64_t storage_reads_ = 0;
  size_t storage_bytes_ = 0;
  std::optional<StorageReadRecord> first_storage_read_;
};

}  // namespace hal::trace
