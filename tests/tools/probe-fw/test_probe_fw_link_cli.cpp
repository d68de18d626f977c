// probe-fw's link options as a user runs them: --rs485 into a file (the
// stream decodes to the same telemetry as --out), --baud and --rs485-mode
// validation, --realtime pacing, and paths that cannot be a link. (Modbus
// mode has its own tests.)
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "probe/csv.hpp"
#include "test_common/run_tool.hpp"

namespace {

using test_common::ToolResult;
using test_common::slurp;

ToolResult run(const std::string& args) { return test_common::run_tool(PROBE_FW_BIN, args); }

/// A still, level probe: n rows at 204.8 Hz, both units.
std::string samples(const std::string& name, int n) {
  const std::string path = test_common::temp_path(name);
  std::ofstream f(path);
  f << probe::kSampleHeader << "\n";
  for (int i = 0; i < n; ++i) {
    char row[256];
    std::snprintf(row, sizeof row, "%.9f,0.1,0.2,%.3f,0,0,1,160,0,-537,25,0.1,0.2,0.3,0,0,1,160,0,-537,25,\n",
                  i / 204.8, 0.04 * (i % 7));
    f << row;
  }
  return path;
}

TEST(ProbeFwLinkCli, StreamIntoAFileDecodesWholeAndMatchesOut) {
  const std::string in = samples("s.csv", 600), stream = test_common::temp_path("stream.bin"),
                    out = test_common::temp_path("o.csv");
  const ToolResult r = run("--hal sim --samples " + in + " --rs485 " + stream + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("rs485: " + stream + ": file"), std::string::npos) << r.err;
  const std::string bytes = slurp(stream);
  ASSERT_FALSE(bytes.empty());
  comms::FrameReceiver rx;
  std::vector<comms::Telemetry> tel;
  size_t status = 0, events = 0;
  rx.feed(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), [&](const comms::FrameView& f) {
    comms::Telemetry t;
    comms::Status s;
    comms::Event e;
    if (comms::parse_message(f, t)) tel.push_back(t);
    if (comms::parse_message(f, s)) ++status;
    if (comms::parse_message(f, e)) ++events;
  });
  EXPECT_EQ(rx.counters().bad_frames(), 0u);
  EXPECT_EQ(rx.counters().seq_gaps, 0u);
  EXPECT_EQ(tel.size(), 75u);  // 600 ticks / 8
  EXPECT_EQ(status, 3u);       // t = 0, 1, 2 s of 2.93 s
  EXPECT_GE(events, 1u);       // boot (and unit-up)
  // Tick for tick, the telemetry times are --out's rows 0, 8, 16...
  std::vector<probe::SampleRow> rows;
  probe::CsvError err;
  ASSERT_TRUE(probe::read_sample_csv(out, rows, err)) << err.message;
  ASSERT_EQ(rows.size(), 600u);
  for (size_t k = 0; k < tel.size(); ++k)
    EXPECT_NEAR(static_cast<double>(tel[k].t_us) * 1e-6, rows[8 * k].t_s, 2e-6) << k;
  EXPECT_NE(r.out.find("link: queued " + std::to_string(rx.counters().frames_ok) + " frames (telemetry 75,"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("tx dropped 0 frames"), std::string::npos) << r.out;
}

// A run recorded with its link keeps the link's reads in the trace: the
// replay runs the link on them whether or not --rs485 is given, and with a
// file it streams the same telemetry as the live run did.
TEST(ProbeFwLinkCli, RecordedLinkInputReplaysWithOrWithoutRs485) {
  const std::string in = samples("rl.csv", 400), stream = test_common::temp_path("rl_live.bin"),
                    out = test_common::temp_path("rl_live.csv"), trc = test_common::temp_path("rl.trc"),
                    rep = test_common::temp_path("rl_rep.csv"), rep_stream = test_common::temp_path("rl_rep.bin");
  ToolResult r = run("--hal sim --samples " + in + " --rs485 " + stream + " --out " + out + " --record " + trc);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("--hal sim --trace " + trc + " --out " + rep);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("the trace's link input is replayed; the stream is dropped"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(rep), slurp(out));
  r = run("--hal sim --trace " + trc + " --rs485 " + rep_stream);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("(commands from the trace)"), std::string::npos) << r.err;
  // Telemetry frames equal the live run's; status frames carry the loop's
  // timing on the replay's own clock, so only their count is compared.
  const auto decode = [](const std::string& bytes, std::vector<std::string>& telemetry, size_t& status) {
    comms::FrameReceiver rx;
    rx.feed(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), [&](const comms::FrameView& f) {
      comms::Telemetry t;
      comms::Status s;
      if (comms::parse_message(f, t)) telemetry.emplace_back(reinterpret_cast<const char*>(f.payload), f.length);
      if (comms::parse_message(f, s)) ++status;
    });
  };
  std::vector<std::string> tel_live, tel_rep;
  size_t st_live = 0, st_rep = 0;
  decode(slurp(stream), tel_live, st_live);
  decode(slurp(rep_stream), tel_rep, st_rep);
  ASSERT_EQ(tel_live.size(), 50u);  // 400 ticks / 8
  EXPECT_EQ(tel_rep, tel_live);
  EXPECT_EQ(st_rep, st_live);
}

// A link a trace does not record (the CAN tool bus; Modbus) is named in the
// trace, and its replay says the commands it carried are missing.
TEST(ProbeFwLinkCli, ReplayWarnsOfALinkTheTraceDoesNotHold) {
  const std::string in = samples("uc.csv", 200), trc = test_common::temp_path("uc.trc");
  const std::string bus = "sim:239.255.67.81:" + std::to_string(30000 + getpid() % 20000);
  ToolResult r = run("--hal sim --samples " + in + " --record " + trc + " --can " + bus);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("--hal sim --trace " + trc);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: the recorded run also took commands over can, which a trace does not hold"),
            std::string::npos)
      << r.err;
  // Without such a link there is no warning.
  const std::string plain = test_common::temp_path("uc_plain.trc");
  ASSERT_EQ(run("--hal sim --samples " + in + " --record " + plain).code, 0);
  r = run("--hal sim --trace " + plain);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
}

TEST(ProbeFwLinkCli, BadLinkArgumentsAreOneLine) {
  const std::string in = samples("s.csv", 10);
  for (const char* baud : {"12345", "abc", "-9600", "115200x", "0"}) {
    const ToolResult r = run("--hal sim --samples " + in + " --rs485 x.bin --baud " + std::string(baud));
    EXPECT_EQ(r.code, 2) << baud;
    EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("is not a supported rate (9600, 19200"), std::string::npos) << r.err;
  }
  ToolResult r = run("--hal sim --samples " + in + " --rs485-mode fancy");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
  // A directory, or a device that is not a tty, is not a line.
  r = run("--hal sim --samples " + in + " --rs485 " + ::testing::TempDir());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not a regular file, serial device or pty"), std::string::npos) << r.err;
  r = run("--hal sim --samples " + in + " --rs485 /dev/null");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
  EXPECT_EQ(r.err.rfind("probe-fw: --rs485 /dev/null: ", 0), 0u) << r.err;
  r = run("--hal sim --samples " + in + " --rs485 /nonexistent-dir/x.bin");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("cannot create"), std::string::npos) << r.err;
}

TEST(ProbeFwLinkCli, RealtimePacesTheLoopToTheWallClock) {
  const std::string in = samples("s.csv", 205);  // 1 s of data
  const auto t0 = std::chrono::steady_clock::now();
  ToolResult r = run("--hal sim --samples " + in + " --realtime");
  const double paced_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.code, 0) << r.err;
  // 1 s of rows plus the boot ticks (≈ 0.9 s of simulated time) in wall time.
  EXPECT_GT(paced_s, 1.7);
  EXPECT_LT(paced_s, 10.0);
  EXPECT_NE(r.out.find("ticks 205"), std::string::npos) << r.out;
}

}  // namespace
