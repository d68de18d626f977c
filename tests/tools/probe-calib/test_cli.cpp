// The probe-calib command line (run as a binary): results, --json, show, the
// one-line errors, and the committed calibration of the simulated probe
// (tools/probe-calib/sim_probe_calib.bin) regenerating byte for byte.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "calib_test_util.hpp"
#include "fusion/calibration.hpp"

using namespace calib_test;

namespace {

const std::string kCalib = PROBE_CALIB_BIN;
const std::string kSim = PROBE_SIM_BIN;

std::string tmp(const std::string& name) { return testing::TempDir() + "calib_cli_" + name; }

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// A simulated run as a sample CSV (cached per scenario and seed).
std::string sim_csv(const std::string& scenario, int seed) {
  // Written under a per-process name and renamed, so tests run in parallel
  // (ctest -j) never read a half-written file.
  const std::string s = tmp(scenario + "_" + std::to_string(seed) + ".csv");
  if (!std::ifstream(s)) {
    const std::string part = s + ".part" + std::to_string(getpid());
    const Cmd c = run_shell(kSim + " --scenario " + scenario + " --seed " + std::to_string(seed) + " --samples " + part +
                          " --truth " + part + ".truth.csv");
    EXPECT_EQ(c.code, 0) << c.err;
    std::rename(part.c_str(), s.c_str());
  }
  return s;
}

void expect_one_line_error(const Cmd& c, int code, const std::string& needle) {
  EXPECT_EQ(c.code, code) << c.err;
  EXPECT_EQ(c.err.rfind("probe-calib: ", 0), 0u) << c.err;
  EXPECT_EQ(std::count(c.err.begin(), c.err.end(), '\n'), 1) << c.err;
  EXPECT_NE(c.err.find(needle), std::string::npos) << "wanted '" << needle << "' in: " << c.err;
}

/// Keep the first `rows` data rows of a CSV (header kept).
std::string head_csv(const std::string& src, size_t rows, const std::string& name) {
  std::ifstream in(src);
  std::ofstream out(tmp(name));
  std::string line;
  for (size_t i = 0; i <= rows && std::getline(in, line); ++i) out << line << "\n";
  return tmp(name);
}

}  // namespace

TEST(CalibrationCli, EllipsoidJsonAndShow) {
  const std::string csv = sim_csv("tumble", 11);
  const std::string out = tmp("e.bin");
  const Cmd c = run_shell(kCalib + " --method ellipsoid --samples " + csv + " --out " + out + " --json");
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_EQ(c.out.rfind("{\"method\":\"ellipsoid\"", 0), 0u) << c.out;
  EXPECT_NE(c.out.find("\"residual_rms_mgauss\""), std::string::npos);
  EXPECT_NE(c.out.find("\"b\":{\"mag\""), std::string::npos);
  EXPECT_EQ(c.out.find("nan"), std::string::npos);
  EXPECT_EQ(std::count(c.out.begin(), c.out.end(), '\n'), 1);
  const std::vector<uint8_t> blob = read_bytes(out);
  ASSERT_EQ(blob.size(), fusion::calib::kBlobSize);
  fusion::calib::CalibrationSet set;
  EXPECT_EQ(fusion::calib::parse(blob, set), fusion::calib::BlobStatus::kOk);
  EXPECT_EQ(set.calibrated_units, 3);
  EXPECT_EQ(set.method, fusion::calib::MagMethod::kEllipsoid);
  const Cmd s = run_shell(kCalib + " show " + out);
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_NE(s.out.find("magnetometer method ellipsoid"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("unit b: calibrated"), std::string::npos);
  const Cmd sj = run_shell(kCalib + " show " + out + " --json");
  ASSERT_EQ(sj.code, 0) << sj.err;
  EXPECT_NE(sj.out.find("\"hard_iron_mgauss\""), std::string::npos);
  // Human-readable run: residuals printed.
  const Cmd t = run_shell(kCalib + " --method minmax --samples " + csv + " --unit a --out " + tmp("m.bin"));
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("residual |B| - 561.25: RMS"), std::string::npos) << t.out;
  EXPECT_EQ(t.out.find("unit b"), std::string::npos);
  const Cmd sm = run_shell(kCalib + " show " + tmp("m.bin"));
  EXPECT_NE(sm.out.find("unit b: identity (not calibrated)"), std::string::npos) << sm.out;
  // 2D on the level turn.
  const Cmd d = run_shell(kCalib + " --method 2d --samples " + sim_csv("level_turn", 12) + " --out " + tmp("2d.bin") + " --json");
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_NE(d.out.find("\"horizontal_residual_rms_mgauss\""), std::string::npos);
}

TEST(CalibrationCli, ErrorsAreOneClearLine) {
  const std::string csv = sim_csv("tumble", 11);
  expect_one_line_error(run_shell(kCalib), 2, "--method is required");
  expect_one_line_error(run_shell(kCalib + " --method fancy --samples x --out y"), 2, "--method");
  expect_one_line_error(run_shell(kCalib + " --method ellipsoid --out y.bin"), 2, "--samples is required");
  expect_one_line_error(run_shell(kCalib + " --method ellipsoid --samples " + csv), 2, "--out is required");
  expect_one_line_error(run_shell(kCalib + " --method ellipsoid --samples " + csv + " --out y --unit c"), 2, "--unit");
  expect_one_line_error(run_shell(kCalib + " --method ellipsoid --samples /no/such.csv --out " + tmp("x.bin")), 1,
                        "/no/such.csv");
  // Too few points.
  expect_one_line_error(
      run_shell(kCalib + " --method ellipsoid --samples " + head_csv(csv, 100, "few.csv") + " --out " + tmp("x.bin")), 1,
      "too few samples");
  // Poor coverage: the two-axis rig (case1) never points the field along ±y_s.
  expect_one_line_error(
      run_shell(kCalib + " --method ellipsoid --samples " + sim_csv("case1", 3) + " --out " + tmp("x.bin")), 1,
      "poor coverage of field directions");
  expect_one_line_error(run_shell(kCalib + " --method 2d --samples " + sim_csv("case1", 3) + " --out " + tmp("x.bin")),
                        1, "full 360 deg");
  // NaN in the file.
  {
    std::ifstream in(csv);
    std::ofstream out(tmp("nan.csv"));
    std::string line;
    for (int i = 0; i < 3000 && std::getline(in, line); ++i) {
      if (i == 2000) line.replace(line.find(',') + 1, line.find(',', line.find(',') + 1) - line.find(',') - 1, "nan");
      out << line << "\n";
    }
  }
  expect_one_line_error(run_shell(kCalib + " --method ellipsoid --samples " + tmp("nan.csv") + " --out " + tmp("x.bin")),
                        1, "nan.csv:");
  // A missing unit.
  {
    const std::string s = tmp("single.toml");
    std::ofstream(s) << "[scenario]\nkind = \"rig\"\nduration_s = 10.0\n[imu.b]\npresent = false\n";
    EXPECT_EQ(run_shell(kSim + " --scenario " + s + " --seed 1 --samples " + tmp("single.csv") + " --truth " +
                      tmp("single_t.csv"))
                  .code,
              0);
  }
  expect_one_line_error(
      run_shell(kCalib + " --method ellipsoid --samples " + tmp("single.csv") + " --out " + tmp("x.bin")), 1,
      "unit b is absent");
  // show: missing, corrupt, not a blob.
  {
    std::ofstream(tmp("erased.bin"), std::ios::binary) << std::string(512, '\xFF');
    std::ofstream(tmp("junk.bin"), std::ios::binary) << "hello, not a calibration";
  }
  expect_one_line_error(run_shell(kCalib + " show " + tmp("erased.bin")), 1, "calibration_missing");
  expect_one_line_error(run_shell(kCalib + " show " + tmp("junk.bin")), 1, "calibration_corrupt");
  expect_one_line_error(run_shell(kCalib + " show /no/such.bin"), 1, "cannot open");
  // A directory, and a good blob with a byte after it: named, never a library message.
  expect_one_line_error(run_shell(kCalib + " show " + testing::TempDir()), 1, "is a directory, not a calibration blob");
  {
    std::ofstream(tmp("long.bin"), std::ios::binary)
        << read_text(std::string(PROBE_CALIB_DIR) + "/sim_probe_calib.bin") << '\0';
  }
  expect_one_line_error(run_shell(kCalib + " show " + tmp("long.bin")), 1, "long.bin: not a usable calibration blob: bytes after");
  expect_one_line_error(run_shell(kCalib + " show"), 2, "blob");
  EXPECT_EQ(run_shell(kCalib + " --help").code, 0);
}

TEST(CalibrationCli, CommittedSimulatedProbeCalibrationRegenerates) {
  // tools/probe-calib/sim_probe_calib.txt's first line is the command.
  const std::string dir = PROBE_CALIB_DIR;
  const std::vector<uint8_t> committed = read_bytes(dir + "/sim_probe_calib.bin");
  ASSERT_EQ(committed.size(), fusion::calib::kBlobSize);
  const std::string dump = read_text(dir + "/sim_probe_calib.txt");
  ASSERT_EQ(dump.rfind("# generated", 0), 0u);
  EXPECT_NE(dump.find("probe-sim --scenario tumble --seed 2019"), std::string::npos);
  const std::string csv = sim_csv("tumble", 2019);
  const Cmd c = run_shell(kCalib + " --method ellipsoid --samples " + csv + " --out " + tmp("regen.bin"));
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_EQ(read_bytes(tmp("regen.bin")), committed)
      << "regenerate with tools/probe-calib/regenerate_sim_calib.sh and review the diff";
  // The dump is `probe-calib show` of the blob after its first line.
  const Cmd s = run_shell(kCalib + " show " + dir + "/sim_probe_calib.bin");
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_EQ(dump.substr(dump.find('\n') + 1), s.out);
}
