// Replay: a driver script recorded over fakes is replayed against ReplayBus,
// unchanged (same answers) and changed (divergence at the right record).
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>

#include "fakes.hpp"
#include "hal/trace/recorder.hpp"
#include "hal/trace/replay.hpp"
#include "hal/trace/text.hpp"

using namespace hal::trace;
using hal::Status;
using trace_test::FakeClock;
using trace_test::FakeDataReady;
using trace_test::FakeOutput;
using trace_test::FakeSpi;

namespace {

struct Ports {
  hal::SpiDevice& a;
  hal::SpiDevice& b;
  hal::DataReadyInput& dr;
  hal::OutputLine& rst;
  hal::Clock& clock;
};

struct Step {
  enum Kind { kSpiA, kSpiB, kWait, kReset } kind;
  std::vector<uint16_t> mosi{};
  bool hold = false;
  uint32_t clock_hz = 1'000'000;
  uint32_t timeout_us = 10'000;
  bool level = false;
};

struct Outcome {
  std::vector<Status> status;
  std::vector<uint16_t> miso;
  std::vector<int64_t> edges;
  std::vector<int64_t> times;  ///< clock after each step
};

const std::vector<uint16_t> kBurst = {0x3E00, 0, 0, 0, 0};

// A miniature driver: reset, identify IMU A, then two data-ready ticks with
// a burst from each IMU. Record indices are noted per step.
std::vector<Step> script() {
  return {
      {Step::kReset, {}, false, 0, 0, true},     // record 0
      {Step::kReset, {}, false, 0, 0, false},    // record 1
      {Step::kSpiA, {0x5600, 0x0000}, false},    // records 2, 3
      {Step::kWait},                              // record 4
      {Step::kSpiA, kBurst, true},                // record 5
      {Step::kSpiB, kBurst, true},                // record 6
      {Step::kWait},                              // record 7
      {Step::kSpiA, kBurst, true},                // record 8
      {Step::kSpiB, kBurst, true},                // record 9
  };
}

Outcome run(Ports p, const std::vector<Step>& steps) {
  Outcome o;
  for (const auto& s : steps) {
    Status st = Status::kOk;
    switch (s.kind) {
      case Step::kSpiA:
      case Step::kSpiB: {
        std::vector<uint16_t> miso(s.mosi.size(), 0xDEAD);
        hal::SpiTransfer t;
        t.mosi = s.mosi.data();
        t.miso = miso.data();
        t.words = s.mosi.size();
        t.hold_cs = s.hold;
        t.clock_hz = s.clock_hz;
        t.stall_us = 9;
        st = (s.kind == Step::kSpiA ? p.a : p.b).transfer(t);
        o.miso.insert(o.miso.end(), miso.begin(), miso.end());
        break;
      }
      case Step::kWait: {
        int64_t edge = -1;
        st = p.dr.wait_edge(s.timeout_us, edge);
        o.edges.push_back(edge);
        break;
      }
      case Step::kReset: st = p.rst.set(s.level); break;
    }
    o.status.push_back(st);
    o.times.push_back(p.clock.now_ns());
  }
  return o;
}

struct Recording {
  std::vector<uint8_t> bytes;
  Outcome outcome;
};

Recording record(const std::vector<Step>& steps) {
  FakeClock clock(-2'000'000'000);
  FakeSpi a(clock, 0), b(clock, 1);
  b.next_miso = 0xB000;
  FakeDataReady dr(clock);
  dr.script.push_back({Status::kOk, -1'999'000'000, 1'100'000});
  dr.script.push_back({Status::kOk, -1'994'000'000, 4'800'000});
  FakeOutput rst;
  TraceRecorder rec(clock);
  Recording r;
  TraceError err;
  std::vector<uint8_t>* out = &r.bytes;
  struct Sink final : ByteSink {
    std::vector<uint8_t>* o;
    bool write(const uint8_t* d, size_t n, std::string&) override {
      o->insert(o->end(), d, d + n);
      return true;
    }
    bool flush(std::string&) override { return true; }
    bool close(std::string&) override { return true; }
  };
  auto sink = std::make_unique<Sink>();
  sink->o = out;
  EXPECT_TRUE(rec.open(std::move(sink), {}, err)) << err.message;
  RecordingSpiDevice ra(a, rec), rb(b, rec);
  RecordingDataReady rdr(dr, 0, rec);
  RecordingOutputLine rrst(rst, 0, rec);
  r.outcome = run({ra, rb, rdr, rrst, clock}, steps);
  EXPECT_TRUE(rec.close(err)) << err.message;
  return r;
}

struct Replay {
  explicit Replay(const std::vector<uint8_t>& bytes, ReplayOptions opt = {}) : bus(opt) {
    TraceError err;
    EXPECT_TRUE(bus.open_memory(bytes, err)) << err.message;
  }
  Ports ports() { return {bus.device(0), bus.device(1), bus.data_ready(0), bus.output_line(0), bus.clock()}; }
  ReplayBus bus;
};

int64_t time_of(const std::vector<uint8_t>& bytes, size_t index) {
  Trace t;
  TraceError err;
  EXPECT_EQ(load_trace_memory(bytes, t, err), LoadResult::kOk);
  return record_time_ns(t.records.at(index));
}

}  // namespace

TEST(Replay, UnchangedDriverGetsTheRecordedAnswersAndClock) {
  const Recording rec = record(script());
  Replay rp(rec.bytes);
  EXPECT_EQ(rp.bus.record_count(), 10u);
  EXPECT_EQ(rp.bus.clock().now_ns(), -2'000'000'000);  // the header's start
  const Outcome o = run(rp.ports(), script());
  EXPECT_EQ(o.miso, rec.outcome.miso);
  EXPECT_EQ(o.edges, rec.outcome.edges);
  EXPECT_EQ(o.status, rec.outcome.status);
  // Waits return with the clock where the recording's did; a transfer puts
  // the clock at its start (the fake bus's time for it is not replayed).
  EXPECT_EQ(o.times[3], rec.outcome.times[3]);
  EXPECT_EQ(o.times[6], rec.outcome.times[6]);
  EXPECT_EQ(o.times[4], time_of(rec.bytes, 5));
  EXPECT_TRUE(rp.bus.finished());
  EXPECT_FALSE(rp.bus.diverged());

  // Past the end: end of stream, not divergence.
  int64_t edge = 0;
  EXPECT_EQ(rp.bus.data_ready(0).wait_edge(10'000, edge), Status::kEndOfStream);
  uint16_t w = 0x3E00, m = 0;
  hal::SpiTransfer t;
  t.mosi = &w;
  t.miso = &m;
  t.words = 1;
  EXPECT_EQ(rp.bus.device(0).transfer(t), Status::kEndOfStream);
  EXPECT_EQ(rp.bus.output_line(0).set(true), Status::kEndOfStream);
  EXPECT_FALSE(rp.bus.diverged());
}

TEST(Replay, ClockNeverGoesBackAndDelayAdvancesIt) {
  const Recording rec = record(script());
  Replay rp(rec.bytes);
  auto steps = script();
  rp.bus.clock().delay_us(5'000'000);  // far past every record
  const int64_t ahead = rp.bus.clock().now_ns();
  EXPECT_EQ(ahead, -2'000'000'000 + 5'000'000'000);
  const Outcome o = run(rp.ports(), steps);
  for (int64_t t : o.times) EXPECT_EQ(t, ahead);
  EXPECT_TRUE(rp.bus.finished());
}

TEST(Replay, ChangedMosiIsDivergenceAtThatRecord) {
  const Recording rec = record(script());
  auto steps = script();
  steps[5].mosi[0] = 0x3F00;  // record 6: IMU B's burst command
  Replay rp(rec.bytes);
  const Outcome o = run(rp.ports(), steps);
  EXPECT_EQ(o.status[5], Status::kDiverged);
  ASSERT_TRUE(rp.bus.divergence());
  const Divergence& d = *rp.bus.divergence();
  EXPECT_EQ(d.record_index, 6u);
  EXPECT_EQ(d.t_ns, time_of(rec.bytes, 6));
  EXPECT_EQ(d.expected.mosi, kBurst);
  EXPECT_EQ(d.got.mosi, (std::vector<uint16_t>{0x3F00, 0, 0, 0, 0}));
  EXPECT_EQ(d.message(), "replay diverged at record 6 (t=" + format_seconds(d.t_ns) +
                             " s): expected cs1 mosi 3E00,0000,0000,0000,0000 got cs1 mosi 3F00,0000,0000,0000,0000");
  // Sticky: a call that would have matched the next record is refused too.
  EXPECT_EQ(o.status[6], Status::kDiverged);
  EXPECT_EQ(o.status[8], Status::kDiverged);
  EXPECT_EQ(rp.bus.divergence()->record_index, 6u);
  EXPECT_FALSE(rp.bus.finished());
}

TEST(Replay, ChangedWordInsideAFrameSequenceNamesThatWord) {
  const Recording rec = record(script());
  auto steps = script();
  steps[2].mosi[1] = 0x5800;  // second assertion of the frame pair: record 3
  Replay rp(rec.bytes);
  const Outcome o = run(rp.ports(), steps);
  EXPECT_EQ(o.status[2], Status::kDiverged);
  ASSERT_TRUE(rp.bus.divergence());
  EXPECT_EQ(rp.bus.divergence()->record_index, 3u);
  EXPECT_EQ(o.miso[0], rec.outcome.miso[0]);  // the first word did match
  EXPECT_NE(rp.bus.divergence()->message().find("expected cs0 mosi 0000 got cs0 mosi 5800"), std::string::npos)
      << rp.bus.divergence()->message();
}

TEST(Replay, ChangedChipSelectIsDivergence) {
  const Recording rec = record(script());
  auto steps = script();
  steps[8].kind = Step::kSpiA;  // IMU B's second burst sent to IMU A: record 9
  Replay rp(rec.bytes);
  const Outcome o = run(rp.ports(), steps);
  EXPECT_EQ(o.status[8], Status::kDiverged);
  ASSERT_TRUE(rp.bus.divergence());
  EXPECT_EQ(rp.bus.divergence()->record_index, 9u);
  EXPECT_EQ(rp.bus.divergence()->expected.index, 1);
  EXPECT_EQ(rp.bus.divergence()->got.index, 0);
  EXPECT_NE(rp.bus.divergence()->message().find("expected cs1 mosi 3E00"), std::string::npos);
  EXPECT_NE(rp.bus.divergence()->message().find("got cs0 mosi 3E00"), std::string::npos);
}

TEST(Replay, ExtraTransferIsDivergenceWhereItHappens) {
  const Recording rec = record(script());
  auto steps = script();
  steps.insert(steps.begin() + 4, Step{Step::kSpiA, {0x5600}, false});  // before record 5
  Replay rp(rec.bytes);
  const Outcome o = run(rp.ports(), steps);
  EXPECT_EQ(o.status[4], Status::kDiverged);
  ASSERT_TRUE(rp.bus.divergence());
  EXPECT_EQ(rp.bus.divergence()->record_index, 5u);
  EXPECT_NE(rp.bus.divergence()->message().find("expected cs0 mosi 3E00,0000,0000,0000,0000 (burst) got cs0 mosi "
                                                "5600 (frame)"),
            std::string::npos)
      << rp.bus.divergence()->message();
}

TEST(Replay, MissingTransferIsDivergenceAtTheRecordSkipped) {
  const Recording rec = record(script());
  auto steps = script();
  steps.erase(steps.begin() + 4);  // IMU A's first burst: record 5
  Replay rp(rec.bytes);
  run(rp.ports(), steps);
  ASSERT_TRUE(rp.bus.divergence());
  EXPECT_EQ(rp.bus.divergence()->record_index, 5u);
}

TEST(Replay, DriverThatStopsEarlyLeavesTheReplayUnfinished) {
  const Recording rec = record(script());
  auto steps = script();
  steps.pop_back();
  Replay rp(rec.bytes);
  run(rp.ports(), steps);
  EXPECT_FALSE(rp.bus.diverged());
  EXPECT_FALSE(rp.bus.finished());
  EXPECT_EQ(rp.bus.records_consumed(), 9u);
}

TEST(Replay, WrongCallKindIsDivergence) {
  const Recording rec = record(script());
  {
    auto steps = script();
    steps[3] = Step{Step::kSpiA, kBurst, true};  // burst where the wait was: record 4
    Replay rp(rec.bytes);
    run(rp.ports(), steps);
    ASSERT_TRUE(rp.bus.divergence());
    EXPECT_EQ(rp.bus.divergence()->record_index, 4u);
    EXPECT_EQ(rp.bus.divergence()->expected.kind, CallDescription::Kind::kDataReady);
    EXPECT_NE(rp.bus.divergence()->message().find(
                  "expected data-ready wait line 0 timeout 10000 us got cs0 mosi 3E00,0000,0000,0000,0000"),
              std::string::npos)
        << rp.bus.divergence()->message();
  }
  {
    auto steps = script();
    steps[4] = Step{Step::kWait};  // wait where IMU A's burst was: record 5
    Replay rp(rec.bytes);
    const Outcome o = run(rp.ports(), steps);
    EXPECT_EQ(o.status[4], Status::kDiverged);
    ASSERT_TRUE(rp.bus.divergence());
    EXPECT_EQ(rp.bus.divergence()->record_index, 5u);
    EXPECT_EQ(rp.bus.divergence()->got.kind, CallDescription::Kind::kDataReady);
  }
}

TEST(Replay, ResetLineIsMatchedToo) {
  const Recording rec = record(script());
  {
    auto steps = script();
    steps.erase(steps.begin() + 1);  // release of reset missing: record 1
    Replay rp(rec.bytes);
    run(rp.ports(), steps);
    ASSERT_TRUE(rp.bus.divergence());
    EXPECT_EQ(rp.bus.divergence()->record_index, 1u);
    EXPECT_NE(rp.bus.divergence()->message().find("expected output line 0 inactive got cs0 mosi 5600"),
              std::string::npos)
        << rp.bus.divergence()->message();
  }
  {
    auto steps = script();
    steps.insert(steps.begin() + 2, Step{Step::kReset, {}, false, 0, 0, true});  // extra reset before record 2
    Replay rp(rec.bytes);
    run(rp.ports(), steps);
    ASSERT_TRUE(rp.bus.divergence());
    EXPECT_EQ(rp.bus.divergence()->record_index, 2u);
  }
  {
    auto steps = script();
    steps[0].level = false;  // wrong level at record 0
    Replay rp(rec.bytes);
    const Outcome o = run(rp.ports(), steps);
    EXPECT_EQ(o.status[0], Status::kDiverged);
    ASSERT_TRUE(rp.bus.divergence());
    EXPECT_EQ(rp.bus.divergence()->record_index, 0u);
  }
}

TEST(Replay, ClockRateStallAndTimeoutChangesAreDivergenceUnlessRelaxed) {
  const Recording rec = record(script());
  auto steps = script();
  steps[4].clock_hz = 2'000'000;
  {
    Replay rp(rec.bytes);
    run(rp.ports(), steps);
    ASSERT_TRUE(rp.bus.divergence());
    EXPECT_EQ(rp.bus.divergence()->record_index, 5u);
    EXPECT_NE(rp.bus.divergence()->message().find("at 1000000 Hz got cs0 mosi 3E00,0000,0000,0000,0000 at 2000000 Hz"),
              std::string::npos)
        << rp.bus.divergence()->message();
  }
  auto steps2 = script();
  steps2[6].timeout_us = 20'000;  // record 7
  {
    Replay rp(rec.bytes);
    run(rp.ports(), steps2);
    ASSERT_TRUE(rp.bus.divergence());
    EXPECT_EQ(rp.bus.divergence()->record_index, 7u);
  }
  {
    ReplayOptions relaxed;
    relaxed.match_clock_and_stall = false;
    relaxed.match_timeouts = false;
    Replay rp(rec.bytes, relaxed);
    run(rp.ports(), steps);
    Replay rp2(rec.bytes, relaxed);
    run(rp2.ports(), steps2);
    EXPECT_TRUE(rp.bus.finished());
    EXPECT_TRUE(rp2.bus.finished());
  }
}

TEST(Replay, MessageFormatAndRecordedErrorStatus) {
  Trace t;
  SpiRecord burst;
  burst.t_ns = 1'234'567'890;
  burst.hold_cs = true;
  burst.clock_hz = 1'000'000;
  burst.mosi.assign(13, 0);
  burst.mosi[0] = 0x3E00;
  burst.miso.assign(13, 0);
  SpiRecord frame;
  frame.t_ns = -1'500;
  frame.cs = 1;
  frame.clock_hz = 1'000'000;
  frame.status = Status::kBusError;
  frame.mosi = {0x5600};
  frame.miso = {0x1234};
  t.header.start_ns = -10'000;
  t.records = {frame, burst};
  Replay rp(encode_trace(t));
  uint16_t w = 0x5600, m = 0;
  hal::SpiTransfer x;
  x.mosi = &w;
  x.miso = &m;
  x.words = 1;
  EXPECT_EQ(rp.bus.device(1).transfer(x), Status::kBusError);  // the recorded outcome
  EXPECT_EQ(rp.bus.clock().now_ns(), -1'500);
  EXPECT_EQ(rp.bus.device(0).transfer(x), Status::kDiverged);
  ASSERT_TRUE(rp.bus.divergence());
  EXPECT_EQ(rp.bus.divergence()->message(),
            "replay diverged at record 1 (t=1.234567 s): expected cs0 mosi "
            "3E00,0000,0000,0000,0000,0000,0000,0000\xE2\x80\xA6 (burst) got cs0 mosi 5600 (frame)");
}

TEST(Replay, RefusesCorruptOrMissingFilesAndReplaysFromAFile) {
  const std::string path = test_common::temp_path("replay.trc");
  {
    FakeClock clock(-7'000);
    FakeSpi spi(clock, 0);
    TraceRecorder rec(clock);
    TraceError err;
    ASSERT_TRUE(rec.open(path, {}, err)) << err.message;
    RecordingSpiDevice dev(spi, rec);
    const uint16_t mosi[2] = {0x5600, 0x0000};
    uint16_t miso[2];
    hal::SpiTransfer x;
    x.mosi = mosi;
    x.miso = miso;
    x.words = 2;
    ASSERT_EQ(dev.transfer(x), Status::kOk);
    ASSERT_TRUE(rec.close(err)) << err.message;
  }
  {
    ReplayBus bus;
    TraceError err;
    ASSERT_TRUE(bus.open(path, err)) << err.message;
    EXPECT_EQ(bus.clock().now_ns(), -7'000);
    const uint16_t mosi[2] = {0x5600, 0x0000};
    uint16_t miso[2] = {};
    hal::SpiTransfer x;
    x.mosi = mosi;
    x.miso = miso;
    x.words = 2;
    EXPECT_EQ(bus.device(0).transfer(x), Status::kOk);
    EXPECT_EQ(miso[0], 0xA000);
    EXPECT_EQ(miso[1], 0xA001);
    EXPECT_TRUE(bus.finished());
  }
  {
    // Flip one bit of the MISO data: the CRC check happens before replay.
    std::FILE* f = std::fopen(path.c_str(), "r+b");
    ASSERT_NE(f, nullptr);
    std::fseek(f, -19, SEEK_END);
    const int c = std::fgetc(f);
    std::fseek(f, -19, SEEK_END);
    std::fputc(c ^ 0x10, f);
    std::fclose(f);
    ReplayBus bus;
    TraceError err;
    EXPECT_FALSE(bus.open(path, err));
    EXPECT_EQ(err.kind, TraceError::Kind::kBadCrc);
    int64_t edge = 0;
    EXPECT_EQ(bus.data_ready(0).wait_edge(1, edge), Status::kEndOfStream);  // nothing loaded
  }
  std::remove(path.c_str());
  ReplayBus bus;
  TraceError err;
  EXPECT_FALSE(bus.open(path, err));
  EXPECT_EQ(err.kind, TraceError::Kind::kIo);
}

// Record times are checked when the trace is opened: a time that goes back,
// or leaps more than kMaxRecordGapNs past the record before (an SPI record
// at INT64_MAX would make the replayed clock leap and report an overrun of
// 9.2e12 ms), is refused naming the record.
TEST(Replay, RecordTimesMustIncreaseWithinASpan) {
  auto spi_at = [](int64_t t_ns) {
    SpiRecord r;
    r.t_ns = t_ns;
    r.clock_hz = 1'000'000;
    r.mosi = {0x5600};
    r.miso = {0x0000};
    return r;
  };
  struct Case {
    std::vector<TraceRecord> records;
    const char* needle;
  };
  DataReadyRecord wait;
  wait.t_ns = 2'000'000;
  wait.done_ns = 1'000'000;  // returned before it started
  const Case cases[] = {
      {{spi_at(1'000'000), spi_at(INT64_MAX)},
       "<memory>: spi record 1 at t=9223372036.854775 s is 9.22337e+09 s after the record before it (at most 60 s"},
      {{spi_at(5'000'000), spi_at(4'000'000)}, "spi record 1 at t=0.004000 s is 0.001 s before the record before it"},
      {{spi_at(INT64_MIN)}, "spi record 0 at t="},
      {{spi_at(0), wait}, "data-ready record 1 at t=0.001000 s is 0.001 s before"},
      {{spi_at(0), spi_at(61'000'000'000)}, "spi record 1 at t=61.000000 s is 61 s after"},
  };
  for (const Case& c : cases) {
    Trace t;
    t.header.start_ns = 0;
    t.records = c.records;
    ReplayBus bus;
    TraceError err;
    EXPECT_FALSE(bus.open_memory(encode_trace(t), err)) << c.needle;
    EXPECT_EQ(err.kind, TraceError::Kind::kBadRecord);
    EXPECT_NE(err.message.find(c.needle), std::string::npos) << err.message;
    EXPECT_EQ(err.message.find('\n'), std::string::npos);
  }
  // 59 s between records (a slow bring-up, a long stall) is still a trace.
  Trace ok;
  ok.records = {spi_at(0), spi_at(59'000'000'000)};
  ReplayBus bus;
  TraceError err;
  EXPECT_TRUE(bus.open_memory(encode_trace(ok), err)) << err.message;
}
