#include "mission.hpp"

#include <cstddef>

#include "comms/messages.hpp"
#include "cortexm/cmsdk_uart.hpp"
#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"
#include "cortexm/watchdog.hpp"
#include "firmware/probe_loop.hpp"
#include "firmware/surface_link.hpp"
#include "hal/sim/adis16448_sim.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/lines.hpp"
#include "hal/sim/sample_pack.hpp"

namespace mcu {
namespace {

using cortexm::Text;
namespace semihost = cortexm::semihost;

/// The same instant as fw_host::kPowerOnNs: the simulated chips power on
/// 1.25 s before t = 0, so bring-up ends before the first row (sim_board.hpp).
constexpr int64_t kPowerOnNs = -1'250'000'000;
/// Watchdog: ten tick periods without a pet is a hung loop.
constexpr uint32_t kWatchdogUs = 48'828;

class SemihostBytes final : public hal::sim::ByteReader {
 public:
  explicit SemihostBytes(semihost::FileReader& f) : f_(f) {}
  size_t read(uint8_t* buf, size_t n) override { return f_.read(buf, n); }

 private:
  semihost::FileReader& f_;
};

/// The pack's md_m column as the loop's depth input (what
/// fw_host::CsvDepthInput is on the host).
class PackDepth final : public firmware::DepthInput {
 public:
  explicit PackDepth(hal::sim::PackStream& s) : s_(s) {}
  bool md_at(int64_t t_ns, double& md_m) override { return s_.md_at(t_ns, md_m); }

 private:
  hal::sim::PackStream& s_;
};

/// Times what happens inside the SPI device's transfers: on this image that
/// is the simulated ADIS16448s, which a real board does not run, so their
/// instructions are taken out of the driver stage.
class TimedSpi final : public hal::SpiDevice {
 public:
  TimedSpi(hal::SpiDevice& inner, hal::Clock& clock) : inner_(inner), clock_(clock) {}
  hal::Status transfer(const hal::SpiTransfer& t) override {
    const int64_t t0 = clock_.now_ns();
    const hal::Status s = inner_.transfer(t);
    spent_ns_ += clock_.now_ns() - t0;
    return s;
  }
  uint8_t chip_select() const override { return inner_.chip_select(); }
  int64_t take_ns() {
    const int64_t v = spent_ns_;
    spent_ns_ = 0;
    return v;
  }

 private:
  hal::SpiDevice& inner_;
  hal::Clock& clock_;
  int64_t spent_ns_ = 0;
};

enum Stage : int {
  kRead, kChips, kCalibration, kOrientation, kSlf, kSlkf, kDadkf, kSurvey, kFraming, kTotal, kStages
};
constexpr const char* kStageName[kStages] = {"driver", "sim_chips", "calibration", "sources", "slf",
                                             "slkf",   "dadkf",     "survey",      "framing", "total"};

struct Stat {
  int64_t sum = 0;
  int64_t max = 0;
  uint32_t n = 0;
  void add(int64_t v) {
    sum += v;
    if (v > max) max = v;
    ++n;
  }
  int64_t mean() const { return n > 0 ? sum / n : 0; }
};

// Everything lives in static storage: the stack stays small and no heap.
semihost::FileReader g_file;
SemihostBytes g_bytes(g_file);
hal::sim::PackStream g_stream(g_bytes);
hal::sim::PackSampleSource g_pack_a(g_stream, 0);
hal::sim::PackSampleSource g_pack_b(g_stream, 1);
// Without a pack: one second of a 10 deg/s turn about sensor z (the built-in
// source holds its t = 0 values while the probe boots).
hal::sim::BuiltinSource g_builtin(10.0f, 1.0f, 25.0f);

/// What a chip samples: the pack or the built-in source, chosen at run time
/// (the chips are constructed statically, before the command line is read).
class BoardSource final : public hal::sim::SampleSource {
 public:
  bool sample_at(int64_t t_ns, hal::sim::PhysicalSample& out) override {
    return source != nullptr && source->sample_at(t_ns, out);
  }
  hal::sim::SampleSource* source = nullptr;
};
BoardSource g_src_a, g_src_b;
PackDepth g_depth(g_stream);
hal::sim::SimClock g_sim(kPowerOnNs);
hal::sim::SimSpiBus g_bus(g_sim);

hal::sim::Adis16448SimSettings chip_settings(int unit) {
  hal::sim::Adis16448SimSettings s;
  s.power_on_ns = kPowerOnNs;
  s.serial_num = static_cast<uint16_t>(0x0A00 + unit);  // as fw_host::SimBoard
  return s;
}
hal::sim::Adis16448Sim g_chip_a(g_src_a, chip_settings(0));
hal::sim::Adis16448Sim g_chip_b(g_src_b, chip_settings(1));
hal::sim::SimDataReady g_drdy_a(g_sim, g_chip_a);
hal::sim::SimDataReady g_drdy_b(g_sim, g_chip_b);
hal::sim::SimResetLine g_reset_a(g_sim, g_chip_a);
hal::sim::SimResetLine g_reset_b(g_sim, g_chip_b);
cortexm::CmsdkUart g_uart(cortexm::CmsdkUart::kUart0Base, 115'200);
firmware::SurfaceLink g_link(&g_uart, firmware::LinkSettings{});

void line(const cortexm::Formatter& t) { semihost::write_line(t.c_str()); }
void print_sample(char unit, const adis16448::Sample& s);

// The host's run loop (host/board/run.cpp drain_events) hands every loop
// event to the link with the driver's last error: the same here, so both
// builds frame the same events in the same order.
void drain_events(firmware::ProbeLoop& loop) {
  for (firmware::LoopEvent e = loop.take_event(); e.event != adis16448::Event::kNone; e = loop.take_event()) {
    const bool good = e.event == adis16448::Event::kUp || e.event == adis16448::Event::kRecovered;
    g_link.on_loop_event(e, g_sim.now_ns(), good ? "" : loop.unit(e.unit).last_error());
  }
}

void print_sample(char unit, const adis16448::Sample& s) {
  Text<160> t;
  t.chr(unit).str(" t_ms=").dec(s.t_ns / 1'000'000);
  t.str(" gyro");
  for (float v : s.gyro_dps) t.chr(' ').fixed(v, 2);
  t.str(" accel");
  for (float v : s.accel_g) t.chr(' ').fixed(v, 4);
  t.str(" mag");
  for (float v : s.mag_mgauss) t.chr(' ').fixed(v, 2);
  t.str(" temp ").fixed(s.temp_c, 2);
  line(t);
}

/// Points the chips at the pack (or, without one, the built-in source) and
/// says which units it has and its first row's time. False: the pack cannot
/// be read (said on the console).
bool open_source(const char* pack_path, bool (&units)[2], double& first_t_s) {
  Text<160> t;
  if (pack_path == nullptr) {
    g_src_a.source = &g_builtin;
    g_src_b.source = &g_builtin;
    line(t.str("mission: built-in source, 1 s of a 10 deg/s turn"));
    return true;
  }
  if (!g_file.open(pack_path)) {
    t.str("mission: cannot open sample pack ").str(pack_path).str(" (host errno ").dec(semihost::last_errno());
    line(t.str(")"));
    return false;
  }
  const hal::sim::PackStatus ps = g_stream.open();
  if (hal::sim::pack_failed(ps)) {
    t.str("mission: ").str(pack_path).str(": ").str(hal::sim::to_string(ps));
    line(t);
    return false;
  }
  const hal::sim::PackHeader& h = g_stream.header();
  t.str("mission: pack ").str(pack_path).str(" rows ").dec(h.rows).str(" t ");
  t.fixed(static_cast<float>(h.t_first_s), 3).str(" .. ").fixed(static_cast<float>(h.t_last_s), 3).str(" s");
  line(t);
  units[0] = h.has_unit(0);
  units[1] = h.has_unit(1);
  first_t_s = h.t_first_s;
  g_src_a.source = &g_pack_a;
  g_src_b.source = &g_pack_b;
  return true;
}

/// The board as fw_host::SimBoard wires it: a unit absent from the pack has
/// no chip (its chip select reads 0x0000).
void wire_board(const bool (&units)[2], TimedSpi& spi_a, TimedSpi& spi_b, firmware::ImuPorts (&ports)[2]) {
  if (units[0]) {
    g_bus.attach(0, &g_chip_a);
    ports[0] = {&spi_a, &g_drdy_a, &g_reset_a};
  } else {
    ports[0] = {&spi_a, nullptr, nullptr};
  }
  if (units[1]) {
    g_bus.attach(1, &g_chip_b);
    ports[1] = {&spi_b, &g_drdy_b, &g_reset_b};
  } else {
    ports[1] = {&spi_b, nullptr, nullptr};
  }
}

/// The calibration blob goes into the board's storage, as probe-fw puts
/// --calib into the simulated board's (no blob: identity, flagged). False:
/// the blob cannot be opened (said on the console).
bool load_calibration(firmware::ProbeLoop& loop, const char* calib_path) {
  static hal::sim::SimNvStorage<fusion::calib::kBlobSize> storage;
  Text<160> t;
  if (calib_path != nullptr) {
    semihost::FileReader calib;  // 0.5 KiB on the stack, only while reading
    if (!calib.open(calib_path)) {
      line(t.str("mission: cannot open calibration blob ").str(calib_path));
      return false;
    }
    uint8_t chunk[64];
    size_t at = 0;
    for (size_t n = calib.read(chunk, sizeof chunk); n > 0 && at + n <= storage.size();
         n = calib.read(chunk, sizeof chunk)) {
      storage.write(at, chunk, n);
      at += n;
    }
  }
  const fusion::calib::BlobStatus cal = loop.load_calibration(calib_path != nullptr ? &storage : nullptr);
  t.str("mission: calibration ").str(calib_path != nullptr ? calib_path : "none").str(": ");
  line(t.str(cal == fusion::calib::BlobStatus::kOk ? "loaded" : "not loaded, identity in use"));
  return true;
}

/// What the run's ticks add up to.
struct Tally {
  Stat quiet[kStages], disturbed[kStages];
  uint32_t ticks = 0, boot_ticks = 0, missed_ticks = 0, pets = 0, both_valid = 0;
  int64_t last_t_ns = 0;
  hal::Status end = hal::Status::kOk;
};

/// The 204.8 Hz loop until the samples end: every tick stepped, framed and
/// timed by stage (quiet and disturbed ticks apart); the watchdog petted.
void run_ticks(firmware::ProbeLoop& loop, cortexm::TickScheduler& sched, TimedSpi& spi_a, TimedSpi& spi_b,
               cortexm::Watchdog* wd, bool builtin, double first_s, Tally& r) {
  firmware::AppliedLinkSettings applied;
  firmware::Tick tick;
  sched.wait_for_tick();  // start on a tick boundary
  while (true) {
    const uint32_t elapsed = sched.wait_for_tick();
    if (elapsed > 1) r.missed_ticks += elapsed - 1;
    if (wd != nullptr) {
      wd->pet();
      ++r.pets;
    }
    spi_a.take_ns();
    spi_b.take_ns();
    r.end = loop.step(tick);
    const int64_t chips_ns = spi_a.take_ns() + spi_b.take_ns();
    drain_events(loop);
    if (r.end != hal::Status::kOk) break;
    r.last_t_ns = tick.t_ns;
    if (static_cast<double>(tick.t_ns) * 1e-9 < first_s) {
      ++r.boot_ticks;
      g_link.service(tick.t_ns);
      continue;
    }
    ++r.ticks;
    if (builtin && (r.ticks <= 2 || r.ticks == 205)) {
      print_sample('A', tick.sample[0]);
      print_sample('B', tick.sample[1]);
    }
    r.both_valid += (tick.valid[0] && tick.valid[1]) ? 1u : 0u;
    const int64_t f0 = sched.now_ns();
    g_link.on_tick(tick, firmware::link_inputs(loop));
    firmware::apply_link_settings(g_link, loop, applied);
    const int64_t framing_ns = sched.now_ns() - f0;

    if (!tick.fused) continue;
    const firmware::StageCosts& c = tick.costs;
    const int64_t v[kStages] = {c.read_ns - chips_ns, chips_ns,  c.calibration_ns, c.orientation_ns,
                                c.slf_ns,             c.slkf_ns, c.dadkf_ns,       c.survey_ns,
                                framing_ns,           c.total_ns - chips_ns + framing_ns};
    // A disturbed tick is one the surface sees flagged: a magnetometer with a
    // large modelled error, or a shock (telemetry_from_tick's flags).
    const uint32_t fl = firmware::telemetry_from_tick(tick, r.ticks, 0).flags;
    const bool dist = (fl & (comms::health::kMagDisturbed | comms::health::kShock)) != 0;
    Stat* s = dist ? r.disturbed : r.quiet;
    for (int k = 0; k < kStages; ++k) s[k].add(v[k]);
  }
}

/// The run's figures on the console: ticks, instructions by stage, the
/// loop's timing and the link's counters.
void print_report(const Tally& r, const firmware::ProbeLoop& loop) {
  Text<160> t;
  t.str("mission: end ").str(r.end == hal::Status::kEndOfStream ? "end of samples" : "error");
  t.str(", ticks ").dec(r.ticks).str(" (boot ").dec(r.boot_ticks).str("), quiet ").dec(r.quiet[kTotal].n);
  t.str(", disturbed ").dec(r.disturbed[kTotal].n).str(", both IMUs valid ").dec(r.both_valid);
  line(t);
  // Instruction counts: under qemu -icount shift=0 one ns of the SysTick
  // clock is one instruction (hal/cortexm/README.md); printed as "instr".
  for (int k = 0; k < kStages; ++k) {
    t.clear();
    t.str("m4 stage ").str(kStageName[k]).str(" quiet ").dec(r.quiet[k].mean()).str(" disturbed ");
    t.dec(r.disturbed[k].mean()).str(" max ");
    t.dec(r.quiet[k].max > r.disturbed[k].max ? r.quiet[k].max : r.disturbed[k].max);
    t.str(" instr");
    line(t);
  }
  t.clear();
  t.str("m4 instructions_per_tick quiet ").dec(r.quiet[kTotal].mean());
  t.str(" disturbed ").dec(r.disturbed[kTotal].mean());
  t.str(" max ").dec(r.quiet[kTotal].max > r.disturbed[kTotal].max ? r.quiet[kTotal].max : r.disturbed[kTotal].max);
  line(t);
  const firmware::LoopTiming& lt = loop.timing();
  t.clear();
  t.str("m4 loop overruns ").dec(lt.overruns).str(" missed_ticks ").dec(r.missed_ticks).str(" max_work_ns ");
  t.dec(lt.max_work_ns).str(" watchdog_pets ").dec(r.pets);
  line(t);
  const firmware::LinkCounters& lc = g_link.counters();
  const comms::TxCounters& tc = g_link.tx_counters();
  t.clear();
  t.str("m4 link telemetry ").dec(lc.telemetry_queued).str(" status ").dec(lc.status_queued).str(" events ");
  t.dec(lc.events_queued).str(" frames_dropped ").dec(tc.frames_dropped).str(" bytes_sent ").dec(tc.bytes_sent);
  t.str(" tx_write_errors ").dec(lc.tx_write_errors).str(" uart_overruns ").dec(g_uart.tx_overruns());
  line(t);
}

/// The counters the mission's tests judge (tests/firmware/mcu): the drivers'
/// read errors and the simulated chips' protocol violations per unit, and
/// the pack's rows (none missed by its consumers).
void print_counters(const firmware::ProbeLoop& loop, bool builtin) {
  const hal::sim::Adis16448Sim* chips[2] = {&g_chip_a, &g_chip_b};
  Text<160> t;
  for (int u = 0; u < 2; ++u) {
    const adis16448::Counters& c = loop.unit(u).counters();
    t.clear();
    t.str("m4 unit ").chr(static_cast<char>('A' + u)).str(" samples_ok ").dec(c.samples_ok);
    t.str(" crc_errors ").dec(c.crc_errors).str(" bus_errors ").dec(c.bus_errors);
    t.str(" chip_violations ").dec(chips[u]->violations().total());
    line(t);
  }
  if (builtin) return;
  t.clear();
  t.str("mission: pack rows read ").dec(g_stream.rows_read()).str(" of ").dec(g_stream.header().rows);
  t.str(", misses ").dec(g_stream.misses()).str(", ").str(hal::sim::to_string(g_stream.status()));
  line(t);
}

}  // namespace

int run_mission(const char* pack_path, const char* calib_path, cortexm::TickScheduler& sched) {
  const bool builtin = pack_path == nullptr;
  bool units[2] = {true, true};
  double first_t_s = 0.0;
  if (!open_source(pack_path, units, first_t_s)) return 1;

  static TimedSpi spi_a(g_bus.device(0), sched);
  static TimedSpi spi_b(g_bus.device(1), sched);
  firmware::ImuPorts ports[2];
  wire_board(units, spi_a, spi_b, ports);

  firmware::LoopSettings settings;
  // As fw_host::run_sim: before the first row the chips repeat it while the
  // probe boots, which is not data. (Rounded by hand: llround would link
  // newlib's errno machinery, 1 KiB of .data.)
  const double first_s = first_t_s - 0.5 / 204.8;
  const double first_ns = first_s * 1e9;
  settings.fusion_start_ns = builtin ? 0 : static_cast<int64_t>(first_ns < 0.0 ? first_ns - 0.5 : first_ns + 0.5);
  if (!builtin) settings.depth = &g_depth;
  settings.work_clock = &sched;
  static firmware::ProbeLoop loop(g_sim, ports[0], ports[1], settings);
  if (!load_calibration(loop, calib_path)) return 1;

  Text<160> t;
  cortexm::Watchdog wd;
  const bool have_wd = wd.present() && wd.start(kWatchdogUs) == hal::Status::kOk;
  t.str("mission: watchdog ").str(have_wd ? "armed, " : "absent, ").dec(kWatchdogUs).str(" us");
  line(t);

  const int up = loop.bring_up();
  drain_events(loop);
  const int present = (units[0] ? 1 : 0) + (units[1] ? 1 : 0);
  t.clear();
  t.str("mission: units up ").dec(up).str(" of ").dec(present);
  line(t);

  Tally tally;
  run_ticks(loop, sched, spi_a, spi_b, have_wd ? &wd : nullptr, builtin, first_s, tally);
  // Let the link's queue drain into the UART (qemu's never fills; bounded).
  for (int i = 0; i < 1000 && !g_link.tx_queue().empty(); ++i) g_link.service(tally.last_t_ns);
  if (have_wd) wd.stop();

  print_report(tally, loop);
  print_counters(loop, builtin);
  // What the firmware itself could not do; how well it did the rest is for
  // the tests to judge from the figures above.
  int rc = 0;
  auto failed = [&](const char* why) {
    Text<96> f;
    line(f.str("mission: failed: ").str(why));
    rc = 1;
  };
  if (up != present) failed("a unit did not come up");
  if (tally.end != hal::Status::kEndOfStream) failed("the loop stopped before the end of the samples");
  if (!builtin && hal::sim::pack_failed(g_stream.status())) failed("the sample pack cannot be read to its end");
  return rc;
}

}  // namespace mcu
