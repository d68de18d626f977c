// probe-fw --hal linux's board run (fw_host::run_board) on a simulated board
// behind the system calls (sim_kernel.hpp): the configuration's calibration,
// mounting map, geomagnetic reference, declination and telemetry rate each
// change what the probe reports, and a corrupt blob is one line and a flag.
// The motion is probe-sim's level turn on held-out seed 9411 (no tuning has
// seen it): its simulated units carry the sensor errors the simulated
// probe's calibration blob corrects.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iterator>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "comms/commands.hpp"
#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "firmware/surface_link.hpp"
#include "fusion/calibration.hpp"
#include "fw_host/board_run.hpp"
#include "fw_host/sim_board.hpp"
#include "hal/linux/config.hpp"
#include "probe/csv.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"
#include "sim_kernel.hpp"
#include "test_common/run_tool.hpp"

namespace {

constexpr uint64_t kSeed = 9411;

struct Data {
  std::vector<probe::SampleRow> rows;
  std::vector<probe::TruthRow> truth;
};

const Data& level_turn() {
  static const Data d = [] {
    Data r;
    probe::sim::Simulator sim(probe::sim::load_scenario_file(probe::sim::find_scenario("level_turn")), kSeed);
    const size_t n = std::min<size_t>(sim.tick_count(), 204 * 40);  // 40 s
    r.rows.resize(n);
    r.truth.resize(n);
    for (size_t k = 0; k < n; ++k) sim.step(r.rows[k], r.truth[k]);
    return r;
  }();
  return d;
}

std::string config_text(const std::string& extra_mounting = "", const std::string& tail = "") {
  return std::string(R"([spi]
a = "/dev/spidev0.0"
b = "/dev/spidev0.1"
[gpio]
chip = "gpiochip0"
data_ready.a = 17
data_ready.b = 22
reset.a = 27
reset.b = 23
[serial]
device = "/dev/ttyS1"
direction = "none"
[geometry]
d_m = 0.6
[mounting]
fusion = "tool"
convention = "borehole"
)") + extra_mounting + R"(
[geomagnetic]
btotal_mgauss = 561.25
dip_deg = 73.3139
declination_deg = 0.0
)" + tail;
}

struct BoardRunView {
  fw_host::BoardRunResult result;
  std::string log;
  std::vector<firmware::Tick> ticks;
  std::vector<comms::Telemetry> telemetry;
  std::vector<comms::Survey> surveys;
  std::vector<comms::Ack> acks;
  std::vector<comms::Nack> nacks;
  std::vector<comms::Status> statuses;
};

/// Runs the board on `rows` with the configuration `toml`; `calib` is
/// probe-fw's --calib, `commands` what the surface sends from the start,
/// `record` probe-fw's --record (empty: none).
BoardRunView run_board(const std::string& toml, const std::vector<probe::SampleRow>& rows, const std::string& calib = "",
                       const std::vector<uint8_t>& commands = {}, const std::string& record = "") {
  BoardRunView r;
  std::string err;
  const auto cfg = hal::linux_io::parse_board_config(toml, test_common::temp_path("probe.toml"), err);
  EXPECT_TRUE(cfg.has_value()) << err;
  if (!cfg) return r;
  fw_host::SimBoard board(rows);
  simk::Kernel kernel(board);
  volatile int stop = 0;
  kernel.stop_flag = &stop;
  kernel.serial_in.assign(commands.begin(), commands.end());
  static int runs = 0;  // one log file a run, in the test's folder
  std::FILE* log = std::fopen(test_common::temp_path("board_run" + std::to_string(runs++) + ".log").c_str(), "w+");
  fw_host::BoardRunOptions opt;
  opt.calib = calib;
  opt.record_path = record;
  opt.stop_flag = &stop;
  opt.sys = &kernel;
  opt.gpio = &kernel;
  opt.clock = &board.clock();
  opt.log = log;
  opt.on_tick = [&](const firmware::Tick& t) { r.ticks.push_back(t); };
  r.result = fw_host::run_board(*cfg, fw_host::board_loop_settings(*cfg), opt);
  std::rewind(log);
  char buf[512];
  while (std::fgets(buf, sizeof buf, log) != nullptr) r.log += buf;
  std::fclose(log);
  comms::FrameReceiver rx;
  rx.feed(kernel.serial_out.data(), kernel.serial_out.size(), [&](const comms::FrameView& f) {
    comms::Telemetry t;
    comms::Survey s;
    comms::Ack a;
    comms::Nack n;
    comms::Status st;
    if (comms::parse_message(f, st)) r.statuses.push_back(st);
    if (comms::parse_message(f, t)) r.telemetry.push_back(t);
    if (comms::parse_message(f, s)) r.surveys.push_back(s);
    if (comms::parse_message(f, a)) r.acks.push_back(a);
    if (comms::parse_message(f, n)) r.nacks.push_back(n);
  });
  return r;
}

double cdiff(double a, double b) { return std::remainder(a - b, 360.0); }

/// RMS of the reported azimuth against truth over the ticks after 10 s.
double azimuth_rms(const BoardRunView& r, const Data& d, double offset_deg = 0.0) {
  double s = 0;
  size_t n = 0;
  for (const firmware::Tick& t : r.ticks) {
    const firmware::ReportedAttitude a = firmware::reported_attitude(t);
    const double t_s = static_cast<double>(t.t_ns) * 1e-9;
    const long k = std::lround(t_s * 204.8);
    if (t_s < 10.0 || !a.valid || k < 0 || k >= static_cast<long>(d.truth.size())) continue;
    const double e = cdiff(a.azimuth_deg, d.truth[static_cast<size_t>(k)].azimuth_deg + offset_deg);
    s += e * e;
    ++n;
  }
  EXPECT_GT(n, 1000u);
  return n > 0 ? std::sqrt(s / static_cast<double>(n)) : 1e9;
}

std::string write_file(const std::string& name, const std::vector<uint8_t>& bytes) {
  const std::string p = test_common::temp_path(name);
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                           static_cast<std::streamsize>(bytes.size()));
  return p;
}

std::vector<uint8_t> sim_blob() {
  std::ifstream in(PROBE_SIM_CALIB, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

std::vector<uint8_t> command(comms::FrameSender& tx, comms::MessageId id, uint8_t key = 0) {
  comms::Command c;
  c.id = id;
  c.read_config.key = key;
  uint8_t out[comms::kMaxWireFrame];
  const comms::EncodeResult e = comms::encode_command(tx, c, out, sizeof out);
  return std::vector<uint8_t>(out, out + e.size);
}

TEST(BoardRun, TheConfiguredCalibrationIsAppliedAndNamed) {
  const Data& d = level_turn();
  const std::string blob = write_file("calib.bin", sim_blob());
  const std::string section = "[calibration]\nfile = \"" + blob + "\"\n";
  const BoardRunView cal = run_board(config_text("", section), d.rows);
  const BoardRunView none = run_board(config_text(), d.rows);
  ASSERT_TRUE(cal.result.ok) << cal.result.error;
  ASSERT_TRUE(none.result.ok) << none.result.error;
  EXPECT_NE(cal.log.find("calibration: " + blob + " crc32 0x"), std::string::npos) << cal.log;
  EXPECT_NE(cal.log.find("ok (ellipsoid"), std::string::npos) << cal.log;
  EXPECT_NE(none.log.find("calibration: none configured"), std::string::npos) << none.log;
  const double rms_cal = azimuth_rms(cal, d), rms_none = azimuth_rms(none, d);
  std::printf("level_turn %llu: azimuth RMS %.3f deg calibrated, %.3f deg uncalibrated\n",
              static_cast<unsigned long long>(kSeed), rms_cal, rms_none);
  EXPECT_LT(rms_cal, 1.0);
  EXPECT_GT(rms_none, 2.0 * rms_cal);
  ASSERT_FALSE(cal.telemetry.empty());
  EXPECT_EQ(cal.telemetry.back().flags & comms::health::kCalibrationMissing, 0u);
  EXPECT_NE(none.telemetry.back().flags & comms::health::kCalibrationMissing, 0u);
  // --calib none wins over the file.
  const BoardRunView forced = run_board(config_text("", section), d.rows, "none");
  EXPECT_NE(forced.telemetry.back().flags & comms::health::kCalibrationMissing, 0u);
}

TEST(BoardRun, ACorruptBlobIsOneLineAndAFlagAndTheProbeRunsOn) {
  const Data& d = level_turn();
  std::vector<uint8_t> bad = sim_blob();
  bad[100] ^= 0x40;
  const std::string path = write_file("bad.bin", bad);
  const BoardRunView r = run_board(config_text("", "[calibration]\nfile = \"" + path + "\"\n"), d.rows);
  ASSERT_TRUE(r.result.ok) << r.result.error;
  EXPECT_NE(r.log.find("corrupt (CRC mismatch)"), std::string::npos) << r.log;
  EXPECT_GT(r.ticks.size(), d.rows.size() - 300);
  size_t flagged = 0;
  for (const auto& t : r.telemetry) flagged += (t.flags & comms::health::kCalibrationMissing) != 0;
  EXPECT_EQ(flagged, r.telemetry.size());
  // A missing file too.
  const BoardRunView m = run_board(config_text("", "[calibration]\nfile = \"nowhere.bin\"\n"), d.rows);
  ASSERT_TRUE(m.result.ok) << m.result.error;
  EXPECT_NE(m.log.find("nowhere.bin: No such file or directory: running uncalibrated"), std::string::npos) << m.log;
}

std::string hex32(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08X", v);
  return b;
}

TEST(BoardRun, StatusCarriesTheCalibrationsIdentity) {
  const Data& d = level_turn();
  namespace fc = fusion::calib;
  // A good blob: its CRC-32 (the whole blob's, as the identity line names
  // it) and its fit quality in every status.
  const std::vector<uint8_t> blob = sim_blob();
  const fc::LoadedCalibration want = fc::load(blob);
  ASSERT_EQ(want.status, fc::BlobStatus::kOk);
  const std::string good_path = write_file("identity.bin", blob);
  const BoardRunView good = run_board(config_text("", "[calibration]\nfile = \"" + good_path + "\"\n"), d.rows);
  ASSERT_TRUE(good.result.ok) << good.result.error;
  ASSERT_GE(good.statuses.size(), 30u);  // one a second
  for (const comms::Status& st : good.statuses) {
    ASSERT_EQ(st.calibration_state, comms::CalibrationState::kOk);
    EXPECT_EQ(st.calibration_reason, 0);
    EXPECT_EQ(st.calibration_version, fc::kBlobVersion);
    ASSERT_EQ(st.calibration_crc32, fc::crc32(blob));
    for (size_t u = 0; u < 2; ++u) {
      EXPECT_EQ(st.calibration_fit[u].mag_residual_rms_mgauss, want.set.fit[u].mag_residual_rms_mgauss);
      EXPECT_EQ(st.calibration_fit[u].accel_residual_rms_g, want.set.fit[u].accel_residual_rms_g);
      EXPECT_GT(st.calibration_fit[u].mag_residual_rms_mgauss, 1.0f);  // the fit's noise, 2.2 mgauss
      EXPECT_LT(st.calibration_fit[u].mag_residual_rms_mgauss, 4.0f);
    }
  }
  EXPECT_NE(good.log.find("crc32 " + hex32(fc::crc32(blob))), std::string::npos) << good.log;
  EXPECT_NE(good.log.find("; fit A mag "), std::string::npos) << good.log;
  for (const comms::Telemetry& t : good.telemetry) ASSERT_EQ(t.flags & comms::health::kCalibrationMissing, 0u);

  // A corrupt blob: status says corrupt and why, with the CRC-32 of what is
  // there; the health flag is set in every telemetry frame.
  std::vector<uint8_t> bad = blob;
  bad[100] ^= 0x40;
  const std::string bad_path = write_file("identity_bad.bin", bad);
  const BoardRunView corrupt = run_board(config_text("", "[calibration]\nfile = \"" + bad_path + "\"\n"), d.rows);
  ASSERT_TRUE(corrupt.result.ok) << corrupt.result.error;
  ASSERT_FALSE(corrupt.statuses.empty());
  for (const comms::Status& st : corrupt.statuses) {
    ASSERT_EQ(st.calibration_state, comms::CalibrationState::kCorrupt);
    EXPECT_EQ(st.calibration_reason, static_cast<uint8_t>(fc::BlobStatus::kBadCrc));
    EXPECT_EQ(st.calibration_crc32, fc::crc32(bad));
    EXPECT_EQ(st.calibration_fit[0].mag_residual_rms_mgauss, comms::kNoFitQuality);
  }
  ASSERT_FALSE(corrupt.telemetry.empty());
  for (const comms::Telemetry& t : corrupt.telemetry) ASSERT_NE(t.flags & comms::health::kCalibrationMissing, 0u);

  // No blob at all: missing, CRC 0. A version 1 blob: ok, no fit quality.
  const BoardRunView none = run_board(config_text(), d.rows);
  ASSERT_FALSE(none.statuses.empty());
  EXPECT_EQ(none.statuses.back().calibration_state, comms::CalibrationState::kMissing);
  EXPECT_EQ(none.statuses.back().calibration_crc32, 0u);
  std::ifstream v1_in(PROBE_CALIB_V1_BLOB, std::ios::binary);
  const std::vector<uint8_t> v1(std::istreambuf_iterator<char>(v1_in), {});
  const BoardRunView old = run_board(config_text("", "[calibration]\nfile = \"" + write_file("v1.bin", v1) + "\"\n"), d.rows);
  ASSERT_FALSE(old.statuses.empty());
  EXPECT_EQ(old.statuses.back().calibration_state, comms::CalibrationState::kOk);
  EXPECT_EQ(old.statuses.back().calibration_version, fc::kBlobVersion1);
  EXPECT_EQ(old.statuses.back().calibration_crc32, fc::crc32(v1));
  EXPECT_EQ(old.statuses.back().calibration_fit[1].accel_residual_rms_g, comms::kNoFitQuality);
  EXPECT_NE(old.log.find("fit quality not recorded (blob v1)"), std::string::npos) << old.log;
}

TEST(BoardRun, TheMountingMapTurnsEachUnitIntoTheToolFrame) {
  const Data& d = level_turn();
  // IMU B mounted turned 90° about its z: its sensor x is the tool's y, its
  // sensor y the tool's -x, so tool (x, y, z) = sensor (-y, +x, +z). (A turn
  // about the tool axis would move only the toolface.)
  std::vector<probe::SampleRow> turned = d.rows;
  for (auto& row : turned) {
    auto turn = [](auto& v) {
      const auto x = v[0], y = v[1];
      v[0] = y;   // sensor x = tool y
      v[1] = -x;  // sensor y = -tool x
    };
    turn(row.b->gyro_dps);
    turn(row.b->accel_g);
    turn(row.b->mag_mgauss);
  }
  const BoardRunView straight = run_board(config_text(), d.rows, "none");
  const BoardRunView mapped = run_board(config_text("b = [\"-y\", \"+x\", \"+z\"]\n"), turned, "none");
  const BoardRunView unmapped = run_board(config_text(), turned, "none");
  ASSERT_TRUE(mapped.result.ok && unmapped.result.ok && straight.result.ok);
  const double rs = azimuth_rms(straight, d), rm = azimuth_rms(mapped, d), ru = azimuth_rms(unmapped, d);
  std::printf("B turned 90 deg: azimuth RMS %.3f mapped, %.3f unmapped, %.3f as mounted straight\n", rm, ru, rs);
  EXPECT_LT(std::fabs(rm - rs), 0.05 + 0.05 * rs);
  EXPECT_GT(ru, rs + 1.0);
}

TEST(BoardRun, DecimationSetsTheTelemetryRate) {
  const Data& d = level_turn();
  const BoardRunView r4 = run_board(config_text("", "[output]\ndecimation = 4\n"), d.rows, "none");
  const BoardRunView r32 = run_board(config_text("", "[output]\ndecimation = 32\n"), d.rows, "none");
  ASSERT_TRUE(r4.result.ok && r32.result.ok);
  const double n = static_cast<double>(r4.ticks.size());
  EXPECT_NEAR(static_cast<double>(r4.telemetry.size()), n / 4.0, 3.0);
  EXPECT_NEAR(static_cast<double>(r32.telemetry.size()), n / 32.0, 3.0);
}

TEST(BoardRun, TheGeomagneticReferenceIsTheLinksAndItsSurveyQc) {
  const Data& d = level_turn();
  comms::FrameSender tx(500);
  std::vector<uint8_t> cmds;
  for (uint8_t key : {uint8_t{1}, uint8_t{2}, uint8_t{3}, uint8_t{4}, uint8_t{5}}) {
    const auto c = command(tx, comms::MessageId::kReadConfig, key);
    cmds.insert(cmds.end(), c.begin(), c.end());
  }
  const auto survey = command(tx, comms::MessageId::kTakeSurvey);
  cmds.insert(cmds.end(), survey.begin(), survey.end());
  const std::string cal =
      "[calibration]\nfile = \"" + write_file("calib.bin", sim_blob()) + "\"\n[output]\ndecimation = 16\n";
  std::string site = config_text("", cal);
  const BoardRunView good = run_board(site, d.rows, "", cmds);
  std::string wrong = site;
  wrong.replace(wrong.find("btotal_mgauss = 561.25"), 22, "btotal_mgauss = 480.00");
  wrong.replace(wrong.find("declination_deg = 0.0"), 21, "declination_deg = 12.5");
  const BoardRunView off = run_board(wrong, d.rows, "", cmds);
  ASSERT_TRUE(good.result.ok && off.result.ok);
  ASSERT_EQ(good.acks.size(), 6u);
  ASSERT_EQ(off.acks.size(), 6u);
  EXPECT_FLOAT_EQ(good.acks[0].value, 0.6f);
  EXPECT_FLOAT_EQ(good.acks[1].value, 16.0f);
  EXPECT_FLOAT_EQ(good.acks[2].value, 561.25f);
  EXPECT_FLOAT_EQ(good.acks[3].value, 73.3139f);
  EXPECT_FLOAT_EQ(off.acks[2].value, 480.0f);
  EXPECT_FLOAT_EQ(off.acks[4].value, 12.5f);
  ASSERT_EQ(good.surveys.size(), 1u);
  ASSERT_EQ(off.surveys.size(), 1u);
  EXPECT_EQ(good.surveys[0].btotal_qc, comms::QcVerdict::kPass);
  EXPECT_EQ(off.surveys[0].btotal_qc, comms::QcVerdict::kFail);
  // The declination turns the reported azimuth true, by that much.
  EXPECT_NE(off.telemetry.back().flags & comms::health::kTrueAzimuth, 0u);
  EXPECT_EQ(good.telemetry.back().flags & comms::health::kTrueAzimuth, 0u);
  EXPECT_LT(azimuth_rms(off, d, 12.5), 1.0);
}


/// The surface's side of a calibration load: every piece of `blob`, then the
/// commit with `crc` (the blob's CRC-32 unless given).
std::vector<uint8_t> calibration_load(comms::FrameSender& tx, const std::vector<uint8_t>& blob, uint32_t crc,
                                      size_t skip_piece = SIZE_MAX) {
  std::vector<uint8_t> out;
  uint8_t frame[comms::kMaxWireFrame];
  for (size_t off = 0, i = 0; off < blob.size(); off += comms::kCalibrationChunkBytes, ++i) {
    if (i == skip_piece) continue;
    comms::Command c;
    c.id = comms::MessageId::kCalibrationData;
    c.calibration_data.offset = static_cast<uint16_t>(off);
    std::memcpy(c.calibration_data.bytes, blob.data() + off,
                std::min<size_t>(comms::kCalibrationChunkBytes, blob.size() - off));
    const comms::EncodeResult e = comms::encode_command(tx, c, frame, sizeof frame);
    EXPECT_TRUE(e.ok());
    out.insert(out.end(), frame, frame + e.size);
  }
  comms::Command c;
  c.id = comms::MessageId::kCalibrationCommit;
  c.calibration_commit.crc32 = crc;
  const comms::EncodeResult e = comms::encode_command(tx, c, frame, sizeof frame);
  out.insert(out.end(), frame, frame + e.size);
  return out;
}

std::vector<uint8_t> slurp_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

TEST(BoardRun, ACalibrationSentOverTheLinkIsStoredWholeAndUsed) {
  const Data& d = level_turn();
  const std::vector<uint8_t> blob = sim_blob();
  ASSERT_EQ(blob.size(), fusion::calib::kBlobSize);
  const std::string path = test_common::temp_path("linked.bin");
  std::remove(path.c_str());
  const std::string toml = config_text("", "[calibration]\nfile = \"" + path + "\"\n");
  comms::FrameSender tx(700);
  const auto load = calibration_load(tx, blob, fusion::calib::crc32(blob));
  const BoardRunView r = run_board(toml, d.rows, "", load);
  ASSERT_TRUE(r.result.ok) << r.result.error;
  EXPECT_NE(r.log.find("running uncalibrated"), std::string::npos) << r.log;
  EXPECT_NE(r.log.find("loaded over the link: calibration: " + path), std::string::npos) << r.log;
  EXPECT_NE(r.log.find("ok (ellipsoid"), std::string::npos) << r.log;
  EXPECT_EQ(r.acks.size(), static_cast<size_t>(comms::kCalibrationChunks) + 1);
  EXPECT_EQ(slurp_bytes(path), blob);  // the file holds the blob, whole
  // Status says missing before the load and then the new blob's CRC-32.
  ASSERT_GE(r.statuses.size(), 2u);
  EXPECT_EQ(r.statuses.front().calibration_state, comms::CalibrationState::kMissing);
  EXPECT_EQ(r.statuses.back().calibration_state, comms::CalibrationState::kOk);
  EXPECT_EQ(r.statuses.back().calibration_crc32, fusion::calib::crc32(blob));
  ASSERT_FALSE(r.telemetry.empty());
  EXPECT_NE(r.telemetry.front().flags & comms::health::kCalibrationMissing, 0u);
  EXPECT_EQ(r.telemetry.back().flags & comms::health::kCalibrationMissing, 0u);
  const double rms = azimuth_rms(r, d);
  std::printf("calibration loaded over the link: azimuth RMS %.3f deg after 10 s\n", rms);
  EXPECT_LT(rms, 1.0);
}

TEST(BoardRun, ACalibrationLoadThatFailsItsChecksKeepsTheOldBlob) {
  const Data& d = level_turn();
  std::vector<uint8_t> old_blob = sim_blob();
  const std::string path = write_file("kept.bin", old_blob);
  const std::string toml = config_text("", "[calibration]\nfile = \"" + path + "\"\n");
  std::vector<uint8_t> other = old_blob;
  other[20] ^= 0x01;  // a different blob (its own CRC now wrong: it must not parse)
  comms::FrameSender tx(900);
  std::vector<uint8_t> cmds = calibration_load(tx, other, fusion::calib::crc32(other) ^ 1u);  // wrong CRC
  const auto bad_blob = calibration_load(tx, other, fusion::calib::crc32(other));             // does not parse
  const auto missing = calibration_load(tx, old_blob, fusion::calib::crc32(old_blob), 3);     // piece 3 left out
  cmds.insert(cmds.end(), bad_blob.begin(), bad_blob.end());
  cmds.insert(cmds.end(), missing.begin(), missing.end());
  const BoardRunView r = run_board(toml, d.rows, "", cmds);
  ASSERT_TRUE(r.result.ok) << r.result.error;
  const std::vector<comms::Nack>& n = r.nacks;
  ASSERT_EQ(n.size(), 3u);
  EXPECT_EQ(n[0].reason, comms::NackReason::kBadValue);
  EXPECT_EQ(n[0].detail, comms::kCommitCrc);
  EXPECT_EQ(n[1].reason, comms::NackReason::kBadValue);
  EXPECT_EQ(n[1].detail, comms::kCommitBlob);
  EXPECT_EQ(n[2].reason, comms::NackReason::kWrongState);
  EXPECT_EQ(n[2].detail, comms::kCommitMissingPiece);
  EXPECT_EQ(slurp_bytes(path), old_blob);
}


TEST(BoardRun, ABoardTraceWithACalibrationLoadReplaysEqual) {
  const Data& d = level_turn();
  const std::vector<uint8_t> blob = sim_blob();
  const std::string path = test_common::temp_path("replayed.bin");
  std::remove(path.c_str());
  const std::string trace = test_common::temp_path("board.trc"), live = test_common::temp_path("live.csv"),
                    replay = test_common::temp_path("replay.csv");
  comms::FrameSender tx(1200);
  const auto load = calibration_load(tx, blob, fusion::calib::crc32(blob));
  const BoardRunView r = run_board(config_text("", "[calibration]\nfile = \"" + path + "\"\n"), d.rows, "", load, trace);
  ASSERT_TRUE(r.result.ok) << r.result.error;
  probe::SampleCsvWriter writer;
  probe::CsvError cerr;
  ASSERT_TRUE(writer.open(live, fw_host::estimate_header(), cerr)) << cerr.message;
  for (const firmware::Tick& t : r.ticks) writer.write(fw_host::to_row(t), fw_host::estimate_cells(t));
  ASSERT_TRUE(writer.close(cerr)) << cerr.message;
  // The replay takes the start's read (nothing stored yet) and the reload's
  // (the loaded blob) from the trace, so no --calib.
  const test_common::ToolResult rr = test_common::run_tool(PROBE_FW_BIN, "--hal sim --trace " + trace + " --out " + replay);
  ASSERT_EQ(rr.code, 0) << rr.err;
  EXPECT_GT(test_common::count_lines(test_common::slurp(live)), d.rows.size() - 300);
  EXPECT_EQ(test_common::slurp(replay), test_common::slurp(live));
}

}  // namespace
