// probe-fw: the probe firmware on the host.
//   probe-fw --hal sim --samples S.csv [--out O.csv] [--record X.trc]
//   probe-fw --hal sim --trace X.trc [--out O.csv]
//   ... [--rs485 PATH [--baud N] [--rs485-mode stream]] [--realtime]
//   ... [--settings FILE.toml] [--set table.key=value]...   (--hal linux: probe.toml [settings])
//   probe-fw --list-settings
// Brings up both simulated ADIS16448s (fed from the sample CSV) or replays a
// recorded SPI trace, runs the 204.8 Hz loop on simulated time as fast as the
// host allows (or paced to the wall clock with --realtime), writes one row
// per tick in the sample-CSV format, and runs the surface link on --rs485.
// Options and exit codes: README.md.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <string>

#include "fw_host/board_run.hpp"
#include "fw_host/link.hpp"
#include "fw_host/tool_links.hpp"
#include "fw_host/run.hpp"
#include "fw_host/sim_board.hpp"
#include "hal/linux/board.hpp"
#include "hal/sim/lines.hpp"
#include "hal/trace/replay.hpp"
#include "probe/cli_number.hpp"
#include "probe/settings_toml.hpp"
#include "probe/board_config_file.hpp"

namespace {

int fail(const std::string& msg) {
  std::fprintf(stderr, "probe-fw: %s\n", msg.c_str());
  return 2;
}

constexpr int kExitUnsupported = 3;  ///< a mode this backend does not have (yet)

// ---- The surface link (--rs485, --baud, --rs485-mode) ----------------------

struct LinkArgs {
  std::string path;            ///< --rs485; empty: no link
  std::string mode = "stream"; ///< --rs485-mode
  uint32_t baud = 115200;      ///< --baud
};

void add_link_options(CLI::App& app, LinkArgs& a) {
  app.add_option("--rs485", a.path,
                 "surface link: a tty or pty (raw 8N1 at --baud, commands read back), or a plain file "
                 "the stream is written into (created if missing)");
  app.add_option("--baud", a.baud, "--rs485 line rate (8N1), default 115200")
      ->check([](const std::string& v) -> std::string {
        char* end = nullptr;
        const unsigned long n = std::strtoul(v.c_str(), &end, 10);
        bool ok = end != v.c_str() && *end == '\0' && v[0] != '-';
        if (ok) ok = std::find(std::begin(hal::linux_io::kSupportedBauds), std::end(hal::linux_io::kSupportedBauds),
                               n) != std::end(hal::linux_io::kSupportedBauds);
        return ok ? std::string() : v + " is not a supported rate (" + hal::linux_io::supported_bauds_text() + ")";
      });
  app.add_option("--rs485-mode", a.mode, "link protocol: stream (framed messages, default) or modbus")
      ->check(CLI::IsMember({"stream", "modbus"}));
}

/// The link's settings on every backend: this build's version, and whether
/// the azimuth it reports is true (a declination is set) or magnetic.
firmware::LinkSettings link_settings(bool azimuth_is_true, firmware::CalibrationStore* store = nullptr) {
  firmware::LinkSettings ls;
  ls.build_version = PROBE_VERSION;
  ls.azimuth_is_true = azimuth_is_true;
  ls.calibration_store = store;
  return ls;
}

/// A replay's calibration store: where the live run stored a blob and
/// reloaded it, the trace holds that reload's storage read (one after the
/// start's), which the replay's loop takes (HostLink::reload_calibration_from).
/// It takes a commit only when such a read is left, as the live store did;
/// nothing is written.
class ReplayedCalibrationStore final : public firmware::CalibrationStore {
 public:
  explicit ReplayedCalibrationStore(const hal::trace::ReplayBus& bus) : bus_(bus) {}
  bool store(const uint8_t*, size_t) override {
    if (taken_ + 1 >= bus_.storage_read_records()) return false;
    ++taken_;
    return true;
  }

 private:
  const hal::trace::ReplayBus& bus_;
  uint64_t taken_ = 0;
};

/// Opens the link when --rs485 was given: null link and 0 without it; a
/// non-zero exit code (the line printed) when it cannot be opened.
int open_link(const LinkArgs& a, std::unique_ptr<fw_host::HostLink>& link, bool azimuth_is_true,
              firmware::CalibrationStore* store = nullptr) {
  if (a.path.empty()) return 0;
  fw_host::LinkOptions opt;
  opt.path = a.path;
  opt.baud = a.baud;
  opt.link = link_settings(azimuth_is_true, store);
  std::string err;
  link = fw_host::HostLink::open(opt, err);
  if (!link) return fail(err);
  std::fprintf(stderr, "probe-fw: %s\n", link->description().c_str());
  return 0;
}

/// After the run: the queue's tail to the line (≤ 1 s), then the summary.
int close_link(std::unique_ptr<fw_host::HostLink>& link) {
  if (!link) return 0;
  std::string err;
  const bool ok = link->finish(1000, err);
  std::printf("%s\n", link->summary().c_str());
  link.reset();  // closes the port: a pty peer sees the hang-up
  return ok ? 0 : fail(err);
}

// Writes the --out rows; md_m from the sample CSV when there is one.
class OutWriter {
 public:
  bool open(const std::string& path, probe::CsvError& err) {
    enabled_ = !path.empty();
    return !enabled_ || writer_.open(path, fw_host::estimate_header(), err);
  }
  void write(const firmware::Tick& tick, const std::vector<probe::SampleRow>* rows,
             const fw_host::CsvSampleSource* lookup, const fw_host::TraceDepthInput* depth = nullptr) {
    if (tick.valid[0] || tick.valid[1]) ++usable_ticks_;
    ++ticks_;
    if (!enabled_) return;
    probe::SampleRow row = fw_host::to_row(tick);
    if (rows != nullptr && lookup != nullptr) {
      const long i = lookup->row_at(tick.t_ns);
      if (i >= 0) row.md_m = (*rows)[static_cast<size_t>(i)].md_m;
    }
    double md = 0.0;
    if (depth != nullptr && depth->reading_for(tick.t_ns, md)) row.md_m = md;
    writer_.write(row, fw_host::estimate_cells(tick));
  }
  bool close(probe::CsvError& err) { return !enabled_ || writer_.close(err); }
  /// Empty when some tick had a valid sample from either unit; else the
  /// line that says the run had nothing usable (it exits non-zero).
  std::string nothing_usable(const fw_host::RunReport& report) const {
    if (usable_ticks_ > 0) return {};
    return "nothing usable: " + std::to_string(ticks_) + " ticks, none with a valid sample from IMU A or B (" +
           std::to_string(report.units_up_at_start) + " units up at start)";
  }

 private:
  uint64_t ticks_ = 0, usable_ticks_ = 0;
  bool enabled_ = false;
  probe::SampleCsvWriter writer_;
};

// ---- Settings (--settings, --set; the board's [settings]) ------------------

struct SettingsArgs {
  std::string file;                      ///< --settings
  std::vector<std::string> assignments;  ///< --set, in order
  bool given() const { return !file.empty() || !assignments.empty(); }
};

/// Applies --settings and each --set to `s`, then --mounting when given.
/// False with the line printed (exit 2).
bool apply_settings(const SettingsArgs& a, const std::string& mounting_name, firmware::LoopSettings& s) {
  std::string err;
  if (!probe::settings::apply_loop_settings(s, a.file, a.assignments, err)) {
    fail(err);
    return false;
  }
  if (!mounting_name.empty()) fusion::parse_mounting(mounting_name.c_str(), s.mounting);
  return true;
}

volatile int g_stop = 0;
extern "C" void on_signal(int) { g_stop = 1; }

// The board: devices from the config, the loop until SIGINT/SIGTERM.
int run_linux(const std::string& config_path, const std::string& out_path, bool realtime,
              const std::string& record_path, const std::string& calib) {
  std::string err;
  const auto cfg = probe::load_board_config(config_path, err);
  if (!cfg) return fail(err);
  firmware::LoopSettings settings = fw_host::board_loop_settings(*cfg);
  // [settings]: the settings-file tables (probe/settings_toml.hpp), checked
  // before any device is opened; its loop.mounting is [mounting] fusion's.
  {
    probe::settings::Schema schema;
    probe::settings::add_loop_settings(schema, settings);
    const fusion::Mounting board_mounting = settings.mounting;
    if (!schema.apply_toml(cfg->settings_toml, config_path, err, "settings.")) return fail(err);
    if (!probe::settings::check_geometry(settings, err)) return fail(config_path + ": settings." + err);
    if (settings.mounting != board_mounting) {
      return fail(config_path + ": settings.loop.mounting: \"" + fusion::name(settings.mounting) +
                  "\" is not [mounting] fusion (\"" + fusion::name(board_mounting) + "\"), which sets the board's");
    }
  }
  OutWriter out;
  probe::CsvError cerr;
  if (!out.open(out_path, cerr)) return fail(cerr.message);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  fw_host::BoardRunOptions opt;
  opt.calib = calib;
  opt.record_path = record_path;
  opt.realtime = realtime;
  opt.stop_flag = &g_stop;
  opt.build_version = PROBE_VERSION;
  opt.on_tick = [&](const firmware::Tick& tick) { out.write(tick, nullptr, nullptr); };
  const fw_host::BoardRunResult r = fw_host::run_board(*cfg, settings, opt);
  if (!r.ok) return fail(r.error);
  if (!out.close(cerr)) return fail(cerr.message);
  fw_host::print_report(stdout, r.report);
  return 0;
}

/// `calib`: --calib's blob (a path or "none"); `calib_given`: it was on the
/// command line. A trace holding the recorded run's storage read (format
/// version 3) replays with the recorded calibration unless one is given; an
/// older trace with --calib's (default: the simulated probe's).
int replay(const std::string& trace_path, const std::string& out_path, const std::string& calib, bool calib_given,
           const LinkArgs& link_args, bool realtime, bool salvage, const std::string& mounting_name,
           const SettingsArgs& settings_args) {
  hal::trace::ReplayOptions ro;
  ro.salvage_truncated = salvage;
  hal::trace::ReplayBus bus(ro);
  hal::trace::TraceError terr;
  if (!bus.open(trace_path, terr)) {
    if (terr.kind == hal::trace::TraceError::Kind::kTruncated && !salvage) {
      return fail(terr.message + " (--salvage replays the records before the cut)");
    }
    return fail(terr.message);
  }
  if (!bus.salvage_warning().empty()) std::fprintf(stderr, "probe-fw: warning: %s\n", bus.salvage_warning().c_str());
  const fw_host::TraceRunInfo info = fw_host::parse_trace_description(bus.header().description);
  if (!info.unrecorded_links.empty()) {
    std::fprintf(stderr,
                 "probe-fw: warning: the recorded run also took commands over %s, which a trace does not hold: "
                 "the replay runs without them\n",
                 info.unrecorded_links.c_str());
  }
  firmware::ImuPorts ports[firmware::kUnits];
  fw_host::trace_ports(bus, info, ports);
  fw_host::TraceDepthInput trace_depth(bus);
  // The recorded run's settings, then --settings, --set and --mounting.
  firmware::LoopSettings settings = fw_host::trace_loop_settings(info, bus, trace_depth);
  if (!apply_settings(settings_args, mounting_name, settings)) return 2;
  if (settings.mounting != info.mounting) {
    std::fprintf(stderr, "probe-fw: warning: the trace was recorded on the %s mounting; replaying on %s\n",
                 fusion::name(info.mounting), fusion::name(settings.mounting));
  }
  firmware::ProbeLoop loop(bus.clock(), ports[0], ports[1], settings);
  // The calibration lives in the probe's storage, not on the SPI bus. A
  // trace that holds the loop's storage read gives the replay the recorded
  // blob; a given --calib replaces it (said when it differs) while the
  // recorded read is still consumed, so the replay stays in step.
  const auto& recorded = bus.first_storage_read();
  fusion::calib::BlobStatus cal_status{};
  if (recorded && !calib_given) {
    cal_status = loop.load_calibration(&bus.storage());
  } else {
    std::vector<uint8_t> blob;
    std::string cal_err;
    if (calib != "none" && !fw_host::read_blob_file(calib, blob, cal_err)) return fail(cal_err);
    hal::sim::SimNvStorage<4096> storage;
    if (calib != "none") storage.write(0, blob.data(), std::min(blob.size(), storage.size()));
    if (recorded) {
      const fw_host::CalibrationCompare cmp = fw_host::compare_calibration(storage, *recorded);
      if (!cmp.same()) {
        std::fprintf(stderr,
                     "probe-fw: warning: --calib %s (CRC-32 %08X) is not the recorded run's calibration (CRC-32 "
                     "%08X): the replay runs with --calib's\n",
                     calib.c_str(), static_cast<unsigned>(cmp.given_crc32), static_cast<unsigned>(cmp.recorded_crc32));
      }
      fw_host::GivenCalibrationStorage given(bus, storage);
      cal_status = loop.load_calibration(&given);
    } else {
      cal_status = loop.load_calibration(&storage);
    }
  }
  OutWriter out;
  probe::CsvError err;
  if (!out.open(out_path, err)) return fail(err.message);
  std::unique_ptr<fw_host::HostLink> link;
  // A board trace recorded with a declination reported true azimuth, as its
  // replay does.
  const bool azimuth_is_true = std::isfinite(info.declination_deg) && info.declination_deg != 0.0f;
  ReplayedCalibrationStore calibration_store(bus);
  if (const int rc = open_link(link_args, link, azimuth_is_true, &calibration_store); rc != 0) return rc;
  // A trace that holds the surface link's input (format version 2) answers
  // the link's reads: the replay applies the recorded commands on their
  // ticks; --rs485, if given, only receives the replayed stream.
  if (bus.serial_read_records(0) != 0) {
    if (link) {
      link->read_from(bus);
    } else {
      link = fw_host::HostLink::replay_only(bus, link_settings(azimuth_is_true, &calibration_store));
    }
    link->reload_calibration_from(&bus.storage());
    std::fprintf(stderr, "probe-fw: %s\n", link->description().c_str());
  }
  fw_host::RunOptions opt;
  opt.first_t_s = info.first_t_s;
  opt.realtime = realtime;
  opt.stop_flag = &g_stop;
  if (link) opt.hooks = link->hooks();
  // A salvaged trace cut inside a tick: that tick's missing transfers read
  // as bus errors the live run never had, so it is dropped (not framed, not
  // written) and the replay ends with the tick before.
  if (opt.hooks.tick) {
    opt.hooks.tick = [inner = opt.hooks.tick, &bus](const firmware::Tick& tick, firmware::ProbeLoop& l) {
      if (!bus.cut_inside_a_tick()) inner(tick, l);
    };
  }
  bool dropped_partial = false;
  fw_host::RunReport report = fw_host::run_loop(loop, bus.clock(), opt, [&](const firmware::Tick& tick) {
    if (bus.cut_inside_a_tick()) {
      dropped_partial = true;
      return;
    }
    out.write(tick, nullptr, nullptr, &trace_depth);
  });
  if (dropped_partial) std::fprintf(stderr, "probe-fw: the trace was cut inside its last tick: that tick is dropped\n");
  // The report names the calibration the replay ran with, as the live run's does.
  report.calibration = fw_host::describe_calibration(cal_status, loop.calibration());
  report.calibration_fit = fw_host::describe_fit(loop.calibration());
  fw_host::print_report(stdout, report);
  if (const int rc = close_link(link); rc != 0) return rc;
  // A replay that failed leaves no --out: its rows stop at the divergence
  // and would pass for a whole run (OutWriter's file is renamed on close only).
  if (bus.diverged()) return fail(bus.divergence()->message());
  if (bus.read_error()) return fail(bus.read_error()->message);
  if (!bus.finished()) {
    return fail("replay ended with " + std::to_string(bus.record_count() - bus.records_consumed()) +
                " of " + std::to_string(bus.record_count()) + " records unused");
  }
  if (const std::string why = out.nothing_usable(report); !why.empty()) return fail(why);
  if (!out.close(err)) return fail(err.message);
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
  probe::SampleTimeLimits time_limits;
  time_limits.first_row_from_zero = true;
  app.add_option("--max-gap", time_limits.max_gap_s,
                 "--samples: longest step between consecutive sample times, s (default 1); a longer gap, or a "
                 "first row outside [0, max-gap] s, is refused with its file and line")
      ->check(probe::cli::decimal_in(0.01, 3600.0));
  app.add_option("--record", record_path,
                 "record the run into a trace file (SPI, data-ready and reset lines, depth, the link's input); "
                 "--samples or --hal linux")
      ->excludes(trace_opt);
  std::string calib;
  auto* calib_opt = app.add_option("--calib", calib,
                 "FILE|sim|none: the calibration blob in the probe's storage ('sim': the simulated "
                 "probe's, 'none': erased storage). Default: none for --samples; for --trace the recorded "
                 "run's (a trace without it: sim); --hal linux: the config's [calibration] file. Given on a "
                 "--trace, it replaces the recorded one (a warning when they differ)");
  LinkArgs link_args;
  add_link_options(app, link_args);
  fw_host::ToolLinkArgs tool_args;  // --modbus-address, --can (fw_host/tool_links.hpp)
  fw_host::add_tool_link_options(app, tool_args);
  bool salvage = false;
  app.add_flag("--salvage", salvage,
               "--trace: replay a truncated trace (a recorder that lost power) up to the cut; its records "
               "were never CRC-checked")
      ->needs(trace_opt);
  std::string mounting_name;
  app.add_option("--mounting", mounting_name,
                 "rig (the lab arm's no-roll 2-DOF kinematics: the thesis's sources, SLF and SL-KF) or tool "
                 "(rolling, free motion: the full-attitude filters); default: rig for --samples, the "
                 "recorded run's for --trace")
      ->check(CLI::IsMember({"rig", "tool"}));
  bool realtime = false;
  app.add_flag("--realtime", realtime,
               "pace the simulated loop at 204.8 Hz of wall-clock time (HIL runs); default: as fast as possible");
  SettingsArgs settings_args;
  app.add_option("--settings", settings_args.file,
                 "settings file (TOML): the fusion and loop settings, [table] key = value (--list-settings); "
                 "--hal linux: the config's [settings]");
  app.add_option("--set", settings_args.assignments, "table.key=value: one setting, after --settings (repeatable)")
      ->allow_extra_args(false);
  bool list_settings = false;
  app.add_flag("--list-settings", list_settings, "print every settings key with its type, default, range and doc");
  app.footer(
      "Settings: --settings FILE.toml, then each --set table.key=value, then --mounting (--hal sim; a replay\n"
      "starts from the recorded run's); the board reads the same tables from probe.toml's [settings].\n"
      "--rs485 PATH: a tty or pty is opened raw 8N1 at --baud (hal/linux serial; direction control is\n"
      "reported on stderr) and commands are read from it; a regular or missing file receives the stream.\n"
      "Exit codes: 0 done, 2 bad arguments or files, 3 a mode this build does not have\n"
      "(--rs485-mode modbus or --can outside --hal sim --samples).");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    return fail(std::string(e.what()) + " (see --help)");
  }
  if (list_settings) {
    firmware::LoopSettings defaults;
    probe::settings::Schema schema;
    probe::settings::add_loop_settings(schema, defaults);
    std::fputs(schema.list().c_str(), stdout);
    return 0;
  }
  const bool modbus_mode = link_args.mode == "modbus";
  if ((modbus_mode || !tool_args.can.empty()) && (hal_name == "linux" || !trace_path.empty())) {
    std::fprintf(stderr, "probe-fw: --rs485-mode modbus and --can run with --hal sim --samples only, for now\n");
    return kExitUnsupported;
  }
  const bool calib_given = calib_opt->count() > 0;
  if (hal_name == "linux") {
    if (calib == "sim") calib = fw_host::sim_probe_calibration_path();
    if (config_path.empty()) return fail("--hal linux needs --config probe.toml (see hal/linux/probe.example.toml)");
    if (!samples_path.empty() || !trace_path.empty()) return fail("--hal linux reads the board, not --samples/--trace");
    if (!link_args.path.empty()) return fail("--hal linux takes the serial device from the config ([serial] device), not --rs485");
    if (settings_args.given()) return fail("--hal linux takes its settings from the config ([settings]), not --settings/--set");
    return run_linux(config_path, out_path, realtime, record_path, calib_given ? calib : std::string());
  }
  if (samples_path.empty() && trace_path.empty()) return fail("give --samples S.csv or --trace X.trc");
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (!trace_path.empty()) {
    // A trace without the recorded storage read replays on the simulated
    // probe's blob unless told: the built-in scenarios it came from ran on it.
    const std::string replay_calib = !calib_given || calib == "sim" ? fw_host::sim_probe_calibration_path() : calib;
    return replay(trace_path, out_path, replay_calib, calib_given, link_args, realtime, salvage, mounting_name,
                  settings_args);
  }

  firmware::LoopSettings loop_settings;  // rig unless told (--mounting, loop.mounting)
  if (!apply_settings(settings_args, mounting_name, loop_settings)) return 2;
  std::vector<probe::SampleRow> rows;
  probe::CsvError err;
  if (!probe::read_sample_csv(samples_path, rows, err, time_limits)) return fail(err.message);

  OutWriter out;
  if (!out.open(out_path, err)) return fail(err.message);
  // md_m comes from the surface on a real probe; here the CSV's column plays
  // the surface's part and is passed through on the nearest row.
  fw_host::CsvSampleSource md_lookup(rows, 0);
  std::vector<uint8_t> blob;
  std::string run_err;
  // A sample file is not the simulated probe's own data: no calibration
  // unless told (--calib sim where it is).
  if (!calib_given) calib = "none";
  if (calib == "sim") calib = fw_host::sim_probe_calibration_path();
  if (calib != "none" && !fw_host::read_blob_file(calib, blob, run_err)) return fail(run_err);
  std::unique_ptr<fw_host::HostLink> link;
  if (const int rc = open_link(modbus_mode ? LinkArgs{} : link_args, link, false); rc != 0) return rc;
  fw_host::SimRunExtras extras;
  extras.realtime = realtime;
  extras.stop_flag = &g_stop;
  if (link) extras.hooks = link->hooks();
  extras.recording = [&link](hal::trace::TraceRecorder& rec) {
    if (link) link->record_reads(rec);
  };
  if (modbus_mode) extras.unrecorded_links = "modbus";
  if (!tool_args.can.empty()) extras.unrecorded_links += extras.unrecorded_links.empty() ? "can" : "+can";
  // Modbus slave on --rs485 (it paces the loop to the wall clock) and the CAN tool bus.
  std::string tool_err;
  const auto tools = fw_host::ToolLinks::open(tool_args, modbus_mode, link_args.path, link_args.baud, tool_err);
  if (!tools) return fail(tool_err);
  tools->describe(stderr);
  extras.hooks = tools->chain(extras.hooks);
  fw_host::RunReport report;
  if (!fw_host::run_sim(rows, record_path, "probe-fw --hal sim samples=" + samples_path,
                        [&](const firmware::Tick& tick) { out.write(tick, &rows, &md_lookup); }, report,
                        run_err, loop_settings, calib == "none" ? nullptr : &blob, extras)) {
    return fail(run_err);
  }
  fw_host::print_report(stdout, report);
  tools->summary(stdout);
  if (const int rc = close_link(link); rc != 0) return rc;
  if (report.units_up_at_start == 0 && report.ticks == 0) return fail("no IMU came up");
  if (const std::string why = out.nothing_usable(report); !why.empty()) return fail(why);
  if (!out.close(err)) return fail(err.message);
  return 0;
}
