#include "fw_host/board_run.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <span>
#include <vector>

#include "hal/linux/board.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/lines.hpp"
#include "probe/output_file.hpp"

namespace fw_host {

namespace {

constexpr size_t kStorageBytes = 4096;  ///< one page of the probe's non-volatile storage

std::string hex32(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08X", v);
  return b;
}

std::string utc_text(time_t t) {
  std::tm tm{};
  if (gmtime_r(&t, &tm) == nullptr) return "";
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return b;
}

/// Reads up to one storage page of `path`. A file that cannot be read is
/// `err` (the run goes on uncalibrated, flagged); a longer file is cut to the
/// page, and the blob's own checks judge the bytes.
bool read_storage_file(const std::string& path, std::vector<uint8_t>& bytes, std::string& date, std::string& err) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    err = path + ": " + std::strerror(errno);
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    err = path + ": not a regular file";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    err = path + ": " + std::strerror(errno != 0 ? errno : EACCES);
    return false;
  }
  bytes.assign(kStorageBytes, 0xFF);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  bytes.resize(static_cast<size_t>(in.gcount()));
  date = utc_text(st.st_mtime);
  return true;
}

/// calibration-commit's store on the board: the blob file, replaced by a
/// rename (a power cut mid-write keeps the old file), then the probe's
/// storage page the loop reloads from.
class BoardCalibrationStore final : public firmware::CalibrationStore {
 public:
  BoardCalibrationStore(std::string path, hal::sim::SimNvStorage<kStorageBytes>& storage, std::FILE* log)
      : path_(std::move(path)), storage_(storage), log_(log) {}
  bool store(const uint8_t* blob, size_t len) override {
    if (path_.empty()) return say("no calibration file configured ([calibration] file or --calib FILE)");
    probe::OutputFile out;
    std::string err;
    if (!out.open(path_, err)) return say(path_ + ": " + err);
    // On the disk before the rename, and the rename on the disk after it:
    // a power cut at any point leaves the old file or the new one, whole.
    if (std::fwrite(blob, 1, len, out.get()) != len || std::fflush(out.get()) != 0 ||
        ::fsync(::fileno(out.get())) != 0) {
      out.discard();
      return say(path_ + ": cannot write");
    }
    if (!out.commit(err)) return say(path_ + ": " + err);
    sync_folder();
    std::vector<uint8_t> page(kStorageBytes, 0xFF);  // erased past the blob
    std::memcpy(page.data(), blob, std::min(len, page.size()));
    storage_.write(0, page.data(), page.size());
    return true;
  }

 private:
  void sync_folder() const {
    const size_t slash = path_.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path_.substr(0, slash));
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    static_cast<void>(::fsync(fd));  // best effort: the rename itself has happened
    ::close(fd);
  }
  bool say(const std::string& why) {
    if (log_ != nullptr) std::fprintf(log_, "probe-fw: calibration-commit refused: %s\n", why.c_str());
    return false;
  }
  std::string path_;
  hal::sim::SimNvStorage<kStorageBytes>& storage_;
  std::FILE* log_;
};

}  // namespace

firmware::LoopSettings board_loop_settings(const hal::linux_io::BoardConfig& cfg) {
  firmware::LoopSettings s;
  // [mounting] fusion: a tool in a borehole rolls (tool, the default); the lab arm does not (rig).
  s.mounting = cfg.fusion == hal::linux_io::FusionMounting::kRig ? fusion::Mounting::kRig : fusion::Mounting::kTool;
  // [mounting] a/b: tool x, y, z as signed sensor axes.
  for (int u = 0; u < firmware::kUnits; ++u) {
    for (size_t k = 0; k < 3; ++k) {
      s.unit_axes[u].axis[k] = cfg.unit[u].mounting[k].axis;
      s.unit_axes[u].sign[k] = cfg.unit[u].mounting[k].sign;
    }
  }
  s.orientation.geometry = fusion::Geometry{cfg.rho_a_m, cfg.rho_b_m, cfg.offset_a_y_m, cfg.offset_a_z_m,
                                            cfg.offset_b_y_m, cfg.offset_b_z_m};
  s.orientation.declination_deg = cfg.geomagnetic.declination_deg;
  return s;
}

std::string CalibrationIdentity::line() const {
  if (path.empty()) return "calibration: none configured ([calibration] file): " + detail;
  std::string l = "calibration: " + path;
  if (crc32 != 0) l += " crc32 " + hex32(crc32);
  if (!file_date.empty()) l += " written " + file_date;
  return l + " " + detail + (fit.empty() ? "" : "; " + fit);
}

BoardRunResult run_board(const hal::linux_io::BoardConfig& cfg, const firmware::LoopSettings& settings_in,
                         const BoardRunOptions& opt) {
  BoardRunResult res;
  auto log = [&](const std::string& line) {
    if (opt.log != nullptr) std::fprintf(opt.log, "probe-fw: %s\n", line.c_str());
  };
  firmware::LoopSettings settings = settings_in;
  std::string err;
  std::unique_ptr<hal::linux_io::LinuxBoard> board =
      opt.sys != nullptr && opt.gpio != nullptr
          ? hal::linux_io::LinuxBoard::open(cfg, *opt.sys, *opt.gpio, err, opt.clock)
          : hal::linux_io::LinuxBoard::open(cfg, err);
  if (!board) {
    res.error = err;
    return res;
  }
  for (const std::string& line : board->describe()) log(line);
  if (board->spi(0) == nullptr && board->spi(1) == nullptr) {
    res.error = cfg.source + ": no IMU configured";
    return res;
  }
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

  // The calibration: --calib, else the configuration's file, in the probe's
  // storage as the MCU keeps it. Missing or corrupt: one line, the flag in
  // every frame, and the probe runs on with the identity.
  CalibrationIdentity& id = res.calibration;
  id.path = opt.calib == "none" ? std::string() : (opt.calib.empty() ? cfg.calibration_file : opt.calib);
  std::vector<uint8_t> blob;
  std::string cal_err;
  if (!id.path.empty() && !read_storage_file(id.path, blob, id.file_date, cal_err)) {
    log("warning: " + cal_err + ": running uncalibrated (calibration-missing flag set)");
    blob.clear();
  }
  hal::sim::SimNvStorage<kStorageBytes> storage;
  BoardCalibrationStore calibration_store(id.path, storage, opt.log);
  if (!blob.empty()) {
    storage.write(0, blob.data(), blob.size());
    // The blob's bytes (the length its header gives; a file that is not a
    // blob: what fits the longest one), as the loop's status reports it.
    const size_t len = fusion::calib::blob_length(blob);
    const size_t n = std::min(blob.size(), len != 0 ? len : fusion::calib::kMaxBlobSize);
    id.crc32 = fusion::calib::crc32(std::span<const uint8_t>(blob.data(), n));
  }

  TraceRecording recording(board->clock());
  hal::SerialPort* serial = board->serial();
  if (!opt.record_path.empty()) {
    TraceRunInfo info;
    info.first_t_s = -INFINITY;  // a board run reports every tick
    for (int u = 0; u < firmware::kUnits; ++u) info.drdy_line[u] = ports[u].data_ready != nullptr;
    info.d_m = settings.orientation.geometry.d_m();
    info.rho_a_m = settings.orientation.geometry.rho_a_m;
    info.rho_b_m = settings.orientation.geometry.rho_b_m;
    const fusion::Geometry& g = settings.orientation.geometry;
    const float offsets[4] = {g.offset_a_y_m, g.offset_a_z_m, g.offset_b_y_m, g.offset_b_z_m};
    std::copy(offsets, offsets + 4, info.offsets_m);
    info.declination_deg = settings.orientation.declination_deg;
    info.mounting = settings.mounting;
    if (!recording.open(opt.record_path, "probe-fw --hal linux config=" + cfg.source, info, err)) {
      res.error = err;
      return res;
    }
    recording.wrap(ports);
    serial = recording.wrap_serial(serial);
    log("recording into " + opt.record_path);
  }
  firmware::ProbeLoop loop(board->clock(), ports[0], ports[1], settings);
  hal::NvStorage* loop_storage = recording.is_open() ? recording.wrap_storage(&storage) : &storage;
  // The calibration in storage, as the loop reads it at start and after
  // each calibration-commit the link took.
  auto load = [&](bool at_start) {
    id.status = loop.load_calibration(loop_storage);
    id.detail = describe_calibration(id.status, loop.calibration());
    id.fit = describe_fit(loop.calibration());
    if (id.path.empty()) id.detail = "identity calibration in use";
    if (!at_start) {  // the blob the link stored, as the loop read it
      id.crc32 = loop.calibration().crc32;
      id.file_date = "";
    }
    log((at_start ? "" : "loaded over the link: ") + id.line());
  };
  load(true);

  RunOptions ro;
  ro.first_t_s = -1e300;
  ro.stop_flag = opt.stop_flag;
  ro.realtime = opt.realtime;  // the board's data-ready edges pace it anyway
  // The surface link on the configured serial port, its configuration from
  // the file: D, the geomagnetic reference survey QC checks against, the
  // declination and the telemetry rate.
  std::unique_ptr<firmware::SurfaceLink> link;
  if (serial != nullptr) {
    firmware::LinkSettings ls;
    ls.build_version = opt.build_version.c_str();
    ls.azimuth_is_true = settings.orientation.declination_deg != 0.0f;
    ls.calibration_store = &calibration_store;
    link = std::make_unique<firmware::SurfaceLink>(serial, ls);
    using comms::ConfigKey;
    const std::pair<ConfigKey, float> seeds[] = {
        {ConfigKey::kDM, settings.orientation.geometry.d_m()},
        {ConfigKey::kRhoAM, settings.orientation.geometry.rho_a_m},
        {ConfigKey::kRhoBM, settings.orientation.geometry.rho_b_m},
        {ConfigKey::kOffsetAYM, settings.orientation.geometry.offset_a_y_m},
        {ConfigKey::kOffsetAZM, settings.orientation.geometry.offset_a_z_m},
        {ConfigKey::kOffsetBYM, settings.orientation.geometry.offset_b_y_m},
        {ConfigKey::kOffsetBZM, settings.orientation.geometry.offset_b_z_m},
        {ConfigKey::kBTotalMgauss, cfg.geomagnetic.btotal_mgauss},
        {ConfigKey::kDipDeg, cfg.geomagnetic.dip_deg},
        {ConfigKey::kDeclinationDeg, settings.orientation.declination_deg},
        {ConfigKey::kTelemetryDecimation, static_cast<float>(cfg.output_decimation)},
    };
    for (const auto& [key, value] : seeds) {
      if (link->configure(key, value) != comms::NackReason::kNone) {
        res.error = cfg.source + ": " + comms::to_string(key) + " " + std::to_string(value) +
                    " is outside the link's range";
        return res;
      }
    }
    ro.hooks.tick = [&, applied = firmware::AppliedLinkSettings{}, loads = uint32_t{0}](
                        const firmware::Tick& tick, firmware::ProbeLoop& l) mutable {
      link->on_tick(tick, firmware::link_inputs(l));
      firmware::apply_link_settings(*link, l, applied);
      if (link->calibration_loads() != loads) {
        loads = link->calibration_loads();
        load(false);
      }
    };
    ro.hooks.event = [&](const firmware::LoopEvent& e, const firmware::ProbeLoop&, int64_t t_ns, const char* text) {
      link->on_loop_event(e, t_ns, text);
    };
  }
  res.report = run_loop(loop, board->clock(), ro, [&](const firmware::Tick& tick) {
    if (opt.on_tick) opt.on_tick(tick);
  });
  res.report.calibration = id.detail;
  res.report.calibration_fit = id.fit;
  if (link) res.link = link->counters();
  if (recording.is_open() && !recording.close(err)) {
    res.error = err;
    return res;
  }
  res.ok = true;
  return res;
}

}  // namespace fw_host
