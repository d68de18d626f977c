// probe-fw: the probe firmware on the host.
//   probe-fw --hal sim --samples S.csv [--out O.csv] [--record X.trc]
//   probe-fw --hal sim --trace X.trc [--out O.csv]
// Brings up both simulated ADIS16448s (fed from the sample CSV) or replays a
// recorded SPI trace, runs the 204.8 Hz loop on simulated time as fast as the
// host allows, and writes one row per tick in the sample-CSV format.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "fw_host/run.hpp"
#include "fw_host/sim_board.hpp"
#include "hal/trace/replay.hpp"

namespace {

int fail(const std::string& msg) {
  std::fprintf(stderr, "probe-fw: %s\n", msg.c_str());
  return 2;
}

// Writes the --out rows; md_m from the sample CSV when there is one.
class OutWriter {
 public:
  bool open(const std::string& path, probe::CsvError& err) {
    enabled_ = !path.empty();
    return !enabled_ || writer_.open(path, "", err);
  }
  void write(const firmware::Tick& tick, const std::vector<probe::SampleRow>* rows,
             const fw_host::CsvSampleSource* lookup) {
    if (!enabled_) return;
    probe::SampleRow row = fw_host::to_row(tick);
    if (rows != nullptr && lookup != nullptr) {
      const long i = lookup->row_at(tick.t_ns);
      if (i >= 0) row.md_m = (*rows)[static_cast<size_t>(i)].md_m;
    }
    writer_.write(row);
  }
  bool close(probe::CsvError& err) { return !enabled_ || writer_.close(err); }

 private:
  bool enabled_ = false;
  probe::SampleCsvWriter writer_;
};

int replay(const std::string& trace_path, const std::string& out_path) {
  hal::trace::ReplayBus bus;
  hal::trace::TraceError terr;
  if (!bus.open(trace_path, terr)) return fail(terr.message);
  const fw_host::TraceRunInfo info = fw_host::parse_trace_description(bus.header().description);
  firmware::ImuPorts ports[firmware::kUnits];
  for (int u = 0; u < firmware::kUnits; ++u) {
    ports[u].spi = &bus.device(static_cast<uint8_t>(u));
    ports[u].data_ready = info.drdy_line[u] ? &bus.data_ready(static_cast<uint8_t>(u)) : nullptr;
    ports[u].reset = info.drdy_line[u] ? &bus.output_line(static_cast<uint8_t>(u)) : nullptr;
  }
  firmware::ProbeLoop loop(bus.clock(), ports[0], ports[1]);
  OutWriter out;
  probe::CsvError err;
  if (!out.open(out_path, err)) return fail(err.message);
  fw_host::RunOptions opt;
  opt.first_t_s = info.first_t_s;
  const fw_host::RunReport report = fw_host::run_loop(
      loop, bus.clock(), opt, [&](const firmware::Tick& tick) { out.write(tick, nullptr, nullptr); });
  if (!out.close(err)) return fail(err.message);
  fw_host::print_report(stdout, report);
  if (bus.diverged()) return fail(bus.divergence()->message());
  if (bus.read_error()) return fail(bus.read_error()->message);
  if (!bus.finished()) {
    return fail("replay ended with " + std::to_string(bus.record_count() - bus.records_consumed()) +
                " of " + std::to_string(bus.record_count()) + " records unused");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"probe-fw: dual-IMU probe firmware on the host (simulated backend or SPI trace replay)"};
  std::string hal_name = "sim";
  std::string samples_path, trace_path, out_path, record_path;
  app.add_option("--hal", hal_name, "backend: sim (simulated ADIS16448s); linux is the board build")
      ->check(CLI::IsMember({"sim", "linux"}));
  auto* samples_opt = app.add_option("--samples", samples_path, "sample CSV feeding the simulated chips");
  auto* trace_opt = app.add_option("--trace", trace_path, "replay a recorded SPI trace instead");
  samples_opt->excludes(trace_opt);
  app.add_option("--out", out_path, "write one row per tick (sample-CSV columns)");
  app.add_option("--record", record_path, "record the SPI traffic into a trace file")->needs(samples_opt);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    return fail(std::string(e.what()) + " (see --help)");
  }
  if (hal_name == "linux") return fail("--hal linux: the board backend is not part of this build yet");
  if (samples_path.empty() && trace_path.empty()) return fail("give --samples S.csv or --trace X.trc");
  if (!trace_path.empty()) return replay(trace_path, out_path);

  std::vector<probe::SampleRow> rows;
  probe::CsvError err;
  if (!probe::read_sample_csv(samples_path, rows, err)) return fail(err.message);

  OutWriter out;
  if (!out.open(out_path, err)) return fail(err.message);
  // md_m comes from the surface on a real probe; here the CSV's column plays
  // the surface's part and is passed through on the nearest row.
  fw_host::CsvSampleSource md_lookup(rows, 0);
  fw_host::RunReport report;
  std::string run_err;
  if (!fw_host::run_sim(rows, record_path, "probe-fw --hal sim samples=" + samples_path,
                        [&](const firmware::Tick& tick) { out.write(tick, &rows, &md_lookup); }, report,
                        run_err)) {
    return fail(run_err);
  }
  if (!out.close(err)) return fail(err.message);
  fw_host::print_report(stdout, report);
  if (report.units_up_at_start == 0 && report.ticks == 0) return fail("no IMU came up");
  return 0;
}
