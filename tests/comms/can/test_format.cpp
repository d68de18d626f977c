// probe-can's text formats: candump's default line (checked against
// can-utils' own formatter, log2long, when it is installed) and cansend's
// ID#DATA.
#include <gtest/gtest.h>

#include <cstdio>
#include <sstream>

#include "probe_can/format.hpp"
#include "test_common/process.hpp"
#include "test_common/run_tool.hpp"

using probe_can::candump_line;
using probe_can::parse_cansend;

namespace {
hal::CanFrame frame(uint32_t id, std::initializer_list<uint8_t> bytes, bool ext = false) {
  hal::CanFrame f;
  f.id = id;
  f.extended = ext;
  for (uint8_t b : bytes) f.data[f.len++] = b;
  return f;
}
}  // namespace

TEST(CanFormat, CandumpLines) {
  EXPECT_EQ(candump_line("vcan0", frame(0x123, {0x11, 0x22, 0x33, 0x44})), "  vcan0  123   [4]  11 22 33 44");
  EXPECT_EQ(candump_line("sim", frame(0x5, {})), "  sim  005   [0]");
  EXPECT_EQ(candump_line("can0", frame(0x1ABCDEF0, {0xAA}, true)), "  can0  1ABCDEF0   [1]  AA");
  hal::CanFrame fd = frame(0x222, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
  fd.fd = true;
  EXPECT_EQ(candump_line("vcan0", fd), "  vcan0  222  [12]  01 02 03 04 05 06 07 08 09 0A 0B 0C");
}

TEST(CanFormat, SameFramePartAsCanUtils) {
  // log2long prints can-utils' long format (with SFF indentation and an
  // ASCII column); the ID, [len] and byte columns must match ours.
  if (!test_common::have_program("log2long")) GTEST_SKIP() << "can-utils not installed (log2long)";
  const hal::CanFrame frames[] = {frame(0x601, {0x01, 0x07}), frame(0x181, {0x39, 0x30, 0x28, 0x23, 1, 0, 0xFF, 0xFF}),
                                  frame(0x7FF, {}), frame(0x12345678, {0xAB, 0xCD}, true)};
  std::string log;
  for (const auto& f : frames) {
    char id[16];
    std::snprintf(id, sizeof id, f.extended ? "%08X" : "%03X", f.id);
    std::string data;
    for (size_t i = 0; i < f.len; ++i) {
      char b[4];
      std::snprintf(b, sizeof b, "%02X", f.data[i]);
      data += b;
    }
    log += "(0.000000) vcan0 " + std::string(id) + "#" + data + "\n";
  }
  const std::string in = test_common::temp_path("log.txt");
  FILE* fp = std::fopen(in.c_str(), "w");
  ASSERT_NE(fp, nullptr);
  std::fputs(log.c_str(), fp);
  std::fclose(fp);
  const auto r = test_common::run_tool("log2long <", in);
  ASSERT_EQ(r.code, 0) << r.err;
  std::stringstream ss(r.out);
  std::string line;
  size_t i = 0;
  while (std::getline(ss, line) && i < 4) {
    // Theirs: "(0.000000)  vcan0       601   [2]  01 07            '..'"
    const size_t q = line.find("  '");
    std::string theirs = line.substr(0, q == std::string::npos ? line.size() : q);
    theirs = theirs.substr(theirs.find("vcan0") + 5);
    theirs = theirs.substr(theirs.find_first_not_of(' '));
    while (!theirs.empty() && theirs.back() == ' ') theirs.pop_back();
    std::string ours = candump_line("vcan0", frames[i]).substr(9);  // after "  vcan0  "
    EXPECT_EQ(ours, theirs) << line;
    ++i;
  }
  EXPECT_EQ(i, 4u);
}

TEST(CanFormat, CansendParsing) {
  std::string err;
  auto f = parse_cansend("601#0107", err);
  ASSERT_TRUE(f) << err;
  EXPECT_EQ(f->id, 0x601u);
  EXPECT_FALSE(f->extended);
  ASSERT_EQ(f->len, 2);
  EXPECT_EQ(f->data[1], 0x07);
  f = parse_cansend("12345678#DE.AD.be.ef", err);
  ASSERT_TRUE(f) << err;
  EXPECT_TRUE(f->extended);
  EXPECT_EQ(f->len, 4);
  EXPECT_EQ(f->data[3], 0xEF);
  f = parse_cansend("7FF#", err);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->len, 0);
  for (const char* bad : {"601", "60#01", "800#01", "601#0", "601#0G", "601#R", "601##1", "601#112233445566778899",
                          "2FFFFFFF#00", "xyz#00"}) {
    err.clear();
    EXPECT_FALSE(parse_cansend(bad, err)) << bad;
    EXPECT_FALSE(err.empty()) << bad;
  }
}
