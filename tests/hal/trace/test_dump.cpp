// The probe-trace binary: the `dump` line format (DESIGN.md §6, contract),
// `dump --events`, `info`, and its one-line errors.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "fakes.hpp"
#include "hal/trace/format.hpp"
#include "hal/trace/text.hpp"
#include "test_common/run_tool.hpp"

using namespace hal::trace;
using hal::Status;

namespace {

using Result = test_common::ToolResult;
using test_common::count_lines;

Result run_tool(const std::string& args) { return test_common::run_tool(PROBE_TRACE_BIN, args); }

SpiRecord spi(int64_t t, uint8_t cs, std::vector<uint16_t> mosi, std::vector<uint16_t> miso) {
  SpiRecord s;
  s.t_ns = t;
  s.cs = cs;
  s.hold_cs = mosi.size() > 1;
  s.clock_hz = 1'000'000;
  s.mosi = std::move(mosi);
  s.miso = std::move(miso);
  return s;
}

Trace dump_trace() {
  Trace t;
  t.header.start_ns = -2'000'000;
  t.header.created_unix_s = 1'700'000'000;
  t.header.producer = "test";
  t.header.description = "probe-sim --scenario case1 --seed 1 --trace x.trc";
  t.records.push_back(OutputRecord{-1'800'000, 0, true, Status::kOk});
  t.records.push_back(spi(-1'500, 0, {0x5600}, {0xFFFF}));          // floor: -2 us
  t.records.push_back(spi(-1'000, 1, {0x0000}, {0x4040}));          // exactly -1 us
  t.records.push_back(DataReadyRecord{-999, 4'000, 0, Status::kOk, 10'000, 3'999});
  t.records.push_back(spi(999, 0, {0x3E00, 0x0000, 0x0000}, {0xFFFF, 0x0010, 0x1234}));  // 0 us
  t.records.push_back(DataReadyRecord{5'000, 10'005'000, 1, Status::kTimeout, 10'000, 0});
  t.records.push_back(spi(1'234'567, 1, {0xabcd}, {0x00ef}));
  return t;
}

std::string write_file(const std::string& leaf, const std::vector<uint8_t>& bytes) {
  const std::string path = test_common::temp_path(leaf);
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return path;
}

}  // namespace

TEST(ProbeTraceDump, PrintsExactlyOneLinePerChipSelectAssertion) {
  const std::string path = write_file("dump.trc", encode_trace(dump_trace()));
  const Result r = run_tool("dump '" + path + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(r.out,
            "-2 0 5600 FFFF\n"
            "-1 1 0000 4040\n"
            "0 0 3E00,0000,0000 FFFF,0010,1234\n"
            "1234 1 ABCD 00EF\n");
  std::remove(path.c_str());
}

TEST(ProbeTraceDump, EventsAddHashLinesInRecordOrder) {
  const std::string path = write_file("events.trc", encode_trace(dump_trace()));
  const Result r = run_tool("dump --events '" + path + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out,
            "# -1800 output line 0 active\n"
            "-2 0 5600 FFFF\n"
            "-1 1 0000 4040\n"
            "# -1 data-ready line 0 ok edge_us 3 timeout_us 10000 done_us 4\n"
            "0 0 3E00,0000,0000 FFFF,0010,1234\n"
            "# 5 data-ready line 1 timeout timeout_us 10000 done_us 10005\n"
            "1234 1 ABCD 00EF\n");
  std::remove(path.c_str());
}

// Format version 2's records: dump shows SPI lines only (the contract);
// --events adds depth readings and link reads that returned bytes; info
// counts them.
TEST(ProbeTraceDump, DepthAndLinkReadsAreEventsAndCounted) {
  Trace t = dump_trace();
  t.records.insert(t.records.begin() + 4, DepthRecord{3'999, true, 1234.5});
  t.records.insert(t.records.begin() + 5, DepthRecord{4'000, false, 0.0});
  t.records.insert(t.records.begin() + 6, SerialReadRecord{4'500, 0, Status::kOk, 64, 0, {1, 2, 3}});
  t.records.insert(t.records.begin() + 7, SerialReadRecord{4'600, 0, Status::kTimeout, 61, 0, {}});
  t.records.insert(t.records.begin() + 8, SerialReadRecord{4'700, 0, Status::kIoError, 64, 0, {}});
  const std::string path = write_file("v2.trc", encode_trace(t));
  Result r = run_tool("dump '" + path + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out,
            "-2 0 5600 FFFF\n"
            "-1 1 0000 4040\n"
            "0 0 3E00,0000,0000 FFFF,0010,1234\n"
            "1234 1 ABCD 00EF\n");
  r = run_tool("dump --events '" + path + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("# -1 data-ready line 0 ok edge_us 3 timeout_us 10000 done_us 4\n"
                       "# 3 depth md_m 1234.5000\n"
                       "# 4 serial-read port 0 ok bytes 3\n"
                       "# 4 serial-read port 0 i/o-error bytes 0\n"
                       "0 0 3E00"),
            std::string::npos)
      << r.out;
  r = run_tool("info '" + path + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("records       12 (spi 4, data-ready 2, output 1, depth 2, serial-read 3)\n"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("depth         2 queries, 1 with a reading\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("serial 0      3 reads, 3 bytes received\n"), std::string::npos) << r.out;
  std::remove(path.c_str());
}

// Format version 3's storage read: an event with the CRC-32 of the bytes
// read (the calibration blob), counted and described by info.
TEST(ProbeTraceDump, StorageReadIsAnEventAndCounted) {
  Trace t = dump_trace();
  t.records.insert(t.records.begin(), StorageReadRecord{-1'900'000, Status::kOk, 4096, 0, 3, {1, 2, 3}});
  const std::string path = write_file("v3.trc", encode_trace(t));
  const uint8_t blob[] = {1, 2, 3};
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08X", crc32_update(0, blob, 3));
  Result r = run_tool("dump --events '" + path + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(std::string("# -1900 storage-read offset 0 len 3 ok crc32 ") + crc + "\n"), std::string::npos)
      << r.out;
  r = run_tool("info '" + path + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("records       8 (spi 4, data-ready 2, output 1, storage-read 1)\n"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find(std::string("storage       read of 3 bytes at offset 0: ok, crc32 ") + crc + "\n"),
            std::string::npos)
      << r.out;
  std::remove(path.c_str());
}

TEST(ProbeTraceDump, SameLinesAsTheLibraryFormatter) {
  // Guards the formatter itself against the contract, independent of the tool.
  SpiRecord s = spi(-1, 7, {0x0001, 0xFFFF}, {0xA5A5, 0x0000});
  EXPECT_EQ(format_dump_line(s), "-1 7 0001,FFFF A5A5,0000");
  EXPECT_EQ(floor_us(-1), -1);
  EXPECT_EQ(floor_us(-1000), -1);
  EXPECT_EQ(floor_us(-1001), -2);
  EXPECT_EQ(floor_us(999), 0);
  EXPECT_EQ(floor_us(INT64_MIN), INT64_MIN / 1000 - 1);
  EXPECT_EQ(format_seconds(-1'500'000), "-0.001500");
  EXPECT_EQ(format_seconds(1'234'567'890), "1.234567");
}

TEST(ProbeTraceInfo, SummarisesHeaderCountsAndDuration) {
  const std::string path = write_file("info.trc", encode_trace(dump_trace()));
  const Result r = run_tool("info '" + path + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("format        version 3\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("description   probe-sim --scenario case1 --seed 1 --trace x.trc\n"), std::string::npos);
  EXPECT_NE(r.out.find("created       2023-11-14T22:13:20Z\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("records       7 (spi 4, data-ready 2, output 1)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("duration      0.011805 s\n"), std::string::npos) << r.out;  // -1.8 ms .. 10.005 ms
  EXPECT_NE(r.out.find("cs0           2 transfers (1 bursts, 1 frames), 4 words, 0 failed\n"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("cs1           2 transfers (0 bursts, 2 frames), 2 words, 0 failed\n"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("data-ready 1  1 waits (0 edges, 1 timeouts, 0 end of stream, 0 other)\n"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("crc           "), std::string::npos);
  std::remove(path.c_str());
}

TEST(ProbeTraceCli, BadFilesGiveOneLineAndNonZeroExit) {
  const auto good = encode_trace(dump_trace());
  {
    const Result r = run_tool("dump /nonexistent/x.trc");
    EXPECT_NE(r.code, 0);
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(count_lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("/nonexistent/x.trc: cannot open"), std::string::npos) << r.err;
  }
  {
    auto bad = good;
    bad[bad.size() - 19] ^= 0x04;  // a MISO byte of the last record
    const std::string path = write_file("crc.trc", bad);
    for (const char* cmd : {"dump ", "dump --events ", "info "}) {
      const Result r = run_tool(cmd + ("'" + path + "'"));
      EXPECT_EQ(r.code, 1) << cmd;
      EXPECT_EQ(r.out, "") << cmd << ": nothing printed from a corrupt file";
      EXPECT_EQ(count_lines(r.err), 1u) << r.err;
      EXPECT_NE(r.err.find("CRC mismatch"), std::string::npos) << r.err;
    }
    std::remove(path.c_str());
  }
  {
    // Truncated: refused, unless salvaged, and then it says so.
    const std::vector<uint8_t> cut(good.begin(), good.end() - 30);
    const std::string path = write_file("cut.trc", cut);
    Result r = run_tool("dump '" + path + "'");
    EXPECT_EQ(r.code, 1);
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(count_lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
    r = run_tool("dump --salvage '" + path + "'");
    EXPECT_EQ(r.code, 0);
    EXPECT_EQ(r.out, "-2 0 5600 FFFF\n-1 1 0000 4040\n0 0 3E00,0000,0000 FFFF,0010,1234\n");
    EXPECT_EQ(count_lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("salvaged"), std::string::npos) << r.err;
    std::remove(path.c_str());
  }
  {
    const std::string path = write_file("text.trc", {'h', 'e', 'l', 'l', 'o', '\n'});
    const Result r = run_tool("dump '" + path + "'");
    EXPECT_EQ(r.code, 1);
    EXPECT_EQ(count_lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("not a probe SPI trace"), std::string::npos) << r.err;
    std::remove(path.c_str());
  }
  {
    const Result r = run_tool("dump '" + test_common::test_dir().string() + "'");
    EXPECT_NE(r.code, 0);
    EXPECT_EQ(count_lines(r.err), 1u) << r.err;
  }
}

TEST(ProbeTraceCli, BadArgumentsGiveOneLineAndHelpWorks) {
  for (const char* args : {"", "dump", "frobnicate x.trc", "dump --bogus x.trc", "info a.trc b.trc"}) {
    const Result r = run_tool(args);
    EXPECT_EQ(r.code, 2) << "'" << args << "': " << r.err;
    EXPECT_EQ(count_lines(r.err), 1u) << "'" << args << "': " << r.err;
    EXPECT_EQ(r.err.rfind("probe-trace: ", 0), 0u) << r.err;
  }
  const Result h = run_tool("--help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("dump"), std::string::npos);
  EXPECT_NE(h.out.find("info"), std::string::npos);
  const Result hd = run_tool("dump --help");
  EXPECT_EQ(hd.code, 0);
  EXPECT_NE(hd.out.find("--events"), std::string::npos);
}
