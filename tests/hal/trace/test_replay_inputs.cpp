// The inputs a trace holds besides the bus (format versions 2 and 3): the
// surface link's serial reads, the loop's depth queries and its storage
// read, recorded and replayed in order with the SPI traffic, and every
// mismatch caught as divergence.
#include <gtest/gtest.h>

#include <cstring>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "fakes.hpp"
#include "hal/trace/recorder.hpp"
#include "hal/trace/replay.hpp"

using namespace hal::trace;
using hal::Status;
using trace_test::FakeClock;
using trace_test::FakeSpi;

namespace {

// A serial line with scripted arrivals: each read returns the next chunk
// (cut to the caller's buffer, the rest kept), or nothing with kTimeout.
class ScriptedSerial final : public hal::SerialPort {
 public:
  Status write(const uint8_t*, size_t len, size_t& written) override {
    written = len / 2;  // a slow line: half taken
    writes += len;
    return Status::kOk;
  }
  Status read(uint8_t* data, size_t cap, size_t& got, uint32_t) override {
    got = 0;
    if (chunks.empty()) return Status::kTimeout;
    std::string& c = chunks.front();
    got = std::min(cap, c.size());
    std::memcpy(data, c.data(), got);
    c.erase(0, got);
    if (c.empty()) chunks.pop_front();
    return Status::kOk;
  }
  Status set_direction(hal::SerialDirection) override {
    ++direction_changes;
    return Status::kOk;
  }
  std::deque<std::string> chunks;
  size_t writes = 0;
  int direction_changes = 0;
};

struct Seen {
  std::vector<std::string> reads;  ///< what each read returned
  std::vector<Status> read_status;
  std::vector<uint16_t> miso;
  Status depth_status = Status::kOk;
};

// One "tick": a burst from cs0, a depth query for the tick's sample, then
// the link reads with a 4-byte buffer until nothing is left.
template <class Depth>
void tick(hal::SpiDevice& spi, hal::SerialPort& port, Depth&& depth, int64_t sample_ns, Seen& seen) {
  uint16_t mosi[3] = {0x3E00, 0, 0}, miso[3] = {};
  hal::SpiTransfer t{mosi, miso, 3, 1'000'000, 9, true};
  spi.transfer(t);
  seen.miso.insert(seen.miso.end(), miso, miso + 3);
  depth(sample_ns);
  for (int i = 0; i < 8; ++i) {
    uint8_t buf[4];
    size_t got = 0;
    const Status st = port.read(buf, sizeof buf, got, 0);
    seen.reads.emplace_back(reinterpret_cast<const char*>(buf), got);
    seen.read_status.push_back(st);
    if (got == 0) break;
  }
  size_t written = 0;
  port.write(reinterpret_cast<const uint8_t*>("frame"), 5, written);
}

std::vector<uint8_t> record(Seen& seen) {
  FakeClock clock(1000);
  FakeSpi spi(clock, 0);
  ScriptedSerial serial;
  serial.chunks = {"set-md", "", "x"};
  TraceRecorder rec(clock);
  TraceError err;
  std::vector<uint8_t> bytes;
  EXPECT_TRUE(rec.open(std::make_unique<trace_test::MemorySink>(bytes), {}, err)) << err.message;
  RecordingSpiDevice r_spi(spi, rec);
  RecordingSerialPort r_port(serial, 0, rec);
  const double mds[3] = {100.25, 0.0, 101.5};
  for (int k = 0; k < 3; ++k) {
    tick(r_spi, r_port, [&](int64_t s) {
      DepthRecord d{s, k != 1, k != 1 ? mds[k] : 0.0};
      rec.record(TraceRecord{d});
    }, 5'000'000 * k, seen);
    clock.now += 1'000'000;
  }
  EXPECT_TRUE(rec.close(err)) << err.message;
  EXPECT_EQ(serial.writes, 15u);  // writes reached the port, unrecorded
  return bytes;
}

}  // namespace

TEST(ReplayInputs, SerialReadsAndDepthComeBackInOrder) {
  Seen live;
  const auto bytes = record(live);
  ReplayBus bus;
  TraceError err;
  ASSERT_TRUE(bus.open_memory(bytes, err)) << err.message;
  EXPECT_EQ(bus.depth_records(), 3u);
  EXPECT_EQ(bus.serial_read_records(0), live.reads.size());
  EXPECT_EQ(bus.serial_read_records(1), 0u);
  ScriptedSerial out;
  bus.set_serial_output(0, &out);
  Seen rep;
  std::vector<std::pair<bool, double>> depths;
  for (int k = 0; k < 3; ++k) {
    tick(bus.device(0), bus.serial_port(0), [&](int64_t s) {
      bool valid = false;
      double md = -1.0;
      rep.depth_status = bus.depth(s, valid, md);
      depths.emplace_back(valid, md);
    }, 5'000'000 * k, rep);
  }
  EXPECT_FALSE(bus.diverged()) << (bus.diverged() ? bus.divergence()->message() : "");
  EXPECT_TRUE(bus.finished());
  EXPECT_EQ(rep.reads, live.reads);
  EXPECT_EQ(rep.read_status, live.read_status);
  EXPECT_EQ(rep.miso, live.miso);
  // "set-md" arrived in 4 + 2 bytes, then nothing; the "" chunk read as empty.
  ASSERT_GE(rep.reads.size(), 3u);
  EXPECT_EQ(rep.reads[0], "set-");
  EXPECT_EQ(rep.reads[1], "md");
  ASSERT_EQ(depths.size(), 3u);
  EXPECT_TRUE(depths[0].first);
  EXPECT_EQ(depths[0].second, 100.25);
  EXPECT_FALSE(depths[1].first);
  EXPECT_EQ(depths[2].second, 101.5);
  // The replayed writes went to the output port (its `written` answered).
  EXPECT_EQ(out.writes, 15u);
}

TEST(ReplayInputs, ADepthQueryForAnotherSampleOrOutOfPlaceIsDivergence) {
  Seen live;
  const auto bytes = record(live);
  {
    ReplayBus bus;
    TraceError err;
    ASSERT_TRUE(bus.open_memory(bytes, err)) << err.message;
    Seen rep;
    tick(bus.device(0), bus.serial_port(0), [&](int64_t) {
      bool valid = true;
      double md = 0.0;
      EXPECT_EQ(bus.depth(7'000'000, valid, md), Status::kDiverged);  // recorded for the sample at 0
    }, 0, rep);
    ASSERT_TRUE(bus.diverged());
    const std::string m = bus.divergence()->message();
    EXPECT_NE(m.find("expected depth query for the sample at t=0.000000 s got depth query for the sample at "
                     "t=0.007000 s"),
              std::string::npos)
        << m;
    EXPECT_EQ(bus.divergence()->record_index, 1u);
  }
  {
    // A replay that skips the depth query: its serial read meets the depth record.
    ReplayBus bus;
    TraceError err;
    ASSERT_TRUE(bus.open_memory(bytes, err)) << err.message;
    Seen rep;
    tick(bus.device(0), bus.serial_port(0), [](int64_t) {}, 0, rep);
    ASSERT_TRUE(bus.diverged());
    EXPECT_NE(bus.divergence()->message().find("got serial read port 0"), std::string::npos)
        << bus.divergence()->message();
    EXPECT_EQ(rep.read_status.front(), Status::kDiverged);
  }
}

TEST(ReplayInputs, ASerialReadWithAnotherBufferOrPortIsDivergence) {
  Seen live;
  const auto bytes = record(live);
  for (int variant = 0; variant < 2; ++variant) {
    ReplayBus bus;
    TraceError err;
    ASSERT_TRUE(bus.open_memory(bytes, err)) << err.message;
    uint16_t mosi[3] = {0x3E00, 0, 0}, miso[3] = {};
    ASSERT_EQ(bus.device(0).transfer({mosi, miso, 3, 1'000'000, 9, true}), Status::kOk);
    bool valid = false;
    double md = 0.0;
    ASSERT_EQ(bus.depth(0, valid, md), Status::kOk);
    uint8_t buf[8];
    size_t got = 99;
    const Status st = variant == 0 ? bus.serial_port(0).read(buf, 8, got, 0) : bus.serial_port(1).read(buf, 4, got, 0);
    EXPECT_EQ(st, Status::kDiverged);
    EXPECT_EQ(got, 0u);
    const std::string m = bus.divergence()->message();
    EXPECT_NE(m.find(variant == 0 ? "expected serial read port 0 of 4 bytes got serial read port 0 of 8 bytes"
                                  : "got serial read port 1"),
              std::string::npos)
        << m;
  }
}

// A recorder that lost power leaves no footer: with salvage_truncated the
// replay serves the whole records before the cut, then end of stream.
TEST(ReplayInputs, SalvageReplaysUpToTheCutAndNoFurther) {
  Seen live;
  const auto bytes = record(live);
  const std::vector<uint8_t> cut(bytes.begin(), bytes.end() - 30);  // inside the last records
  {
    ReplayBus bus;
    TraceError err;
    EXPECT_FALSE(bus.open_memory(cut, err));
    EXPECT_EQ(err.kind, TraceError::Kind::kTruncated);
  }
  ReplayOptions o;
  o.salvage_truncated = true;
  ReplayBus bus(o);
  TraceError err;
  ASSERT_TRUE(bus.open_memory(cut, err)) << err.message;
  EXPECT_NE(bus.salvage_warning().find("not CRC-checked"), std::string::npos) << bus.salvage_warning();
  const uint64_t whole = bus.record_count();
  uint64_t full_count = 0;
  {
    ReplayBus all;
    ASSERT_TRUE(all.open_memory(bytes, err));
    full_count = all.record_count();
  }
  EXPECT_LT(whole, full_count);
  EXPECT_GT(whole, full_count - 4);
  Seen rep;
  for (int k = 0; k < 3; ++k) {
    tick(bus.device(0), bus.serial_port(0), [&](int64_t s) {
      bool valid = false;
      double md = 0.0;
      bus.depth(s, valid, md);
    }, 5'000'000 * k, rep);
  }
  EXPECT_FALSE(bus.diverged());
  EXPECT_EQ(bus.records_consumed(), whole);
  EXPECT_EQ(rep.read_status.back(), Status::kEndOfStream);
  // A corrupt trace is refused even so.
  auto flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x01;
  ReplayBus strict(o);
  EXPECT_FALSE(strict.open_memory(flipped, err));
  EXPECT_EQ(err.kind, TraceError::Kind::kBadCrc) << err.message;
}

// A read asking for more than a record holds is cut to kMaxSerialReadBytes
// by the recorder, and the replay cuts it the same way: no false divergence.
TEST(ReplayInputs, AnOversizedReadIsCutAlikeOnBothSides) {
  FakeClock clock(0);
  ScriptedSerial serial;
  serial.chunks = {"ab"};
  TraceRecorder rec(clock);
  TraceError err;
  std::vector<uint8_t> bytes;
  ASSERT_TRUE(rec.open(std::make_unique<trace_test::MemorySink>(bytes), {}, err)) << err.message;
  RecordingSerialPort port(serial, 0, rec);
  std::vector<uint8_t> big(kMaxSerialReadBytes + 10);
  size_t got = 0;
  ASSERT_EQ(port.read(big.data(), big.size(), got, 0), Status::kOk);
  EXPECT_EQ(got, 2u);
  ASSERT_TRUE(rec.close(err)) << err.message;
  ReplayBus bus;
  ASSERT_TRUE(bus.open_memory(bytes, err)) << err.message;
  got = 0;
  EXPECT_EQ(bus.serial_port(0).read(big.data(), big.size(), got, 0), Status::kOk);
  EXPECT_EQ(got, 2u);
  EXPECT_EQ(big[0], 'a');
  EXPECT_FALSE(bus.diverged());
  EXPECT_TRUE(bus.finished());
}

namespace {

// Storage of `n` bytes holding 0, 1, 2, ...; reads past the end fail.
class CountingStorage final : public hal::NvStorage {
 public:
  explicit CountingStorage(size_t n) : n_(n) {}
  size_t size() const override { return n_; }
  Status read(size_t offset, uint8_t* data, size_t len) override {
    if (offset > n_ || len > n_ - offset) return Status::kInvalidArgument;
    for (size_t i = 0; i < len; ++i) data[i] = static_cast<uint8_t>(offset + i);
    return Status::kOk;
  }
  Status write(size_t, const uint8_t*, size_t) override {
    ++writes;
    return Status::kOk;
  }
  int writes = 0;

 private:
  size_t n_;
};

}  // namespace

// The loop's storage read (format version 3): recorded with the bytes and
// the storage's size, answered in order with the SPI traffic, and a read of
// another place in the storage is divergence.
TEST(ReplayInputs, StorageReadsComeBackInOrder) {
  FakeClock clock(1'000);
  FakeSpi spi(clock, 0);
  CountingStorage storage(512);
  std::vector<uint8_t> bytes;
  {
    TraceRecorder rec(clock);
    TraceError err;
    ASSERT_TRUE(rec.open(std::make_unique<trace_test::MemorySink>(bytes), {}, err)) << err.message;
    RecordingSpiDevice dev(spi, rec);
    RecordingNvStorage nv(storage, rec);
    EXPECT_EQ(nv.size(), 512u);
    uint8_t blob[8] = {};
    EXPECT_EQ(nv.read(4, blob, sizeof blob), Status::kOk);
    EXPECT_EQ(blob[0], 4);
    EXPECT_EQ(nv.read(510, blob, 4), Status::kInvalidArgument);  // past the end: recorded, no bytes
    EXPECT_EQ(nv.write(0, blob, 1), Status::kOk);                 // forwarded, not recorded
    EXPECT_EQ(storage.writes, 1);
    uint16_t mosi = 0x5600, miso = 0;
    EXPECT_EQ(dev.transfer({&mosi, &miso, 1, 1'000'000, 9, false}), Status::kOk);
    ASSERT_TRUE(rec.close(err)) << err.message;
  }
  {
    ReplayBus bus;
    TraceError err;
    ASSERT_TRUE(bus.open_memory(bytes, err)) << err.message;
    EXPECT_EQ(bus.storage_read_records(), 2u);
    ASSERT_TRUE(bus.first_storage_read().has_value());
    EXPECT_EQ(bus.first_storage_read()->offset, 4u);
    EXPECT_EQ(bus.storage().size(), 512u);
    uint8_t blob[8] = {};
    EXPECT_EQ(bus.storage().read(4, blob, sizeof blob), Status::kOk);
    for (size_t i = 0; i < sizeof blob; ++i) EXPECT_EQ(blob[i], 4 + i);
    EXPECT_EQ(bus.storage().read(510, blob, 4), Status::kInvalidArgument);
    EXPECT_EQ(bus.storage().write(0, blob, 1), Status::kOk);  // the firmware's output: dropped
    uint16_t mosi = 0x5600, miso = 0;
    EXPECT_EQ(bus.device(0).transfer({&mosi, &miso, 1, 1'000'000, 9, false}), Status::kOk);
    EXPECT_TRUE(bus.finished());
  }
  {
    ReplayBus bus;
    TraceError err;
    ASSERT_TRUE(bus.open_memory(bytes, err)) << err.message;
    uint8_t blob[8] = {};
    EXPECT_EQ(bus.storage().read(0, blob, sizeof blob), Status::kDiverged);
    ASSERT_TRUE(bus.diverged());
    const std::string m = bus.divergence()->message();
    EXPECT_NE(m.find("expected storage read of 8 bytes at offset 4 got storage read of 8 bytes at offset 0"),
              std::string::npos)
        << m;
  }
  {
    // A replay that skips the read: its first transfer meets the storage record.
    ReplayBus bus;
    TraceError err;
    ASSERT_TRUE(bus.open_memory(bytes, err)) << err.message;
    uint16_t mosi = 0x5600, miso = 0;
    EXPECT_EQ(bus.device(0).transfer({&mosi, &miso, 1, 1'000'000, 9, false}), Status::kDiverged);
    EXPECT_NE(bus.divergence()->message().find("expected storage read of 8 bytes at offset 4 got cs0 mosi 5600"),
              std::string::npos)
        << bus.divergence()->message();
  }
}
