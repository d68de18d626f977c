// probe-eval: the project's yardstick (DESIGN.md §6).
//   probe-eval --scenario NAME --seed N [--json] [--out-dir DIR] [--mounting rig|tool]
//   probe-eval --family NAME --seed N ...   (a scenario family's draw for the seed, probe_sim/family.hpp)
//   probe-eval --samples S.csv[.gz] --truth T.csv[.gz] [--json] [--out-dir DIR] [--mounting rig|tool]
//   ... [--calib FILE|none] [--settings FILE.toml] [--set table.key=value]...
//   probe-eval --list-settings
// Runs the whole chain (simulated chips fed from the samples, the driver, the
// firmware loop) and scores every estimate against the truth. Every fusion
// and loop setting, and the training export, is a settings key
// (probe/settings_toml.hpp).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fusion/calibration.hpp"
#include "probe/cli_number.hpp"
#include "probe/settings_toml.hpp"
#include "probe_eval/eval.hpp"
#include "probe_eval/training_export.hpp"
#include "probe_sim/family.hpp"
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

// A rig scenario's geometry (its [rig] imu_a_m, imu_b_m); a cart's D is its
// separation_m with IMU A at the default radius; a free tool's levers are not
// an arm through a centre of rotation (the default radii), but their y and
// z are each IMU's offset from the tool axis.
fusion::Geometry scenario_geometry(const probe::sim::Scenario& sc) {
  fusion::Geometry g{};
  if (sc.kind == probe::sim::ScenarioKind::kRig) {
    g.rho_a_m = static_cast<float>(sc.rig.rho_a_m);
    g.rho_b_m = static_cast<float>(sc.rig.rho_b_m);
    return g;
  }
  if (sc.kind == probe::sim::ScenarioKind::kField) return fusion::with_d(g, static_cast<float>(sc.field.separation_m));
  g.offset_a_y_m = static_cast<float>(sc.tool.lever_a_m[1]);
  g.offset_a_z_m = static_cast<float>(sc.tool.lever_a_m[2]);
  g.offset_b_y_m = static_cast<float>(sc.tool.lever_b_m[1]);
  g.offset_b_z_m = static_cast<float>(sc.tool.lever_b_m[2]);
  return g;
}

/// The [training] table: probe-eval's training-data export.
struct TrainingOut {
  std::string out_dir;           ///< SLF/SL-KF/acc-correction rows (TrainingExport)
  uint32_t stride = probe_eval::TrainingExport::Settings{}.stride;
  uint32_t event_stride = probe_eval::TrainingExport::Settings{}.event_stride;
  std::string wellpath_out_dir;  ///< well-path ANFIS rows (write_wellpath_training)
};

const probe::settings::Field<TrainingOut> kTraining[] = {
    {"out_dir", &TrainingOut::out_dir, {},
     "append this run's SLF/SL-KF/acceleration-correction model inputs and teaching errors to DIR/*.csv (empty: "
     "none)"},
    {"stride", &TrainingOut::stride, probe::settings::closed(1, 100000, "ticks"),
     "out_dir keeps every Nth quiet tick"},
    {"event_stride", &TrainingOut::event_stride, probe::settings::closed(1, 100000, "ticks"),
     "out_dir keeps every Nth tick during a shock, field anomaly or large magnetometer error"},
    {"wellpath_out_dir", &TrainingOut::wellpath_out_dir, {},
     "append this field run's well-path ANFIS rows to DIR/wellpath_*.csv (empty: none)"},
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"probe-eval: run the probe's whole chain on a scenario or recorded samples and score it"};
  std::string scenario, family, samples_path, truth_path, out_dir;
  long long seed = 0;
  bool json = false;
  auto* scen_opt = app.add_option("--scenario", scenario, "built-in scenario name or scenario .toml");
  // Kept off the option list (at most ten), like --max-gap: the footer names it.
  auto* family_opt = app.add_option("--family", family)->group("");
  auto* seed_opt = app.add_option("--seed", seed, "noise seed for --scenario (with --family: the scenario too)");
  auto* samples_opt = app.add_option("--samples", samples_path, "sample CSV (DESIGN.md §5), plain or gzip (.csv.gz)");
  auto* truth_opt = app.add_option("--truth", truth_path,
                                   "truth CSV for the samples, rig or tool file (DESIGN.md §5), plain or gzip");
  std::string mounting_name;
  auto* mounting_opt = app.add_option(
      "--mounting", mounting_name,
      "rig|tool: which constraints the fusion may use (DESIGN.md §4); default: a scenario's own (its "
      "mounting key), tool for --samples");
  app.add_flag("--json", json, "print the JSON object of DESIGN.md §6");
  probe::SampleTimeLimits time_limits;
  time_limits.first_row_from_zero = true;
  // Kept off the option list (at most ten): the footer names it. Checked
  // after parsing, as a hidden option's errors would not carry its name.
  std::string max_gap_text;
  auto* max_gap_opt = app.add_option("--max-gap", max_gap_text)->group("");
  app.add_option("--out-dir", out_dir, "also write per-tick CSVs of every source and the truth");
  std::string calib;
  app.add_option("--calib", calib,
                 "FILE|sim|none: the calibration blob in the simulated board's storage ('sim': the simulated "
                 "probe's, what probe-sim's units need); default: sim for --scenario, none for --samples");
  std::string settings_file;
  app.add_option("--settings", settings_file,
                 "settings file (TOML): the fusion, loop and training-export settings, [table] key = value "
                 "(--list-settings)");
  std::vector<std::string> assignments;
  app.add_option("--set", assignments, "table.key=value: one setting, after --settings (repeatable)")
      ->allow_extra_args(false);
  bool list_settings = false;
  app.add_flag("--list-settings", list_settings, "print every settings key with its type, default, range and doc")
      ->group("");  // not counted among the run's options: the footer names it
  app.footer(
      "Settings: --settings FILE.toml, then each --set table.key=value (e.g. --set shock_gate.enabled=false);\n"
      "--mounting, when given, wins over loop.mounting. probe-eval --list-settings prints every key with its\n"
      "type, default, range and doc (tools/probe-eval/README.md).\n"
      "--max-gap S: with --samples, the longest step allowed between consecutive sample times (default 1 s,\n"
      "0.01-3600); a longer gap, or a first row outside [0, S] s, is refused naming the file and line.\n"
      "--family NAME --seed N: instead of --scenario, the scenario family NAME's draw for the seed\n"
      "(probe-sim --list-families), simulated with the same seed.");
  scen_opt->excludes(samples_opt)->excludes(truth_opt)->excludes(family_opt);
  family_opt->excludes(samples_opt)->excludes(truth_opt);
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
  if (max_gap_opt->count() > 0) {
    std::string text = max_gap_text;
    const std::string why = probe::cli::decimal_in(0.01, 3600.0)(text);
    if (!why.empty()) return fail("--max-gap: " + why + " (see --help)");
    probe::parse_decimal(max_gap_text, time_limits.max_gap_s);
  }
  fusion::Mounting mounting = fusion::Mounting::kTool;
  if (mounting_opt->count() > 0 && !fusion::parse_mounting(mounting_name.c_str(), mounting)) {
    return fail("--mounting must be rig or tool, not '" + mounting_name + "'");
  }
  firmware::LoopSettings loop{};
  TrainingOut training_out;
  probe::settings::Schema schema;
  probe::settings::add_loop_settings(schema, loop);
  schema.add("training",
             "probe-eval only: the ANFIS training rows of this run, appended to CSVs (scripts/train-models.sh)",
             training_out, kTraining);
  if (list_settings) {
    std::fputs(schema.list().c_str(), stdout);
    return 0;
  }
  if (seed_opt->count() > 0 && scenario.empty() && family.empty()) {
    return fail("--seed requires --scenario or --family (see --help)");
  }
  if (scenario.empty() && family.empty() && samples_path.empty()) {
    return fail("give --scenario NAME --seed N, or --samples S.csv --truth T.csv (see --help)");
  }
  if (!scenario.empty() && seed_opt->count() == 0) return fail("--scenario needs --seed N");
  if (!family.empty() && seed_opt->count() == 0) return fail("--family needs --seed N");

  std::optional<probe::sim::Scenario> sc;
  try {
    if (!scenario.empty()) sc = probe::sim::load_scenario_file(probe::sim::find_scenario(scenario));
    if (!family.empty()) sc = probe::sim::draw_family(family, static_cast<uint64_t>(seed));
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  // The settings: the loop's defaults on the run's mounting (a scenario's
  // own, tool for a file: DESIGN.md §6) and geometry (a scenario's own, the
  // defaults for --samples), then the file, each --set, and --mounting when
  // given.
  loop.mounting = sc ? scenario_mounting(*sc) : fusion::Mounting::kTool;
  if (sc) loop.orientation.geometry = scenario_geometry(*sc);
  std::string err;
  if (!schema.apply(settings_file, assignments, err)) return fail(err);
  if (mounting_opt->count() > 0) loop.mounting = mounting;
  if (!probe::settings::check_geometry(loop, err)) return fail(err);

  std::vector<probe::SampleRow> samples;
  std::vector<probe::TruthRow> truth;
  probe_eval::EvalResult result;
  std::string events_csv = "kind,unit,start_s,end_s\n";  // disturbances, for shading plots
  try {
    if (sc) {
      probe::sim::Simulator sim(*sc, static_cast<uint64_t>(seed));
      samples.resize(sim.tick_count());
      truth.resize(sim.tick_count());
      for (size_t k = 0; k < samples.size(); ++k) sim.step(samples[k], truth[k]);
      result.scenario = sc->name;
      result.seed = seed;
      char line[96];
      for (const auto& m : sc->magnets) {
        if (!m.windowed) continue;
        std::snprintf(line, sizeof line, "magnet,%c,%.3f,%.3f\n", m.anchor_unit == 0 ? 'a' : 'b', m.t_on_s,
                      m.t_off_s);
        events_csv += line;
      }
      for (const auto& h : sc->shocks) {
        std::snprintf(line, sizeof line, "shock,ab,%.3f,%.3f\n", h.t_s, h.t_s + 0.1);
        events_csv += line;
      }
    } else {
      probe::CsvError cerr;
      if (!probe::read_sample_csv(samples_path, samples, cerr, time_limits)) return fail(cerr.message);
      if (!probe::read_truth_csv(truth_path, truth, cerr)) return fail(cerr.message);
      std::string why;
      if (!probe_eval::check_truth_matches(samples, truth, samples_path, truth_path, why)) return fail(why);
    }
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  if (samples.empty()) return fail("no samples");

  std::vector<probe_eval::TickEstimates> per_tick;
  std::vector<uint8_t> blob;
  // DESIGN.md §6: a built-in scenario's units are the simulated probe's; a
  // file's are not (another board's blob applied to them is wrong by
  // degrees), so a file runs uncalibrated unless told.
  if (calib.empty()) calib = sc ? "sim" : "none";
  const std::string calib_path = calib == "sim" ? fw_host::sim_probe_calibration_path() : calib;
  if (calib != "none" && !fw_host::read_blob_file(calib_path, blob, err)) return fail(err);

  probe_eval::TrainingExport training;
  probe_eval::TickObserver observer;
  if (!training_out.out_dir.empty()) {
    probe_eval::TrainingExport::Settings ts;
    ts.stride = training_out.stride;
    ts.event_stride = training_out.event_stride;
    if (!training.open(training_out.out_dir, ts, loop, err)) return fail(err);
    observer = [&training](const firmware::Tick& t, const probe::TruthRow* tr) { training.observe(t, tr); };
  }
  if (!probe_eval::evaluate(samples, truth, result, err, out_dir.empty() ? nullptr : &per_tick,
                            calib == "none" ? nullptr : &blob, observer, loop)) {
    return fail(err);
  }
  result.calibration_blob = calib == "sim" || calib == "none" ? calib : calib_path;
  if (calib != "none") result.calibration_crc32 = fusion::calib::crc32(blob);
  if (result.usable_ticks == 0) {
    return fail("nothing usable: " + std::to_string(result.ticks) +
                " ticks, none with a valid sample from IMU A or B (" +
                std::to_string(result.report.units_up_at_start) + " units up at start)");
  }
  if (!training_out.out_dir.empty() && !training.close(err)) return fail(err);
  if (!training_out.wellpath_out_dir.empty() &&
      !probe_eval::write_wellpath_training(training_out.wellpath_out_dir, result.wellpath, err)) {
    return fail(err);
  }
  if (!out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (ec) return fail(out_dir + ": cannot create: " + ec.message());
    if (!probe_eval::write_ticks_csv(out_dir + "/ticks.csv", per_tick, truth, err)) return fail(err);
    if (!probe_eval::write_text_file(out_dir + "/events.csv", events_csv, err)) return fail(err);
  }
  if (json) {
    std::printf("%s\n", probe_eval::to_json(result).c_str());
  } else {
    std::fputs(probe_eval::to_table(result).c_str(), stdout);
  }
  return 0;
}
