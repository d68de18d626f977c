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

namespace {

int fail(const std::string& msg) {
  std::fprintf(stderr, "probe-fw: %s\n", msg.c_str());
  return 2;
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
  if (!trace_path.empty()) return fail("--trace: replay is not available in this build yet");
  if (!record_path.empty()) return fail("--record: recording is not available in this build yet");

  std::vector<probe::SampleRow> rows;
  probe::CsvError err;
  if (!probe::read_sample_csv(samples_path, rows, err)) return fail(err.message);

  fw_host::SimBoard board(rows);
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1));

  probe::SampleCsvWriter writer;
  if (!out_path.empty() && !writer.open(out_path, "", err)) return fail(err.message);

  // md_m comes from the surface on a real probe; here the CSV's column plays
  // the surface's part and is passed through on the nearest row.
  fw_host::CsvSampleSource md_lookup(rows, 0);
  fw_host::RunOptions opt;
  opt.first_t_s = rows.front().t_s;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  const fw_host::RunReport report =
      fw_host::run_loop(loop, board.clock(), opt, [&](const firmware::Tick& tick) {
        if (out_path.empty()) return;
        probe::SampleRow row = fw_host::to_row(tick);
        const long i = md_lookup.row_at(tick.t_ns);
        if (i >= 0) row.md_m = rows[static_cast<size_t>(i)].md_m;
        writer.write(row);
      });
  fw_host::RunReport shown = report;
  for (int u = 0; u < firmware::kUnits; ++u) {
    if (board.chip(u) != nullptr) shown.unit[u].violations = board.chip(u)->violations().total();
  }
  if (!out_path.empty() && !writer.close(err)) return fail(err.message);
  fw_host::print_report(stdout, shown);
  if (report.units_up_at_start == 0 && report.ticks == 0) {
    std::fprintf(stderr, "probe-fw: no IMU came up\n");
    return 3;
  }
  return 0;
}
