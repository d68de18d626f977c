// probe-eval's JSON (DESIGN.md §6) on the rig scenarios the READMEs quote,
// against the golden files tests/golden/probe-eval/<scenario>_<seed>.json:
// every number of today's output must lie within the golden value's margin
// (5 % of it plus 0.005 in its unit), every null must stay null, and no key
// may appear or vanish. PROBE_UPDATE_GOLDEN=1 (scripts/update-golden.sh)
// rewrites the files from today's output.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "test_common/golden_json.hpp"
#include "test_common/sim_run.hpp"
#include "fw_host/run.hpp"
#include "probe_eval/eval.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace {

constexpr double kMarginFrac = 0.05, kMarginAbs = 0.005;

nlohmann::json evaluate(const std::string& name, uint64_t seed) {
  const test_common::SimRun sim = test_common::simulate(name, seed);
  const probe::sim::Scenario& sc = sim.scenario;
  std::string err;
  probe_eval::EvalResult r;
  r.scenario = sc.name;
  r.seed = static_cast<long long>(seed);
  firmware::LoopSettings loop;
  loop.mounting = sc.mounting == probe::sim::ScenarioMounting::kTool ? fusion::Mounting::kTool : fusion::Mounting::kRig;
  EXPECT_TRUE(probe_eval::evaluate(sim.samples, sim.truth, r, err, nullptr, &sim.calibration_blob, {}, loop)) << err;
  return nlohmann::json::parse(probe_eval::to_json(r));
}

void compare(const nlohmann::json& want, const nlohmann::json& got, const std::string& at) {
  test_common::compare_golden(want, got, at, kMarginFrac, kMarginAbs);
}

void check(const std::string& name, uint64_t seed) {
  const std::string path = std::string(PROBE_REPO_DIR) + "/tests/golden/probe-eval/" + name + "_" +
                           std::to_string(seed) + ".json";
  const nlohmann::json got = evaluate(name, seed);
  if (std::getenv("PROBE_UPDATE_GOLDEN") != nullptr) {
    std::ofstream(path) << got.dump(2) << "\n";
    return;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in.good()) << path << ": no golden file (scripts/update-golden.sh writes it)";
  nlohmann::json want;
  in >> want;
  compare(want, got, name);
}

// The rig scenarios of the thesis (DESIGN.md §6) and a tool scenario, on
// the seeds the READMEs quote.
TEST(EvalGolden, Case1) { check("case1", 1001); }
TEST(EvalGolden, Verify1) { check("verify1", 9001); }
TEST(EvalGolden, Verify2) { check("verify2", 9001); }
TEST(EvalGolden, Field65) { check("field65", 1001); }
TEST(EvalGolden, Drilling) { check("drilling", 1001); }

}  // namespace
