// probe-eval's scoring apart from the firmware (DESIGN.md §6): the tool-file
// mask, circular toolface, rig files, the fused output's uncertainty, which
// estimate carries which angle (estimates_of), the JSON keys and ticks.csv.
// Hand-made estimates and truth only: nothing here depends on fusion accuracy.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "probe_eval/eval.hpp"
#include "test_common/run_tool.hpp"

namespace {

using probe::TruthRow;
using probe_eval::EvalResult;
using probe_eval::kAzimuthKeys;
using probe_eval::TickEstimates;
using probe_eval::TickScorer;

size_t key(const char* name) {
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
    if (std::string(kAzimuthKeys[k]) == name) return k;
  }
  ADD_FAILURE() << "no key " << name;
  return 0;
}

TruthRow tool_row(double t, double azimuth, double inclination, double toolface, bool valid = true) {
  TruthRow r;
  r.tool_form = true;
  r.t_s = t;
  r.azimuth_deg = azimuth;
  r.inclination_deg = inclination;
  r.toolface_deg = toolface;
  r.valid = valid;
  return r;
}

TruthRow rig_row(double t, double azimuth, double inclination) {
  TruthRow r;
  r.t_s = t;
  r.azimuth_deg = azimuth;
  r.inclination_deg = inclination;
  return r;
}

// Every key valid with the truth's angles plus the given errors.
TickEstimates estimates(const TruthRow& t, double az_err, double inc_err, double tf_err) {
  TickEstimates e;
  e.t_s = t.t_s;
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
    e.azimuth_deg[k] = static_cast<float>(std::fmod(t.azimuth_deg + az_err + 720.0, 360.0));
    e.azimuth_valid[k] = true;
    e.key_inclination_deg[k] = static_cast<float>(t.inclination_deg + inc_err);
    e.key_inclination_valid[k] = true;
    e.toolface_deg[k] = static_cast<float>(std::fmod(t.toolface_deg + tf_err + 720.0, 360.0));
    e.toolface_valid[k] = true;
  }
  for (size_t k = 0; k < probe_eval::kInclinationKeys.size(); ++k) {
    e.inclination_deg[k] = static_cast<float>(t.inclination_deg + inc_err);
    e.inclination_valid[k] = true;
  }
  return e;
}

nlohmann::json json_of(const EvalResult& r) { return nlohmann::json::parse(probe_eval::to_json(r)); }

// A tool file where the ticks before 3 s, the invalid ones and those within
// 10 deg of vertical (either way) carry large errors, the rest small ones:
// only the rest may be scored, and scored_ticks counts exactly them.
TEST(EvalScoring, ToolFileMaskScoresOnlyValidTicksAfterThreeSecondsAwayFromVertical) {
  const double first = 0.5;
  TickScorer scorer(first);
  std::vector<TickEstimates> ticks;
  std::vector<bool> expect_scored;
  size_t good = 0, early = 0;
  for (size_t i = 0; i < 2048; ++i) {
    const double t = first + static_cast<double>(i) / 204.8;
    const bool is_early = t < first + 3.0;
    // Past the start, by i % 6: invalid, near vertical up (5 deg), near
    // vertical down (175), just inside (9.99 / 170.01: still masked) and two
    // good ticks, one of them on the mask's edges 10 and 170.
    const size_t cat = is_early ? 99 : i % 6;
    double inc = 60.0;
    bool valid = true;
    if (cat == 0) valid = false;
    if (cat == 1) inc = 5.0;
    if (cat == 2) inc = 175.0;
    if (cat == 3) inc = (i % 12 == 3) ? 9.99 : 170.01;
    if (cat == 4) inc = (i % 12 == 4) ? 10.0 : 170.0;
    const bool ok = !is_early && (cat == 4 || cat == 5);
    const TruthRow row = tool_row(t, 123.0, inc, 200.0, valid);
    const double sign = (i % 2 == 0) ? 1.0 : -1.0;
    TickEstimates e = ok ? estimates(row, sign * 1.0, sign * 0.5, sign * 2.0) : estimates(row, 90.0, 30.0, 120.0);
    scorer.add(e, &row);
    ticks.push_back(e);
    expect_scored.push_back(ok);
    good += ok ? 1u : 0u;
    early += is_early ? 1u : 0u;
  }
  ASSERT_EQ(early, 615u);  // t - first < 3 s: ticks 0..614
  EvalResult r;
  scorer.finish(r);
  EXPECT_TRUE(r.tool_file);
  EXPECT_EQ(r.scored.azimuth, good);
  EXPECT_EQ(r.scored.inclination, good);
  ASSERT_TRUE(r.scored.toolface.has_value());
  EXPECT_EQ(*r.scored.toolface, good);
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
    ASSERT_TRUE(r.azimuth[k].rms.has_value()) << kAzimuthKeys[k];
    EXPECT_NEAR(*r.azimuth[k].rms, 1.0, 1e-4) << kAzimuthKeys[k];
    EXPECT_NEAR(*r.azimuth[k].max_abs, 1.0, 1e-4) << kAzimuthKeys[k];
    EXPECT_EQ(r.azimuth[k].valid_ticks, good);
    ASSERT_TRUE(r.toolface[k].rms.has_value()) << kAzimuthKeys[k];
    EXPECT_NEAR(*r.toolface[k].rms, 2.0, 1e-4) << kAzimuthKeys[k];
    EXPECT_NEAR(*r.toolface[k].max_abs, 2.0, 1e-4) << kAzimuthKeys[k];
    EXPECT_NEAR(*r.key_inclination[k].rms, 0.5, 1e-4) << kAzimuthKeys[k];
  }
  for (const auto& inc : r.inclination) {
    ASSERT_TRUE(inc.rms.has_value());
    EXPECT_NEAR(*inc.rms, 0.5, 1e-4);
    EXPECT_NEAR(*inc.max_abs, 0.5, 1e-4);
  }
  for (size_t i = 0; i < ticks.size(); ++i) ASSERT_EQ(ticks[i].scored, expect_scored[i]) << i;
  const nlohmann::json j = json_of(r);
  EXPECT_EQ(j["scored_ticks"]["azimuth"], good);
  EXPECT_EQ(j["scored_ticks"]["toolface"], good);
  EXPECT_EQ(j["scored_ticks"]["inclination"], good);
  EXPECT_NEAR(j["toolface_rms_deg"]["slkf"].get<double>(), 2.0, 1e-4);
  EXPECT_NEAR(j["inclination_rms_deg"]["kf_b"].get<double>(), 0.5, 1e-4);
}

TEST(EvalScoring, MaskStartsThreeSecondsAfterTheFirstSample) {
  const double first = 10.0;
  for (const auto& [t, scored] : std::vector<std::pair<double, bool>>{
           {10.0, false}, {12.999, false}, {13.0, true}, {13.001, true}, {70.0, true}}) {
    const TruthRow row = tool_row(t, 10.0, 45.0, 0.0);
    EXPECT_EQ(probe_eval::scored_tick(row, first), scored) << t;
  }
  // A rig file's row is scored whatever its time, validity or inclination.
  TruthRow rig = rig_row(0.0, 10.0, 0.0);
  rig.valid = false;
  EXPECT_TRUE(probe_eval::scored_tick(rig, first));
}

TEST(EvalScoring, ToolfaceAndAzimuthErrorsAreCircular) {
  EXPECT_DOUBLE_EQ(probe_eval::circ_diff_deg(359.0, 1.0), -2.0);
  EXPECT_DOUBLE_EQ(probe_eval::circ_diff_deg(1.0, 359.0), 2.0);
  EXPECT_DOUBLE_EQ(probe_eval::circ_diff_deg(0.0, 180.0), 180.0);   // (-180, 180]
  EXPECT_DOUBLE_EQ(probe_eval::circ_diff_deg(180.0, 0.0), 180.0);
  EXPECT_DOUBLE_EQ(probe_eval::circ_diff_deg(-180.0, 180.0), 0.0);
  TickScorer scorer(0.0);
  // Truth 1 deg, estimate 359 (and the other way round): 2 deg, not 358.
  for (size_t i = 0; i < 10; ++i) {
    const bool flip = i % 2 == 1;
    const TruthRow row = tool_row(5.0 + 0.1 * static_cast<double>(i), flip ? 359.0 : 1.0, 45.0, flip ? 359.0 : 1.0);
    TickEstimates e = estimates(row, 0.0, 0.0, 0.0);
    for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
      e.toolface_deg[k] = flip ? 1.0f : 359.0f;
      e.azimuth_deg[k] = flip ? 1.0f : 359.0f;
    }
    scorer.add(e, &row);
  }
  EvalResult r;
  scorer.finish(r);
  EXPECT_NEAR(*r.toolface[key("slf")].rms, 2.0, 1e-5);
  EXPECT_NEAR(*r.toolface[key("mag_a")].max_abs, 2.0, 1e-5);
  EXPECT_NEAR(*r.azimuth[key("slkf")].rms, 2.0, 1e-5);
  EXPECT_EQ(r.scored.azimuth, 10u);
}

TEST(EvalScoring, RigFileScoresEveryTickAndHasNoToolface) {
  TickScorer scorer(0.0);
  size_t n = 0;
  // Arm vertical (inclination 0) from t = 0: every tick counts on the rig.
  for (size_t i = 0; i < 100; ++i) {
    const TruthRow row = rig_row(0.01 * static_cast<double>(i), 90.0, i < 50 ? 0.0 : 90.0);
    TickEstimates e = estimates(row, 3.0, 0.25, 50.0);
    scorer.add(e, &row);
    EXPECT_TRUE(e.scored);
    ++n;
  }
  TickEstimates no_truth;
  scorer.add(no_truth, nullptr);  // a tick without a truth row is not scored
  EXPECT_FALSE(no_truth.scored);
  EvalResult r;
  scorer.finish(r);
  EXPECT_FALSE(r.tool_file);
  EXPECT_EQ(r.scored.azimuth, n);
  EXPECT_EQ(r.scored.inclination, n);
  EXPECT_FALSE(r.scored.toolface.has_value());
  EXPECT_NEAR(*r.azimuth[key("mag_a")].rms, 3.0, 1e-4);
  EXPECT_NEAR(*r.inclination[0].rms, 0.25, 1e-4);
  const nlohmann::json j = json_of(r);
  for (const char* k : kAzimuthKeys) EXPECT_TRUE(j["toolface_rms_deg"][k].is_null()) << k;
  EXPECT_EQ(j["toolface_rms_deg"].size(), kAzimuthKeys.size());
  EXPECT_TRUE(j["scored_ticks"]["toolface"].is_null());
  EXPECT_EQ(j["scored_ticks"]["azimuth"], n);
  EXPECT_TRUE(j["uncertainty"]["toolface"].is_null());
}

TEST(EvalScoring, UncertaintyCountsErrorsWithinTheReportedSigma) {
  TickScorer scorer(0.0);
  const double az_err[] = {0.5, 1.5, 2.5, -0.9, 0.1};
  const double inc_err[] = {1.0, -3.0, 1.0, -3.0, 1.0};
  for (size_t i = 0; i < 5; ++i) {
    const TruthRow row = tool_row(4.0 + static_cast<double>(i), 350.0, 80.0, 10.0);
    TickEstimates e = estimates(row, az_err[i], inc_err[i], 0.0);
    e.fused_sigma_deg = {1.0f, 2.0f, 1.0f};
    e.fused_sigma_valid = {true, true, false};  // no toolface sigma reported
    if (i == 4) e.fused_sigma_deg[0] = 0.0f;    // a sigma of 0 is no report
    scorer.add(e, &row);
  }
  EvalResult r;
  scorer.finish(r);
  EXPECT_EQ(r.uncertainty[0].ticks, 4u);
  EXPECT_DOUBLE_EQ(*r.uncertainty[0].within_1sigma, 0.5);   // 0.5, 0.9 of 0.5, 1.5, 2.5, 0.9
  EXPECT_DOUBLE_EQ(*r.uncertainty[0].within_2sigma, 0.75);  // and 1.5
  EXPECT_DOUBLE_EQ(*r.uncertainty[1].within_1sigma, 0.6);
  EXPECT_DOUBLE_EQ(*r.uncertainty[1].within_2sigma, 1.0);
  EXPECT_FALSE(r.uncertainty[2].within_1sigma.has_value());
  const nlohmann::json j = json_of(r);
  EXPECT_DOUBLE_EQ(j["uncertainty"]["azimuth"]["within_1sigma"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["uncertainty"]["inclination"]["within_2sigma"].get<double>(), 1.0);
  EXPECT_TRUE(j["uncertainty"]["toolface"].is_null());
}

TEST(EvalScoring, NonFiniteEstimatesAreCountedNotScored) {
  TickScorer scorer(0.0);
  const TruthRow row = tool_row(5.0, 10.0, 45.0, 20.0);
  TickEstimates e = estimates(row, 1.0, 0.0, 1.0);
  e.toolface_deg[key("kf_a")] = NAN;
  e.key_inclination_deg[key("gyro_b")] = INFINITY;
  scorer.add(e, &row);
  EvalResult r;
  scorer.finish(r);
  EXPECT_EQ(scorer.nan_outputs(), 2u);
  EXPECT_FALSE(r.toolface[key("kf_a")].rms.has_value());
  EXPECT_TRUE(r.toolface[key("kf_b")].rms.has_value());
  EXPECT_FALSE(r.key_inclination[key("gyro_b")].rms.has_value());
}

TEST(EvalScoring, JsonExtendsTheContractOnToolFiles) {
  TickScorer scorer(0.0);
  for (size_t i = 0; i < 20; ++i) {
    const TruthRow row = tool_row(3.5 + 0.1 * static_cast<double>(i), 10.0, 45.0, 20.0);
    TickEstimates e = estimates(row, 1.0, 1.0, 1.0);
    e.toolface_valid[key("acc_tangential")] = false;  // an estimate without a toolface
    scorer.add(e, &row);
  }
  EvalResult r;
  scorer.finish(r);
  r.mounting = fusion::Mounting::kTool;
  const std::string text = probe_eval::to_json(r);
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["mounting"], "tool");
  EXPECT_TRUE(j["toolface_rms_deg"]["acc_tangential"].is_null());
  EXPECT_NEAR(j["toolface_rms_deg"]["mag_b"].get<double>(), 1.0, 1e-4);
  EXPECT_EQ(j["scored_ticks"]["toolface"], 20);
  // inclination_rms_deg: the contract's keys first, then slf, kf_a, kf_b.
  const nlohmann::ordered_json ordered = nlohmann::ordered_json::parse(text);
  std::vector<std::string> inc_keys;
  for (const auto& [k, v] : ordered["inclination_rms_deg"].items()) inc_keys.push_back(k);
  EXPECT_EQ(inc_keys, (std::vector<std::string>{"acc_a", "acc_b", "slkf", "slf", "kf_a", "kf_b"}));
  // Every earlier key, in its order, before the new ones.
  std::vector<std::string> top;
  for (const auto& [k, v] : ordered.items()) top.push_back(k);
  EXPECT_EQ(top, (std::vector<std::string>{"scenario", "seed", "ticks", "duration_s", "azimuth_rms_deg",
                                           "azimuth_max_abs_deg", "inclination_rms_deg", "position_rms_m",
                                           "wellpath", "health", "toolface_rms_deg", "scored_ticks", "uncertainty",
                                           "mounting", "calibration"}));
  r.mounting = fusion::Mounting::kRig;
  EXPECT_EQ(json_of(r)["mounting"], "rig");
}

firmware::Tick hand_made_tick(fusion::Mounting m) {
  firmware::Tick t;
  t.t_ns = 5'000'000'000;
  t.mounting = m;
  fusion::OrientationOutput& o = t.orientation;
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) {
    o.azimuth[k].azimuth_deg = 100.0f + static_cast<float>(k);  // the rig sources' theta_z
    o.azimuth[k].valid = true;
  }
  o.inclination[0].inclination_deg = 41.0f;
  o.inclination[0].valid = true;
  o.inclination[1].inclination_deg = 42.0f;
  o.inclination[1].valid = true;
  for (size_t u = 0; u < 2; ++u) {
    const float f = static_cast<float>(u);
    o.unit[u].tool_azimuth_deg = 10.0f + f;
    o.unit[u].tool_azimuth_valid = true;
    o.unit[u].gravity_toolface_deg = 20.0f + f;
    o.unit[u].gravity_toolface_valid = true;
    o.unit[u].gyro_tool_azimuth_deg = 30.0f + f;
    o.unit[u].gyro_inclination_deg = 40.0f + f;
    fusion::ToolAngles& a = t.unit_attitude[u];
    a.azimuth_deg = 50.0f + f;
    a.inclination_deg = 60.0f + f;
    a.toolface_deg = 70.0f + f;
    a.azimuth_valid = a.inclination_valid = a.toolface_valid = true;
  }
  o.azimuth[static_cast<size_t>(fusion::AzimuthSource::gyro_b)].valid = false;
  o.azimuth[static_cast<size_t>(fusion::AzimuthSource::mag_a)].valid = false;  // the rig source only
  o.kf_a.azimuth_deg = 111.0f;
  o.kf_a.inclination_deg = 112.0f;
  o.kf_a.valid = true;
  o.kf_b.azimuth_deg = 113.0f;
  o.kf_b.inclination_deg = 114.0f;
  o.kf_b.valid = true;
  t.slf.azimuth_deg = 121.0f;
  t.slf.azimuth_valid = true;
  t.slf.inclination_deg = 122.0f;
  t.slf.inclination_valid = true;
  t.slkf.azimuth.angle_deg = 131.0f;
  t.slkf.azimuth.valid = true;
  t.slkf.azimuth.var_angle_deg2 = 0.01f;
  t.slkf.azimuth.sigma_deg = 0.5f;
  t.slkf.inclination.angle_deg = 132.0f;
  t.slkf.inclination.valid = true;
  t.slkf.inclination.var_angle_deg2 = 0.01f;
  t.slkf.inclination.sigma_deg = 2.0f;
  t.tool_attitude.azimuth_deg = 141.0f;
  t.tool_attitude.inclination_deg = 142.0f;
  t.tool_attitude.toolface_deg = 143.0f;
  t.tool_attitude.azimuth_valid = t.tool_attitude.inclination_valid = t.tool_attitude.toolface_valid = true;
  t.tool_attitude.sigma_azimuth_deg = 1.5f;
  t.tool_attitude.sigma_inclination_deg = 0.5f;
  t.tool_attitude.sigma_toolface_deg = 2.5f;
  return t;
}

TEST(EvalEstimates, ToolMountingReadsToolAxisAzimuthsAndFullAttitudes) {
  const TickEstimates e = probe_eval::estimates_of(hand_made_tick(fusion::Mounting::kTool));
  EXPECT_DOUBLE_EQ(e.t_s, 5.0);
  // Magnetometers: tool-axis azimuth and gravity toolface of their unit.
  EXPECT_EQ(e.azimuth_deg[key("mag_a")], 10.0f);
  EXPECT_EQ(e.azimuth_deg[key("mag_b")], 11.0f);
  EXPECT_TRUE(e.azimuth_valid[key("mag_a")]);
  EXPECT_EQ(e.toolface_deg[key("mag_b")], 21.0f);
  EXPECT_TRUE(e.toolface_valid[key("mag_a")]);
  EXPECT_FALSE(e.key_inclination_valid[key("mag_a")]);
  // Gyros: tool-axis azimuth, the source's validity, gyro inclination.
  EXPECT_EQ(e.azimuth_deg[key("gyro_a")], 30.0f);
  EXPECT_TRUE(e.azimuth_valid[key("gyro_a")]);
  EXPECT_FALSE(e.azimuth_valid[key("gyro_b")]);
  EXPECT_EQ(e.key_inclination_deg[key("gyro_b")], 41.0f);
  EXPECT_FALSE(e.key_inclination_valid[key("gyro_b")]);
  EXPECT_FALSE(e.toolface_valid[key("gyro_a")]);
  // Dual-accelerometer sources: unchanged.
  EXPECT_EQ(e.azimuth_deg[key("acc_ratio_a")], 105.0f);
  EXPECT_FALSE(e.toolface_valid[key("acc_tangential")]);
  // kf_a/kf_b: the units' full attitudes; slf and slkf: the tool's.
  EXPECT_EQ(e.azimuth_deg[key("kf_b")], 51.0f);
  EXPECT_EQ(e.key_inclination_deg[key("kf_a")], 60.0f);
  EXPECT_EQ(e.toolface_deg[key("kf_b")], 71.0f);
  for (const char* k : {"slf", "slkf"}) {
    EXPECT_EQ(e.azimuth_deg[key(k)], 141.0f) << k;
    EXPECT_EQ(e.key_inclination_deg[key(k)], 142.0f) << k;
    EXPECT_EQ(e.toolface_deg[key(k)], 143.0f) << k;
    EXPECT_TRUE(e.toolface_valid[key(k)]) << k;
  }
  // inclination_rms_deg's keys: acc_a, acc_b as before, slkf the tool's.
  EXPECT_EQ(e.inclination_deg[0], 41.0f);
  EXPECT_EQ(e.inclination_deg[1], 42.0f);
  EXPECT_EQ(e.inclination_deg[2], 142.0f);
  EXPECT_EQ(e.fused_sigma_deg, (std::array<float, 3>{1.5f, 0.5f, 2.5f}));
  EXPECT_EQ(e.fused_sigma_valid, (std::array<bool, 3>{true, true, true}));
}

TEST(EvalEstimates, RigMountingKeepsTheThesisSourcesWithoutFusedToolface) {
  const TickEstimates e = probe_eval::estimates_of(hand_made_tick(fusion::Mounting::kRig));
  EXPECT_EQ(e.azimuth_deg[key("mag_b")], 101.0f);
  EXPECT_FALSE(e.azimuth_valid[key("mag_a")]);
  EXPECT_EQ(e.azimuth_deg[key("gyro_a")], 102.0f);
  EXPECT_EQ(e.azimuth_deg[key("kf_a")], 111.0f);
  EXPECT_EQ(e.key_inclination_deg[key("kf_b")], 114.0f);
  EXPECT_EQ(e.azimuth_deg[key("slf")], 121.0f);
  EXPECT_EQ(e.key_inclination_deg[key("slf")], 122.0f);
  EXPECT_EQ(e.azimuth_deg[key("slkf")], 131.0f);
  EXPECT_EQ(e.inclination_deg[2], 132.0f);
  for (const char* k : {"kf_a", "kf_b", "slf", "slkf"}) EXPECT_FALSE(e.toolface_valid[key(k)]) << k;
  EXPECT_FLOAT_EQ(e.fused_sigma_deg[0], 0.5f);  // SlkfAxisOutput::sigma_deg, not sqrt(var_angle_deg2)
  EXPECT_FLOAT_EQ(e.fused_sigma_deg[1], 2.0f);
  EXPECT_FALSE(e.fused_sigma_valid[2]);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

TEST(EvalTicksCsv, EveryEstimateHasItsThreeAngleColumnsOnceAndTheMask) {
  std::vector<TruthRow> truth;
  std::vector<TickEstimates> ticks;
  TickScorer scorer(0.0);
  for (size_t i = 0; i < 800; ++i) {
    const double t = static_cast<double>(i) / 204.8;
    truth.push_back(tool_row(t, 20.0, 45.0, 300.0, i % 2 == 0));
    TickEstimates e = estimates(truth.back(), 1.0, 0.0, -1.0);
    e.toolface_valid[key("gyro_a")] = false;
    scorer.add(e, &truth.back());
    ticks.push_back(e);
  }
  const std::string path = test_common::temp_path("ticks.csv");
  std::string err;
  ASSERT_TRUE(probe_eval::write_ticks_csv(path, ticks, truth, err)) << err;
  std::ifstream f(path);
  std::string line;
  ASSERT_TRUE(std::getline(f, line));
  const std::vector<std::string> header = split(line);
  auto col = [&](const std::string& name) {
    size_t n = 0, at = 0;
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) {
        ++n;
        at = i;
      }
    }
    EXPECT_EQ(n, 1u) << name << " appears " << n << " times";
    return at;
  };
  std::vector<std::string> estimates_list(kAzimuthKeys.begin(), kAzimuthKeys.end());
  estimates_list.insert(estimates_list.end(), {"acc_a", "acc_b"});
  for (const std::string& e : estimates_list) {
    for (const char* angle : {"_azimuth_deg", "_inclination_deg", "_toolface_deg"}) col(e + angle);
  }
  // The columns of before keep their places.
  EXPECT_EQ(header[0], "t_s");
  EXPECT_EQ(header[3], "mag_a_azimuth_deg");
  EXPECT_EQ(header[4], "mag_a_azimuth_err_deg");
  const size_t scored = col("scored"), valid = col("truth_valid"), tf = col("truth_toolface_deg");
  const size_t mag_tf = col("mag_a_toolface_deg"), gyro_tf = col("gyro_a_toolface_deg"), acc_az = col("acc_a_azimuth_deg");
  size_t rows = 0, scored_rows = 0;
  while (std::getline(f, line)) {
    const std::vector<std::string> c = split(line);
    ASSERT_EQ(c.size(), header.size()) << line;
    const bool is_scored = c[scored] == "1";
    EXPECT_EQ(is_scored, ticks[rows].scored);
    EXPECT_EQ(c[valid], rows % 2 == 0 ? "1" : "0");
    EXPECT_NEAR(std::stod(c[tf]), 300.0, 1e-6);
    EXPECT_NEAR(std::stod(c[mag_tf]), 299.0, 1e-3);
    EXPECT_TRUE(c[gyro_tf].empty());
    EXPECT_TRUE(c[acc_az].empty());
    scored_rows += is_scored ? 1u : 0u;
    ++rows;
  }
  EXPECT_EQ(rows, 800u);
  EvalResult r;
  scorer.finish(r);
  EXPECT_EQ(scored_rows, r.scored.azimuth);
  EXPECT_GT(scored_rows, 0u);
}

}  // namespace
