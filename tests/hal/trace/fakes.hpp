#pragma once
// Small hand-written HAL fakes for the trace tests: a clock that moves only
// when told, an SPI device that logs every call and answers predictably, a
// scripted data-ready line and a logging output line.
#include <cstdint>
#include <deque>
#include <string>
#include <unistd.h>
#include <vector>

#include "hal/clock.hpp"
#include "hal/gpio.hpp"
#include "hal/spi.hpp"
#include "hal/trace/format.hpp"
#include "test_common/temp_dir.hpp"

namespace trace_test {

/// A trace sink into a vector (the recorder tests read back what was written).
class MemorySink final : public hal::trace::ByteSink {
 public:
  explicit MemorySink(std::vector<uint8_t>& out) : out_(out) {}
  bool write(const uint8_t* d, size_t n, std::string&) override {
    out_.insert(out_.end(), d, d + n);
    return true;
  }
  bool flush(std::string&) override { return true; }
  bool close(std::string&) override { return true; }

 private:
  std::vector<uint8_t>& out_;
};

class FakeClock final : public hal::Clock {
 public:
  explicit FakeClock(int64_t start_ns = 0) : now(start_ns) {}
  int64_t now_ns() override { return now; }
  void delay_us(uint32_t us) override { now += int64_t{us} * 1000; }
  int64_t now;
};

/// Each word costs `ns_per_word` of bus time; MISO is a running counter
/// (0xA000, 0xA001, ...) so every recorded word is distinguishable.
class FakeSpi final : public hal::SpiDevice {
 public:
  struct Call {
    std::vector<uint16_t> mosi;
    bool hold_cs;
    int64_t t_ns;
  };
  FakeSpi(FakeClock& clock, uint8_t cs, int64_t ns_per_word = 10'000)
      : clock_(clock), cs_(cs), ns_per_word_(ns_per_word) {}
  hal::Status transfer(const hal::SpiTransfer& t) override {
    calls.push_back({std::vector<uint16_t>(t.mosi, t.mosi + t.words), t.hold_cs, clock_.now});
    if (fail_on_call >= 0 && static_cast<int>(calls.size()) - 1 == fail_on_call) return hal::Status::kBusError;
    for (size_t i = 0; i < t.words; ++i) t.miso[i] = next_miso++;
    clock_.now += ns_per_word_ * static_cast<int64_t>(t.words);
    return hal::Status::kOk;
  }
  uint8_t chip_select() const override { return cs_; }

  std::vector<Call> calls;
  uint16_t next_miso = 0xA000;
  int fail_on_call = -1;  ///< index of the call that returns kBusError

 private:
  FakeClock& clock_;
  uint8_t cs_;
  int64_t ns_per_word_;
};

class FakeDataReady final : public hal::DataReadyInput {
 public:
  struct Outcome {
    hal::Status status;
    int64_t edge_ns;   ///< for kOk
    int64_t wait_ns;   ///< how long the wait takes
  };
  explicit FakeDataReady(FakeClock& clock) : clock_(clock) {}
  hal::Status wait_edge(uint32_t timeout_us, int64_t& edge_ns) override {
    timeouts.push_back(timeout_us);
    if (script.empty()) return hal::Status::kEndOfStream;
    const Outcome o = script.front();
    script.pop_front();
    clock_.now += o.wait_ns;
    if (o.status == hal::Status::kOk) edge_ns = o.edge_ns;
    return o.status;
  }
  std::deque<Outcome> script;
  std::vector<uint32_t> timeouts;

 private:
  FakeClock& clock_;
};

class FakeOutput final : public hal::OutputLine {
 public:
  hal::Status set(bool active) override {
    levels.push_back(active);
    return hal::Status::kOk;
  }
  std::vector<bool> levels;
};

/// A disk that fills up: accepts `capacity` bytes, then fails (keeping the
/// part of the failing write that still fitted, as a real file system does).
class FillingSink final : public hal::trace::ByteSink {
 public:
  FillingSink(std::vector<uint8_t>& out, size_t capacity) : out_(out), capacity_(capacity) {}
  bool write(const uint8_t* data, size_t len, std::string& why) override {
    const size_t room = capacity_ - out_.size();
    out_.insert(out_.end(), data, data + (len < room ? len : room));
    if (len <= room) return true;
    why = "No space left on device";
    return false;
  }
  bool flush(std::string&) override { return true; }
  bool close(std::string&) override { return true; }

 private:
  std::vector<uint8_t>& out_;
  size_t capacity_;
};


}  // namespace trace_test
