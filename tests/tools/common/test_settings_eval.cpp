// An ablation through probe-eval's settings gives the JSON of the same run
// with the LoopSettings field set directly (probe_eval::evaluate, as
// probe-eval's main runs it: the scenario simulated, the simulated probe's
// calibration, the scenario's own mounting).
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <string>

#include "fusion/calibration.hpp"
#include "fw_host/run.hpp"
#include "probe_eval/eval.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"
#include "test_common/run_tool.hpp"

namespace {

using firmware::LoopSettings;

std::string direct_json(const std::string& scenario, uint64_t seed, const std::function<void(LoopSettings&)>& change) {
  const auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario(scenario));
  probe::sim::Simulator sim(sc, seed);
  std::vector<probe::SampleRow> samples(sim.tick_count());
  std::vector<probe::TruthRow> truth(sim.tick_count());
  for (size_t k = 0; k < samples.size(); ++k) sim.step(samples[k], truth[k]);
  probe_eval::EvalResult result;
  result.scenario = sc.name;
  result.seed = static_cast<long long>(seed);
  LoopSettings loop;
  loop.mounting = sc.mounting == probe::sim::ScenarioMounting::kTool ? fusion::Mounting::kTool : fusion::Mounting::kRig;
  if (change) change(loop);
  std::vector<uint8_t> blob;
  std::string err;
  EXPECT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  EXPECT_TRUE(probe_eval::evaluate(samples, truth, result, err, nullptr, &blob, {}, loop)) << err;
  result.calibration_blob = "sim";  // what probe-eval names it
  result.calibration_crc32 = fusion::calib::crc32(blob);
  return probe_eval::to_json(result) + "\n";
}

std::string cli_json(const std::string& args) {
  const test_common::ToolResult r = test_common::run_tool(PROBE_EVAL_BIN, args + " --json");
  EXPECT_EQ(r.code, 0) << args << ": " << r.err;
  return r.out;
}

struct Ablation {
  const char* settings;  ///< probe-eval's arguments
  std::function<void(LoopSettings&)> change;
};

TEST(SettingsEval, AnAblationThroughSetGivesTheJsonOfTheFieldSetDirectly) {
  const std::string base = direct_json("case1", 9001, {});
  ASSERT_EQ(cli_json("--scenario case1 --seed 9001"), base);
  for (const Ablation& a : std::vector<Ablation>{
           {"--set shock_gate.enabled=false", [](LoopSettings& l) { l.shock_gate.enabled = false; }},
           {"--set shock_gate.correct_bridge=false", [](LoopSettings& l) { l.shock_gate.correct_bridge = false; }},
           {"--set orientation.acc_correction=false", [](LoopSettings& l) { l.orientation.acc_correction = false; }},
           {"--set orientation.field_tc_s=0", [](LoopSettings& l) { l.orientation.field_tc_s = 0.0f; }},
           {"--set orientation.gyro_rest_bias=false", [](LoopSettings& l) { l.orientation.gyro_rest_bias = false; }},
           {"--set orientation.rest_bias_undo=false", [](LoopSettings& l) { l.orientation.rest_bias_undo = false; }},
           {"--set slf.peer_floor=false", [](LoopSettings& l) { l.slf.peer_floor = false; }},
           {"--set slkf.q_release_s=1", [](LoopSettings& l) { l.slkf.q_release_s = 1.0f; }},
       }) {
    const std::string direct = direct_json("case1", 9001, a.change);
    EXPECT_NE(direct, base) << a.settings << " changes nothing on case1";
    EXPECT_EQ(cli_json(std::string("--scenario case1 --seed 9001 ") + a.settings), direct) << a.settings;
  }
}

TEST(SettingsEval, ASettingsFileAndTheToolsAhrsGiveTheDirectJson) {
  const std::string path = test_common::temp_path("ablation.toml");
  std::ofstream(path) << "[shock_gate]\nenabled = false\n[slf]\npeer_floor = false\n";
  EXPECT_EQ(cli_json("--scenario case1 --seed 9001 --settings " + path), direct_json("case1", 9001, [](LoopSettings& l) {
              l.shock_gate.enabled = false;
              l.slf.peer_floor = false;
            }));
  // The tool's full-attitude filters (freehand: a tool scenario).
  const auto tau = [](LoopSettings& l) { l.ahrs.mag_tau_s = 3.0f; };
  const std::string direct = direct_json("freehand", 9001, tau);
  EXPECT_NE(direct, direct_json("freehand", 9001, {}));
  EXPECT_EQ(cli_json("--scenario freehand --seed 9001 --set ahrs.mag_tau_s=3"), direct);
  // loop.mounting is --mounting's setting.
  EXPECT_EQ(cli_json("--scenario case1 --seed 9001 --set loop.mounting=tool"),
            cli_json("--scenario case1 --seed 9001 --mounting tool"));
}

}  // namespace
