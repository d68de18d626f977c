// probe-fw as a user runs it: clear one-line errors, non-zero exits, output.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "hal/trace/format.hpp"
#include "probe/csv.hpp"

#include "test_common/run_tool.hpp"

namespace {

using Result = test_common::ToolResult;
using test_common::slurp;

Result run(const std::string& args) { return test_common::run_tool(PROBE_FW_BIN, args); }
size_t lines(const std::string& s) { return test_common::count_lines(s); }

void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}

std::string good_row(double t) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%.6f,0.1,0.2,0.3,0,0,1,160,0,-537,25,0.1,0.2,0.3,0,0,1,160,0,-537,25,", t);
  return buf;
}

TEST(ProbeFwCli, HelpExitsZero) {
  const Result r = run("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("--samples"), std::string::npos);
}

TEST(ProbeFwCli, BadArgumentsGiveOneLine) {
  for (const char* args : {"--bogus", "--hal moon --samples x.csv", "", "--samples a.csv --trace b.trc"}) {
    const Result r = run(args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_EQ(lines(r.err), 1u) << args << ": " << r.err;
    EXPECT_EQ(r.err.rfind("probe-fw: ", 0), 0u) << r.err;
  }
}

TEST(ProbeFwCli, MissingAndBrokenFilesNameTheProblem) {
  const std::string dir = ::testing::TempDir();
  Result r = run("--samples " + dir + "does_not_exist.csv");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("does_not_exist.csv: cannot open"), std::string::npos) << r.err;

  const std::string truncated = dir + "truncated.csv";
  write_file(truncated, std::string(probe::kSampleHeader) + "\n" + good_row(0) + "\n" +
                            good_row(1 / 204.8).substr(0, 30) + "\n");
  r = run("--samples " + truncated);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("truncated.csv:3:"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1u);

  const std::string backwards = dir + "backwards.csv";
  write_file(backwards, std::string(probe::kSampleHeader) + "\n" + good_row(1) + "\n" + good_row(0.5) + "\n");
  r = run("--samples " + backwards);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("time does not increase"), std::string::npos) << r.err;

  const std::string garbage = dir + "garbage.csv";
  write_file(garbage, "\x01\x02 not a csv\n");
  r = run("--samples " + garbage);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("header column 1"), std::string::npos) << r.err;
}

TEST(ProbeFwCli, GoodRunWritesEveryRow) {
  const std::string dir = ::testing::TempDir();
  const std::string in = dir + "good.csv", out = dir + "good_out.csv";
  std::string text = std::string(probe::kSampleHeader) + "\n";
  for (int i = 0; i < 500; ++i) {
    // vary gyro z so bursts differ
    std::string row = good_row(i / 204.8);
    text += row.replace(row.find(",0.3,"), 5, "," + std::to_string(0.04 * (i % 7)) + ",") + "\n";
  }
  write_file(in, text);
  const Result r = run("--hal sim --samples " + in + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<probe::SampleRow> rows;
  probe::CsvError err;
  ASSERT_TRUE(probe::read_sample_csv(out, rows, err)) << err.message;
  EXPECT_EQ(rows.size(), 500u);
  EXPECT_NE(r.out.find("running"), std::string::npos) << r.out;

  // The loop's DAD-KF positions, six columns from dadkf_a_north_m on: at
  // rest, A and B sit at their geometry radii (0.4 m and 1.0 m from the rig
  // centre).
  std::istringstream lines_in(slurp(out));
  std::string header, row, last;
  std::getline(lines_in, header);
  while (std::getline(lines_in, row)) last = row;
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    return cells;
  };
  const auto names = split(header), cells = split(last);
  ASSERT_EQ(names.size(), cells.size());
  ASSERT_GE(names.size(), 6u);
  const size_t a = static_cast<size_t>(std::find(names.begin(), names.end(), "dadkf_a_north_m") - names.begin());
  ASSERT_LE(a + 6, names.size());
  EXPECT_EQ(names[a + 5], "dadkf_b_down_m");
  double ra = 0.0, rb = 0.0;
  for (size_t k = 0; k < 3; ++k) {
    ASSERT_FALSE(cells[a + k].empty()) << names[a + k];
    ASSERT_FALSE(cells[a + 3 + k].empty()) << names[a + 3 + k];
    ra += std::stod(cells[a + k]) * std::stod(cells[a + k]);
    rb += std::stod(cells[a + 3 + k]) * std::stod(cells[a + 3 + k]);
  }
  EXPECT_NEAR(std::sqrt(ra), 0.4, 0.02);
  EXPECT_NEAR(std::sqrt(rb), 1.0, 0.02);
}

// A sample file runs uncalibrated unless told: the default is none, and
// --calib sim (the simulated probe's blob) gives another result.
TEST(ProbeFwCli, SamplesRunWithoutCalibrationUnlessTold) {
  const std::string dir = ::testing::TempDir();
  const std::string in = dir + "calib_in.csv";
  std::string text = std::string(probe::kSampleHeader) + "\n";
  for (int i = 0; i < 300; ++i) {
    std::string row = good_row(i / 204.8);
    text += row.replace(row.find(",0.3,"), 5, "," + std::to_string(0.04 * (i % 7)) + ",") + "\n";
  }
  write_file(in, text);
  const std::string by_default = dir + "calib_default.csv", sim = dir + "calib_sim.csv", none = dir + "calib_none.csv";
  const Result r = run("--hal sim --samples " + in + " --out " + by_default);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("calibration: missing: identity calibration in use"), std::string::npos) << r.out;
  ASSERT_EQ(run("--hal sim --samples " + in + " --calib sim --out " + sim).code, 0);
  ASSERT_EQ(run("--hal sim --samples " + in + " --calib none --out " + none).code, 0);
  EXPECT_EQ(slurp(none), slurp(by_default));
  EXPECT_NE(slurp(sim), slurp(by_default));
}

// The calibration a live run loaded travels in its trace (the storage
// read, format version 3): a replay told nothing gives the live run's --out
// byte for byte, with no calibration and with the simulated probe's; a
// replay given another --calib says so in one line, runs with it, and
// still consumes the recorded read (so it finishes); a trace without the
// storage read replays on --calib's default, the simulated probe's blob.
TEST(ProbeFwCli, ATraceCarriesItsCalibration) {
  const std::string dir = ::testing::TempDir();
  const std::string in = dir + "tc.csv";
  std::string text = std::string(probe::kSampleHeader) + "\n";
  for (int i = 0; i < 300; ++i) {
    std::string row = good_row(i / 204.8);
    text += row.replace(row.find(",0.3,"), 5, "," + std::to_string(0.03 * (i % 9)) + ",") + "\n";
  }
  write_file(in, text);
  struct Live {
    std::string calib, out, trc;
  };
  const Live none{"none", dir + "tc_none.csv", dir + "tc_none.trc"}, sim{"sim", dir + "tc_sim.csv", dir + "tc_sim.trc"};
  for (const Live& l : {none, sim}) {
    Result r = run("--hal sim --samples " + in + " --calib " + l.calib + " --out " + l.out + " --record " + l.trc);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string rep = dir + "tc_replay_" + l.calib + ".csv";
    r = run("--hal sim --trace " + l.trc + " --out " + rep);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find(l.calib == "sim" ? "calibration: ok (" : "calibration: missing"), std::string::npos) << r.out;
    EXPECT_EQ(slurp(rep), slurp(l.out)) << l.calib;
    // The same calibration given again: no warning, the same rows.
    r = run("--hal sim --trace " + l.trc + " --calib " + l.calib + " --out " + rep);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(rep), slurp(l.out)) << l.calib;
  }
  ASSERT_NE(slurp(none.out), slurp(sim.out));

  // Another calibration on the replay: one warning line, and the rows are
  // what the live run gives with that calibration (the SPI traffic does not
  // depend on it).
  const std::string other = dir + "tc_other.csv";
  Result r = run("--hal sim --trace " + sim.trc + " --calib none --out " + other);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("calibration: missing: identity calibration in use"), std::string::npos) << r.out;
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("warning: --calib none (CRC-32 "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("is not the recorded run's calibration"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(other), slurp(none.out));
  r = run("--hal sim --trace " + none.trc + " --calib sim --out " + other);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_EQ(slurp(other), slurp(sim.out));

  // Without the storage read (as a version 1 or 2 trace is) the replay
  // runs on --calib, default the simulated probe's blob.
  hal::trace::Trace t;
  hal::trace::TraceError terr;
  ASSERT_EQ(hal::trace::load_trace_file(none.trc, t, terr), hal::trace::LoadResult::kOk) << terr.message;
  const size_t before = t.records.size();
  std::erase_if(t.records, [](const hal::trace::TraceRecord& rec) {
    return std::holds_alternative<hal::trace::StorageReadRecord>(rec);
  });
  ASSERT_EQ(t.records.size(), before - 1);
  const std::vector<uint8_t> bytes = hal::trace::encode_trace(t);
  const std::string bare = dir + "tc_bare.trc";
  write_file(bare, std::string(bytes.begin(), bytes.end()));
  r = run("--hal sim --trace " + bare + " --out " + other);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(other), slurp(sim.out));
  r = run("--hal sim --trace " + bare + " --calib none --out " + other);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(other), slurp(none.out));
}

TEST(ProbeFwCli, LinuxBoardWithoutDevicesNamesTheMissingOne) {
  // This machine has no spidev: the example config must fail on its first
  // device with one line naming the config key and the path.
  Result r = run(std::string("--hal linux --config ") + PROBE_EXAMPLE_CONFIG);
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("spi.a: /dev/spidev"), std::string::npos) << r.err;
  const std::string bad = ::testing::TempDir() + "bad_probe.toml";
  write_file(bad, "[geometry]\nd_m = 12\n");
  r = run("--hal linux --config " + bad);
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("bad_probe.toml"), std::string::npos) << r.err;
  r = run("--hal linux");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("--config"), std::string::npos) << r.err;
}

// --settings and --set (probe/settings_toml.hpp) on the simulated run and
// the replay; the board's probe.toml [settings], checked before any device.
std::string settings_samples(const std::string& name) {
  const std::string in = ::testing::TempDir() + name;
  std::string text = std::string(probe::kSampleHeader) + "\n";
  for (int i = 0; i < 400; ++i) {
    std::string row = good_row(i / 204.8);
    text += row.replace(row.find(",0.3,"), 5, "," + std::to_string(0.04 * (i % 5)) + ",") + "\n";
  }
  write_file(in, text);
  return in;
}

TEST(ProbeFwCli, SettingsApplyToTheSimulatedRunAndTheReplay) {
  const std::string dir = ::testing::TempDir();
  const std::string in = settings_samples("settings.csv"), trc = dir + "settings.trc";
  // The sources start after 50 rest ticks instead of 1000: the 400-row run has estimates.
  const std::string early = " --set orientation.init_samples=50 --set orientation.kf_init_samples=50";
  const std::string file = dir + "early.toml";
  write_file(file, "[orientation]\ninit_samples = 50\nkf_init_samples = 50\n");
  ASSERT_EQ(run("--hal sim --samples " + in + " --out " + dir + "plain.csv --record " + trc).code, 0);
  Result r = run("--hal sim --samples " + in + " --out " + dir + "early.csv" + early);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(dir + "early.csv"), slurp(dir + "plain.csv"));
  r = run("--hal sim --samples " + in + " --out " + dir + "early_file.csv --settings " + file);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(dir + "early_file.csv"), slurp(dir + "early.csv"));
  // --set after the file.
  r = run("--hal sim --samples " + in + " --out " + dir + "undone.csv --settings " + file +
          " --set orientation.init_samples=1000 --set orientation.kf_init_samples=1000");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(dir + "undone.csv"), slurp(dir + "plain.csv"));
  // The replay of the plain run with the settings is the live run with them.
  r = run("--hal sim --trace " + trc + " --out " + dir + "early_replay.csv" + early);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(dir + "early_replay.csv"), slurp(dir + "early.csv"));
}

TEST(ProbeFwCli, SettingsErrorsGiveOneLine) {
  const std::string dir = ::testing::TempDir();
  const std::string in = settings_samples("settings_err.csv");
  const std::string example = slurp(PROBE_EXAMPLE_CONFIG);
  const std::string bad_board = dir + "bad_settings_probe.toml";
  write_file(bad_board, example.substr(0, example.find("\n[settings]") + 1) + "[settings.slf]\npeer_flor = false\n");
  struct Case {
    std::string args, err;
  };
  for (const Case& c : std::vector<Case>{
           {"--samples " + in + " --set slf.peer_flor=false", "probe-fw: --set: unknown key slf.peer_flor\n"},
           {"--samples " + in + " --set shock_gate.pre_ticks=40",
            "probe-fw: --set: shock_gate.pre_ticks: 40 is out of range [2, 16] ticks\n"},
           {"--samples " + in + " --settings " + dir + "none.toml", "probe-fw: " + dir + "none.toml: No such file or directory\n"},
           {"--samples " + in + " --set training.stride=8", "probe-fw: --set: unknown table [training]\n"},
           {std::string("--hal linux --config ") + PROBE_EXAMPLE_CONFIG + " --set slf.peer_floor=false",
            "probe-fw: --hal linux takes its settings from the config ([settings]), not --settings/--set\n"},
           {"--hal linux --config " + bad_board, "probe-fw: " + bad_board + ": unknown key settings.slf.peer_flor\n"},
       }) {
    const Result r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_EQ(r.err, c.err) << c.args;
  }
  // A good [settings] gets the board as far as its first device.
  const std::string good_board = dir + "good_settings_probe.toml";
  write_file(good_board, example + "\n[settings.ahrs]\nmag_tau_s = 5\n");
  const Result r = run("--hal linux --config " + good_board);
  EXPECT_NE(r.err.find("spi.a: /dev/spidev"), std::string::npos) << r.err;
}

TEST(ProbeFwCli, AnInconsistentGeometryPairIsRefused) {
  // Each radius passes its own range; the pair must leave IMU B at least
  // 0.01 m beyond IMU A (probe-eval's check, probe::settings::check_geometry).
  const std::string in = settings_samples("geometry_pair.csv");
  struct Case {
    std::string set, err;
  };
  for (const Case& c : std::vector<Case>{
           {"--set geometry.rho_a_m=0.9 --set geometry.rho_b_m=0.905",
            "probe-fw: geometry.rho_b_m: 0.905 is not at least 0.01 m beyond geometry.rho_a_m 0.9\n"},
           {"--set geometry.rho_a_m=1.5", "probe-fw: geometry.rho_b_m: 1 is not at least 0.01 m beyond geometry.rho_a_m 1.5\n"},
           {"--set geometry.rho_b_m=0.4", "probe-fw: geometry.rho_b_m: 0.4 is not at least 0.01 m beyond geometry.rho_a_m 0.4\n"},
       }) {
    const Result r = run("--samples " + in + " " + c.set);
    EXPECT_EQ(r.code, 2) << c.set;
    EXPECT_EQ(r.err, c.err) << c.set;
    EXPECT_EQ(r.out, "") << c.set;  // refused before the run
  }
  // 0.01 m apart is the closest pair taken; so is a long arm.
  for (const std::string set : {"--set geometry.rho_a_m=0.9 --set geometry.rho_b_m=0.91",
                                "--set geometry.rho_a_m=0.25 --set geometry.rho_b_m=1.45"}) {
    const Result r = run("--samples " + in + " " + set);
    EXPECT_EQ(r.code, 0) << set << "\n" << r.err;
  }
}

TEST(ProbeFwCli, ListSettingsPrintsTheLoopTables) {
  const Result r = run("--list-settings");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* t : {"[loop]", "[orientation]", "[shock_gate]", "[slf]", "[slkf]", "[ahrs]", "[dadkf]", "[survey]"}) {
    EXPECT_NE(r.out.find(std::string("\n") + t + "  # "), std::string::npos) << t;
  }
  EXPECT_EQ(r.out.find("[training]"), std::string::npos);  // probe-eval's
  EXPECT_NE(r.out.find("\nmag_tau_s = 9.0"), std::string::npos) << r.out;
}

TEST(ProbeFwCli, RecordThenReplayFromFiles) {
  const std::string dir = ::testing::TempDir();
  const std::string in = dir + "rr.csv", out = dir + "rr_out.csv", trc = dir + "rr.trc",
                    rep = dir + "rr_replay.csv";
  std::string text = std::string(probe::kSampleHeader) + "\n";
  for (int i = 0; i < 400; ++i) {
    std::string row = good_row(i / 204.8);
    row.replace(row.find(",0.3,"), 5, "," + std::to_string(0.04 * (i % 5)) + ",");
    if (i % 100 == 50) row += std::to_string(1000 + i / 100);  // a depth reading now and then
    text += row + "\n";
  }
  write_file(in, text);
  Result r = run("--hal sim --samples " + in + " --out " + out + " --record " + trc);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("--hal sim --trace " + trc + " --out " + rep);
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<probe::SampleRow> live, replayed;
  probe::CsvError err;
  ASSERT_TRUE(probe::read_sample_csv(out, live, err)) << err.message;
  ASSERT_TRUE(probe::read_sample_csv(rep, replayed, err)) << err.message;
  ASSERT_EQ(live.size(), 400u);
  ASSERT_EQ(replayed.size(), live.size());
  for (size_t i = 0; i < live.size(); ++i) {
    EXPECT_EQ(replayed[i].t_s, live[i].t_s);
    ASSERT_TRUE(replayed[i].a && replayed[i].b);
    EXPECT_EQ(replayed[i].a->gyro_dps, live[i].a->gyro_dps);
    EXPECT_EQ(replayed[i].b->mag_mgauss, live[i].b->mag_mgauss);
    // md_m is not on the SPI bus: the trace keeps the loop's depth readings.
    EXPECT_EQ(replayed[i].md_m, live[i].md_m) << i;
  }
  EXPECT_TRUE(live[50].md_m.has_value());
  // Every column, the estimates (DAD-KF positions from the depth readings
  // included), byte for byte.
  EXPECT_EQ(slurp(rep), slurp(out));

  // A trace cut short (a field recording that lost power) is a clear error.
  std::string bytes = slurp(trc);
  const std::string cut = dir + "rr_cut.trc";
  write_file(cut, bytes.substr(0, bytes.size() / 2));
  r = run("--hal sim --trace " + cut);
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--salvage"), std::string::npos) << r.err;
  // --salvage replays it up to the cut: every tick before the one the cut
  // fell in is the live run's, and stderr says the records were not checked.
  const std::string salvaged = dir + "rr_salvaged.csv";
  r = run("--hal sim --trace " + cut + " --salvage --out " + salvaged);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("not CRC-checked"), std::string::npos) << r.err;
  std::vector<probe::SampleRow> part;
  ASSERT_TRUE(probe::read_sample_csv(salvaged, part, err)) << err.message;
  ASSERT_GT(part.size(), 80u);  // half the file: the boot's transfers, then ~115 ticks of 400
  ASSERT_LT(part.size(), live.size());
  for (size_t i = 0; i < part.size(); ++i) {
    EXPECT_EQ(part[i].t_s, live[i].t_s);
    ASSERT_TRUE(part[i].a && part[i].b) << i;
    EXPECT_EQ(part[i].a->accel_g, live[i].a->accel_g) << i;
    EXPECT_EQ(part[i].md_m, live[i].md_m) << i;
  }
  // Cut anywhere within a tick's worth of bytes (so once between one unit's
  // burst and the other's): the partial last tick is dropped, never written
  // with a bus error the live run did not have; every row is the live run's.
  bool dropped = false;
  for (size_t k = 0; k < 24; ++k) {
    const std::string cut_k = dir + "rr_cut_k.trc";
    write_file(cut_k, bytes.substr(0, bytes.size() / 2 + 11 * k));
    r = run("--hal sim --trace " + cut_k + " --salvage --out " + salvaged);
    ASSERT_EQ(r.code, 0) << r.err;
    dropped = dropped || r.err.find("cut inside its last tick") != std::string::npos;
    ASSERT_TRUE(probe::read_sample_csv(salvaged, part, err)) << err.message;
    for (size_t i = 0; i < part.size(); ++i) {
      ASSERT_TRUE(part[i].a && part[i].b) << "cut " << k << " row " << i << " of " << part.size();
      ASSERT_EQ(part[i].b->gyro_dps, live[i].b->gyro_dps) << "cut " << k << " row " << i;
    }
  }
  EXPECT_TRUE(dropped);
  // A corrupt trace is never salvaged.
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  const std::string bad = dir + "rr_flipped.trc";
  write_file(bad, flipped);
  r = run("--hal sim --trace " + bad + " --salvage");
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  r = run("--hal sim --samples " + in + " --salvage");
  EXPECT_NE(r.code, 0);  // --salvage is for --trace
}

// A replay that diverges from its trace is an error, and its --out keeps
// what it had: rows that stop at the divergence would pass for a whole run.
TEST(ProbeFwCli, ADivergedReplayLeavesNoOut) {
  const std::string dir = ::testing::TempDir();
  const std::string in = dir + "dv.csv", trc = dir + "dv.trc", changed = dir + "dv_changed.trc",
                    out = dir + "dv_out.csv";
  std::string text = std::string(probe::kSampleHeader) + "\n";
  for (int i = 0; i < 300; ++i) text += good_row(i / 204.8) + "\n";
  write_file(in, text);
  ASSERT_EQ(run("--hal sim --samples " + in + " --record " + trc).code, 0);
  // One MOSI word changed late in the trace: the firmware asks for
  // something else there, so the replay diverges.
  hal::trace::Trace t;
  hal::trace::TraceError terr;
  ASSERT_EQ(hal::trace::load_trace_file(trc, t, terr), hal::trace::LoadResult::kOk) << terr.message;
  size_t spi = 0, changed_at = 0;
  for (size_t i = 0; i < t.records.size(); ++i) spi += std::holds_alternative<hal::trace::SpiRecord>(t.records[i]);
  for (size_t i = 0, k = 0; i < t.records.size(); ++i) {
    auto* r = std::get_if<hal::trace::SpiRecord>(&t.records[i]);
    if (r == nullptr || ++k < spi * 3 / 4) continue;
    r->mosi[0] ^= 0x0100;
    changed_at = i;
    break;
  }
  ASSERT_GT(changed_at, 0u);
  const std::vector<uint8_t> bytes = hal::trace::encode_trace(t);
  write_file(changed, std::string(bytes.begin(), bytes.end()));
  write_file(out, "yesterday's rows\n");
  const Result r = run("--hal sim --trace " + changed + " --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("diverged"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(out), "yesterday's rows\n");
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "dv_out.csv" || name.rfind("dv_out.csv", 0) != 0) << "left behind: " << name;
  }
}

// Sample times far apart would make the simulated board tick through the
// whole gap (and write a row for every tick of it): a gap beyond --max-gap
// (default 1 s), or a first row outside [0, max-gap] s, is refused with the
// file and line. timeout(1) bounds the runs should one slip through.
TEST(ProbeFwCli, SampleTimeGapsAreRefusedWithTheirLine) {
  const std::string dir = ::testing::TempDir();
  const std::string head = std::string(probe::kSampleHeader) + "\n";
  struct Case {
    std::string name, rows, needle;
  };
  const Case cases[] = {
      {"huge.csv", good_row(0) + "\n1e308" + good_row(0).substr(8) + "\n", "huge.csv:3: t_s 1e308 is beyond +-1e+09 s"},
      {"late.csv", "1000000" + good_row(0).substr(8) + "\n", "late.csv:2: the first t_s 1000000 is not in [0, 1] s"},
      {"early.csv", "-5" + good_row(0).substr(8) + "\n", "early.csv:2: the first t_s -5 is not in [0, 1] s"},
      {"gap.csv", good_row(0) + "\n" + good_row(0.0049) + "\n1000000" + good_row(0).substr(8) + "\n",
       "gap.csv:4: t_s 1000000 comes 1e+06 s after the row before, a gap longer than 1 s (--max-gap)"},
  };
  for (const Case& c : cases) {
    write_file(dir + c.name, head + c.rows);
    const Result r = test_common::run_tool(std::string("timeout 60 ") + PROBE_FW_BIN,
                                           "--hal sim --samples " + dir + c.name + " --out " + dir + "gap_out.csv");
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
  }
  // --max-gap widens it: a 3 s pause runs, and stops.
  std::string text = head;
  for (int i = 0; i < 100; ++i) text += good_row(i / 204.8) + "\n";
  for (int i = 0; i < 100; ++i) text += good_row(3.5 + i / 204.8) + "\n";
  write_file(dir + "pause.csv", text);
  Result r = run("--hal sim --samples " + dir + "pause.csv");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("pause.csv:102:"), std::string::npos) << r.err;
  r = run("--hal sim --samples " + dir + "pause.csv --max-gap 5 --out " + dir + "pause_out.csv");
  EXPECT_EQ(r.code, 0) << r.err;
  for (const char* bad : {"nan", "0", "1e9", "0x1"}) {
    r = run("--hal sim --samples " + dir + "pause.csv --max-gap " + bad);
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.err.find("--max-gap"), std::string::npos) << r.err;
  }
  EXPECT_NE(run("--help").out.find("--max-gap"), std::string::npos);
}

// A calibration file named with --calib that cannot be used is one line
// naming it and exit 2, never a run on the identity calibration; --calib
// none stays the way to run without one.
TEST(ProbeFwCli, AnUnusableCalibrationFileIsRefused) {
  const std::string dir = ::testing::TempDir();
  const std::string in = dir + "cal.csv";
  std::string text = std::string(probe::kSampleHeader) + "\n";
  for (int i = 0; i < 50; ++i) text += good_row(i / 204.8) + "\n";
  write_file(in, text);
  const std::string good = slurp(PROBE_SIM_CALIB);
  ASSERT_EQ(good.size(), 324u);
  std::string flipped = good;
  flipped[100] = static_cast<char>(flipped[100] ^ 0x01);
  write_file(dir + "flipped.bin", flipped);
  write_file(dir + "long.bin", good + "x");
  write_file(dir + "erased.bin", std::string(324, '\xFF'));
  struct Case {
    std::string path, needle;
  };
  for (const Case& c : {Case{dir + "flipped.bin", "flipped.bin: not a usable calibration blob: CRC"},
                        Case{dir + "long.bin", "long.bin: not a usable calibration blob: bytes after the 324-byte blob"},
                        Case{dir + "erased.bin", "erased.bin: not a usable calibration blob"},
                        Case{dir, "is a directory, not a calibration blob"},
                        Case{dir + "missing.bin", "missing.bin: cannot open"}}) {
    const Result r = run("--hal sim --samples " + in + " --calib " + c.path);
    EXPECT_EQ(r.code, 2) << c.path;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "") << "the run did not start";
  }
  EXPECT_EQ(run("--hal sim --samples " + in + " --calib none").code, 0);
  EXPECT_EQ(run("--hal sim --samples " + in + " --calib " + PROBE_SIM_CALIB).code, 0);
}

// A run with nothing usable (no unit populated, a trace of no records)
// exits non-zero with one line, and writes no --out.
TEST(ProbeFwCli, NothingUsableExitsNonZero) {
  const std::string dir = ::testing::TempDir();
  std::string text = std::string(probe::kSampleHeader) + "\n";
  for (int i = 0; i < 50; ++i) {
    char row[64];
    std::snprintf(row, sizeof row, "%.6f,,,,,,,,,,,,,,,,,,,,,\n", i / 204.8);
    text += row;
  }
  write_file(dir + "nounit.csv", text);
  Result r = run("--hal sim --samples " + dir + "nounit.csv --out " + dir + "nounit_out.csv");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("nothing usable: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("none with a valid sample from IMU A or B"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "nounit_out.csv"));

  // A trace with its header and no records.
  std::string good = std::string(probe::kSampleHeader) + "\n";
  for (int i = 0; i < 50; ++i) good += good_row(i / 204.8) + "\n";
  write_file(dir + "nothing.csv", good);
  ASSERT_EQ(run("--hal sim --samples " + dir + "nothing.csv --record " + dir + "full.trc").code, 0);
  hal::trace::Trace t;
  hal::trace::TraceError terr;
  ASSERT_EQ(hal::trace::load_trace_file(dir + "full.trc", t, terr), hal::trace::LoadResult::kOk) << terr.message;
  t.records.clear();
  const std::vector<uint8_t> bytes = hal::trace::encode_trace(t);
  write_file(dir + "empty.trc", std::string(bytes.begin(), bytes.end()));
  r = run("--hal sim --trace " + dir + "empty.trc --out " + dir + "empty_out.csv");
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "empty_out.csv"));
}

}  // namespace
