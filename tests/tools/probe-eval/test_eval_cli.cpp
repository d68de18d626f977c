// probe-eval as the checks outside our tests run it: the JSON contract of
// DESIGN.md §6, clear one-line errors, never NaN.
#include <gtest/gtest.h>

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "probe/csv.hpp"
#include "test_common/run_tool.hpp"

namespace {

using Result = test_common::ToolResult;
using test_common::slurp;

std::string tmp(const std::string& name) { return test_common::temp_path("eval_" + name); }
Result run(const std::string& bin, const std::string& args) { return test_common::run_tool(bin, args); }
size_t lines(const std::string& s) { return test_common::count_lines(s); }

class EvalCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    samples_ = tmp("verify1_s.csv");
    truth_ = tmp("verify1_t.csv");
    const Result r = run(PROBE_SIM_BIN, "--scenario verify1 --seed 9101 --samples " + samples_ + " --truth " + truth_);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  static std::string samples_, truth_;
};
std::string EvalCli::samples_, EvalCli::truth_;

TEST_F(EvalCli, JsonHasEveryContractKeyAndNoNaN) {
  const Result r = run(PROBE_EVAL_BIN, "--samples " + samples_ + " --truth " + truth_ + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(lines(r.out), 1u);
  for (const char* key :
       {"\"scenario\":", "\"seed\":", "\"ticks\":", "\"duration_s\":", "\"azimuth_rms_deg\":",
        "\"azimuth_max_abs_deg\":", "\"inclination_rms_deg\":", "\"position_rms_m\":", "\"wellpath\":",
        "\"health\":", "\"mag_a\":", "\"mag_b\":", "\"gyro_a\":", "\"gyro_b\":", "\"acc_tangential\":",
        "\"acc_ratio_a\":", "\"acc_ratio_b\":", "\"kf_a\":", "\"kf_b\":", "\"slf\":", "\"slkf\":",
        "\"acc_a\":", "\"acc_b\":", "\"dadkf_md\":", "\"dadkf_acc\":", "\"double_integration\":",
        "\"horizontal_rms_m\":", "\"horizontal_max_m\":", "\"mcm\":", "\"spline\":", "\"anfis\":",
        "\"crc_errors\":", "\"dropped_samples\":", "\"overruns\":", "\"nan_outputs\":"}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key << " missing in " << r.out;
  }
  EXPECT_EQ(r.out.find("nan"), r.out.find("nan_outputs")) << r.out;  // the only "nan" is the key
  EXPECT_EQ(r.out.find("inf"), std::string::npos);
  EXPECT_NE(r.out.find("\"ticks\":"), std::string::npos);
}

TEST_F(EvalCli, ScenarioModeNamesScenarioAndSeed) {
  const Result r = run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"scenario\":\"verify1\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"seed\":9101"), std::string::npos) << r.out;
}

TEST_F(EvalCli, TruncatedInconsistentAndBrokenInputsGiveOneLine) {
  const std::string s = slurp(samples_), t = slurp(truth_);
  // A sample file cut in the middle of a row.
  const std::string cut = tmp("cut.csv");
  std::ofstream(cut) << s.substr(0, s.size() / 2);
  // A truth file of another length.
  const std::string short_truth = tmp("short_truth.csv");
  std::ofstream(short_truth) << t.substr(0, t.find('\n', t.size() / 3) + 1);
  // A sample file with a missing column in the header.
  const std::string no_col = tmp("no_col.csv");
  std::ofstream(no_col) << "t_s,a_gx_dps\n0,1\n";
  // Time going backwards.
  const std::string header = s.substr(0, s.find('\n') + 1);
  const size_t r1 = s.find('\n') + 1, r2 = s.find('\n', r1) + 1, r3 = s.find('\n', r2) + 1;
  const std::string back = tmp("back.csv");
  std::ofstream(back) << header << s.substr(r2, r3 - r2) << s.substr(r1, r2 - r1);
  // A gap of 1e6 s after the second row, and a first row 1e6 s after t = 0:
  // the simulated probe would tick through them.
  auto at = [](const std::string& row, const char* time) { return time + row.substr(row.find(',')); };
  const std::string gap = tmp("gap.csv"), late = tmp("late.csv");
  // The samples with both units' columns empty: nothing usable.
  const std::string nounit = tmp("nounit.csv");
  {
    std::ofstream o(nounit);
    o << header;
    for (size_t pos = r1; pos < s.size();) {
      const size_t end = s.find('\n', pos);
      const std::string row = s.substr(pos, end - pos);
      o << row.substr(0, row.find(',')) << std::string(21, ',') << "\n";
      pos = end + 1;
    }
  }
  // A calibration blob with one byte changed, and a directory for one.
  const std::string flipped = tmp("flipped.bin"), header_dir = ::testing::TempDir();
  {
    std::string blob = slurp(PROBE_SIM_CALIB);
    blob[100] = static_cast<char>(blob[100] ^ 0x01);
    std::ofstream(flipped, std::ios::binary) << blob;
  }
  std::ofstream(gap) << header << s.substr(r1, r3 - r1) << at(s.substr(r2, r3 - r2), "1e+06");
  std::ofstream(late) << header << at(s.substr(r1, r2 - r1), "1e+06");

  struct Case {
    std::string args, expect;
  } cases[] = {
      {"--samples " + cut + " --truth " + truth_, "columns"},
      {"--samples " + samples_ + " --truth " + short_truth, "rows but"},
      {"--samples " + no_col + " --truth " + truth_, "header column"},
      {"--samples " + back + " --truth " + truth_, "time does not increase"},
      {"--samples " + gap + " --truth " + truth_, "gap.csv:4: t_s 1e+06 comes"},
      {"--samples " + late + " --truth " + truth_, "late.csv:2: the first t_s 1e+06 is not in [0, 1] s"},
      {"--samples " + samples_ + " --truth " + truth_ + " --max-gap nan", "--max-gap: 'nan' is not a decimal number"},
      {"--samples " + samples_ + " --truth " + truth_ + " --calib " + flipped, "flipped.bin: not a usable calibration blob: CRC"},
      {"--scenario verify1 --seed 1 --calib " + header_dir, "is a directory, not a calibration blob"},
      {"--samples " + nounit + " --truth " + truth_, "nothing usable: "},
      {"--samples " + samples_, "--truth"},
      {"--scenario nosuch --seed 1", "nosuch"},
      {"--scenario case1", "--seed"},
      {"", "--scenario"},
  };
  for (const Case& c : cases) {
    const Result r = run(PROBE_EVAL_BIN, c.args + " --json");
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_EQ(lines(r.err), 1u) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args;
  }
}

nlohmann::json json_of(const Result& r) {
  EXPECT_EQ(r.code, 0) << r.err;
  return nlohmann::json::parse(r.out, nullptr, false);
}

void gzip_file(const std::string& from, const std::string& to) {
  const std::string text = slurp(from);
  gzFile g = gzopen(to.c_str(), "wb");
  ASSERT_NE(g, nullptr);
  ASSERT_EQ(gzwrite(g, text.data(), static_cast<unsigned>(text.size())), static_cast<int>(text.size()));
  ASSERT_EQ(gzclose(g), Z_OK);
}

TEST_F(EvalCli, MountingBadValueGivesOneLineAndExitCodeTwo) {
  for (const std::string& args : {"--samples " + samples_ + " --truth " + truth_ + " --mounting sideways",
                                  std::string("--scenario verify1 --seed 9101 --mounting RIG"),
                                  std::string("--scenario verify1 --seed 9101 --mounting ''")}) {
    const Result r = run(PROBE_EVAL_BIN, args + " --json");
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_EQ(lines(r.err), 1u) << args << ": " << r.err;
    EXPECT_NE(r.err.find("--mounting must be rig or tool"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << args;
  }
}

TEST_F(EvalCli, MountingDefaultsToTheScenarioOrToToolForFiles) {
  EXPECT_EQ(json_of(run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101 --json"))["mounting"], "rig");
  EXPECT_EQ(json_of(run(PROBE_EVAL_BIN, "--samples " + samples_ + " --truth " + truth_ + " --json"))["mounting"],
            "tool");
  EXPECT_EQ(json_of(run(PROBE_EVAL_BIN, "--samples " + samples_ + " --truth " + truth_ + " --mounting rig --json"))
                ["mounting"],
            "rig");
  EXPECT_EQ(json_of(run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101 --mounting tool --json"))["mounting"], "tool");
  // A tool scenario (mounting = "tool" in its file): tool, and scored as a tool file.
  const nlohmann::json tool = json_of(run(PROBE_EVAL_BIN, "--scenario freehand --seed 9101 --json"));
  EXPECT_EQ(tool["mounting"], "tool");
  EXPECT_TRUE(tool["scored_ticks"]["toolface"].is_number());
  EXPECT_LT(tool["scored_ticks"]["azimuth"].get<size_t>(), tool["ticks"].get<size_t>());
  const Result table = run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101");
  ASSERT_EQ(table.code, 0) << table.err;
  EXPECT_NE(table.out.find("mounting rig"), std::string::npos) << table.out;
}

// A rig file: every tick scored against the rig azimuth, no toolface.
TEST_F(EvalCli, RigFileHasTheToolKeysNull) {
  const nlohmann::json j = json_of(run(PROBE_EVAL_BIN, "--samples " + samples_ + " --truth " + truth_ + " --mounting rig --json"));
  ASSERT_TRUE(j.is_object());
  const auto ticks = j["ticks"].get<size_t>();
  ASSERT_EQ(j["toolface_rms_deg"].size(), 11u);
  for (const auto& [k, v] : j["toolface_rms_deg"].items()) EXPECT_TRUE(v.is_null()) << k;
  EXPECT_EQ(j["scored_ticks"]["azimuth"], ticks);
  EXPECT_EQ(j["scored_ticks"]["inclination"], ticks);
  EXPECT_TRUE(j["scored_ticks"]["toolface"].is_null());
  EXPECT_TRUE(j["uncertainty"]["toolface"].is_null());
  EXPECT_TRUE(j["uncertainty"]["azimuth"]["within_1sigma"].is_number());  // the SL-KF's variance
  for (const char* k : {"acc_a", "acc_b", "slkf", "slf", "kf_a", "kf_b"}) {
    EXPECT_TRUE(j["inclination_rms_deg"][k].is_number()) << k;
  }
}

// The same run as a tool file: toolface_deg 0 (the rig does not roll),
// the first third of the rows invalid, every tenth near vertical; scored
// are the valid rows at least 3 s in with inclination in [10, 170].
TEST_F(EvalCli, ToolFileScoresTheMaskedTicksAndHasToolKeys) {
  std::vector<probe::TruthRow> rows;
  probe::CsvError cerr;
  ASSERT_TRUE(probe::read_truth_csv(truth_, rows, cerr)) << cerr.message;
  const std::string tool_truth = tmp("tool_truth.csv");
  probe::TruthCsvWriter w;
  ASSERT_TRUE(w.open(tool_truth, cerr, false, true)) << cerr.message;
  size_t expect = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    probe::TruthRow r = rows[i];
    r.tool_form = true;
    r.toolface_deg = 0.0;
    r.valid = i >= rows.size() / 3;
    r.have_position[1] = i % 2 == 0;
    if (i % 10 == 0) r.inclination_deg = 5.0;  // near vertical: masked
    w.write(r);
    expect += (r.valid && r.t_s - rows.front().t_s >= 3.0 && r.inclination_deg >= 10.0 && r.inclination_deg <= 170.0)
                  ? 1u
                  : 0u;
  }
  ASSERT_TRUE(w.close(cerr)) << cerr.message;
  ASSERT_GT(expect, 0u);
  ASSERT_LT(expect, rows.size() * 2 / 3 - 100);  // the inclination mask takes some
  const std::string dir = tmp("out");
  const Result r = run(PROBE_EVAL_BIN, "--samples " + samples_ + " --truth " + tool_truth + " --json --out-dir " + dir);
  const nlohmann::json j = json_of(r);
  ASSERT_TRUE(j.is_object()) << r.out;
  EXPECT_EQ(j["mounting"], "tool");
  EXPECT_EQ(j["scored_ticks"]["azimuth"], expect);
  EXPECT_EQ(j["scored_ticks"]["toolface"], expect);
  EXPECT_EQ(j["scored_ticks"]["inclination"], expect);
  ASSERT_EQ(j["toolface_rms_deg"].size(), 11u);
  EXPECT_TRUE(j["toolface_rms_deg"]["mag_a"].is_number()) << j["toolface_rms_deg"];
  EXPECT_TRUE(j["toolface_rms_deg"]["acc_tangential"].is_null());
  EXPECT_TRUE(j["uncertainty"].contains("toolface"));
  EXPECT_EQ(j["health"]["nan_outputs"], 0);
  // ticks.csv: the mask per tick, as counted in the JSON.
  std::ifstream f(dir + "/ticks.csv");
  std::string line;
  ASSERT_TRUE(std::getline(f, line));
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) header.push_back(c);
  }
  auto col = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    return static_cast<size_t>(it - header.begin());
  };
  const size_t scored_col = col("scored"), err_col = col("slkf_azimuth_err_deg");
  const size_t sigma_col = col("slkf_azimuth_sigma_deg");
  EXPECT_EQ(sigma_col, scored_col + 1);  // appended after the mask: earlier columns keep their places
  EXPECT_EQ(col("slkf_toolface_sigma_deg"), header.size() - 1);
  // The 1 sigma column gives the JSON's azimuth coverage.
  size_t scored = 0, in1 = 0, with_sigma = 0;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (line.back() == ',') cells.emplace_back();
    ASSERT_EQ(cells.size(), header.size()) << line;
    if (cells[scored_col] != "1") continue;
    ++scored;
    if (cells[sigma_col].empty() || cells[err_col].empty()) continue;
    ++with_sigma;
    const double sigma = std::stod(cells[sigma_col]);
    EXPECT_GT(sigma, 0.0);
    EXPECT_LT(sigma, 180.0);
    in1 += std::fabs(std::stod(cells[err_col])) <= sigma ? 1u : 0u;
  }
  EXPECT_EQ(scored, expect);
  ASSERT_GT(with_sigma, expect / 2);
  EXPECT_NEAR(static_cast<double>(in1) / static_cast<double>(with_sigma),
              j["uncertainty"]["azimuth"]["within_1sigma"].get<double>(), 0.01);
}

// Empty position cells (here IMU B's, in a rig file) are unknown: B is not
// scored, A's scores do not change.
TEST_F(EvalCli, UnknownPositionsAreNotScored) {
  std::vector<probe::TruthRow> rows;
  probe::CsvError cerr;
  ASSERT_TRUE(probe::read_truth_csv(truth_, rows, cerr)) << cerr.message;
  const std::string no_b = tmp("no_b_truth.csv");
  probe::TruthCsvWriter w;
  ASSERT_TRUE(w.open(no_b, cerr)) << cerr.message;
  for (probe::TruthRow r : rows) {
    r.have_position[1] = false;
    w.write(r);
  }
  ASSERT_TRUE(w.close(cerr)) << cerr.message;
  ASSERT_NE(slurp(no_b).find(",,,\n"), std::string::npos);  // B's three cells empty
  const std::string common = "--samples " + samples_ + " --mounting rig --json --truth ";
  const nlohmann::json full = json_of(run(PROBE_EVAL_BIN, common + truth_));
  const nlohmann::json part = json_of(run(PROBE_EVAL_BIN, common + no_b));
  ASSERT_TRUE(full["position_rms_m"]["dadkf_acc"].is_object()) << full["position_rms_m"];
  for (const char* est : {"dadkf_acc", "double_integration"}) {
    EXPECT_TRUE(full["position_rms_m"][est]["b"].is_array()) << est;
    EXPECT_TRUE(part["position_rms_m"][est]["b"].is_null()) << est << ": " << part["position_rms_m"];
    EXPECT_EQ(part["position_rms_m"][est]["a"], full["position_rms_m"][est]["a"]) << est;
  }
  EXPECT_EQ(part["azimuth_rms_deg"], full["azimuth_rms_deg"]);
}

TEST_F(EvalCli, ReadsGzipSamplesAndTruthAsThePlainFiles) {
  const std::string s_gz = tmp("s.csv.gz"), t_gz = tmp("t.csv.gz");
  gzip_file(samples_, s_gz);
  gzip_file(truth_, t_gz);
  const Result plain = run(PROBE_EVAL_BIN, "--samples " + samples_ + " --truth " + truth_ + " --mounting rig --json");
  const Result gz = run(PROBE_EVAL_BIN, "--samples " + s_gz + " --truth " + t_gz + " --mounting rig --json");
  ASSERT_EQ(gz.code, 0) << gz.err;
  EXPECT_EQ(gz.out, plain.out);
  // Cut in the middle: one line naming the file, exit 2.
  const std::string cut = tmp("cut.csv.gz");
  const std::string bytes = slurp(t_gz);
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  const Result bad = run(PROBE_EVAL_BIN, "--samples " + s_gz + " --truth " + cut + " --json");
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(lines(bad.err), 1u) << bad.err;
  EXPECT_NE(bad.err.find(cut + ":"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("gzip data truncated"), std::string::npos) << bad.err;
}

// --help: the contract's options (DESIGN.md §6) and the two settings
// options, no more than 10 besides -h,--help; the fusion knobs are settings.
TEST(EvalCliOptions, HelpHasAtMostTenOptions) {
  const Result r = run(PROBE_EVAL_BIN, "--help");
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> options;
  std::istringstream in(r.out);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("  -", 0) != 0) continue;
    const std::string name = line.substr(2, line.find(' ', 2) - 2);
    if (name != "-h,--help") options.push_back(name);
  }
  EXPECT_LE(options.size(), 10u) << r.out;
  for (const char* o : {"--scenario", "--seed", "--samples", "--truth", "--json", "--out-dir", "--mounting", "--calib",
                        "--settings", "--set"}) {
    EXPECT_NE(std::find(options.begin(), options.end(), o), options.end()) << o << " missing in\n" << r.out;
  }
  EXPECT_NE(r.out.find("--list-settings"), std::string::npos) << r.out;  // named in the footer
}

TEST(EvalCliOptions, TheFusionKnobsAreNotOptions) {
  for (const char* flag : {"--no-shock-gate", "--no-bridge-correction", "--no-acc-correction", "--acc-correction-dual-acc",
                           "--field-tc 0", "--field-jump 20", "--slkf-q-release 1", "--no-rest-bias", "--no-rest-undo",
                           "--no-peer-floor", "--training-out x", "--wellpath-training-out x", "--training-stride 8"}) {
    const Result r = run(PROBE_EVAL_BIN, std::string("--scenario verify1 --seed 9101 --json ") + flag);
    EXPECT_EQ(r.code, 2) << flag;
    EXPECT_EQ(lines(r.err), 1u) << flag << ": " << r.err;
    EXPECT_EQ(r.err.rfind("probe-eval: ", 0), 0u) << r.err;
    EXPECT_TRUE(r.out.empty()) << flag;
  }
}

TEST(EvalCliOptions, SettingsErrorsGiveOneLineAndExitCodeTwo) {
  const std::string file = tmp("bad_settings.toml");
  std::ofstream(file) << "[slf]\npeer_floor = 1\n";
  struct Case {
    std::string args, err;
  };
  for (const Case& c : std::vector<Case>{
           {"--set slf.peer_flor=false", "probe-eval: --set: unknown key slf.peer_flor\n"},
           {"--set orientation.field_tc_s=99", "probe-eval: --set: orientation.field_tc_s: 99 is out of range [0, 60] s\n"},
           {"--set shock_gate.enabled=off", "probe-eval: --set: shock_gate.enabled: expected a boolean, got 'off'\n"},
           {"--set loop.mounting=pipe", "probe-eval: --set: loop.mounting: 'pipe' is not one of rig, tool\n"},
           {"--set training.stride=0", "probe-eval: --set: training.stride: 0 is out of range [1, 100000] ticks\n"},
           {"--settings " + file, "probe-eval: " + file + ": slf.peer_floor: expected a boolean, got an integer\n"},
           {"--settings " + tmp("missing.toml"), "probe-eval: " + tmp("missing.toml") + ": No such file or directory\n"},
       }) {
    const Result r = run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101 --json " + c.args);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_EQ(r.err, c.err) << c.args;
    EXPECT_TRUE(r.out.empty()) << c.args;
  }
}

TEST(EvalCliOptions, SetOverridesTheSettingsFileAndMountingOverridesBoth) {
  const std::string file = tmp("gate_off.toml");
  std::ofstream(file) << "[shock_gate]\nenabled = false\n[loop]\nmounting = \"tool\"\n";
  const std::string base = "--scenario verify1 --seed 9101 --json";
  const Result plain = run(PROBE_EVAL_BIN, base);
  const Result off = run(PROBE_EVAL_BIN, base + " --settings " + file + " --set loop.mounting=rig");
  const Result on = run(PROBE_EVAL_BIN, base + " --settings " + file + " --set shock_gate.enabled=true --set loop.mounting=rig");
  ASSERT_EQ(plain.code, 0) << plain.err;
  ASSERT_EQ(off.code, 0) << off.err;
  ASSERT_EQ(on.code, 0) << on.err;
  EXPECT_NE(off.out, plain.out);  // verify1 has hits: the gate matters
  EXPECT_EQ(on.out, plain.out);
  EXPECT_EQ(json_of(run(PROBE_EVAL_BIN, base + " --settings " + file))["mounting"], "tool");
  EXPECT_EQ(json_of(run(PROBE_EVAL_BIN, base + " --settings " + file + " --mounting rig"))["mounting"], "rig");
}

TEST(EvalCliOptions, ListSettingsPrintsEveryTable) {
  const Result r = run(PROBE_EVAL_BIN, "--list-settings");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* t : {"[loop]", "[orientation]", "[rest_bias]", "[acc_correction]", "[shock_gate]", "[slf]", "[slkf]",
                        "[ahrs]", "[dadkf]", "[survey]", "[training]"}) {
    EXPECT_NE(r.out.find(std::string("\n") + t + "  # "), std::string::npos) << t;
  }
  EXPECT_NE(r.out.find("\nenabled = true"), std::string::npos);
  EXPECT_NE(r.out.find("\nstride = 64"), std::string::npos);
  // It is a settings file at the defaults: applied, the run is the default run.
  const std::string file = tmp("defaults.toml");
  std::ofstream(file) << r.out;
  const Result a = run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101 --json --settings " + file);
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_EQ(a.out, run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101 --json").out);
}

TEST(EvalCliOptions, TrainingExportIsASetting) {
  const std::string dir = tmp("training");
  const Result r =
      run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101 --set training.out_dir=" + dir + " --set training.stride=32");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string mag = slurp(dir + "/slf_mag.csv");
  EXPECT_GT(lines(mag), 10u) << dir;
  const std::string dir64 = tmp("training64");
  ASSERT_EQ(run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101 --set training.out_dir=" + dir64).code, 0);
  EXPECT_GT(lines(mag), lines(slurp(dir64 + "/slf_mag.csv")));  // every 32nd quiet tick, not every 64th
  // The well-path rows of a field run (one per station and unit).
  const std::string wp = tmp("wellpath");
  ASSERT_EQ(run(PROBE_EVAL_BIN, "--scenario field65 --seed 9001 --set training.wellpath_out_dir=" + wp).code, 0);
  for (const char* f : {"/wellpath_global.csv", "/wellpath_local_a.csv", "/wellpath_local_b.csv"}) {
    EXPECT_GT(lines(slurp(wp + f)), 10u) << f;
  }
}

// DESIGN.md §6: a built-in scenario runs with the simulated probe's
// calibration, a sample file uncalibrated unless told; the JSON names the
// blob and its CRC-32.
TEST_F(EvalCli, TheCalibrationDefaultsByModeAndIsNamed) {
  const nlohmann::json file = json_of(run(PROBE_EVAL_BIN, "--samples " + samples_ + " --truth " + truth_ + " --json"));
  EXPECT_EQ(file["calibration"]["blob"], "none");
  EXPECT_TRUE(file["calibration"]["crc32"].is_null());
  EXPECT_NE(file["calibration"]["status"].get<std::string>().find("identity"), std::string::npos);
  const nlohmann::json sim =
      json_of(run(PROBE_EVAL_BIN, "--samples " + samples_ + " --truth " + truth_ + " --calib sim --mounting rig --json"));
  EXPECT_EQ(sim["calibration"]["blob"], "sim");
  EXPECT_EQ(sim["calibration"]["crc32"].get<std::string>().size(), 10u);
  const nlohmann::json scen = json_of(run(PROBE_EVAL_BIN, "--scenario verify1 --seed 9101 --json"));
  EXPECT_EQ(scen["calibration"], sim["calibration"]);
  // The same samples, calibrated as they were made and on the scenario's
  // mounting, score as the scenario.
  EXPECT_NEAR(sim["azimuth_rms_deg"]["slf"].get<double>(), scen["azimuth_rms_deg"]["slf"].get<double>(), 1e-6);
  EXPECT_NE(file["azimuth_rms_deg"]["mag_b"], sim["azimuth_rms_deg"]["mag_b"]);
}

}  // namespace

namespace {

// --family NAME --seed N is the family's draw for the seed, simulated with
// that seed: the same JSON as probe-sim's params file of the draw run as a
// scenario file with the same seed.
TEST(EvalCliFamily, AFamilyRunIsItsParamsFileRun) {
  const std::string s = tmp("fam_s.csv"), t = tmp("fam_t.csv");
  const Result sim = run(PROBE_SIM_BIN, "--family tool_wireline --seed 1000003 --samples " + s + " --truth " + t);
  ASSERT_EQ(sim.code, 0) << sim.err;
  const nlohmann::json fam = json_of(run(PROBE_EVAL_BIN, "--family tool_wireline --seed 1000003 --json"));
  const nlohmann::json file =
      json_of(run(PROBE_EVAL_BIN, "--scenario " + s + ".params.toml --seed 1000003 --json"));
  EXPECT_EQ(fam["scenario"], "tool_wireline");
  EXPECT_EQ(fam["seed"], 1000003);
  EXPECT_EQ(fam["mounting"], "tool");
  EXPECT_EQ(fam["calibration"]["blob"], "sim");  // a drawn scenario's units are the simulated probe's
  EXPECT_EQ(fam, file);
  // A rig family runs on the rig mounting, as a rig scenario does.
  EXPECT_EQ(json_of(run(PROBE_EVAL_BIN, "--family rig_passing --seed 1000001 --json"))["mounting"], "rig");
}

TEST(EvalCliFamily, BadFamilyArgumentsGiveOneLine) {
  struct Case {
    std::string args, expect;
  } cases[] = {
      {"--family nosuch --seed 1", "unknown family 'nosuch' (families: tool_rotary"},
      {"--family tool_thermal", "--family needs --seed N"},
      {"--family tool_thermal --scenario case1 --seed 1", "excludes"},
      {"--family tool_thermal --seed 1 --samples x.csv --truth y.csv", "excludes"},
      {"--seed 3", "--seed requires --scenario or --family"},
  };
  for (const Case& c : cases) {
    const Result r = run(PROBE_EVAL_BIN, c.args + " --json");
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_EQ(lines(r.err), 1u) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args;
  }
  // The help's footer names the option (it is off the option list).
  EXPECT_NE(run(PROBE_EVAL_BIN, "--help").out.find("--family NAME --seed N"), std::string::npos);
}

}  // namespace
