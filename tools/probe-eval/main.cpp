// probe-eval: the project's yardstick (DESIGN.md §6).
//   probe-eval --scenario NAME --seed N [--json] [--out-dir DIR] [--mounting rig|tool]
//   probe-eval --samples S.csv[.gz] --truth T.csv[.gz] [--json] [--out-dir DIR] [--mounting rig|tool]
// Runs the whole chain (simulated chips fed from the samples, the driver, the
// firmware loop) and scores every estimate against the truth.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <string>

#include "probe_eval/eval.hpp"
#include "probe_eval/training_export.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace {

int fail(const std::string& msg) {
  std::fprintf(stderr, "probe-eval: %s\n", msg.c_str());
  return 2;
}

// A scenario's own mounting (probe::sim::Scenario::mounting).
fusion::Mounting scenario_mounting(const probe::sim::Scenario& sc) {
  return sc.mounting == probe::sim::ScenarioMounting::kTool ? fusion::Mounting::kTool : fusion::Mounting::kRig;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"probe-eval: run the probe's whole chain on a scenario or recorded samples and score it"};
  std::string scenario, samples_path, truth_path, out_dir;
  long long seed = 0;
  bool json = false;
  auto* scen_opt = app.add_option("--scenario", scenario, "built-in scenario name or scenario .toml");
  auto* seed_opt = app.add_option("--seed", seed, "noise seed for --scenario");
  auto* samples_opt = app.add_option("--samples", samples_path, "sample CSV (DESIGN.md §5), plain or gzip (.csv.gz)");
  auto* truth_opt = app.add_option("--truth", truth_path,
                                   "truth CSV for the samples, rig or tool file (DESIGN.md §5), plain or gzip");
  std::string mounting_name;
  auto* mounting_opt = app.add_option(
      "--mounting", mounting_name,
      "rig|tool: which constraints the fusion may use (DESIGN.md §4); default: a scenario's own (its "
      "mounting key), tool for --samples");
  app.add_flag("--json", json, "print the JSON object of DESIGN.md §6");
  app.add_option("--out-dir", out_dir, "also write per-tick CSVs of every source and the truth");
  std::string calib = fw_host::sim_probe_calibration_path();
  app.add_option("--calib", calib,
                 "calibration blob for the simulated board's storage, or 'none'; default: the simulated "
                 "probe's calibration (what probe-sim's units need)");
  std::string training_dir;
  unsigned training_stride = 64;
  bool no_acc_correction = false;
  bool no_shock_gate = false;
  app.add_flag("--no-shock-gate", no_shock_gate,
               "feed the sources the raw gyro rates through shocks (fusion/shock_gate.hpp off: the thesis's "
               "baseline sources)");
  bool no_bridge_correction = false;
  app.add_flag("--no-bridge-correction", no_bridge_correction,
               "keep the shock gate's held rate without the correction for the rig's angular acceleration "
               "while it held (fusion/shock_gate.hpp Settings::correct_bridge off)");
  app.add_flag("--no-acc-correction", no_acc_correction,
               "run the orientation sources without the dynamic-acceleration correction "
               "(fusion/acc_correction.hpp off)");
  // Default: the OrientationCore's own setting; "--acc-correction-dual-acc=false" turns it off.
  bool acc_correction_dual_acc = firmware::LoopSettings{}.orientation.acc_correction_dual_acc;
  app.add_flag("--acc-correction-dual-acc", acc_correction_dual_acc,
               "feed the corrected dynamic accelerations into the dual-accelerometer azimuth sources "
               "(OrientationCore::Settings::acc_correction_dual_acc; =false to turn off)");
  float field_tc_s = firmware::LoopSettings{}.orientation.field_tc_s;
  app.add_option("--field-tc", field_tc_s,
                 "time constant of the gyro-carried magnetic field the magnetometer sources use, s "
                 "(OrientationCore::Settings::field_tc_s; 0: the raw magnetometer of each tick)")
      ->check(CLI::Range(0.0f, 60.0f));
  float field_jump_mgauss = firmware::LoopSettings{}.orientation.field_jump_mgauss;
  app.add_option("--field-jump", field_jump_mgauss,
                 "a magnetometer reading this far from the carried field restarts its average, mgauss "
                 "(OrientationCore::Settings::field_jump_mgauss)")
      ->check(CLI::Range(0.001f, 1.0e6f));
  float slkf_q_release_s = fusion::SlKf::Settings{}.q_release_s;
  app.add_option("--slkf-q-release", slkf_q_release_s,
                 "release time of the SL-KF's modelled rate error, s (fusion/slkf.hpp Settings::q_release_s)")
      ->check(CLI::Range(0.0f, 60.0f));
  bool no_rest_bias = false, no_rest_undo = false;
  app.add_flag("--no-rest-bias", no_rest_bias,
               "keep the gyros' turn-on bias for the whole run (no in-run bias at rests: fusion/gyro_attitude.hpp "
               "RestBias; the thesis's gyro source)");
  app.add_flag("--no-rest-undo", no_rest_undo,
               "take the bias at rests but do not undo what the shifted bias integrated since the last shock "
               "(GyroIntegrator::update_bias)");
  bool no_peer_floor = false;
  app.add_flag("--no-peer-floor", no_peer_floor,
               "SLF azimuth weights from the error models alone, without the peer bound on each modelled error "
               "(fusion/slf.hpp apply_peer_floor: the thesis's Fig 4.1.3 block d as printed)");
  app.add_option("--training-out", training_dir,
                 "append the SLF/SL-KF model inputs and teaching errors of this run to the CSVs in DIR "
                 "(scripts/train-models.sh)");
  std::string wellpath_training_dir;
  app.add_option("--wellpath-training-out", wellpath_training_dir,
                 "append this field run's well-path ANFIS training rows to DIR/wellpath_*.csv "
                 "(tools/probe-eval/include/probe_eval/wellpath_eval.hpp)");
  app.add_option("--training-stride", training_stride, "keep every Nth quiet tick in --training-out (64)")
      ->check(CLI::Range(1u, 100000u));
  scen_opt->excludes(samples_opt)->excludes(truth_opt);
  seed_opt->needs(scen_opt);
  samples_opt->needs(truth_opt);
  truth_opt->needs(samples_opt);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    if (const auto nl = what.find('\n'); nl != std::string::npos) what.resize(nl);
    return fail(what + " (see --help)");
  }
  fusion::Mounting mounting = fusion::Mounting::kTool;  // a file: tool unless told (DESIGN.md §6)
  if (mounting_opt->count() > 0 && !fusion::parse_mounting(mounting_name.c_str(), mounting)) {
    return fail("--mounting must be rig or tool, not '" + mounting_name + "'");
  }
  if (scenario.empty() && samples_path.empty()) {
    return fail("give --scenario NAME --seed N, or --samples S.csv --truth T.csv (see --help)");
  }
  if (!scenario.empty() && seed_opt->count() == 0) return fail("--scenario needs --seed N");

  std::vector<probe::SampleRow> samples;
  std::vector<probe::TruthRow> truth;
  probe_eval::EvalResult result;
  std::string events_csv = "kind,unit,start_s,end_s\n";  // disturbances, for shading plots
  try {
    if (!scenario.empty()) {
      const auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario(scenario));
      probe::sim::Simulator sim(sc, static_cast<uint64_t>(seed));
      samples.resize(sim.tick_count());
      truth.resize(sim.tick_count());
      for (size_t k = 0; k < samples.size(); ++k) sim.step(samples[k], truth[k]);
      result.scenario = sc.name;
      result.seed = seed;
      if (mounting_opt->count() == 0) mounting = scenario_mounting(sc);
      char line[96];
      for (const auto& m : sc.magnets) {
        if (!m.windowed) continue;
        std::snprintf(line, sizeof line, "magnet,%c,%.3f,%.3f\n", m.anchor_unit == 0 ? 'a' : 'b', m.t_on_s,
                      m.t_off_s);
        events_csv += line;
      }
      for (const auto& h : sc.shocks) {
        std::snprintf(line, sizeof line, "shock,ab,%.3f,%.3f\n", h.t_s, h.t_s + 0.1);
        events_csv += line;
      }
    } else {
      probe::CsvError err;
      if (!probe::read_sample_csv(samples_path, samples, err)) return fail(err.message);
      if (!probe::read_truth_csv(truth_path, truth, err)) return fail(err.message);
      std::string why;
      if (!probe_eval::check_truth_matches(samples, truth, samples_path, truth_path, why)) return fail(why);
    }
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  if (samples.empty()) return fail("no samples");

  std::vector<probe_eval::TickEstimates> per_tick;
  std::string err;
  std::vector<uint8_t> blob;
  if (calib != "none" && !fw_host::read_blob_file(calib, blob, err)) return fail(err);
  firmware::LoopSettings loop{};
  loop.mounting = mounting;
  loop.orientation.acc_correction = !no_acc_correction;
  loop.shock_gate.enabled = !no_shock_gate;
  loop.shock_gate.correct_bridge = !no_bridge_correction;
  loop.orientation.acc_correction_dual_acc = acc_correction_dual_acc;
  loop.orientation.field_tc_s = field_tc_s;
  loop.orientation.field_jump_mgauss = field_jump_mgauss;
  loop.slf.peer_floor = !no_peer_floor;
  loop.orientation.gyro_rest_bias = !no_rest_bias;
  loop.orientation.rest_bias_undo = !no_rest_undo;
  loop.slkf.q_release_s = slkf_q_release_s;
  probe_eval::TrainingExport training;
  probe_eval::TickObserver observer;
  if (!training_dir.empty()) {
    probe_eval::TrainingExport::Settings ts;
    ts.stride = training_stride;
    if (!training.open(training_dir, ts, loop, err)) return fail(err);
    observer = [&training](const firmware::Tick& t, const probe::TruthRow* tr) { training.observe(t, tr); };
  }
  if (!probe_eval::evaluate(samples, truth, result, err, out_dir.empty() ? nullptr : &per_tick,
                            calib == "none" ? nullptr : &blob, observer, loop)) {
    return fail(err);
  }
  if (!training_dir.empty() && !training.close(err)) return fail(err);
  if (!wellpath_training_dir.empty() &&
      !probe_eval::write_wellpath_training(wellpath_training_dir, result.wellpath, err)) {
    return fail(err);
  }
  if (!out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (ec) return fail(out_dir + ": cannot create: " + ec.message());
    if (!probe_eval::write_ticks_csv(out_dir + "/ticks.csv", per_tick, truth, err)) return fail(err);
    std::FILE* ev = std::fopen((out_dir + "/events.csv").c_str(), "wb");
    if (ev == nullptr || std::fputs(events_csv.c_str(), ev) < 0 || std::fclose(ev) != 0) {
      return fail(out_dir + "/events.csv: cannot write");
    }
  }
  if (json) {
    std::printf("%s\n", probe_eval::to_json(result).c_str());
  } else {
    std::fputs(probe_eval::to_table(result).c_str(), stdout);
  }
  return 0;
}
