// The held-out scenario families through probe-eval (`probe-eval --family
// NAME --seed N --json`, the run a user makes), against
// tests/golden/families/<family>.json. Per run the golden holds, for
// azimuth, inclination and toolface: the SLF and SL-KF RMS, each unit's
// baseline KF (kf_a, kf_b), the best single source (the lowest RMS among
// every non-fused estimate) and the fused / best ratios; the uncertainty
// coverage probe-eval reports; the NaN outputs. And per family the mean over
// its seeds, and the worst run's SLF / best ratio per angle.
//
// The test reruns every seed of the golden (kSeeds per family, held-out
// seeds kHeldOutSeedBase + 1 ...; a few seconds in all: probe-eval runs a
// 100 s scenario in well under a second) and checks every number within 5 %
// of the golden value plus 0.005 in its unit (tests/golden/probe-eval's
// margin). PROBE_UPDATE_GOLDEN=1 (scripts/update-golden.sh) rewrites the
// files. Nothing is tuned on these families (tools/probe-sim/README.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "test_common/golden_json.hpp"
#include "probe_sim/family.hpp"
#include "test_common/run_tool.hpp"

namespace {

using nlohmann::ordered_json;

constexpr int kSeeds = 5;
constexpr double kMarginFrac = 0.05, kMarginAbs = 0.005;

std::string golden_path(const std::string& family) {
  return std::string(PROBE_REPO_DIR) + "/tests/golden/families/" + family + ".json";
}

ordered_json eval_json(const std::string& family, uint64_t seed) {
  const auto r = test_common::run_tool(PROBE_EVAL_BIN, "--family " + family + " --seed " + std::to_string(seed) +
                                                           " --json");
  EXPECT_EQ(r.code, 0) << r.err;
  return ordered_json::parse(r.out);
}

/// One angle of a run: fused, per unit, best single source, ratios.
ordered_json angle_summary(const ordered_json& rms) {
  ordered_json a;
  if (!rms.is_object()) return nullptr;
  for (const char* k : {"slf", "slkf", "kf_a", "kf_b"}) a[k] = rms.contains(k) ? rms.at(k) : ordered_json(nullptr);
  std::string best;
  double best_rms = 0.0;
  for (const auto& [k, v] : rms.items()) {
    if (k == "slf" || k == "slkf" || !v.is_number()) continue;
    if (best.empty() || v.get<double>() < best_rms) {
      best = k;
      best_rms = v.get<double>();
    }
  }
  if (best.empty() || !a["slf"].is_number()) return nullptr;
  a["best_source"] = best;
  a["best_rms"] = best_rms;
  a["slf_over_best"] = a["slf"].get<double>() / best_rms;
  a["slkf_over_best"] = a["slkf"].is_number() ? ordered_json(a["slkf"].get<double>() / best_rms) : ordered_json(nullptr);
  return a;
}

ordered_json run_summary(const std::string& family, uint64_t seed) {
  const ordered_json j = eval_json(family, seed);
  ordered_json s;
  s["seed"] = seed;
  s["duration_s"] = j.at("duration_s");
  s["scored_ticks"] = j.at("scored_ticks");
  s["azimuth"] = angle_summary(j.at("azimuth_rms_deg"));
  s["inclination"] = angle_summary(j.at("inclination_rms_deg"));
  s["toolface"] = angle_summary(j.at("toolface_rms_deg"));
  s["uncertainty"] = j.at("uncertainty");
  s["nan_outputs"] = j.at("health").at("nan_outputs");
  return s;
}

/// Mean over the runs of every number at the same place (nulls skipped; a
/// place no run has a number for stays null).
ordered_json mean_of(const std::vector<const ordered_json*>& at) {
  const ordered_json* shape = nullptr;
  for (const ordered_json* v : at) {
    if (v != nullptr && !v->is_null()) shape = v;
  }
  if (shape == nullptr) return nullptr;
  if (shape->is_object()) {
    ordered_json o;
    for (const auto& [k, v] : shape->items()) {
      if (k == "best_source" || k == "seed") continue;
      std::vector<const ordered_json*> sub;
      for (const ordered_json* r : at) sub.push_back(r && r->is_object() && r->contains(k) ? &r->at(k) : nullptr);
      o[k] = mean_of(sub);
    }
    return o;
  }
  double sum = 0.0;
  int n = 0;
  for (const ordered_json* v : at) {
    if (v != nullptr && v->is_number()) {
      sum += v->get<double>();
      ++n;
    }
  }
  return n ? ordered_json(sum / n) : ordered_json(nullptr);
}

void compare(const ordered_json& want, const ordered_json& got, const std::string& at) {
  // A near tie may name the other best source; best_rms is checked.
  test_common::compare_golden(want, got, at, kMarginFrac, kMarginAbs, "best_source");
}

void check(const std::string& family) {
  const probe::sim::FamilyInfo* info = probe::sim::find_family(family);
  ASSERT_NE(info, nullptr);
  ASSERT_EQ(info->split, probe::sim::FamilySplit::kHeldOut) << family << " is a training family";
  const uint64_t first = probe::sim::kHeldOutSeedBase + 1;
  if (std::getenv("PROBE_UPDATE_GOLDEN") != nullptr) {
    std::vector<ordered_json> runs;
    for (int k = 0; k < kSeeds; ++k) runs.push_back(run_summary(family, first + static_cast<uint64_t>(k)));
    ordered_json g;
    g["family"] = family;
    g["split"] = "held-out";
    g["command"] = "probe-eval --family " + family + " --seed N --json";
    std::vector<const ordered_json*> all;
    for (const ordered_json& r : runs) all.push_back(&r);
    g["seeds"] = kSeeds;
    g["mean"] = mean_of(all);
    // The worst run per angle: the issue's bar is SLF <= 1.1 x the best source on every run.
    ordered_json worst;
    for (const char* angle : {"azimuth", "inclination", "toolface"}) {
      ordered_json w = nullptr;
      for (const ordered_json& r : runs) {
        const ordered_json& a = r.at(angle);
        if (!a.is_object()) continue;
        if (w.is_null() || a.at("slf_over_best").get<double>() > w.at("slf_over_best").get<double>()) {
          w = {{"seed", r.at("seed")}, {"slf_over_best", a.at("slf_over_best")}, {"best_source", a.at("best_source")}};
        }
      }
      worst[angle] = w;
    }
    g["worst"] = worst;
    g["runs"] = runs;
    std::ofstream(golden_path(family)) << g.dump(2) << "\n";
    return;
  }
  std::ifstream in(golden_path(family));
  ASSERT_TRUE(in.good()) << golden_path(family) << ": no golden file (scripts/update-golden.sh writes it)";
  const ordered_json want = ordered_json::parse(in);
  ASSERT_EQ(want.at("runs").size(), static_cast<size_t>(kSeeds));
  for (int k = 0; k < kSeeds; ++k) {
    const ordered_json& w = want.at("runs").at(static_cast<size_t>(k));
    const uint64_t seed = first + static_cast<uint64_t>(k);
    ASSERT_EQ(w.at("seed").get<uint64_t>(), seed);
    const ordered_json got = run_summary(family, seed);
    compare(w, got, family + "#" + std::to_string(seed));
    // Whatever the figures, a held-out run never gives a NaN.
    EXPECT_EQ(got.at("nan_outputs").get<int>(), 0) << family << "#" << seed;
  }
}

TEST(FamilyGolden, ToolThermal) { check("tool_thermal"); }
TEST(FamilyGolden, ToolWireline) { check("tool_wireline"); }
TEST(FamilyGolden, RigPassing) { check("rig_passing"); }

// Every held-out family has a golden test above.
TEST(FamilyGolden, EveryHeldOutFamilyIsMeasured) {
  for (const probe::sim::FamilyInfo& f : probe::sim::scenario_families()) {
    if (f.split != probe::sim::FamilySplit::kHeldOut) continue;
    std::ifstream in(golden_path(f.name));
    EXPECT_TRUE(in.good()) << f.name << ": no " << golden_path(f.name);
  }
}

}  // namespace
