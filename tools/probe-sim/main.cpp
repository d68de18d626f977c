// probe-sim: the thesis's rig and field experiments, and the tool rolling and
// moving freely (tool scenarios, tool-form truth), with exact truth.
//   probe-sim --scenario NAME --seed N --samples S.csv --truth T.csv [--trace X.trc]
//   probe-sim --family NAME --seed N --samples S.csv --truth T.csv  (a scenario drawn from the seed)
// (DESIGN.md §6, contract). Writes S.csv.params.toml beside the samples: the
// complete parameter set of the run, itself a scenario file.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "probe/csv.hpp"
#include "probe/output_file.hpp"
#include "probe_sim/family.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"
#include "probe_sim/trace_sink.hpp"

namespace {

int fail(const std::string& msg) {
  std::fprintf(stderr, "probe-sim: %s\n", msg.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"probe-sim: dual-ADIS16448 rig, field-cart and tool simulator (thesis §3-5).\n"
               "Writes the sample and truth CSVs of DESIGN.md §5 and, beside the samples,\n"
               "SAMPLES.params.toml with every parameter used (a scenario file itself)."};
  std::string scenario, family, samples, truth, trace;
  uint64_t seed = 1;
  bool noiseless = false, list = false, list_families = false;
  auto* scen_opt = app.add_option("--scenario", scenario, "built-in scenario NAME (see --list) or path/to/file.toml");
  app.add_option("--family", family,
                 "scenario family NAME (see --list-families): the seed draws the scenario, then its noise")
      ->excludes(scen_opt);
  app.add_option("--seed", seed, "random seed (noise, per-run constants; with --family the scenario too)")
      ->default_val(1);
  app.add_option("--samples", samples, "sample CSV to write");
  app.add_option("--truth", truth, "truth CSV to write");
  app.add_option("--trace", trace, "also write the SPI trace of the firmware reading the simulated chips");
  app.add_flag("--noiseless", noiseless, "ideal sensors, no magnets, no shocks: the pure physics");
  bool truth_dyn = false;
  app.add_flag("--truth-dyn", truth_dyn,
               "append the extension columns a_dyn_x_g..b_dyn_z_g (each IMU's dynamic acceleration, g) to the "
               "truth CSV; without it the header is exactly DESIGN.md's");
  app.add_flag("--list", list, "list the built-in scenarios and exit");
  app.add_flag("--list-families", list_families,
               "list the scenario families (name, kind, training or held-out, description) and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One clear line, non-zero exit (DESIGN.md §6).
    std::string what = e.what();
    if (const auto nl = what.find('\n'); nl != std::string::npos) what.resize(nl);
    return fail(what + " (see --help)");
  }

  try {
    if (list) {
      for (const std::string& n : probe::sim::list_scenarios()) {
        const auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario(n));
        const char* kind = sc.kind == probe::sim::ScenarioKind::kTool
                               ? "tool"
                               : (sc.kind == probe::sim::ScenarioKind::kField ? "field" : "rig");
        std::printf("%-18s %-5s %s\n", n.c_str(), kind, sc.description.c_str());
      }
      return 0;
    }
    if (list_families) {
      for (const probe::sim::FamilyInfo& f : probe::sim::scenario_families()) {
        std::printf("%-14s %-4s %-9s %s\n", f.name, f.kind == probe::sim::ScenarioKind::kTool ? "tool" : "rig",
                    f.split == probe::sim::FamilySplit::kTraining ? "training" : "held-out", f.description);
      }
      return 0;
    }
    if (scenario.empty() && family.empty()) return fail("--scenario (or --family) is required (see --help)");
    if (samples.empty()) return fail("--samples is required (see --help)");
    if (truth.empty()) return fail("--truth is required (see --help)");

    const probe::sim::Scenario sc = family.empty()
                                        ? probe::sim::load_scenario_file(probe::sim::find_scenario(scenario))
                                        : probe::sim::draw_family(family, seed);
    std::unique_ptr<probe::sim::TraceSink> trace_sink;
    if (!trace.empty()) {
      std::string err;
      trace_sink = probe::sim::open_trace_sink(trace, err);
      if (!trace_sink) return fail(err);
    }
    probe::sim::Simulator sim(sc, seed, noiseless ? probe::sim::SimOptions::noiseless() : probe::sim::SimOptions{});

    probe::CsvError err;
    probe::SampleCsvWriter sw;
    probe::TruthCsvWriter tw;
    if (!sw.open(samples, "", err)) return fail(err.message);
    if (!tw.open(truth, err, truth_dyn, sim.tool_truth())) return fail(err.message);
    const std::string params_path = samples + ".params.toml";
    probe::OutputFile params;
    {
      std::string why;
      if (!params.open(params_path, why)) return fail(params_path + ": cannot create: " + why);
      std::fputs(probe::sim::scenario_to_toml(sim.resolved(), seed).c_str(), params.get());
      if (noiseless) std::fputs("# run with --noiseless: sensor errors, magnets and shocks were off\n", params.get());
    }

    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    auto last_print = start;
    bool printed = false;
    probe::SampleRow row;
    probe::TruthRow tr;
    const size_t n = sim.tick_count();
    for (size_t k = 0; k < n; ++k) {
      sim.step(row, tr);
      sw.write(row);
      tw.write(tr);
      if (trace_sink) {
        std::string terr;
        if (!trace_sink->write(row, terr)) return fail(terr);
      }
      if ((k & 1023) == 0) {
        const auto now = clock::now();
        // Progress on stderr once a run has taken more than 2 s.
        if (now - start > std::chrono::seconds(2) && now - last_print > std::chrono::milliseconds(500)) {
          std::fprintf(stderr, "\rprobe-sim: %s %5.1f%% (%.1f of %.1f s simulated)", sc.name.c_str(),
                       100.0 * static_cast<double>(k) / static_cast<double>(n), tr.t_s, sc.duration_s);
          last_print = now;
          printed = true;
        }
      }
    }
    if (printed) std::fprintf(stderr, "\rprobe-sim: %s 100.0%% done%30s\n", sc.name.c_str(), "");
    // Every file is written under a temporary name; they take their names
    // only once the whole run has succeeded (the trace last: it runs the
    // firmware over the rows).
    if (trace_sink) {
      std::string terr;
      if (!trace_sink->close(terr)) return fail(terr);
    }
    if (!sw.close(err)) return fail(err.message);
    if (!tw.close(err)) return fail(err.message);
    {
      std::string why;
      if (!params.commit(why)) return fail(params_path + ": " + why);
    }
  } catch (const probe::sim::ScenarioError& e) {
    return fail(e.what());
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  return 0;
}
