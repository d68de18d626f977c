// probe-fw: the probe firmware on the host.
//   probe-fw --hal sim --samples S.csv [--out O.csv] [--record X.trc]
//   probe-fw --hal sim --trace X.trc [--out O.csv]
// Brings up both simulated ADIS16448s (fed from the sample CSV) or replays a
// recorded SPI trace, runs the 204.8 Hz loop on simulated time as fast as the
// host allows, and writes one row per tick in the sample-CSV format.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <string>

#include "fw_host/run.hpp"
#include "fw_host/sim_board.hpp"
#include "hal/linux/board.hpp"
#include "hal/sim/lines.hpp"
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
    return !enabled_ || writer_.open(path, fw_host::estimate_header(), err);
  }
  void write(const firmware::Tick& tick, const std::vector<probe::SampleRow>* rows,
             const fw_host::CsvSampleSource* lookup) {
    if (!enabled_) return;
    probe::SampleRow row = fw_host::to_row(tick);
    if (rows != nullptr && lookup != nullptr) {
      const long i = lookup->row_at(tick.t_ns);
      if (i >= 0) row.md_m = (*rows)[static_cast<size_t>(i)].md_m;
    }
    writer_.write(row, fw_host::estimate_cells(tick));
  }
  bool close(probe::CsvError& err) { return !enabled_ || writer_.close(err); }

 private:
  bool enabled_ = false;
  probe::SampleCsvWriter writer_;
};

volatile int g_stop = 0;
extern "C" void on_signal(int) { g_stop = 1; }

// The board: devices from the config, the loop until SIGINT/SIGTERM.
int run_linux(const std::string& config_path, const std::string& out_path) {
  std::string err;
  const auto cfg = hal::linux_io::load_board_config(config_path, err);
  if (!cfg) return fail(err);
  auto board = hal::linux_io::LinuxBoard::open(*cfg, err);
  if (!board) return fail(err);
  for (const std::string& line : board->describe()) std::fprintf(stderr, "probe-fw: %s\n", line.c_str());
  firmware::LoopSettings settings;
  settings.orientation.d_m = cfg->d_m;
  settings.orientation.declination_deg = cfg->geomagnetic.declination_deg;
  firmware::ImuPorts ports[firmware::kUnits];
  for (int u = 0; u < firmware::kUnits; ++u) {
    const auto p = board->ports(u);
    ports[u] = {p.spi, p.data_ready, p.reset};
  }
  // An unfitted unit (no [spi.b]) still needs an SPI device for the loop:
  // an empty simulated chip select, which reads 0x0000, so the driver
  // reports the unit absent and the loop runs single-IMU.
  hal::sim::SimClock empty_clock;
  hal::sim::SimSpiBus empty_bus(empty_clock);
  for (int u = 0; u < firmware::kUnits; ++u) {
    if (ports[u].spi == nullptr) ports[u] = {&empty_bus.device(static_cast<uint8_t>(u)), nullptr, nullptr};
  }
  if (board->spi(0) == nullptr && board->spi(1) == nullptr) return fail(config_path + ": no IMU configured");
  firmware::ProbeLoop loop(board->clock(), ports[0], ports[1], settings);
  OutWriter out;
  probe::CsvError cerr;
  if (!out.open(out_path, cerr)) return fail(cerr.message);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  fw_host::RunOptions opt;
  opt.first_t_s = -1e300;
  opt.stop_flag = &g_stop;
  const fw_host::RunReport report =
      fw_host::run_loop(loop, board->clock(), opt, [&](const firmware::Tick& tick) { out.write(tick, nullptr, nullptr); });
  if (!out.close(cerr)) return fail(cerr.message);
  fw_host::print_report(stdout, report);
  return 0;
}

int replay(const std::string& trace_path, const std::string& out_path, const std::string& calib) {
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
  firmware::LoopSettings settings;
  settings.fusion_start_ns = static_cast<int64_t>(std::llround((info.first_t_s - 0.5 / 204.8) * 1e9));
  firmware::ProbeLoop loop(bus.clock(), ports[0], ports[1], settings);
  // The calibration lives in the probe's storage, not on the SPI bus: the
  // replay loads the same blob the live run had (--calib).
  std::vector<uint8_t> blob;
  std::string cal_err;
  if (calib != "none" && !fw_host::read_blob_file(calib, blob, cal_err)) return fail(cal_err);
  hal::sim::SimNvStorage<4096> storage;
  if (calib != "none") storage.write(0, blob.data(), std::min(blob.size(), storage.size()));
  loop.load_calibration(&storage);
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
  std::string config_path;
  app.add_option("--config", config_path, "board configuration (TOML) for --hal linux");
  auto* samples_opt = app.add_option("--samples", samples_path, "sample CSV feeding the simulated chips");
  auto* trace_opt = app.add_option("--trace", trace_path, "replay a recorded SPI trace instead");
  samples_opt->excludes(trace_opt);
  app.add_option("--out", out_path, "write one row per tick (sample-CSV columns)");
  app.add_option("--record", record_path, "record the SPI traffic into a trace file")->needs(samples_opt);
  std::string calib = fw_host::sim_probe_calibration_path();
  app.add_option("--calib", calib,
                 "calibration blob in the simulated board's storage, or 'none' (erased storage); "
                 "default: the simulated probe's calibration")
;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    return fail(std::string(e.what()) + " (see --help)");
  }
  if (hal_name == "linux") {
    if (config_path.empty()) return fail("--hal linux needs --config probe.toml (see hal/linux/probe.example.toml)");
    if (!samples_path.empty() || !trace_path.empty()) return fail("--hal linux reads the board, not --samples/--trace");
    return run_linux(config_path, out_path);
  }
  if (samples_path.empty() && trace_path.empty()) return fail("give --samples S.csv or --trace X.trc");
  if (!trace_path.empty()) return replay(trace_path, out_path, calib);

  std::vector<probe::SampleRow> rows;
  probe::CsvError err;
  if (!probe::read_sample_csv(samples_path, rows, err)) return fail(err.message);

  OutWriter out;
  if (!out.open(out_path, err)) return fail(err.message);
  // md_m comes from the surface on a real probe; here the CSV's column plays
  // the surface's part and is passed through on the nearest row.
  fw_host::CsvSampleSource md_lookup(rows, 0);
  std::vector<uint8_t> blob;
  std::string run_err;
  if (calib != "none" && !fw_host::read_blob_file(calib, blob, run_err)) return fail(run_err);
  fw_host::RunReport report;
  if (!fw_host::run_sim(rows, record_path, "probe-fw --hal sim samples=" + samples_path,
                        [&](const firmware::Tick& tick) { out.write(tick, &rows, &md_lookup); }, report,
                        run_err, {}, calib == "none" ? nullptr : &blob)) {
    return fail(run_err);
  }
  if (!out.close(err)) return fail(err.message);
  fw_host::print_report(stdout, report);
  if (report.units_up_at_start == 0 && report.ticks == 0) return fail("no IMU came up");
  return 0;
}
