// CAN tool bus HIL: probe-fw on the simulated bus (--can sim:GROUP:PORT,
// --realtime) and probe-can as the second process: `probe-can dump` receives
// the telemetry subset (0x181 angles, 0x281 status) in candump's format, and
// commands sent with `probe-can send` get their ack (or nack) on 0x581.
// Each test process uses its own port, so parallel tests never share a bus.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "test_common/process.hpp"
#include "test_common/run_tool.hpp"

namespace {

using test_common::Process;
using test_common::run_tool;
using test_common::temp_path;

struct Line {
  std::string id;
  std::vector<unsigned> bytes;
  std::string note;
};

// "  sim  281   [8]  1B 80 ... 00  # status 0x801B tick 40 seq 5 nacks 0"
bool parse_line(const std::string& s, Line& out) {
  std::stringstream ss(s);
  std::string ifname, len;
  if (!(ss >> ifname >> out.id >> len) || ifname != "sim" || len.size() < 3) return false;
  const unsigned n = static_cast<unsigned>(std::stoul(len.substr(1, len.size() - 2)));
  out.bytes.clear();
  for (unsigned i = 0; i < n; ++i) {
    std::string b;
    if (!(ss >> b)) return false;
    out.bytes.push_back(static_cast<unsigned>(std::stoul(b, nullptr, 16)));
  }
  std::getline(ss, out.note);
  return true;
}

uint32_t status_tick(const Line& l) { return l.bytes[2] | l.bytes[3] << 8 | l.bytes[4] << 16 | uint32_t(l.bytes[5]) << 24; }

}  // namespace

TEST(CanHil, DumpSeesTelemetryAndCommandsAreAcked) {
  const std::string bus = "sim:239.255.67.80:" + std::to_string(30000 + getpid() % 20000);
  const std::string full = temp_path("S_full.csv"), samples = temp_path("S.csv");
  ASSERT_EQ(run_tool(PROBE_SIM_BIN, "--scenario case1 --seed 9001 --samples " + full + " --truth " +
                                        temp_path("T.csv")).code, 0);
  ASSERT_EQ(test_common::run_shell("head -n 1229 " + full + " > " + samples).code, 0);  // 6 s

  Process dump, fw;
  const std::string dump_out = temp_path("dump.txt");
  ASSERT_TRUE(dump.start({PROBE_CAN_BIN, "dump", "--bus", bus, "--timeout", "20", "--decode"}, dump_out,
                         temp_path("dump.err")));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let it join the group
  const std::string fw_out = temp_path("fw.out"), fw_err = temp_path("fw.err");
  ASSERT_TRUE(fw.start({PROBE_FW_BIN, "--hal", "sim", "--samples", samples, "--calib", "sim", "--can", bus, "--realtime"}, fw_out, fw_err));
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));  // boot + some telemetry at decimation 8

  // ping, sequence 7: ack with value 1.0f (protocol version) = 00 00 80 3F.
  auto r = run_tool(PROBE_CAN_BIN, "send --bus " + bus + " 601#0107 --wait-reply 3");
  EXPECT_EQ(r.code, 0) << r.out << r.err << test_common::slurp(fw_err);
  EXPECT_NE(r.out.find("  sim  581   [8]  01 07 00 00 00 00 80 3F"), std::string::npos) << r.out;
  // An unknown command: nack, result 1 (unknown command), exit 1.
  r = run_tool(PROBE_CAN_BIN, "send --bus " + bus + " 601#0908 --wait-reply 3");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("  sim  581   [8]  09 08 01 00 00 00 00 00"), std::string::npos) << r.out;
  // Telemetry every 16 ticks from now on: ack value 16.0f = 00 00 80 41.
  r = run_tool(PROBE_CAN_BIN, "send --bus " + bus + " 601#02091000 --wait-reply 3");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("  sim  581   [8]  02 09 00 00 00 00 80 41"), std::string::npos) << r.out;

  EXPECT_EQ(fw.wait(15.0), 0) << test_common::slurp(fw_err);
  dump.stop();
  const std::string fw_stdout = test_common::slurp(fw_out);
  EXPECT_NE(fw_stdout.find("commands acked 2, nacked 1"), std::string::npos) << fw_stdout;

  std::stringstream ss(test_common::slurp(dump_out));
  std::string s;
  int telemetry = 0, status = 0, acks = 0, bad_lines = 0;
  int steps8 = 0, steps16 = 0, other_steps = 0, seq_gaps = 0, valid_azimuths = 0;
  Line prev_status;
  bool have_prev = false;
  while (std::getline(ss, s)) {
    Line l;
    if (!parse_line(s, l)) {
      ++bad_lines;
      continue;
    }
    if (l.id == "181") {
      ASSERT_EQ(l.bytes.size(), 8u) << s;
      ++telemetry;
      const unsigned az = l.bytes[0] | l.bytes[1] << 8, inc = l.bytes[2] | l.bytes[3] << 8;
      EXPECT_TRUE(az == 0xFFFF || az < 36000) << s;
      EXPECT_TRUE(inc == 0xFFFF || inc <= 18000) << s;
      if (az != 0xFFFF) ++valid_azimuths;
      EXPECT_NE(l.note.find("# telemetry az"), std::string::npos) << s;
    } else if (l.id == "281") {
      ASSERT_EQ(l.bytes.size(), 8u) << s;
      ++status;
      if (have_prev) {
        const uint32_t step = status_tick(l) - status_tick(prev_status);
        if (step == 8) ++steps8;
        else if (step == 16) ++steps16;
        else ++other_steps;
        if (((prev_status.bytes[6] + 1) & 0xFF) != l.bytes[6]) ++seq_gaps;
      }
      prev_status = l;
      have_prev = true;
    } else if (l.id == "581") {
      ++acks;
    }
  }
  EXPECT_EQ(bad_lines, 0);
  EXPECT_EQ(acks, 3) << "the dump sees the probe's replies too";
  // ~6 s at 25.6 Hz then 12.8 Hz: tens of frames of each kind.
  EXPECT_GT(telemetry, 40);
  EXPECT_EQ(telemetry, status) << "one status per telemetry set";
  EXPECT_GT(valid_azimuths, 10) << "the KF is valid from ~4.9 s";
  EXPECT_GT(steps8, 20) << "telemetry every 8 ticks before set-decimation";
  EXPECT_GT(steps16, 5) << "and every 16 after it";
  EXPECT_LE(other_steps, 1) << "only at the switch";
  EXPECT_EQ(seq_gaps, 0) << "no frame lost on the loopback bus";
  std::printf("measured: %d telemetry + %d status frames, %d steps of 8 ticks, %d of 16\n", telemetry, status,
              steps8, steps16);
}
