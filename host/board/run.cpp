#include "fw_host/run.hpp"

#include <chrono>
#include <cinttypes>
#include <cstdlib>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <thread>

#include <cmath>

#include "fw_host/sim_board.hpp"
#include "probe/calib_file.hpp"
#include "probe/output_file.hpp"
#include "hal/sim/lines.hpp"
#include "hal/trace/recorder.hpp"

namespace fw_host {

namespace {
const char* event_name(adis16448::Event e) {
  switch (e) {
    case adis16448::Event::kUp: return "up";
    case adis16448::Event::kReinit: return "re-initialising";
    case adis16448::Event::kFailed: return "FAILED";
    case adis16448::Event::kRecovered: return "recovered";
    case adis16448::Event::kNone: break;
  }
  return "";
}

void drain_events(firmware::ProbeLoop& loop, hal::Clock& clock, RunReport& r, const RunOptions& opt) {
  const LoopHooks& hooks = opt.hooks;
  for (firmware::LoopEvent e = loop.take_event(); e.event != adis16448::Event::kNone;
       e = loop.take_event()) {
    char buf[256];
    const auto& d = loop.unit(e.unit);
    if (hooks.event) {
      const bool good = e.event == adis16448::Event::kUp || e.event == adis16448::Event::kRecovered;
      hooks.event(e, loop, clock.now_ns(), good ? "" : d.last_error());
    }
    if (r.events.size() >= opt.max_report_events) {
      ++r.events_not_kept;
      continue;
    }
    std::snprintf(buf, sizeof buf, "t=%.3f s IMU %c %s%s%s", static_cast<double>(clock.now_ns()) * 1e-9,
                  e.unit == 0 ? 'A' : 'B', event_name(e.event),
                  (e.event == adis16448::Event::kUp || e.event == adis16448::Event::kRecovered ||
                   d.last_error()[0] == '\0')
                      ? ""
                      : ": ",
                  (e.event == adis16448::Event::kUp || e.event == adis16448::Event::kRecovered)
                      ? ""
                      : d.last_error());
    r.events.emplace_back(buf);
  }
}
}  // namespace

probe::SampleRow to_row(const firmware::Tick& tick) {
  probe::SampleRow row;
  row.t_s = static_cast<double>(tick.t_ns) * 1e-9;
  for (int u = 0; u < firmware::kUnits; ++u) {
    if (!tick.valid[u]) continue;
    const adis16448::Sample& s = tick.sample[u];
    probe::UnitSample v;
    for (size_t k = 0; k < 3; ++k) {
      v.gyro_dps[k] = static_cast<double>(s.gyro_dps[k]);
      v.accel_g[k] = static_cast<double>(s.accel_g[k]);
      v.mag_mgauss[k] = static_cast<double>(s.mag_mgauss[k]);
    }
    v.temp_c = static_cast<double>(s.temp_c);
    (u == 0 ? row.a : row.b) = v;
  }
  return row;
}

RunReport run_loop(firmware::ProbeLoop& loop, hal::Clock& clock, const RunOptions& opt,
                   const std::function<void(const firmware::Tick&)>& on_tick) {
  RunReport r;
  r.settings_adjusted = loop.settings_adjusted();
  r.units_up_at_start = loop.bring_up();
  drain_events(loop, clock, r, opt);
  // Half a tick of tolerance so the sample at exactly first_t_s is kept.
  const double first = opt.first_t_s - 0.5 / 204.8;
  firmware::Tick tick;
  // --realtime: tick k is released at wall0 + (t_k − t_0), so the simulated
  // clock keeps pace with the wall clock (an absolute schedule: no drift).
  using wall = std::chrono::steady_clock;
  wall::time_point wall0{};
  int64_t sim0_ns = 0;
  bool paced = false;
  while (true) {
    if (opt.stop_flag != nullptr && *opt.stop_flag != 0) {
      r.end = hal::Status::kOk;
      break;
    }
    if (static_cast<double>(clock.now_ns()) * 1e-9 > opt.stop_after_t_s) {
      r.end = hal::Status::kTimeout;
      break;
    }
    const hal::Status s = loop.step(tick);
    if (s == hal::Status::kOk && opt.realtime) {
      if (!paced) {
        paced = true;
        wall0 = wall::now();
        sim0_ns = tick.t_ns;
      } else {
        std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(tick.t_ns - sim0_ns));
      }
    }
    drain_events(loop, clock, r, opt);
    if (s != hal::Status::kOk) {
      r.end = s;
      break;
    }
    if (static_cast<double>(tick.t_ns) * 1e-9 < first) {
      if (opt.hooks.boot_tick) opt.hooks.boot_tick(tick.t_ns);
      continue;
    }
    ++r.ticks;
    if (tick.single_imu) ++r.ticks_single_imu;
    if (opt.hooks.tick) opt.hooks.tick(tick, loop);
    on_tick(tick);
  }
  r.timing = loop.timing();
  for (int u = 0; u < firmware::kUnits; ++u) {
    r.unit[u].state = loop.unit(u).state();
    r.unit[u].counters = loop.unit(u).counters();
    r.unit[u].last_error = loop.unit(u).last_error();
  }
  return r;
}

std::string describe_calibration(fusion::calib::BlobStatus status, const fusion::calib::LoadedCalibration& c) {
  if (status == fusion::calib::BlobStatus::kMissing) return "missing: identity calibration in use";
  if (status != fusion::calib::BlobStatus::kOk) {
    return std::string("corrupt (") + fusion::calib::to_string(status) + "): identity calibration in use";
  }
  static const char* const kMethods[] = {"identity", "2d", "min/max", "ellipsoid"};
  const auto m = static_cast<size_t>(c.set.method);
  std::string units;
  if (c.set.calibrated_units & 1u) units += "A";
  if (c.set.calibrated_units & 2u) units += units.empty() ? "B" : "+B";
  return std::string("ok (") + (m < 4 ? kMethods[m] : "?") + ", units " + (units.empty() ? "none" : units) + ")";
}

std::string describe_fit(const fusion::calib::LoadedCalibration& c) {
  namespace fc = fusion::calib;
  if (c.status != fc::BlobStatus::kOk) return "";
  if (c.version == fc::kBlobVersion1) return "fit quality not recorded (blob v1)";
  std::string s = "fit";
  char b[48];
  auto part = [&b](float v, const char* what, const char* fmt) {
    if (v == fc::kNoFit) return std::string(" ") + what + " not fitted";
    std::snprintf(b, sizeof b, fmt, static_cast<double>(v));
    return std::string(" ") + what + " " + b;
  };
  for (size_t u = 0; u < 2; ++u) {
    s += u == 0 ? " A" : ", B";
    s += part(c.set.fit[u].mag_residual_rms_mgauss, "mag", "%.3f mgauss");
    s += part(c.set.fit[u].accel_residual_rms_g, "accel", "%.5f g");
  }
  return s;
}

bool read_blob_file(const std::string& path, std::vector<uint8_t>& bytes, std::string& err) {
  fusion::calib::CalibrationSet set;
  return probe::read_calibration_file(path, bytes, set, err);
}

const char* sim_probe_calibration_path() { return PROBE_SIM_CALIBRATION_BLOB; }

std::string trace_description_keys(const TraceRunInfo& info) {
  char keys[256];
  int n = std::snprintf(keys, sizeof keys, " first_t_s=%.9g drdy=%d%d", info.first_t_s, info.drdy_line[0] ? 1 : 0,
                        info.drdy_line[1] ? 1 : 0);
  if (n > 0 && std::isfinite(info.d_m)) {
    n += std::snprintf(keys + n, sizeof keys - static_cast<size_t>(n), " d_m=%.9g", static_cast<double>(info.d_m));
  }
  if (n > 0 && std::isfinite(info.rho_a_m) && std::isfinite(info.rho_b_m)) {
    n += std::snprintf(keys + n, sizeof keys - static_cast<size_t>(n), " rho_a_m=%.9g rho_b_m=%.9g",
                       static_cast<double>(info.rho_a_m), static_cast<double>(info.rho_b_m));
  }
  const float* o = info.offsets_m;
  if (n > 0 && (o[0] != 0.0f || o[1] != 0.0f || o[2] != 0.0f || o[3] != 0.0f)) {
    n += std::snprintf(keys + n, sizeof keys - static_cast<size_t>(n), " offsets_m=%.9g,%.9g,%.9g,%.9g",
                       static_cast<double>(o[0]), static_cast<double>(o[1]), static_cast<double>(o[2]),
                       static_cast<double>(o[3]));
  }
  if (n > 0 && std::isfinite(info.declination_deg)) {
    std::snprintf(keys + n, sizeof keys - static_cast<size_t>(n), " declination_deg=%.9g",
                  static_cast<double>(info.declination_deg));
  }
  std::string out = keys;
  if (!info.unrecorded_links.empty()) out += " unrecorded=" + info.unrecorded_links;
  if (info.mounting != fusion::Mounting::kRig) out += std::string(" mounting=") + fusion::name(info.mounting);
  return out;
}

TraceRunInfo parse_trace_description(const std::string& description) {
  TraceRunInfo info;
  // The keys are what the recorder appended: from the last " first_t_s="
  // on (it always writes that key first), so the free part before it (a
  // command line, a path) cannot set one.
  const size_t keys_at = description.rfind(" first_t_s=");
  const std::string d = keys_at == std::string::npos ? std::string() : description.substr(keys_at);
  const auto value = [&d](const char* key, double& out) {
    const size_t f = d.rfind(key);
    if (f == std::string::npos) return false;
    char* end = nullptr;
    const double v = std::strtod(d.c_str() + f + std::strlen(key), &end);
    if (end == d.c_str() + f + std::strlen(key) || std::isnan(v)) return false;
    out = v;
    return true;
  };
  value(" first_t_s=", info.first_t_s);
  const size_t r = d.rfind(" drdy=");
  if (r != std::string::npos && r + 8 <= d.size()) {
    info.drdy_line[0] = d[r + 6] == '1';
    info.drdy_line[1] = d[r + 7] == '1';
  }
  double v = 0.0;
  if (value(" d_m=", v) && std::isfinite(v) && v > 0.0) info.d_m = static_cast<float>(v);
  if (value(" rho_a_m=", v) && std::isfinite(v) && v >= 0.0) info.rho_a_m = static_cast<float>(v);
  if (value(" rho_b_m=", v) && std::isfinite(v) && v > 0.0) info.rho_b_m = static_cast<float>(v);
  if (value(" declination_deg=", v) && std::isfinite(v)) info.declination_deg = static_cast<float>(v);
  const size_t off = d.rfind(" offsets_m=");
  if (off != std::string::npos) {  // four numbers within the geometry's limit, else none
    float got[4];
    const char* p = d.c_str() + off + std::strlen(" offsets_m=");
    bool ok = true;
    for (int i = 0; i < 4 && ok; ++i) {
      char* end = nullptr;
      const double x = std::strtod(p, &end);
      ok = end != p && std::isfinite(x) && std::fabs(x) <= static_cast<double>(fusion::kGeometryMaxOffsetM) && (i == 3 || *end == ',');
      got[i] = static_cast<float>(x);
      p = end + (i == 3 ? 0 : 1);
    }
    if (ok) std::copy(got, got + 4, info.offsets_m);
  }
  const size_t u = d.rfind(" unrecorded=");
  if (u != std::string::npos) {
    const size_t from = u + 12, to = d.find(' ', from);
    info.unrecorded_links = d.substr(from, to == std::string::npos ? std::string::npos : to - from);
  }
  const size_t m = d.rfind(" mounting=");
  if (m != std::string::npos) {
    const size_t from = m + 10, to = d.find(' ', from);
    const std::string word = d.substr(from, to == std::string::npos ? std::string::npos : to - from);
    fusion::parse_mounting(word.c_str(), info.mounting);
  }
  return info;
}

// The samples before the first reported row are boot ticks (the simulated
// chips repeat the first row while the probe boots): the fusion starts half
// a tick before it, in a live run and in its replay alike.
static int64_t fusion_start_ns(double first_t_s) {
  // A board run reports every tick (first_t_s = -inf): no boot ticks.
  if (!(first_t_s > -9.0e9 && first_t_s < 9.0e9)) return INT64_MIN;
  return static_cast<int64_t>(std::llround((first_t_s - 0.5 / 204.8) * 1e9));
}

void trace_ports(hal::trace::ReplayBus& bus, const TraceRunInfo& info, firmware::ImuPorts (&ports)[firmware::kUnits]) {
  for (int u = 0; u < firmware::kUnits; ++u) {
    ports[u].spi = &bus.device(static_cast<uint8_t>(u));
    ports[u].data_ready = info.drdy_line[u] ? &bus.data_ready(static_cast<uint8_t>(u)) : nullptr;
    ports[u].reset = info.drdy_line[u] ? &bus.output_line(static_cast<uint8_t>(u)) : nullptr;
  }
}

bool TraceDepthInput::md_at(int64_t t_ns, double& md_m) {
  bool valid = false;
  double md = 0.0;
  last_valid_ = false;
  if (bus_.depth(t_ns, valid, md) != hal::Status::kOk || !valid) return false;
  last_t_ns_ = t_ns;
  last_md_m_ = md;
  last_valid_ = true;
  md_m = md;
  return true;
}

firmware::LoopSettings trace_loop_settings(const TraceRunInfo& info, hal::trace::ReplayBus& bus,
                                           TraceDepthInput& depth) {
  firmware::LoopSettings settings;
  settings.fusion_start_ns = fusion_start_ns(info.first_t_s);
  if (bus.depth_records() != 0) settings.depth = &depth;
  fusion::Geometry& g = settings.orientation.geometry;
  if (std::isfinite(info.rho_a_m) && std::isfinite(info.rho_b_m)) {
    g.rho_a_m = info.rho_a_m;
    g.rho_b_m = info.rho_b_m;
  } else if (std::isfinite(info.d_m)) {
    g = fusion::with_d(g, info.d_m);
  }
  g.offset_a_y_m = info.offsets_m[0];
  g.offset_a_z_m = info.offsets_m[1];
  g.offset_b_y_m = info.offsets_m[2];
  g.offset_b_z_m = info.offsets_m[3];
  if (std::isfinite(info.declination_deg)) settings.orientation.declination_deg = info.declination_deg;
  settings.mounting = info.mounting;
  return settings;
}

// The recording side of TraceDepthInput: every query and its answer go into
// the trace. A non-finite reading is passed on as no reading (the DAD-KF
// would refuse it, and a trace record cannot hold it).
class TraceRecording::Depth final : public firmware::DepthInput {
 public:
  Depth(firmware::DepthInput& inner, hal::trace::TraceRecorder& rec) : inner_(inner), rec_(rec) {}
  bool md_at(int64_t t_ns, double& md_m) override {
    double md = 0.0;
    const bool valid = inner_.md_at(t_ns, md) && std::isfinite(md);
    hal::trace::DepthRecord r;
    r.t_ns = t_ns;
    r.valid = valid;
    r.md_m = valid ? md : 0.0;
    rec_.record(hal::trace::TraceRecord{r});
    if (valid) md_m = md;
    return valid;
  }

 private:
  firmware::DepthInput& inner_;
  hal::trace::TraceRecorder& rec_;
};

namespace {

// The trace goes to a temporary beside its name (probe::OutputFile) and is
// renamed onto it when the recording closes, so the previous trace under
// that name stays whole until the new one is complete. A run killed outright
// leaves NAME.tmp-XXXXXX, a cut trace that probe-trace salvages.
class OutputFileSink final : public hal::trace::ByteSink {
 public:
  bool open(const std::string& path, std::string& why) {
    if (!out_.open(path, why)) return false;
    // The writer's own blocks decide when bytes reach the disk; stdio
    // buffering on top would report a full disk late, against the wrong records.
    std::setvbuf(out_.get(), nullptr, _IONBF, 0);
    return true;
  }
  bool write(const uint8_t* data, size_t len, std::string& why) override {
    if (out_ && std::fwrite(data, 1, len, out_.get()) == len) return true;
    why = std::strerror(errno);
    return false;
  }
  bool flush(std::string& why) override {
    if (out_ && std::fflush(out_.get()) == 0) return true;
    why = std::strerror(errno);
    return false;
  }
  bool close(std::string& why) override { return out_.commit(why); }

 private:
  probe::OutputFile out_;
};

}  // namespace

TraceRecording::TraceRecording(hal::Clock& clock) : recorder_(clock) {}
TraceRecording::~TraceRecording() = default;

bool TraceRecording::open(const std::string& path, const std::string& description, const TraceRunInfo& info,
                          std::string& err) {
  hal::trace::TraceHeader header;
  header.producer = "probe-fw 0.1.0";
  header.description = description + trace_description_keys(info);
  auto sink = std::make_unique<OutputFileSink>();
  std::string why;
  if (!sink->open(path, why)) {
    err = path + ": cannot create trace: " + why;
    return false;
  }
  hal::trace::TraceError terr;
  if (!recorder_.open(std::move(sink), header, terr, path)) {
    err = terr.message;
    return false;
  }
  return true;
}

void TraceRecording::wrap(firmware::ImuPorts (&ports)[firmware::kUnits]) {
  for (int u = 0; u < firmware::kUnits; ++u) {
    const auto line = static_cast<uint8_t>(u);
    if (ports[u].spi != nullptr) {
      spi_[u] = std::make_unique<hal::trace::RecordingSpiDevice>(*ports[u].spi, recorder_);
      ports[u].spi = spi_[u].get();
    }
    if (ports[u].data_ready != nullptr) {
      drdy_[u] = std::make_unique<hal::trace::RecordingDataReady>(*ports[u].data_ready, line, recorder_);
      ports[u].data_ready = drdy_[u].get();
    }
    if (ports[u].reset != nullptr) {
      reset_[u] = std::make_unique<hal::trace::RecordingOutputLine>(*ports[u].reset, line, recorder_);
      ports[u].reset = reset_[u].get();
    }
  }
}

firmware::DepthInput* TraceRecording::wrap_depth(firmware::DepthInput* inner) {
  if (inner == nullptr) return nullptr;
  depth_ = std::make_unique<Depth>(*inner, recorder_);
  return depth_.get();
}

hal::SerialPort* TraceRecording::wrap_serial(hal::SerialPort* inner) {
  if (inner == nullptr) return nullptr;
  serial_ = std::make_unique<hal::trace::RecordingSerialPort>(*inner, 0, recorder_);
  return serial_.get();
}

hal::NvStorage* TraceRecording::wrap_storage(hal::NvStorage* inner) {
  if (inner == nullptr) return nullptr;
  storage_ = std::make_unique<hal::trace::RecordingNvStorage>(*inner, recorder_);
  return storage_.get();
}

hal::Status GivenCalibrationStorage::read(size_t offset, uint8_t* data, size_t len) {
  std::vector<uint8_t> recorded(len);
  const uint64_t consumed = bus_.records_consumed();
  const hal::Status st = bus_.storage().read(offset, recorded.data(), len);
  // A read the trace does not hold (divergence, past the end) reads nothing,
  // and the replay stops there with its report. The recorded read's own
  // status is the live storage's, not the given one's: not passed on.
  if (bus_.records_consumed() == consumed) return st;
  return given_.read(offset, data, len);
}

CalibrationCompare compare_calibration(hal::NvStorage& storage, const hal::trace::StorageReadRecord& recorded) {
  CalibrationCompare c;
  c.recorded_crc32 = fusion::calib::crc32(std::span<const uint8_t>(recorded.data.data(), recorded.data.size()));
  std::vector<uint8_t> given(recorded.len);
  const bool ok = storage.size() >= static_cast<size_t>(recorded.offset) + recorded.len &&
                  storage.read(recorded.offset, given.data(), given.size()) == hal::Status::kOk;
  if (!ok) given.clear();
  c.given_crc32 = fusion::calib::crc32(std::span<const uint8_t>(given.data(), given.size()));
  return c;
}

bool TraceRecording::close(std::string& err) {
  hal::trace::TraceError terr;
  if (!recorder_.close(terr)) {
    err = terr.message;
    return false;
  }
  return true;
}

bool run_sim(const std::vector<probe::SampleRow>& rows, const std::string& trace_path,
             const std::string& description, const std::function<void(const firmware::Tick&)>& on_tick,
             RunReport& report, std::string& err, const firmware::LoopSettings& settings_in,
             const std::vector<uint8_t>* calibration_blob, const SimRunExtras& extras) {
  if (rows.empty()) {
    err = "no samples";
    return false;
  }
  SimBoard board(rows);
  TraceRunInfo info;
  info.first_t_s = rows.front().t_s;
  info.unrecorded_links = extras.unrecorded_links;
  info.mounting = settings_in.mounting;
  firmware::ImuPorts ports[firmware::kUnits] = {board.ports(0), board.ports(1)};
  for (int u = 0; u < firmware::kUnits; ++u) info.drdy_line[u] = ports[u].data_ready != nullptr;

  TraceRecording recording(board.clock());
  if (!trace_path.empty()) {
    if (!recording.open(trace_path, description, info, err)) return false;
    recording.wrap(ports);
  }

  firmware::LoopSettings settings = settings_in;
  // Before the first row the simulated chips repeat it while the probe boots:
  // boot time, not data, so the fusion starts at the first row.
  settings.fusion_start_ns = fusion_start_ns(info.first_t_s);
  // md_m comes from the surface on a probe; the CSV's column plays its part.
  CsvDepthInput depth(rows);
  if (settings.depth == nullptr) settings.depth = &depth;
  // A recorded run keeps its depth readings in the trace (format version 2):
  // depth is not on the SPI bus, and without it a replay's DAD-KF and survey
  // stations would part from the live run at the first reading.
  if (recording.is_open()) {
    settings.depth = recording.wrap_depth(settings.depth);
    if (extras.recording) extras.recording(recording.recorder());
  }
  firmware::ProbeLoop loop(board.clock(), ports[0], ports[1], settings);
  hal::sim::SimNvStorage<4096> storage;
  if (calibration_blob != nullptr) {
    if (calibration_blob->size() > storage.size()) {
      err = "calibration blob larger than the simulated storage";
      return false;
    }
    storage.write(0, calibration_blob->data(), calibration_blob->size());
  }
  // The blob is not on the SPI bus: a recorded run keeps the loop's read of
  // it, so its replay loads the same calibration untold.
  hal::NvStorage* loop_storage = recording.is_open() ? recording.wrap_storage(&storage) : &storage;
  const fusion::calib::BlobStatus cal = loop.load_calibration(loop_storage);
  RunOptions opt;
  opt.loop = settings;
  opt.first_t_s = info.first_t_s;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  opt.realtime = extras.realtime;
  opt.hooks = extras.hooks;
  opt.stop_flag = extras.stop_flag;
  report = run_loop(loop, board.clock(), opt, on_tick);
  report.calibration = describe_calibration(cal, loop.calibration());
  report.calibration_fit = describe_fit(loop.calibration());
  for (int u = 0; u < firmware::kUnits; ++u) {
    if (board.chip(u) != nullptr) report.unit[u].violations = board.chip(u)->violations().total();
  }
  if (recording.is_open() && !recording.close(err)) return false;
  return true;
}

std::string estimate_header() {
  std::string h;
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) {
    h += ",";
    h += fusion::name(static_cast<fusion::AzimuthSource>(k));
    h += "_azimuth_deg";
  }
  h += ",acc_a_inclination_deg,acc_b_inclination_deg";
  h += ",kf_a_azimuth_deg,kf_a_inclination_deg,kf_b_azimuth_deg,kf_b_inclination_deg";
  h += ",dual_acc_rate_dps,calibration_flags";
  h += ",slf_azimuth_deg,slf_inclination_deg,slkf_azimuth_deg,slkf_inclination_deg";
  // The firmware loop's DAD-KF positions (NED, m, relative to the rig centre).
  h += ",dadkf_a_north_m,dadkf_a_east_m,dadkf_a_down_m,dadkf_b_north_m,dadkf_b_east_m,dadkf_b_down_m";
  // The full attitudes (fusion/ahrs.hpp, tool convention): the tool's with
  // its 1-sigma, then each unit's.
  h += ",tool_azimuth_deg,tool_inclination_deg,tool_toolface_deg,tool_magnetic_toolface_deg";
  h += ",tool_azimuth_sigma_deg,tool_inclination_sigma_deg,tool_toolface_sigma_deg";
  h += ",ahrs_a_azimuth_deg,ahrs_a_inclination_deg,ahrs_a_toolface_deg";
  h += ",ahrs_b_azimuth_deg,ahrs_b_inclination_deg,ahrs_b_toolface_deg";
  return h;
}

std::string estimate_cells(const firmware::Tick& tick) {
  std::string s;
  char buf[32];
  auto cell = [&](bool valid, float v) {
    s += ',';
    if (valid && std::isfinite(v)) {
      std::snprintf(buf, sizeof buf, "%.4f", static_cast<double>(v));
      s += buf;
    }
  };
  const fusion::OrientationOutput& o = tick.orientation;
  for (const auto& a : o.azimuth) cell(a.valid, a.azimuth_deg);
  for (const auto& i : o.inclination) cell(i.valid, i.inclination_deg);
  cell(o.kf_a.valid, o.kf_a.azimuth_deg);
  cell(o.kf_a.valid, o.kf_a.inclination_deg);
  cell(o.kf_b.valid, o.kf_b.azimuth_deg);
  cell(o.kf_b.valid, o.kf_b.inclination_deg);
  cell(o.dual_acc.valid, o.dual_acc.perp_rate_dps);
  std::snprintf(buf, sizeof buf, ",%u", static_cast<unsigned>(tick.calibration_flags));
  s += buf;
  cell(tick.slf.azimuth_valid, tick.slf.azimuth_deg);
  cell(tick.slf.inclination_valid, tick.slf.inclination_deg);
  cell(tick.slkf.azimuth.valid, tick.slkf.azimuth.angle_deg);
  cell(tick.slkf.inclination.valid, tick.slkf.inclination.angle_deg);
  for (float v : tick.dadkf.pos_a_ned_m) cell(tick.dadkf.valid, v);
  for (float v : tick.dadkf.pos_b_ned_m) cell(tick.dadkf.valid, v);
  const fusion::ToolAngles& t = tick.tool_attitude;
  cell(t.azimuth_valid, t.azimuth_deg);
  cell(t.inclination_valid, t.inclination_deg);
  cell(t.toolface_valid, t.toolface_deg);
  cell(t.magnetic_toolface_valid, t.magnetic_toolface_deg);
  cell(t.azimuth_valid, t.sigma_azimuth_deg);
  cell(t.inclination_valid, t.sigma_inclination_deg);
  cell(t.toolface_valid, t.sigma_toolface_deg);
  for (const fusion::ToolAngles& u : tick.unit_attitude) {
    cell(u.azimuth_valid, u.azimuth_deg);
    cell(u.inclination_valid, u.inclination_deg);
    cell(u.toolface_valid, u.toolface_deg);
  }
  return s;
}

void print_report(std::FILE* f, const RunReport& r) {
  if (r.settings_adjusted != 0) {
    static constexpr const char* kNames[] = {"orientation", "shock_gate", "slf", "slkf", "dadkf", "survey", "ahrs"};
    std::string names;
    for (size_t i = 0; i < sizeof kNames / sizeof kNames[0]; ++i) {
      if ((r.settings_adjusted & (1u << i)) == 0) continue;
      names += names.empty() ? "" : ", ";
      names += kNames[i];
    }
    std::fprintf(f, "settings: out-of-range values replaced by the defaults in %s\n", names.c_str());
  }
  std::fprintf(f, "ticks %" PRIu64 " (single-IMU %" PRIu64 "), units up at start %d, ended: %s\n",
               r.ticks, r.ticks_single_imu, r.units_up_at_start,
               r.end == hal::Status::kEndOfStream ? "end of data" : hal::to_string(r.end));
  std::fprintf(f, "loop: overruns %u, max work %.3f ms, max edge jitter %.3f ms, missed edges %u\n",
               r.timing.overruns, static_cast<double>(r.timing.max_work_ns) * 1e-6,
               static_cast<double>(r.timing.max_edge_jitter_ns) * 1e-6, r.timing.missed_edges);
  std::fprintf(f, "%-4s %-10s %8s %5s %5s %5s %5s %5s %6s %6s %6s %6s %6s\n", "imu", "state", "samples",
               "crc", "bus", "spi", "diag", "drdy", "reinit", "failed", "recov", "cfg", "viol");
  for (int u = 0; u < firmware::kUnits; ++u) {
    const auto& c = r.unit[u].counters;
    std::fprintf(f, "%-4c %-10s %8u %5u %5u %5u %5u %5u %6u %6u %6u %6u %6u\n", u == 0 ? 'A' : 'B',
                 adis16448::to_string(r.unit[u].state), c.samples_ok, c.crc_errors, c.bus_errors,
                 c.spi_failures, c.diag_errors, c.drdy_timeouts, c.reinits, c.unit_failures,
                 c.recoveries, c.config_mismatches, r.unit[u].violations);
    if (!r.unit[u].last_error.empty() && r.unit[u].state != adis16448::State::kRunning) {
      std::fprintf(f, "     last error: %s\n", r.unit[u].last_error.c_str());
    }
  }
  if (!r.calibration.empty()) {
    std::fprintf(f, "calibration: %s%s%s\n", r.calibration.c_str(), r.calibration_fit.empty() ? "" : "; ",
                 r.calibration_fit.c_str());
  }
  for (const auto& e : r.events) std::fprintf(f, "event: %s\n", e.c_str());
  if (r.events_not_kept > 0) std::fprintf(f, "event: %" PRIu64 " more not kept\n", r.events_not_kept);
}

}  // namespace fw_host
