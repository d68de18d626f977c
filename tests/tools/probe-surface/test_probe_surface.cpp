// probe-surface run as a binary: a byte stream built with the comms encoder
// (telemetry, survey, status, event, garbage and one corrupted frame) is
// decoded from a plain file and from a pty; CSV rows must equal the encoded
// values, the WITS Level 0 output must match byte for byte.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <pty.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "comms/commands.hpp"
#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "test_common/run_tool.hpp"
#include "test_common/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<uint8_t>;

const char* const kBin = PROBE_SURFACE_BIN;

template <class M>
void append(comms::FrameSender& tx, const M& m, Bytes& out) {
  uint8_t buf[comms::kMaxWireFrame];
  const auto r = comms::encode_message(tx, m, buf, sizeof buf);
  ASSERT_TRUE(r.ok());
  out.insert(out.end(), buf, buf + r.size);
}

comms::Telemetry telemetry(int i, uint32_t flags) {
  comms::Telemetry t;
  t.t_us = 1'000'000'000ull + static_cast<uint64_t>(i) * 39'062ull;
  t.tick = static_cast<uint32_t>(8 * i);
  t.azimuth_deg = 12.345f + static_cast<float>(i);
  t.inclination_deg = 7.0625f + 0.1f * static_cast<float>(i);
  t.gravity_toolface_deg = 123.45f;
  t.magnetic_toolface_deg = 301.7f - static_cast<float>(i);
  t.rate_dps[0] = -0.125f;
  t.rate_dps[1] = 1.0e-3f * static_cast<float>(i);
  t.rate_dps[2] = 33.3f;
  for (int k = 0; k < comms::kAzimuthSources; ++k)
    t.weight[k] = 1.0f / 7.0f + 0.01f * static_cast<float>(k - 3);
  t.slf_azimuth_deg = 12.3f + static_cast<float>(i);
  t.flags = flags;
  // Every other frame carries sigmas (the toolface's 0: none); the rest
  // none, as a probe without telemetry extension 1 sends.
  if (i % 2 == 0) {
    t.sigma_azimuth_deg = 0.3125f + 0.01f * static_cast<float>(i);
    t.sigma_inclination_deg = 0.0625f;
  }
  return t;
}

constexpr uint32_t kTelFlags = comms::health::kImuAValid | comms::health::kImuBValid |
                               comms::health::kAzimuthValid | comms::health::kInclinationValid;

comms::Survey survey_a() {
  comms::Survey s;
  s.t_us = 1'100'000'000ull;
  s.station = 1;
  s.md_m = 1000.0f;
  s.inclination_deg = 10.0f;
  s.azimuth_deg = 45.0f;
  s.north_m = 50.25f;
  s.east_m = 60.5f;
  s.tvd_m = 990.75f;
  s.gtotal_g = 1.0005f;
  s.btotal_mgauss = 561.0f;
  s.dip_deg = 73.2f;
  s.gtotal_qc = comms::QcVerdict::kPass;
  s.btotal_qc = comms::QcVerdict::kPass;
  s.dip_qc = comms::QcVerdict::kFail;
  s.flags = comms::survey_flags::kPositionValid | comms::survey_flags::kTrueAzimuth;
  return s;
}

comms::Survey survey_b() {
  comms::Survey s;
  s.t_us = 1'200'000'000ull;
  s.station = 2;
  s.md_m = 1030.0f;
  s.inclination_deg = 13.0f;
  s.azimuth_deg = 45.0f;
  s.gtotal_g = 0.999f;
  s.btotal_mgauss = 560.0f;
  s.dip_deg = 73.3f;
  s.flags = comms::survey_flags::kRequested;  // magnetic azimuth, no position
  return s;
}

struct Stream {
  Bytes bytes;
  std::vector<std::pair<uint16_t, comms::Telemetry>> telemetry;  ///< the ones that arrive intact
};

/// garbage | tel 0..2 | survey A | garbage | corrupted tel | status | event |
/// tel (inclination not valid) | survey B | tel
Stream build_stream() {
  Stream s;
  comms::FrameSender tx;
  auto tel = [&](int i, uint32_t flags) {
    const uint16_t seq = tx.next_seq();
    const auto t = telemetry(i, flags);
    append(tx, t, s.bytes);
    s.telemetry.emplace_back(seq, t);
  };
  // Line noise before the first frame, ended by a delimiter: a COBS error.
  for (const uint8_t b : {uint8_t{0x11}, uint8_t{0x22}, uint8_t{0x33}, uint8_t{0x00}}) s.bytes.push_back(b);
  for (int i = 0; i < 3; ++i) tel(i, kTelFlags);
  append(tx, survey_a(), s.bytes);
  s.bytes.push_back(0x00);  // idle fill: not an error
  s.bytes.push_back(0x00);
  {
    // One telemetry frame damaged on the line: one byte changed (never to 0x00).
    Bytes frame;
    append(tx, telemetry(3, kTelFlags), frame);
    uint8_t& b = frame[40];
    b = static_cast<uint8_t>(b ^ (b != 0x5A ? 0x5Au : 0x33u));
    s.bytes.insert(s.bytes.end(), frame.begin(), frame.end());
  }
  comms::Status st;
  st.t_us = 1'150'000'000ull;
  st.ticks = 12345;
  st.temp_c[0] = 85.5f;
  st.temp_c[1] = 86.0f;
  comms::set_text(st.build_version, "0.1.0-test");
  append(tx, st, s.bytes);
  comms::Event ev;
  ev.t_us = 1'160'000'000ull;
  ev.kind = comms::EventKind::kUnitFailed;
  ev.unit = 1;
  ev.code = 7;
  comms::set_text(ev.text, "drdy timeout");
  append(tx, ev, s.bytes);
  tel(4, comms::health::kImuAValid | comms::health::kSingleImu);
  append(tx, survey_b(), s.bytes);
  tel(5, kTelFlags | comms::health::kShock);
  return s;
}

void write_file(const fs::path& p, const Bytes& b) {
  std::ofstream f(p, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

/// Run the binary with `args`; stdout/stderr land in dir/stdout, dir/stderr.
int run(const fs::path& dir, const std::string& args) {
  return test_common::run_tool(kBin, args + " </dev/null", {(dir / "stdout").string(), (dir / "stderr").string()}).code;
}

float f(const std::string& s) { return std::strtof(s.c_str(), nullptr); }

void check_telemetry_csv(const std::string& csv, const Stream& s) {
  const auto rows = lines(csv);
  ASSERT_EQ(rows.size(), 1 + s.telemetry.size()) << csv;
  EXPECT_EQ(rows[0],
            "seq,t_us,tick,azimuth_deg,inclination_deg,gravity_toolface_deg,magnetic_toolface_deg,"
            "rate_x_dps,rate_y_dps,rate_z_dps,w_mag_a,w_mag_b,w_gyro_a,w_gyro_b,w_acc_tangential,"
            "w_acc_ratio_a,w_acc_ratio_b,slf_azimuth_deg,flags,health,azimuth_sigma_deg,inclination_sigma_deg,"
            "gravity_toolface_sigma_deg");
  for (size_t r = 0; r < s.telemetry.size(); ++r) {
    const auto& [seq, t] = s.telemetry[r];
    const auto c = split(rows[r + 1]);
    ASSERT_EQ(c.size(), 23u) << rows[r + 1];
    EXPECT_EQ(std::stoul(c[0]), seq);
    EXPECT_EQ(std::stoull(c[1]), t.t_us);
    EXPECT_EQ(std::stoul(c[2]), t.tick);
    EXPECT_EQ(f(c[3]), t.azimuth_deg);
    EXPECT_EQ(f(c[4]), t.inclination_deg);
    EXPECT_EQ(f(c[5]), t.gravity_toolface_deg);
    EXPECT_EQ(f(c[6]), t.magnetic_toolface_deg);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(f(c[7 + static_cast<size_t>(k)]), t.rate_dps[k]);
    for (int k = 0; k < comms::kAzimuthSources; ++k)
      EXPECT_EQ(f(c[10 + static_cast<size_t>(k)]), t.weight[k]);
    EXPECT_EQ(f(c[17]), t.slf_azimuth_deg);
    EXPECT_EQ(std::stoul(c[18]), t.flags);
    // A sigma the probe sent reads back exactly; none (0) is an empty cell.
    const float sigma[3] = {t.sigma_azimuth_deg, t.sigma_inclination_deg, t.sigma_toolface_deg};
    for (size_t k = 0; k < 3; ++k) {
      if (sigma[k] > 0.0f) {
        EXPECT_EQ(f(c[20 + k]), sigma[k]) << rows[r + 1];
      } else {
        EXPECT_TRUE(c[20 + k].empty()) << rows[r + 1];
      }
    }
  }
}

TEST(ProbeSurface, FileStreamDecodesEveryIntactFrame) {
  const auto dir = test_common::fresh_dir("file");
  const Stream s = build_stream();
  write_file(dir / "stream.bin", s.bytes);
  ASSERT_EQ(run(dir, "--in '" + (dir / "stream.bin").string() + "' --csv '" + (dir / "tel.csv").string() +
                         "' --surveys '" + (dir / "surveys.csv").string() + "' --wits0 '" +
                         (dir / "out.wits").string() + "'"),
            0)
      << read_file(dir / "stderr");
  ASSERT_EQ(s.telemetry.size(), 5u);
  check_telemetry_csv(read_file(dir / "tel.csv"), s);

  // Health flags by name; the frames after the corrupted one decode.
  const auto rows = lines(read_file(dir / "tel.csv"));
  EXPECT_EQ(split(rows[1])[19], "imu_a_valid|imu_b_valid|azimuth_valid|inclination_valid");
  EXPECT_EQ(split(rows[4])[19], "imu_a_valid|single_imu");
  EXPECT_EQ(split(rows[5])[19], "imu_a_valid|imu_b_valid|azimuth_valid|inclination_valid|shock");

  // Summary (stdout is not a terminal): the garbage (COBS) and the corrupted
  // frame are counted, the corrupted frame's sequence number is one gap.
  const std::string out = read_file(dir / "stdout");
  EXPECT_NE(out.find("frames ok 9, bad 2 ("), std::string::npos) << out;
  EXPECT_NE(out.find("cobs "), std::string::npos) << out;
  EXPECT_NE(out.find("seq gaps 1 (missed 1, backwards 0)"), std::string::npos) << out;
  EXPECT_NE(out.find("messages: telemetry 5, survey 2, status 1, event 1, ack 0, nack 0, malformed 0, unknown 0"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("event: unit-failed unit B code 7 \"drdy timeout\""), std::string::npos) << out;
  EXPECT_NE(out.find("status: build 0.1.0-test, ticks 12345"), std::string::npos) << out;
  EXPECT_EQ(read_file(dir / "stderr"), "");
  fs::remove_all(dir);
}

TEST(ProbeSurface, Wits0RecordsForKnownSurveys) {
  const auto dir = test_common::fresh_dir("wits");
  const Stream s = build_stream();
  write_file(dir / "stream.bin", s.bytes);
  ASSERT_EQ(run(dir, "--in '" + (dir / "stream.bin").string() + "' --wits0 '" + (dir / "out.wits").string() + "'"), 0);
  // A: position valid, true azimuth (0715), toolface from the telemetry before
  // it, first station (no DLS). B: magnetic azimuth (0714), no position, the
  // telemetry before it has no valid inclination (no 0717), DLS 3°/30 m.
  EXPECT_EQ(read_file(dir / "out.wits"),
            "&&\r\n"
            "07081000.00\r\n"
            "0709990.75\r\n"
            "071310.00\r\n"
            "071545.00\r\n"
            "0717123.45\r\n"
            "071850.25\r\n"
            "071960.50\r\n"
            "!!\r\n"
            "&&\r\n"
            "07081030.00\r\n"
            "071313.00\r\n"
            "071445.00\r\n"
            "07203.00\r\n"
            "!!\r\n");
  fs::remove_all(dir);
}

TEST(ProbeSurface, SurveyCsv) {
  const auto dir = test_common::fresh_dir("surveys");
  const Stream s = build_stream();
  write_file(dir / "stream.bin", s.bytes);
  ASSERT_EQ(run(dir, "--in '" + (dir / "stream.bin").string() + "' --surveys '" + (dir / "s.csv").string() + "'"), 0);
  const auto rows = lines(read_file(dir / "s.csv"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0],
            "seq,t_us,station,md_m,inclination_deg,azimuth_deg,azimuth_ref,north_m,east_m,tvd_m,"
            "gtotal_g,btotal_mgauss,dip_deg,gtotal_qc,btotal_qc,dip_qc,requested,dls_deg_30m");
  const auto a = split(rows[1]);
  ASSERT_EQ(a.size(), 18u);
  EXPECT_EQ(a[0], "3");
  EXPECT_EQ(a[2], "1");
  EXPECT_EQ(f(a[3]), 1000.0f);
  EXPECT_EQ(a[6], "true");
  EXPECT_EQ(f(a[7]), 50.25f);
  EXPECT_EQ(f(a[8]), 60.5f);
  EXPECT_EQ(f(a[9]), 990.75f);
  EXPECT_EQ(f(a[10]), 1.0005f);
  EXPECT_EQ(a[13], "pass");
  EXPECT_EQ(a[15], "fail");
  EXPECT_EQ(a[16], "0");
  EXPECT_EQ(a[17], "");
  const auto b = split(rows[2]);
  ASSERT_EQ(b.size(), 18u);
  EXPECT_EQ(b[6], "magnetic");
  EXPECT_EQ(b[7], "");
  EXPECT_EQ(b[8], "");
  EXPECT_EQ(b[9], "");
  EXPECT_EQ(b[13], "not-checked");
  EXPECT_EQ(b[16], "1");
  EXPECT_EQ(b[17], "3.0000");
  fs::remove_all(dir);
}

// The survey's DLS: the probe's own when the frame carries it (flag bit 3),
// computed at the surface from the previous station for a probe that sends
// the older 50-byte survey (extension 1 absent).
TEST(ProbeSurface, SurveyCsvPrefersTheProbesDlsAndReadsTheOlderSurvey) {
  const auto dir = test_common::fresh_dir("surveys_dls");
  Bytes bytes;
  comms::FrameSender tx;
  comms::Survey a = survey_a();
  a.flags = static_cast<uint8_t>(a.flags & ~comms::survey_flags::kDlsValid);
  append(tx, a, bytes);
  comms::Survey b = survey_b();  // 30 m on, inc 10 -> 13: 3.0 deg/30 m by minimum curvature
  b.flags = comms::survey_flags::kDlsValid | comms::survey_flags::kPositionValid;
  b.dls_deg_30m = 4.5f;  // what the probe's path says (its own stations): not the surface's 3.0
  append(tx, b, bytes);
  {
    // A third station from an older probe: the first 50 bytes only.
    comms::Survey c = survey_b();
    c.md_m = 1060.0f;
    c.inclination_deg = 19.0f;  // 6 deg of build in 30 m: 6.0 deg/30 m
    uint8_t payload[64];
    ASSERT_EQ(comms::serialise(c, payload, sizeof payload), 54u);
    uint8_t frame[comms::kMaxWireFrame];
    const auto r = comms::encode_frame(static_cast<uint8_t>(comms::MessageId::kSurvey), tx.next_seq(), payload,
                                       comms::base_wire_size<comms::Survey>(), frame, sizeof frame);
    ASSERT_TRUE(r.ok());
    bytes.insert(bytes.end(), frame, frame + r.size);
  }
  write_file(dir / "stream.bin", bytes);
  ASSERT_EQ(run(dir, "--in '" + (dir / "stream.bin").string() + "' --surveys '" + (dir / "s.csv").string() + "'"), 0);
  const auto rows = lines(read_file(dir / "s.csv"));
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(split(rows[1])[17], "");
  EXPECT_EQ(split(rows[2])[17], "4.5000");
  const auto c = split(rows[3]);
  EXPECT_EQ(f(c[3]), 1060.0f) << "the 50-byte survey decodes";
  EXPECT_EQ(c[17], "6.0000");
  fs::remove_all(dir);
}

TEST(ProbeSurface, StatusShowsTheCalibrationIdentity) {
  // Status extension 1: state, blob version, CRC-32 and fit quality; a
  // corrupt blob with its reason; a 178-byte status from an older probe.
  struct Case {
    comms::Status st;
    bool old_form;
    std::string line;
  };
  comms::Status ok;
  ok.calibration_state = comms::CalibrationState::kOk;
  ok.calibration_version = 2;
  ok.calibration_crc32 = 0x1A2B3C4Du;
  ok.calibration_fit[0] = {2.25f, 0.00021f};
  ok.calibration_fit[1] = {2.23f, comms::kNoFitQuality};
  comms::Status corrupt;
  corrupt.calibration_state = comms::CalibrationState::kCorrupt;
  corrupt.calibration_reason = 6;  // fusion::calib::BlobStatus::kBadCrc
  corrupt.calibration_version = 2;
  corrupt.calibration_crc32 = 0xDEADBEEFu;
  comms::Status missing;
  missing.calibration_state = comms::CalibrationState::kMissing;
  for (const Case& c : std::vector<Case>{
           {ok, false,
            "calibration: ok, blob v2 crc32 0x1A2B3C4D, fit A mag 2.250 mgauss accel 0.00021 g, B mag 2.230 mgauss "
            "accel not fitted\n"},
           {corrupt, false, "calibration: corrupt (CRC mismatch), blob v2 crc32 0xDEADBEEF: identity calibration in use\n"},
           {missing, false, "calibration: missing: identity calibration in use\n"},
           {ok, true, "calibration: not reported (a probe built before the field)\n"},
       }) {
    const auto dir = test_common::fresh_dir("status_calibration");
    comms::Status st = c.st;
    comms::set_text(st.build_version, "0.1.0-test");
    Bytes bytes;
    comms::FrameSender tx;
    uint8_t payload[comms::kMaxPayload];
    const size_t n = comms::serialise(st, payload, sizeof payload);
    ASSERT_EQ(n, 201u);
    uint8_t frame[comms::kMaxWireFrame];
    const auto r = comms::encode_frame(static_cast<uint8_t>(comms::MessageId::kStatus), tx.next_seq(), payload,
                                       c.old_form ? comms::base_wire_size<comms::Status>() : n, frame, sizeof frame);
    ASSERT_TRUE(r.ok());
    bytes.insert(bytes.end(), frame, frame + r.size);
    write_file(dir / "stream.bin", bytes);
    ASSERT_EQ(run(dir, "--in '" + (dir / "stream.bin").string() + "'"), 0) << read_file(dir / "stderr");
    const std::string out = read_file(dir / "stdout");
    EXPECT_NE(out.find("messages: telemetry 0, survey 0, status 1,"), std::string::npos) << out;
    EXPECT_NE(out.find(c.line), std::string::npos) << out;
    fs::remove_all(dir);
  }
}

TEST(ProbeSurface, Pty) {
  const auto dir = test_common::fresh_dir("pty");
  const Stream s = build_stream();
  int master = -1, slave = -1;
  char name[256] = {};
  ASSERT_EQ(::openpty(&master, &slave, name, nullptr, nullptr), 0);
  // Raw before any byte arrives, so the line discipline changes nothing.
  termios tio{};
  ASSERT_EQ(::tcgetattr(slave, &tio), 0);
  ::cfmakeraw(&tio);
  ASSERT_EQ(::tcsetattr(slave, TCSANOW, &tio), 0);

  const std::string out = (dir / "stdout").string();
  const std::string csv = (dir / "tel.csv").string();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    ::close(master);
    ::close(slave);
    ::execl(kBin, kBin, "--in", name, "--duration", "1", "--baud", "115200", "--csv", csv.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Bytes in small chunks, as a line delivers them.
  for (size_t i = 0; i < s.bytes.size(); i += 37) {
    const size_t n = std::min<size_t>(37, s.bytes.size() - i);
    ASSERT_EQ(::write(master, s.bytes.data() + i, n), static_cast<ssize_t>(n));
    ::usleep(2000);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ::close(master);
  ::close(slave);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << read_file(out);
  check_telemetry_csv(read_file(csv), s);
  const std::string text = read_file(out);
  EXPECT_NE(text.find("frames ok 9, bad 2 ("), std::string::npos) << text;
  EXPECT_NE(text.find("seq gaps 1 (missed 1, backwards 0)"), std::string::npos) << text;
  fs::remove_all(dir);
}

TEST(ProbeSurface, Errors) {
  const auto dir = test_common::fresh_dir("errors");
  EXPECT_EQ(run(dir, "--in '" + (dir / "missing.bin").string() + "'"), 1);
  EXPECT_EQ(read_file(dir / "stderr"),
            "probe-surface: cannot open " + (dir / "missing.bin").string() + ": No such file or directory\n");

  EXPECT_EQ(run(dir, "--in '" + dir.string() + "'"), 1);
  EXPECT_EQ(lines(read_file(dir / "stderr")).size(), 1u);

  write_file(dir / "empty.bin", {});
  EXPECT_EQ(run(dir, "--in '" + (dir / "empty.bin").string() + "' --csv /nonexistent-dir/x.csv"), 1);
  EXPECT_EQ(read_file(dir / "stderr"),
            "probe-surface: cannot write /nonexistent-dir/x.csv: No such file or directory\n");

  EXPECT_EQ(run(dir, "--csv x.csv"), 2);
  EXPECT_EQ(lines(read_file(dir / "stderr")).size(), 1u);
  EXPECT_EQ(run(dir, "--in x --bogus"), 2);
  EXPECT_EQ(lines(read_file(dir / "stderr")).size(), 1u);
  EXPECT_EQ(run(dir, "--in x --baud 1234"), 2);
  EXPECT_NE(read_file(dir / "stderr").find("1234 is not a supported rate"), std::string::npos);

  // --send talks to a tty: a recording cannot answer.
  EXPECT_EQ(run(dir, "--in '" + (dir / "empty.bin").string() + "' --send 'set-md 1234.5'"), 2);
  EXPECT_EQ(read_file(dir / "stderr"), "probe-surface: --send needs a tty, pty or serial device to talk to; " +
                                           (dir / "empty.bin").string() + " is not one\n");
  // Bad command text is refused before anything is opened, one line each.
  for (const char* bad : {"'set-md'", "'set-md abc'", "'set-md 30000'", "'launch'", "'set-ref 56125 95 0'",
                          "'read-config nokey'", "'write-config protocol_version 2'", "'start-cal heat 10'",
                          "'set-decimation 0'", "'ping 1'", "'set-mounting sideways'", "''"}) {
    EXPECT_EQ(run(dir, "--in /nonexistent --send " + std::string(bad)), 2) << bad;
    const std::string err = read_file(dir / "stderr");
    EXPECT_EQ(lines(err).size(), 1u) << err;
    EXPECT_EQ(err.rfind("probe-surface: --send ", 0), 0u) << err;
  }
  EXPECT_NE(read_file(dir / "stderr").find("empty command"), std::string::npos);
  EXPECT_EQ(run(dir, "--in /nonexistent --send 'set-mounting sideways'"), 2);
  EXPECT_EQ(read_file(dir / "stderr"),
            "probe-surface: --send 'set-mounting sideways': 'sideways' is not a mounting (rig, tool)\n");
  // Numeric options: finite decimals within their range, the limits readable.
  for (const char* bad : {"--timeout nan", "--timeout inf", "--timeout 0x1", "--timeout 1e-45", "--timeout 61",
                          "--duration nan", "--duration 1e300", "--duration -1", "--retries 0x3", "--retries 1e1"}) {
    EXPECT_EQ(run(dir, "--in x --send ping " + std::string(bad)), 2) << bad;
    const std::string err = read_file(dir / "stderr");
    EXPECT_EQ(lines(err).size(), 1u) << err;
    EXPECT_EQ(err.rfind("probe-surface: --", 0), 0u) << err;
    EXPECT_LT(err.size(), 120u) << err;
  }
  EXPECT_EQ(read_file(dir / "stderr"), "probe-surface: --retries: '1e1' is not a whole number in [0, 20] (see --help)\n");
  EXPECT_EQ(run(dir, "--in x --send ping --timeout nan"), 2);
  EXPECT_EQ(read_file(dir / "stderr"),
            "probe-surface: --timeout: 'nan' is not a decimal number in [0.01, 60] (see --help)\n");
  EXPECT_EQ(run(dir, "--in x --listen"), 2);
  EXPECT_EQ(run(dir, "--in x --send ping --retries 99"), 2);

  // An empty recording is not an error: nothing decoded.
  EXPECT_EQ(run(dir, "--in '" + (dir / "empty.bin").string() + "'"), 0);
  EXPECT_NE(read_file(dir / "stdout").find("frames ok 0, bad 0"), std::string::npos);
  fs::remove_all(dir);
}

// A run that fails (here: a typo in --in) leaves the output files of an
// earlier run exactly as they were, and no temporary file beside them; a run
// that succeeds replaces them.
TEST(ProbeSurface, AFailedRunKeepsTheEarlierOutputs) {
  const auto dir = test_common::fresh_dir("keep_outputs");
  const std::string outs = " --csv '" + (dir / "tel.csv").string() + "' --surveys '" +
                           (dir / "surveys.csv").string() + "' --wits0 '" + (dir / "out.wits").string() + "'";
  for (const char* name : {"tel.csv", "surveys.csv", "out.wits"}) {
    std::ofstream(dir / name) << "yesterday's " << name << "\n";
  }
  EXPECT_EQ(run(dir, "--in '" + (dir / "typo.bin").string() + "'" + outs), 1);
  EXPECT_EQ(lines(read_file(dir / "stderr")).size(), 1u);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"out.wits", "stderr", "stdout", "surveys.csv", "tel.csv"}));
  for (const char* name : {"tel.csv", "surveys.csv", "out.wits"}) {
    EXPECT_EQ(read_file(dir / name), std::string("yesterday's ") + name + "\n");
  }

  const Stream s = build_stream();
  write_file(dir / "stream.bin", s.bytes);
  ASSERT_EQ(run(dir, "--in '" + (dir / "stream.bin").string() + "'" + outs), 0) << read_file(dir / "stderr");
  check_telemetry_csv(read_file(dir / "tel.csv"), s);
  EXPECT_EQ(lines(read_file(dir / "surveys.csv")).size(), 3u);
  EXPECT_EQ(read_file(dir / "out.wits").rfind("&&\r\n", 0), 0u);
  size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 6u) << "no temporary file is left";
  fs::remove_all(dir);
}

// ---- --send against a scripted probe on a pty --------------------------------

/// What the fake probe does with each command frame it receives.
enum class Answer { kAck, kNack, kIgnore, kAckWrongSeq };

struct FakeProbeRun {
  int exit_code = -1;
  std::string out, err;
  std::vector<comms::FrameView> commands;  ///< ids/seqs only (payload pointers not kept)
  std::vector<std::vector<uint8_t>> payloads;
};

/// Runs probe-surface --send on a pty slave while this process plays the
/// probe on the master: it streams a status frame (so the link is "up"), and
/// answers the k-th command frame as `script[k]` says (kIgnore past the end).
FakeProbeRun with_fake_probe(const fs::path& dir, const std::vector<std::string>& args,
                             const std::vector<Answer>& script) {
  FakeProbeRun run;
  int master = -1, slave = -1;
  char name[256] = {};
  EXPECT_EQ(::openpty(&master, &slave, name, nullptr, nullptr), 0);
  termios tio{};
  ::tcgetattr(slave, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(slave, TCSANOW, &tio);
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, STDOUT_FILENO);
    ::dup2(e, STDERR_FILENO);
    ::close(master);
    ::close(slave);
    std::vector<std::string> all = {kBin, "--in", name};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(kBin, argv.data());
    ::_exit(127);
  }
  comms::FrameSender up;
  auto send_up = [&](const auto& m) {
    uint8_t buf[comms::kMaxWireFrame];
    const auto r = comms::encode_message(up, m, buf, sizeof buf);
    if (r.ok()) (void)!::write(master, buf, r.size);
  };
  comms::Status st;
  comms::set_text(st.build_version, "fake");
  send_up(st);  // the probe is up
  comms::FrameReceiver rx;
  size_t k = 0;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      break;
    }
    pollfd p{master, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    uint8_t buf[256];
    const ssize_t n = ::read(master, buf, sizeof buf);
    for (ssize_t i = 0; i < n; ++i) {
      if (!rx.push(buf[i])) continue;
      const comms::FrameView f = rx.frame();
      run.commands.push_back({f.version, f.message_id, f.seq, nullptr, f.length});
      run.payloads.emplace_back(f.payload, f.payload + f.length);
      const Answer a = k < script.size() ? script[k] : Answer::kIgnore;
      ++k;
      const comms::ParseResult pr = comms::parse_command(f);
      if (a == Answer::kAck || a == Answer::kAckWrongSeq) {
        comms::Command c = pr.command;
        if (a == Answer::kAckWrongSeq) c.seq = static_cast<uint16_t>(c.seq + 100);
        send_up(comms::make_ack(c, 1, 0.75f));
      } else if (a == Answer::kNack) {
        send_up(comms::make_nack(pr.command, comms::NackReason::kBusy));
      }
    }
  }
  if (run.exit_code < 0) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    ADD_FAILURE() << "probe-surface did not finish";
  }
  ::close(master);
  ::close(slave);
  run.out = read_file(out);
  run.err = read_file(err);
  return run;
}

TEST(ProbeSurfaceSend, AckedCommandPrintsTheAckAndExitsZero) {
  const auto dir = test_common::fresh_dir("send_ack");
  const auto r = with_fake_probe(dir, {"--send", "set-d 0.75", "--send", "ping"}, {Answer::kAck, Answer::kAck});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(r.commands.size(), 2u);
  EXPECT_EQ(r.commands[0].message_id, static_cast<uint8_t>(comms::MessageId::kSetD));
  comms::SetD d;
  ASSERT_EQ(comms::parse(r.payloads[0].data(), r.payloads[0].size(), d), comms::WireError::kNone);
  EXPECT_EQ(d.d_m, 0.75f);
  EXPECT_EQ(static_cast<uint16_t>(r.commands[1].seq - r.commands[0].seq), 1u);  // one sender, consecutive
  EXPECT_NE(r.out.find("ack: set-d 0.75: seq " + std::to_string(r.commands[0].seq) + ", d_m = 0.75 (attempt 1 of 4"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("commands: 2 frames sent, acked 2, nacked 0, retries 0"), std::string::npos) << r.out;
  EXPECT_EQ(r.err, "");
  fs::remove_all(dir);
}

TEST(ProbeSurfaceSend, SetMountingSendsTheOneBytePayload) {
  const auto dir = test_common::fresh_dir("send_mounting");
  const auto r = with_fake_probe(dir, {"--send", "set-mounting tool", "--send", "set-mounting rig"},
                                 {Answer::kAck, Answer::kAck});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(r.commands.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(r.commands[k].message_id, static_cast<uint8_t>(comms::MessageId::kSetMounting));
    comms::SetMounting m;
    ASSERT_EQ(comms::parse(r.payloads[k].data(), r.payloads[k].size(), m), comms::WireError::kNone);
    EXPECT_EQ(m.mounting, k == 0 ? comms::Mounting::kTool : comms::Mounting::kRig);
  }
  EXPECT_NE(r.out.find("ack: set-mounting tool: seq " + std::to_string(r.commands[0].seq)), std::string::npos)
      << r.out;
  EXPECT_EQ(r.err, "");
  fs::remove_all(dir);
}

TEST(ProbeSurfaceSend, RetriesOnTimeoutWithANewSequenceAndIgnoresStrayAcks) {
  const auto dir = test_common::fresh_dir("send_retry");
  // 1st attempt: no answer; 2nd: an ack for another sequence (stray); 3rd: ack.
  const auto r = with_fake_probe(dir, {"--send", "survey", "--timeout", "0.2"},
                                 {Answer::kIgnore, Answer::kAckWrongSeq, Answer::kAck});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(r.commands.size(), 3u);
  for (const auto& c : r.commands) EXPECT_EQ(c.message_id, static_cast<uint8_t>(comms::MessageId::kTakeSurvey));
  EXPECT_NE(r.commands[0].seq, r.commands[1].seq);
  EXPECT_NE(r.out.find("(attempt 3 of 4"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("retries 2, stale replies 1"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

TEST(ProbeSurfaceSend, NackIsOneLineAndExitThree) {
  const auto dir = test_common::fresh_dir("send_nack");
  const auto r = with_fake_probe(dir, {"--send", "start-cal mag 60", "--send", "ping"}, {Answer::kNack});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.commands.size(), 1u);  // no retry on a nack, and nothing after it
  EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("probe-surface: nack: start-cal mag 60: seq"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("busy"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

TEST(ProbeSurfaceSend, NoReplyGivesUpAfterTheRetriesExitFour) {
  const auto dir = test_common::fresh_dir("send_silent");
  const auto r = with_fake_probe(dir, {"--send", "ping", "--timeout", "0.1", "--retries", "2"}, {});
  EXPECT_EQ(r.exit_code, 4);
  EXPECT_EQ(r.commands.size(), 3u);  // 1 + 2 retries
  EXPECT_EQ(r.err, "probe-surface: --send 'ping': no reply after 3 attempts of 100 ms\n");
  fs::remove_all(dir);
}

}  // namespace
