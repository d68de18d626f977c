// The trace file format: round trip, byte layout, and the reader's answer to
// truncated and corrupted files.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <variant>

#include "fakes.hpp"
#include "hal/trace/format.hpp"

using namespace hal::trace;
using hal::Status;

namespace {

SpiRecord spi(int64_t t, uint8_t cs, std::vector<uint16_t> mosi, std::vector<uint16_t> miso, bool hold,
              Status st = Status::kOk) {
  SpiRecord s;
  s.t_ns = t;
  s.cs = cs;
  s.hold_cs = hold;
  s.status = st;
  s.clock_hz = hold ? 1'000'000 : 2'000'000;
  s.stall_us = 9;
  s.mosi = std::move(mosi);
  s.miso = std::move(miso);
  return s;
}

Trace sample_trace() {
  Trace t;
  t.header.start_ns = -1'250'000'000;
  t.header.created_unix_s = 1'700'000'000;
  t.header.producer = "probe-fw 0.1.0";
  t.header.description = "probe-fw --hal sim --samples s.csv --record x.trc";
  t.records.push_back(OutputRecord{-1'249'000'000, 0, true, Status::kOk});
  t.records.push_back(OutputRecord{-1'248'999'000, 0, false, Status::kOk});
  t.records.push_back(spi(-1'100'000'001, 0, {0x5600}, {0xFFFF}, false));
  t.records.push_back(spi(-1'099'990'000, 0, {0x0000}, {0x4040}, false));
  t.records.push_back(DataReadyRecord{-5'000'000, -4'882'812, 0, Status::kOk, 10'000, -4'882'812});
  std::vector<uint16_t> mosi(13, 0x0000), miso(13);
  mosi[0] = 0x3E00;
  for (size_t i = 0; i < 13; ++i) miso[i] = static_cast<uint16_t>(0x1000 + i * 0x111);
  t.records.push_back(spi(-4'800'000, 1, mosi, miso, true));
  t.records.push_back(DepthRecord{-4'882'812, true, 1234.5625});
  t.records.push_back(SerialReadRecord{-4'000'000, 0, Status::kOk, 64, 0, {0x00, 0x11, 0xFF}});
  t.records.push_back(SerialReadRecord{-3'999'000, 0, Status::kTimeout, 61, 0, {}});
  t.records.push_back(DepthRecord{0, false, 0.0});
  t.records.push_back(spi(1, 1, {0xBE04}, {0x0000}, false, Status::kBusError));
  t.records.push_back(DataReadyRecord{10, 10'000'010, 1, Status::kTimeout, 10'000, 0});
  t.records.push_back(DataReadyRecord{20'000'000, 20'000'000, 0, Status::kEndOfStream, 0, 0});
  return t;
}

void expect_same(const Trace& a, const Trace& b) {
  EXPECT_EQ(a.header.version, b.header.version);
  EXPECT_EQ(a.header.start_ns, b.header.start_ns);
  EXPECT_EQ(a.header.created_unix_s, b.header.created_unix_s);
  EXPECT_EQ(a.header.producer, b.header.producer);
  EXPECT_EQ(a.header.description, b.header.description);
  ASSERT_EQ(a.records.size(), b.records.size());
  for (size_t i = 0; i < a.records.size(); ++i) EXPECT_TRUE(a.records[i] == b.records[i]) << "record " << i;
}

// Byte offsets where each record starts, and where the footer starts (last).
std::vector<size_t> record_offsets(const Trace& t) {
  std::vector<size_t> offs;
  Trace partial;
  partial.header = t.header;
  for (const auto& r : t.records) {
    offs.push_back(encode_trace(partial).size() - 17);  // minus the footer
    partial.records.push_back(r);
  }
  offs.push_back(encode_trace(partial).size() - 17);
  return offs;
}

}  // namespace

TEST(TraceCrc, MatchesTheStandardCheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(crc32_update(0, reinterpret_cast<const uint8_t*>(s), 9), 0xCBF43926u);
  // Running in pieces gives the same as in one go.
  uint32_t c = crc32_update(0, reinterpret_cast<const uint8_t*>(s), 4);
  EXPECT_EQ(crc32_update(c, reinterpret_cast<const uint8_t*>(s) + 4, 5), 0xCBF43926u);
}

// The sliced CRC (eight bytes per step) against the bit-at-a-time
// definition, on every length 0..67 and every split of it into two calls, so
// each alignment of the 8-byte steps and of the byte-wise tail is covered.
TEST(TraceCrc, SlicedEqualsBitwiseAtEveryLengthAndSplit) {
  const auto bitwise = [](const uint8_t* p, size_t n) {
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
      c ^= p[i];
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    }
    return ~c;
  };
  uint8_t buf[67];
  uint32_t x = 12345u;
  for (uint8_t& b : buf) {
    x = x * 1664525u + 1013904223u;
    b = static_cast<uint8_t>(x >> 24);
  }
  for (size_t n = 0; n <= sizeof buf; ++n) {
    const uint32_t want = bitwise(buf, n);
    ASSERT_EQ(crc32_update(0, buf, n), want) << "length " << n;
    for (size_t cut = 0; cut <= n; ++cut) {
      ASSERT_EQ(crc32_update(crc32_update(0, buf, cut), buf + cut, n - cut), want) << "length " << n << " cut " << cut;
    }
  }
}

TEST(TraceFormat, RoundTripsEveryRecordKindInMemory) {
  const Trace t = sample_trace();
  const auto bytes = encode_trace(t);
  Trace back;
  TraceError err;
  ASSERT_EQ(load_trace_memory(bytes, back, err), LoadResult::kOk) << err.message;
  expect_same(t, back);
}

TEST(TraceFormat, RoundTripsThroughAFile) {
  const Trace t = sample_trace();
  const std::string path = test_common::temp_path("roundtrip.trc");
  {
    TraceWriter w;
    TraceError err;
    ASSERT_TRUE(w.open_file(path, t.header, err)) << err.message;
    for (const auto& r : t.records) w.write(r);
    ASSERT_TRUE(w.close(err)) << err.message;
    EXPECT_EQ(w.stats().records_written, t.records.size());
  }
  Trace back;
  TraceError err;
  ASSERT_EQ(load_trace_file(path, back, err), LoadResult::kOk) << err.message;
  expect_same(t, back);
  std::remove(path.c_str());
}

TEST(TraceFormat, LayoutIsExplicitLittleEndian) {
  Trace t;
  t.header.start_ns = -2;  // FE FF FF FF FF FF FF FF
  t.header.created_unix_s = 0x0102030405060708;
  t.header.producer = "p";
  t.header.description = "dd";
  t.records.push_back(spi(0x1122334455667788, 3, {0x3E00}, {0xBEEF}, false));
  const auto b = encode_trace(t);
  const std::vector<uint8_t> expect = {
      'P', 'R', 'O', 'B', 'E', 'T', 'R', 'C', 3, 0, 0, 0,             // magic, version 3, reserved
      0xFE, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF,                  // start_ns
      8, 7, 6, 5, 4, 3, 2, 1,                                          // created
      1, 0, 'p', 2, 0, 0, 0, 'd', 'd',                                 // producer, description
      1, 27, 0, 0, 0,                                                  // spi record, 27 bytes
      0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11,                  // t_ns
      3, 0, 0,                                                         // cs, flags, status
      0x80, 0x84, 0x1E, 0x00, 9, 0, 0, 0, 1, 0, 0, 0,                  // 2 MHz, stall 9, 1 word
      0x00, 0x3E, 0xEF, 0xBE,                                          // mosi, miso
      0xFF, 12, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0,                       // footer, count 1
  };
  ASSERT_EQ(b.size(), expect.size() + 4);
  EXPECT_TRUE(std::equal(expect.begin(), expect.end(), b.begin()));
  const uint32_t crc = crc32_update(0, b.data(), b.size() - 4);
  EXPECT_EQ(b[b.size() - 4], crc & 0xFF);
  EXPECT_EQ(b[b.size() - 1], crc >> 24);
}

// The two records of format version 2, byte by byte (hal/trace/README.md).
TEST(TraceFormat, DepthAndSerialReadLayout) {
  Trace t;
  t.records.push_back(DepthRecord{0x0102030405060708, true, 1.5});
  t.records.push_back(SerialReadRecord{-1, 0, Status::kTimeout, 64, 7, {0xAB, 0xCD}});
  const auto b = encode_trace(t);
  const std::vector<uint8_t> expect = {
      4, 17, 0, 0, 0,                                  // depth record, 17 bytes
      8, 7, 6, 5, 4, 3, 2, 1,                          // t_ns: the sample asked about
      1,                                               // valid
      0, 0, 0, 0, 0, 0, 0xF8, 0x3F,                    // md_m = 1.5 (binary64)
      5, 24, 0, 0, 0,                                  // serial-read record, 22 + 2 bytes
      0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF,  // t_ns = -1
      0, static_cast<uint8_t>(Status::kTimeout),       // port, status
      64, 0, 0, 0, 7, 0, 0, 0, 2, 0, 0, 0,             // cap, timeout_us, byte count
      0xAB, 0xCD,                                      // the bytes
  };
  const size_t header = encode_trace(Trace{}).size() - 17;
  ASSERT_EQ(b.size(), header + expect.size() + 17);
  EXPECT_TRUE(std::equal(expect.begin(), expect.end(), b.begin() + static_cast<std::ptrdiff_t>(header)));
  Trace back;
  TraceError err;
  ASSERT_EQ(load_trace_memory(b, back, err), LoadResult::kOk) << err.message;
  expect_same(t, back);
}

// The record of format version 3, byte by byte (hal/trace/README.md), and
// its round trip: a read that returned the blob, one that failed (no bytes).
TEST(TraceFormat, StorageReadLayoutAndRoundTrip) {
  Trace t;
  t.records.push_back(StorageReadRecord{0x0102030405060708, Status::kOk, 4096, 0x10, 3, {0xAB, 0xCD, 0xEF}});
  t.records.push_back(StorageReadRecord{0x0102030405060709, Status::kIoError, 64, 0, 308, {}});
  const auto b = encode_trace(t);
  const std::vector<uint8_t> expect = {
      6, 24, 0, 0, 0,                                  // storage-read record, 21 + 3 bytes
      8, 7, 6, 5, 4, 3, 2, 1,                          // t_ns
      0,                                               // status
      0x00, 0x10, 0, 0, 0x10, 0, 0, 0, 3, 0, 0, 0,     // storage_bytes 4096, offset 16, len 3
      0xAB, 0xCD, 0xEF,                                // the bytes read
      6, 21, 0, 0, 0,                                  // a failed read: no bytes
      9, 7, 6, 5, 4, 3, 2, 1,
      static_cast<uint8_t>(Status::kIoError),
      64, 0, 0, 0, 0, 0, 0, 0, 0x34, 0x01, 0, 0,       // storage_bytes 64, offset 0, len 308
  };
  const size_t header = encode_trace(Trace{}).size() - 17;
  ASSERT_EQ(b.size(), header + expect.size() + 17);
  EXPECT_TRUE(std::equal(expect.begin(), expect.end(), b.begin() + static_cast<std::ptrdiff_t>(header)));
  Trace back;
  TraceError err;
  ASSERT_EQ(load_trace_memory(b, back, err), LoadResult::kOk) << err.message;
  EXPECT_EQ(back.header.version, 3u);
  expect_same(t, back);
}

// A storage read whose byte count does not fit its status and length is
// refused by the reader and kept out of a file by the writer.
TEST(TraceFormat, StorageReadBytesMustMatchItsLength) {
  Trace t;
  t.records.push_back(StorageReadRecord{5, Status::kOk, 4096, 0, 2, {1, 2}});
  auto b = encode_trace(t);
  const size_t at = encode_trace(Trace{}).size() - 17 + 5;  // the record's payload
  b[at + 17] = 3;                                           // len 3 for two bytes
  const uint32_t crc = crc32_update(0, b.data(), b.size() - 4);
  for (int i = 0; i < 4; ++i) b[b.size() - 4 + static_cast<size_t>(i)] = static_cast<uint8_t>(crc >> (8 * i));
  Trace back;
  TraceError err;
  ASSERT_EQ(load_trace_memory(b, back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kBadRecord);
  EXPECT_NE(err.message.find("storage-read record 0"), std::string::npos) << err.message;
  EXPECT_NE(err.message.find("2 bytes for a read of 3"), std::string::npos) << err.message;
  std::vector<uint8_t> bytes;
  TraceWriter w;
  ASSERT_TRUE(w.open_memory(bytes, {}, err));
  w.write(StorageReadRecord{0, Status::kOk, 4096, 0, 3, {1, 2}});       // fewer bytes than asked
  w.write(StorageReadRecord{0, Status::kTimeout, 4096, 0, 2, {1, 2}});  // bytes from a failed read
  EXPECT_FALSE(w.close(err));
  EXPECT_EQ(w.stats().records_rejected, 2u);
}

// A version 1 file (before the depth and serial-read records) still reads;
// a version 2 record inside one is refused, by name; the same for version 2
// and the storage read of version 3.
TEST(TraceReader, ReadsVersions1And2AndRefusesTheirMissingKinds) {
  const auto with_version = [](Trace t, uint8_t version) {
    auto b = encode_trace(t);
    b[8] = version;
    const uint32_t crc = crc32_update(0, b.data(), b.size() - 4);
    for (int i = 0; i < 4; ++i) b[b.size() - 4 + static_cast<size_t>(i)] = static_cast<uint8_t>(crc >> (8 * i));
    return b;
  };
  Trace v1 = sample_trace();
  std::erase_if(v1.records, [](const TraceRecord& r) {
    return std::holds_alternative<DepthRecord>(r) || std::holds_alternative<SerialReadRecord>(r);
  });
  Trace back;
  TraceError err;
  ASSERT_EQ(load_trace_memory(with_version(v1, 1), back, err), LoadResult::kOk) << err.message;
  EXPECT_EQ(back.header.version, 1u);
  v1.header.version = 1;
  expect_same(v1, back);

  ASSERT_EQ(load_trace_memory(with_version(sample_trace(), 1), back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kBadRecord);
  EXPECT_NE(err.message.find("a depth record in a version 1 file"), std::string::npos) << err.message;

  // Version 2 (before the storage read) reads too, and refuses a storage
  // read by name, as version 1 refuses a depth record.
  Trace v2 = sample_trace();
  ASSERT_EQ(load_trace_memory(with_version(v2, 2), back, err), LoadResult::kOk) << err.message;
  EXPECT_EQ(back.header.version, 2u);
  v2.header.version = 2;
  expect_same(v2, back);
  v2.records.insert(v2.records.begin() + 2, StorageReadRecord{-1'249'000'000, Status::kOk, 4096, 0, 1, {0x5A}});
  ASSERT_EQ(load_trace_memory(with_version(v2, 2), back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kBadRecord);
  EXPECT_NE(err.message.find("record 2"), std::string::npos) << err.message;
  EXPECT_NE(err.message.find("a storage-read record in a version 2 file (it came with version 3)"), std::string::npos)
      << err.message;
  ASSERT_EQ(load_trace_memory(with_version(v2, 1), back, err), LoadResult::kFailed);
  EXPECT_NE(err.message.find("a storage-read record in a version 1 file"), std::string::npos) << err.message;
}

// Fields the reader checks in the version 2 records.
TEST(TraceReader, RefusesBadDepthAndSerialReadFields) {
  const auto one = [](const TraceRecord& r) {
    Trace t;
    t.records.push_back(r);
    return encode_trace(t);
  };
  const size_t at = encode_trace(Trace{}).size() - 17 + 5;  // the first record's payload
  const auto patched = [](std::vector<uint8_t> b) {
    const uint32_t crc = crc32_update(0, b.data(), b.size() - 4);
    for (int i = 0; i < 4; ++i) b[b.size() - 4 + static_cast<size_t>(i)] = static_cast<uint8_t>(crc >> (8 * i));
    return b;
  };
  Trace back;
  TraceError err;
  auto b = one(DepthRecord{5, true, 2.0});
  b[at + 8] = 2;  // valid is neither 0 nor 1
  ASSERT_EQ(load_trace_memory(patched(b), back, err), LoadResult::kFailed);
  EXPECT_NE(err.message.find("depth record 0"), std::string::npos) << err.message;
  EXPECT_NE(err.message.find("valid 2"), std::string::npos) << err.message;
  b = one(DepthRecord{5, true, 2.0});
  b[at + 16] = 0x7F;  // exponent all ones (byte 7 and the top of byte 6): md_m = +Inf
  b[at + 15] = 0xF0;
  ASSERT_EQ(load_trace_memory(patched(b), back, err), LoadResult::kFailed);
  EXPECT_NE(err.message.find("not a finite reading"), std::string::npos) << err.message;
  b = one(SerialReadRecord{5, 0, Status::kOk, 2, 0, {1, 2}});
  b[at + 10] = 1;  // cap 1 for two bytes returned
  ASSERT_EQ(load_trace_memory(patched(b), back, err), LoadResult::kFailed);
  EXPECT_NE(err.message.find("2 bytes returned for a read of at most 1"), std::string::npos) << err.message;
  b = one(SerialReadRecord{5, 0, Status::kOk, 2, 0, {1, 2}});
  b[at + 18] = 3;  // byte count disagrees with the record length
  ASSERT_EQ(load_trace_memory(patched(b), back, err), LoadResult::kFailed);
  EXPECT_NE(err.message.find("does not match length"), std::string::npos) << err.message;
  // The writer keeps such records out of a file.
  std::vector<uint8_t> bytes;
  TraceWriter w;
  ASSERT_TRUE(w.open_memory(bytes, {}, err));
  w.write(SerialReadRecord{0, 0, Status::kOk, 1, 0, {1, 2}});
  w.write(DepthRecord{0, true, std::numeric_limits<double>::quiet_NaN()});
  EXPECT_FALSE(w.close(err));
  EXPECT_EQ(w.stats().records_rejected, 2u);
}

TEST(TraceFormat, WriterRefusesRecordsTheReaderWouldReject) {
  std::vector<uint8_t> bytes;
  TraceWriter w;
  TraceError err;
  ASSERT_TRUE(w.open_memory(bytes, {}, err));
  w.write(spi(0, 0, {1, 2}, {3, 4}, false));  // two words, no hold_cs: two assertions
  w.write(spi(0, 0, {}, {}, true));
  w.write(spi(0, 0, {1, 2}, {3}, true));
  w.write(spi(0, 0, {1}, {3}, false));
  EXPECT_FALSE(w.close(err));
  EXPECT_EQ(w.stats().records_rejected, 3u);
  EXPECT_NE(err.message.find("3 invalid records"), std::string::npos) << err.message;
  Trace back;
  ASSERT_EQ(load_trace_memory(bytes, back, err), LoadResult::kOk) << err.message;
  EXPECT_EQ(back.records.size(), 1u);
}

TEST(TraceReader, EveryTruncationIsAnErrorAndSalvageKeepsWholeRecords) {
  const Trace t = sample_trace();
  const auto bytes = encode_trace(t);
  const auto offs = record_offsets(t);
  const size_t header_end = offs.front();
  for (size_t len = 0; len < bytes.size(); ++len) {
    const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(len));
    Trace back;
    TraceError err;
    ASSERT_EQ(load_trace_memory(cut, back, err), LoadResult::kFailed) << "length " << len;
    EXPECT_EQ(err.kind, TraceError::Kind::kTruncated) << "length " << len << ": " << err.message;
    EXPECT_TRUE(back.records.empty());
    EXPECT_EQ(err.message.find('\n'), std::string::npos);
    EXPECT_NE(err.message.find(len == 0 ? "empty" : "truncated"), std::string::npos) << err.message;

    TraceError serr;
    const LoadResult r = load_trace_memory(cut, back, serr, LoadOptions{true});
    if (len < header_end) {
      EXPECT_EQ(r, LoadResult::kFailed) << "length " << len;
      continue;
    }
    ASSERT_EQ(r, LoadResult::kSalvaged) << "length " << len;
    size_t whole = 0;
    while (whole + 1 < offs.size() && offs[whole + 1] <= len) ++whole;
    ASSERT_EQ(back.records.size(), whole) << "length " << len;
    for (size_t i = 0; i < whole; ++i) EXPECT_TRUE(back.records[i] == t.records[i]);
    EXPECT_EQ(serr.record_index, whole);
    EXPECT_NE(serr.message.find("salvaged " + std::to_string(whole) + " records"), std::string::npos)
        << serr.message;
  }
}

TEST(TraceReader, TruncationMessageNamesRecordAndByte) {
  const Trace t = sample_trace();
  const auto bytes = encode_trace(t);
  const auto offs = record_offsets(t);
  // Cut in the middle of record 5 (the burst).
  const size_t len = offs[5] + 20;
  const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(len));
  Trace back;
  TraceError err;
  ASSERT_EQ(load_trace_memory(cut, back, err), LoadResult::kFailed);
  EXPECT_EQ(err.record_index, 5u);
  EXPECT_NE(err.message.find("record 5 at byte " + std::to_string(offs[5])), std::string::npos) << err.message;
  EXPECT_NE(err.message.find("ends at byte " + std::to_string(len)), std::string::npos) << err.message;
  // Cut exactly before the footer: no footer.
  const std::vector<uint8_t> nofooter(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(offs.back()));
  ASSERT_EQ(load_trace_memory(nofooter, back, err), LoadResult::kFailed);
  EXPECT_NE(err.message.find("no footer"), std::string::npos) << err.message;
}

TEST(TraceReader, EverySingleBitFlipIsDetected) {
  const Trace t = sample_trace();
  const auto bytes = encode_trace(t);
  for (size_t i = 0; i < bytes.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      auto bad = bytes;
      bad[i] = static_cast<uint8_t>(bad[i] ^ (1u << bit));
      Trace back;
      TraceError err;
      ASSERT_EQ(load_trace_memory(bad, back, err), LoadResult::kFailed) << "byte " << i << " bit " << bit;
      EXPECT_FALSE(err.message.empty());
      EXPECT_EQ(err.message.find('\n'), std::string::npos);
      EXPECT_LE(err.byte_offset, bytes.size());
    }
  }
}

TEST(TraceReader, NamesBadMagicVersionCrcAndTrailingBytes) {
  const auto good = encode_trace(sample_trace());
  Trace back;
  TraceError err;

  auto b = good;
  b[2] = 'X';
  ASSERT_EQ(load_trace_memory(b, back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kBadMagic);
  EXPECT_NE(err.message.find("bad magic at byte 2"), std::string::npos) << err.message;

  b = good;
  b[8] = 4;
  ASSERT_EQ(load_trace_memory(b, back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kBadVersion);
  EXPECT_NE(err.message.find("version 4 (this reader knows 1 to 3)"), std::string::npos) << err.message;
  b[8] = 0;
  ASSERT_EQ(load_trace_memory(b, back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kBadVersion);

  b = good;
  b[b.size() - 30] ^= 0x01;  // inside the last record's payload
  ASSERT_EQ(load_trace_memory(b, back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kBadCrc);
  EXPECT_NE(err.message.find("CRC mismatch"), std::string::npos) << err.message;
  // A corrupt file is not salvageable: its records are not to be trusted.
  EXPECT_EQ(load_trace_memory(b, back, err, LoadOptions{true}), LoadResult::kFailed);

  b = good;
  b.push_back(0);
  ASSERT_EQ(load_trace_memory(b, back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kBadFooter);
  EXPECT_NE(err.message.find("after the footer"), std::string::npos) << err.message;

  const std::vector<uint8_t> text = {'t', '_', 's', ',', 'a'};
  ASSERT_EQ(load_trace_memory(text, back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kBadMagic);
}

TEST(TraceReader, UnknownRecordKindNamesRecordAndByte) {
  const Trace t = sample_trace();
  auto b = encode_trace(t);
  const auto offs = record_offsets(t);
  b[offs[3]] = 0x07;
  Trace back;
  TraceError err;
  ASSERT_EQ(load_trace_memory(b, back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kBadRecord);
  EXPECT_EQ(err.record_index, 3u);
  EXPECT_EQ(err.byte_offset, offs[3]);
  EXPECT_NE(err.message.find("record 3 at byte " + std::to_string(offs[3]) + ": unknown record kind 0x07"),
            std::string::npos)
      << err.message;
}

TEST(TraceReader, MissingFileIsOneLine) {
  Trace back;
  TraceError err;
  ASSERT_EQ(load_trace_file("/nonexistent/dir/x.trc", back, err), LoadResult::kFailed);
  EXPECT_EQ(err.kind, TraceError::Kind::kIo);
  EXPECT_NE(err.message.find("/nonexistent/dir/x.trc: cannot open"), std::string::npos) << err.message;
}

TEST(TraceWriter, DiskFullIsCountedAndWhatWasWrittenSalvages) {
  const Trace t = sample_trace();
  std::vector<uint8_t> disk;
  TraceWriter w;
  TraceError err;
  // Room for the header and a little: the 64 KiB blocks fail part way.
  ASSERT_TRUE(w.open_sink(std::make_unique<trace_test::FillingSink>(disk, 100'000), t.header, err)) << err.message;
  const size_t total = 20'000;
  for (size_t i = 0; i < total; ++i) w.write(t.records[i % t.records.size()]);
  EXPECT_FALSE(w.close(err));
  const auto& st = w.stats();
  EXPECT_GE(st.write_errors, 1u);
  EXPECT_GT(st.records_dropped, 0u);
  EXPECT_EQ(st.records_written + st.records_dropped, total);
  EXPECT_NE(err.message.find("No space left on device"), std::string::npos) << err.message;
  EXPECT_NE(err.message.find(std::to_string(st.records_dropped) + " records lost"), std::string::npos)
      << err.message;

  Trace back;
  ASSERT_EQ(load_trace_memory(disk, back, err, LoadOptions{true}), LoadResult::kSalvaged) << err.message;
  EXPECT_GE(back.records.size(), st.records_written);
  EXPECT_LT(back.records.size(), total);
  for (size_t i = 0; i < back.records.size(); ++i) {
    ASSERT_TRUE(back.records[i] == t.records[i % t.records.size()]) << i;
  }
}

TEST(TraceWriter, UnwritableFileFailsAtOpen) {
  TraceWriter w;
  TraceError err;
  EXPECT_FALSE(w.open_file("/nonexistent/dir/x.trc", {}, err));
  EXPECT_NE(err.message.find("cannot create"), std::string::npos) << err.message;
  if (std::FILE* f = std::fopen("/dev/full", "wb")) {
    std::fclose(f);
    EXPECT_FALSE(w.open_file("/dev/full", {}, err));
    EXPECT_NE(err.message.find("cannot write trace header"), std::string::npos) << err.message;
  }
  // Writing to a writer that is not open drops, never crashes.
  w.write(OutputRecord{});
  EXPECT_EQ(w.stats().records_dropped, 1u);
}
