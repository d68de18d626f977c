// Recording decorators: what they forward, what they record, and that a
// failing disk never disturbs the bus.
#include <gtest/gtest.h>

#include <memory>

#include "fakes.hpp"
#include "hal/trace/recorder.hpp"

using namespace hal::trace;
using hal::Status;
using trace_test::FakeClock;
using trace_test::FakeDataReady;
using trace_test::FakeOutput;
using trace_test::FakeSpi;

namespace {

Trace reload(const std::vector<uint8_t>& bytes) {
  Trace t;
  TraceError err;
  EXPECT_EQ(load_trace_memory(bytes, t, err), LoadResult::kOk) << err.message;
  return t;
}

hal::SpiTransfer xfer(const uint16_t* mosi, uint16_t* miso, size_t n, bool hold) {
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = n;
  t.hold_cs = hold;
  t.clock_hz = hold ? 1'000'000 : 2'000'000;
  t.stall_us = 9;
  return t;
}

struct Rig {
  FakeClock clock{-1'000'000};
  FakeSpi spi0{clock, 0};
  FakeSpi spi1{clock, 1};
  FakeDataReady dr{clock};
  FakeOutput rst;
  std::vector<uint8_t> bytes;
  TraceRecorder rec{clock};
  RecordingSpiDevice dev0{spi0, rec};
  RecordingSpiDevice dev1{spi1, rec};
  RecordingDataReady ready{dr, 0, rec};
  RecordingOutputLine reset{rst, 1, rec};

  void open() {
    TraceError err;
    TraceHeader h;
    h.description = "unit test";
    ASSERT_TRUE(rec.open(std::make_unique<trace_test::MemorySink>(bytes), h, err)) << err.message;
  }
  Trace finish() {
    TraceError err;
    EXPECT_TRUE(rec.close(err)) << err.message;
    return reload(bytes);
  }
};

}  // namespace

TEST(Recorder, FrameTransferIsSplitIntoOneRecordPerAssertionWithTrueTimes) {
  Rig r;
  r.open();
  const uint16_t mosi[3] = {0x5600, 0x5800, 0x0000};
  uint16_t miso[3] = {};
  ASSERT_EQ(r.dev0.transfer(xfer(mosi, miso, 3, false)), Status::kOk);

  // The device saw three single-word assertions, not one three-word call.
  ASSERT_EQ(r.spi0.calls.size(), 3u);
  for (const auto& c : r.spi0.calls) {
    EXPECT_EQ(c.mosi.size(), 1u);
    EXPECT_FALSE(c.hold_cs);
  }
  // The driver got what the device shifted out.
  EXPECT_EQ(miso[0], 0xA000);
  EXPECT_EQ(miso[1], 0xA001);
  EXPECT_EQ(miso[2], 0xA002);

  const Trace t = r.finish();
  EXPECT_EQ(t.header.description, "unit test");
  EXPECT_EQ(t.header.start_ns, -1'000'000);
  ASSERT_EQ(t.records.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const auto& s = std::get<SpiRecord>(t.records[i]);
    EXPECT_EQ(s.t_ns, -1'000'000 + static_cast<int64_t>(i) * 10'000) << i;  // each word's own start
    EXPECT_EQ(s.cs, 0);
    EXPECT_FALSE(s.hold_cs);
    EXPECT_EQ(s.clock_hz, 2'000'000u);
    EXPECT_EQ(s.stall_us, 9u);
    EXPECT_EQ(s.mosi, std::vector<uint16_t>{mosi[i]});
    EXPECT_EQ(s.miso, std::vector<uint16_t>{static_cast<uint16_t>(0xA000 + i)});
  }
}

TEST(Recorder, BurstIsOneAssertionAndOneRecord) {
  Rig r;
  r.open();
  const uint16_t mosi[4] = {0x3E00, 0, 0, 0};
  uint16_t miso[4] = {};
  ASSERT_EQ(r.dev1.transfer(xfer(mosi, miso, 4, true)), Status::kOk);
  ASSERT_EQ(r.spi1.calls.size(), 1u);
  EXPECT_EQ(r.spi1.calls[0].mosi.size(), 4u);
  EXPECT_TRUE(r.spi1.calls[0].hold_cs);
  const Trace t = r.finish();
  ASSERT_EQ(t.records.size(), 1u);
  const auto& s = std::get<SpiRecord>(t.records[0]);
  EXPECT_EQ(s.cs, 1);
  EXPECT_TRUE(s.hold_cs);
  EXPECT_EQ(s.mosi, (std::vector<uint16_t>{0x3E00, 0, 0, 0}));
  EXPECT_EQ(s.miso, (std::vector<uint16_t>{0xA000, 0xA001, 0xA002, 0xA003}));
}

TEST(Recorder, EventsFromAllDevicesAndLinesInterleaveInCallOrder) {
  Rig r;
  r.dr.script.push_back({Status::kOk, -996'000, 5'000});
  r.dr.script.push_back({Status::kTimeout, 0, 10'000'000});
  r.open();
  ASSERT_EQ(r.reset.set(true), Status::kOk);
  ASSERT_EQ(r.reset.set(false), Status::kOk);
  int64_t edge = 0;
  ASSERT_EQ(r.ready.wait_edge(10'000, edge), Status::kOk);
  EXPECT_EQ(edge, -996'000);
  const uint16_t w = 0x5600;
  uint16_t m = 0;
  ASSERT_EQ(r.dev1.transfer(xfer(&w, &m, 1, false)), Status::kOk);
  ASSERT_EQ(r.dev0.transfer(xfer(&w, &m, 1, false)), Status::kOk);
  edge = 12345;
  ASSERT_EQ(r.ready.wait_edge(10'000, edge), Status::kTimeout);
  ASSERT_EQ(r.ready.wait_edge(777, edge), Status::kEndOfStream);
  EXPECT_EQ(r.rst.levels, (std::vector<bool>{true, false}));

  const Trace t = r.finish();
  ASSERT_EQ(t.records.size(), 7u);
  EXPECT_TRUE(t.records[0] == TraceRecord(OutputRecord{-1'000'000, 1, true, Status::kOk}));
  EXPECT_TRUE(t.records[1] == TraceRecord(OutputRecord{-1'000'000, 1, false, Status::kOk}));
  EXPECT_TRUE(t.records[2] == TraceRecord(DataReadyRecord{-1'000'000, -995'000, 0, Status::kOk, 10'000, -996'000}));
  EXPECT_EQ(std::get<SpiRecord>(t.records[3]).cs, 1);
  EXPECT_EQ(std::get<SpiRecord>(t.records[3]).t_ns, -995'000);
  EXPECT_EQ(std::get<SpiRecord>(t.records[4]).cs, 0);
  EXPECT_EQ(std::get<SpiRecord>(t.records[4]).t_ns, -985'000);
  // A timeout records no edge time, whatever the caller's variable held.
  EXPECT_TRUE(t.records[5] == TraceRecord(DataReadyRecord{-975'000, 9'025'000, 0, Status::kTimeout, 10'000, 0}));
  EXPECT_TRUE(t.records[6] ==
              TraceRecord(DataReadyRecord{9'025'000, 9'025'000, 0, Status::kEndOfStream, 777, 0}));
}

TEST(Recorder, FailingWordEndsTheTransferAndIsRecordedWithItsStatus) {
  Rig r;
  r.spi0.fail_on_call = 1;
  r.open();
  const uint16_t mosi[3] = {0x5600, 0x5800, 0x0000};
  uint16_t miso[3] = {};
  EXPECT_EQ(r.dev0.transfer(xfer(mosi, miso, 3, false)), Status::kBusError);
  EXPECT_EQ(r.spi0.calls.size(), 2u);  // the third word never went out
  const Trace t = r.finish();
  ASSERT_EQ(t.records.size(), 2u);
  EXPECT_EQ(std::get<SpiRecord>(t.records[0]).status, Status::kOk);
  EXPECT_EQ(std::get<SpiRecord>(t.records[1]).status, Status::kBusError);
  EXPECT_EQ(std::get<SpiRecord>(t.records[1]).mosi, std::vector<uint16_t>{0x5800});
}

TEST(Recorder, MalformedTransferIsRefusedAndNotRecorded) {
  Rig r;
  r.open();
  uint16_t miso[1];
  const uint16_t mosi[1] = {0};
  EXPECT_EQ(r.dev0.transfer(xfer(mosi, miso, 0, false)), Status::kInvalidArgument);
  EXPECT_EQ(r.dev0.transfer(xfer(nullptr, miso, 1, false)), Status::kInvalidArgument);
  EXPECT_EQ(r.dev0.transfer(xfer(mosi, nullptr, 1, true)), Status::kInvalidArgument);
  EXPECT_TRUE(r.spi0.calls.empty());
  EXPECT_EQ(r.dev0.chip_select(), 0);
  EXPECT_EQ(r.dev1.chip_select(), 1);
  EXPECT_TRUE(r.finish().records.empty());
}

TEST(Recorder, DiskFullIsCountedAndTheBusKeepsWorking) {
  FakeClock clock;
  FakeSpi spi(clock, 0);
  std::vector<uint8_t> disk;
  TraceRecorder rec(clock);
  TraceError err;
  ASSERT_TRUE(rec.open(std::make_unique<trace_test::FillingSink>(disk, 4096), {}, err)) << err.message;
  RecordingSpiDevice dev(spi, rec);
  const uint16_t mosi[13] = {0x3E00};
  uint16_t miso[13];
  const int n = 20'000;
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(dev.transfer(xfer(mosi, miso, 13, true)), Status::kOk);
    ASSERT_EQ(miso[12], static_cast<uint16_t>(0xA000 + 13 * i + 12));
  }
  EXPECT_EQ(spi.calls.size(), static_cast<size_t>(n));
  EXPECT_GE(rec.stats().write_errors, 1u);
  EXPECT_FALSE(rec.close(err));
  EXPECT_NE(err.message.find("records lost"), std::string::npos) << err.message;
  const WriteStats st = rec.stats();
  EXPECT_EQ(st.records_written + st.records_dropped, static_cast<uint64_t>(n));
  // After close, recording counts as dropped rather than crashing.
  ASSERT_EQ(dev.transfer(xfer(mosi, miso, 1, false)), Status::kOk);
  EXPECT_EQ(rec.stats().records_dropped, st.records_dropped + 1);
}
