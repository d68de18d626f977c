#pragma once
// Running the firmware loop on the host: one function used by probe-fw,
// probe-eval and the tests, so every path runs the same loop code.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "firmware/probe_loop.hpp"
#include "hal/trace/recorder.hpp"
#include "hal/trace/replay.hpp"
#include "probe/csv.hpp"

namespace fw_host {

/// Hooks for what needs more than the tick (the surface link): the loop's
/// counters and timing, and its events as they are taken.
struct LoopHooks {
  /// Each reported tick, before on_tick. The loop is mutable so a link can
  /// apply what the surface set (firmware::apply_link_settings).
  std::function<void(const firmware::Tick&, firmware::ProbeLoop&)> tick;
  /// Each boot tick (before first_t_s, not reported): the link still serves
  /// commands while the probe boots.
  std::function<void(int64_t t_ns)> boot_tick;
  /// Each loop event (unit up, failed, ...) at simulated time `t_ns`; `text`
  /// is the driver's last error (empty for up/recovered).
  std::function<void(const firmware::LoopEvent&, const firmware::ProbeLoop&, int64_t t_ns, const char* text)>
      event;
};

struct RunOptions {
  firmware::LoopSettings loop{};
  /// Ticks before this time (seconds) are boot ticks and not reported.
  double first_t_s = 0.0;
  /// Stop when the simulated clock passes this (seconds), whatever happens:
  /// a run whose units never tick still ends.
  double stop_after_t_s = 1e300;
  /// Set (e.g. by a SIGINT handler) to end the run after the current tick.
  const volatile int* stop_flag = nullptr;
  /// Pace the loop at 204.8 Hz of wall-clock time (probe-fw --realtime, for
  /// HIL runs against a live peer); otherwise as fast as the host can.
  bool realtime = false;
  LoopHooks hooks{};
  /// The report keeps the first this many events' texts and counts the rest
  /// (RunReport::events_not_kept): a long run with a flapping unit keeps
  /// its memory flat. The hooks see every event.
  size_t max_report_events = SIZE_MAX;
};

/// What run_sim passes on to run_loop besides the rows.
struct SimRunExtras {
  bool realtime = false;
  LoopHooks hooks{};
  const volatile int* stop_flag = nullptr;
  /// Called once the trace is open (only when run_sim records one), before
  /// the first tick: the surface link puts its port's reads into it
  /// (HostLink::record_reads).
  std::function<void(hal::trace::TraceRecorder&)> recording;
  /// Links that took commands but are not recorded ("modbus", "can",
  /// "modbus+can"): kept in the trace so its replay can say so.
  std::string unrecorded_links;
};

struct UnitReport {
  adis16448::State state = adis16448::State::kIdle;
  adis16448::Counters counters{};
  std::string last_error;
  uint32_t violations = 0;  ///< protocol violations seen by the simulated chip (sim only)
};

struct RunReport {
  uint64_t ticks = 0;          ///< ticks reported (after first_t_s)
  uint64_t ticks_single_imu = 0;
  int units_up_at_start = 0;
  firmware::LoopTiming timing{};
  UnitReport unit[firmware::kUnits];
  std::vector<std::string> events;  ///< "t=1.234 s IMU B failed: PROD_ID ..." in order
  uint64_t events_not_kept = 0;     ///< past RunOptions::max_report_events
  std::string calibration;          ///< "ok (ellipsoid, A+B)", "missing: identity in use", ...
  std::string calibration_fit;      ///< describe_fit() (empty: no blob loaded)
  hal::Status end = hal::Status::kOk;  ///< why the run ended
  /// firmware::SettingsAdjusted bits: filters that replaced out-of-range
  /// settings by their defaults (print_report names them).
  uint16_t settings_adjusted = 0;
};

/// Convert a firmware tick to a sample-CSV row (units that gave no valid
/// sample this tick are empty).
probe::SampleRow to_row(const firmware::Tick& tick);

/// Bring up and run `loop` until the backend reports the end of its data or
/// the clock passes `stop_after_t_s`. `on_tick` sees every reported tick.
RunReport run_loop(firmware::ProbeLoop& loop, hal::Clock& clock, const RunOptions& opt,
                   const std::function<void(const firmware::Tick&)>& on_tick);

/// The firmware on a simulated board fed from `rows`, as `probe-fw --hal sim
/// --samples` runs it. With a non-empty `trace_path` every HAL call goes
/// through a recording decorator into that SPI trace (header description
/// `description` plus the keys a replay needs). False with `err` set when a
/// file cannot be written.
/// `calibration_blob`: the bytes in the simulated board's non-volatile
/// storage (null: erased storage, so identity calibration, flagged).
bool run_sim(const std::vector<probe::SampleRow>& rows, const std::string& trace_path,
             const std::string& description, const std::function<void(const firmware::Tick&)>& on_tick,
             RunReport& report, std::string& err, const firmware::LoopSettings& settings = {},
             const std::vector<uint8_t>* calibration_blob = nullptr, const SimRunExtras& extras = {});

/// The simulated probe's calibration (tools/probe-calib/sim_probe_calib.bin,
/// computed by probe-calib from a tumble run of the simulated units): what the
/// simulated board's storage holds unless told otherwise. False with `err`
/// (one line naming the file) unless the file is exactly one blob that
/// parses (probe/calib_file.hpp): a corrupt, erased or longer file, or a
/// directory, is refused rather than run with the identity calibration.
bool read_blob_file(const std::string& path, std::vector<uint8_t>& bytes, std::string& err);
const char* sim_probe_calibration_path();
/// "ok (ellipsoid, units A+B)", "missing: identity calibration in use",
/// "corrupt (bad CRC): identity calibration in use".
std::string describe_calibration(fusion::calib::BlobStatus status, const fusion::calib::LoadedCalibration& c);
/// A loaded blob's fit quality, as status carries it: "fit A mag 2.250
/// mgauss accel 0.00021 g, B mag 2.230 mgauss accel 0.00037 g" ("not
/// fitted" per triad without one), "fit quality not recorded (blob v1)";
/// empty when no blob loaded.
std::string describe_fit(const fusion::calib::LoadedCalibration& c);

/// What a replay needs to know about the recorded run besides the SPI
/// traffic, kept in the trace header's description as "key=value" words.
struct TraceRunInfo {
  /// Ticks before this were boot ticks (-inf: a board run, every tick reported).
  double first_t_s = 0.0;
  bool drdy_line[firmware::kUnits] = {true, true};   ///< unit had data-ready and reset lines
  /// The board configuration's geometry and declination (probe.toml), when
  /// the run had them: NaN leaves the loop's defaults, as run_sim runs.
  float d_m = NAN;
  float rho_a_m = NAN, rho_b_m = NAN;  ///< without them IMU B replays at rho_A + d_m
  /// The IMUs' offsets from the tool axis (A y, A z, B y, B z; fusion::Geometry),
  /// kept only where one is not 0.
  float offsets_m[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  float declination_deg = NAN;
  /// Links the run took commands over that the trace does not hold
  /// ("modbus", "can", "modbus+can"; empty: none): the replay warns.
  std::string unrecorded_links;
  /// The fusion's mounting (LoopSettings::mounting); a trace without the key
  /// replays on the rig mounting.
  fusion::Mounting mounting = fusion::Mounting::kRig;
};
/// The keys appended to a trace's description: " first_t_s=0 drdy=11" and,
/// when set, " d_m=0.6 rho_a_m=0.4 rho_b_m=1 offsets_m=0.03,0,0,0.03 declination_deg=-4.5 unrecorded=can", and
/// " mounting=tool" on the tool mounting.
std::string trace_description_keys(const TraceRunInfo& info);
/// Reads the keys back, from the last " first_t_s=" on (what the recorder
/// appended), so the description's free part cannot set one. Missing keys
/// keep their defaults.
TraceRunInfo parse_trace_description(const std::string& description);
/// The firmware's ports on a replay bus, wired as the recorded run had them
/// (data-ready and reset lines only where it had them), and the loop
/// settings that start its fusion where the recorded run's did: what
/// probe-fw --trace and bench_probe's trace replay both build.
void trace_ports(hal::trace::ReplayBus& bus, const TraceRunInfo& info, firmware::ImuPorts (&ports)[firmware::kUnits]);
/// The loop's depth readings from the trace's depth records (format
/// version 2): each query meets the next record, as every HAL call does, so
/// a query the recorded run did not make (or one for another sample) is a
/// divergence. A query that diverged or ran past the trace is no reading;
/// the replay then stops at the next bus call.
class TraceDepthInput final : public firmware::DepthInput {
 public:
  explicit TraceDepthInput(hal::trace::ReplayBus& bus) : bus_(bus) {}
  bool md_at(int64_t t_ns, double& md_m) override;
  /// The reading the last query for the sample at `t_ns` returned (probe-fw
  /// --trace --out writes it in the md_m column, as the live run did).
  bool reading_for(int64_t t_ns, double& md_m) const {
    if (!last_valid_ || last_t_ns_ != t_ns) return false;
    md_m = last_md_m_;
    return true;
  }

 private:
  hal::trace::ReplayBus& bus_;
  int64_t last_t_ns_ = 0;
  double last_md_m_ = 0.0;
  bool last_valid_ = false;
};
/// Records a live run into one trace (format version 3): both units' SPI
/// devices, data-ready and reset lines, the loop's depth input, the surface
/// link's port and the storage the loop loads its calibration from, each
/// through its recording decorator. run_sim and
/// probe-fw --hal linux --record both wire their run through this.
class TraceRecording {
 public:
  explicit TraceRecording(hal::Clock& clock);
  ~TraceRecording();
  TraceRecording(const TraceRecording&) = delete;
  TraceRecording& operator=(const TraceRecording&) = delete;
  /// Creates `path`; the header's description is `description` followed by
  /// trace_description_keys(info). False with `err` (one line) on failure.
  bool open(const std::string& path, const std::string& description, const TraceRunInfo& info, std::string& err);
  bool is_open() const { return recorder_.is_open(); }
  /// Replace each port by its recording decorator (null ports stay null).
  void wrap(firmware::ImuPorts (&ports)[firmware::kUnits]);
  /// The depth input the loop should use: one that records every query and
  /// answers from `inner` (null stays null: a board run gets depth from the link).
  firmware::DepthInput* wrap_depth(firmware::DepthInput* inner);
  /// The surface link's port, recording its reads (port 0).
  hal::SerialPort* wrap_serial(hal::SerialPort* inner);
  /// The probe's storage, recording its reads (the calibration blob).
  hal::NvStorage* wrap_storage(hal::NvStorage* inner);
  hal::trace::TraceRecorder& recorder() { return recorder_; }
  /// Writes the footer. False with `err` when records were lost (a full disk).
  bool close(std::string& err);

 private:
  class Depth;
  hal::trace::TraceRecorder recorder_;
  std::unique_ptr<hal::trace::RecordingSpiDevice> spi_[firmware::kUnits];
  std::unique_ptr<hal::trace::RecordingDataReady> drdy_[firmware::kUnits];
  std::unique_ptr<hal::trace::RecordingOutputLine> reset_[firmware::kUnits];
  std::unique_ptr<Depth> depth_;
  std::unique_ptr<hal::trace::RecordingSerialPort> serial_;
  std::unique_ptr<hal::trace::RecordingNvStorage> storage_;
};

/// A replay's storage when it is told which calibration to use (probe-fw
/// --trace --calib) and the trace holds the recorded run's storage read
/// (format version 3): each read is first matched against the trace's next
/// storage read, whose bytes are dropped, so the replay stays in step with
/// the recording; the loop gets `given`'s bytes and status.
class GivenCalibrationStorage final : public hal::NvStorage {
 public:
  GivenCalibrationStorage(hal::trace::ReplayBus& bus, hal::NvStorage& given) : bus_(bus), given_(given) {}
  size_t size() const override { return given_.size(); }
  hal::Status read(size_t offset, uint8_t* data, size_t len) override;
  hal::Status write(size_t offset, const uint8_t* data, size_t len) override {
    return given_.write(offset, data, len);
  }

 private:
  hal::trace::ReplayBus& bus_;
  hal::NvStorage& given_;
};

/// CRC-32 (fusion::calib::crc32) of the bytes `storage` holds where the
/// trace's first storage read read (`recorded`), and of the bytes that read
/// returned: equal CRCs say a given calibration is the recorded one. A read
/// of `storage` that fails counts as no bytes, as a failed recorded read does.
struct CalibrationCompare {
  uint32_t given_crc32 = 0;
  uint32_t recorded_crc32 = 0;
  bool same() const { return given_crc32 == recorded_crc32; }
};
CalibrationCompare compare_calibration(hal::NvStorage& storage, const hal::trace::StorageReadRecord& recorded);

/// `depth` is used (LoopSettings::depth) only when the trace holds depth
/// records: a version 1 trace, or one recorded without depth queries,
/// replays without depth, as it was recorded.
firmware::LoopSettings trace_loop_settings(const TraceRunInfo& info, hal::trace::ReplayBus& bus,
                                           TraceDepthInput& depth);

/// The estimate columns probe-fw --out appends after the sample-CSV columns
/// (",mag_a_azimuth_deg,..."), and one tick's cells (empty where invalid).
std::string estimate_header();
std::string estimate_cells(const firmware::Tick& tick);

/// Human-readable summary (units, counters, timing, events).
void print_report(std::FILE* f, const RunReport& r);

}  // namespace fw_host
