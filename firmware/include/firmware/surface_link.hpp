#pragma once
// The probe's end of the RS485/TTL surface link (comms/rs485/README.md has the
// wire format). Once per loop tick the link
//   1. reads what the surface sent (bounded, never waits), decodes frames,
//      parses and applies commands and queues an ack or a nack for each;
//   2. queues a survey if one was asked for (from this tick's estimates);
//   3. queues telemetry every `telemetry_decimation` ticks while streaming,
//      status every `status_period_s`, and events as they happen;
//   4. drains the bounded TX queue into the port without blocking.
// A slow or dead line never stalls the loop: frames that do not fit the queue
// are dropped and counted (the surface sees the same loss as a sequence gap).
//
// Probe path (host and Cortex-M4F): no heap, no exceptions, float only.
#include <cstddef>
#include <cstdint>

#include "comms/bandwidth.hpp"
#include "comms/commands.hpp"
#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "comms/tx_queue.hpp"
#include "firmware/calibration_store.hpp"
#include "firmware/probe_loop.hpp"
#include "hal/serial.hpp"

namespace firmware {

/// What the link needs from the loop besides the tick: timing and each unit's
/// driver state and counters. `link_inputs(loop)` fills it from a ProbeLoop;
/// tests fill it by hand.
struct LinkInputs {
  LoopTiming timing{};
  comms::ImuCounters imu[kUnits]{};
  /// The calibration the loop runs with (its identity goes in status); null:
  /// not reported. A pointer, so the copy each tick stays one word.
  const fusion::calib::LoadedCalibration* calibration = nullptr;
};
LinkInputs link_inputs(const ProbeLoop& loop);
/// Status's calibration identity (extension 1) from the calibration the loop
/// runs with: state, reason, version, CRC-32, each unit's fit quality.
void set_calibration_identity(comms::Status& st, const fusion::calib::LoadedCalibration& cal);

/// Where telemetry's values come from: azimuth/inclination from
/// reported_attitude(), the SLF azimuth and its seven source weights from
/// tick.slf (kMagDisturbed when a valid magnetometer's modelled error
/// exceeds 3 deg). Health bits
/// that only the tick knows are set here; `link_flags` (calibrating, true
/// azimuth, overrun/CRC since the last frame...) are OR-ed in. A non-finite
/// value is replaced by 0 and flagged kNonFiniteGuarded, so the frame is
/// never refused by the serialiser.
/// The azimuth/inclination the probe reports on every link (telemetry,
/// surveys, Modbus, CAN): the SL-KF (thesis §4.2), or IMU A's baseline KF
/// until the SL-KF has started. The one place that picks the source.
/// Rig mounting: the SL-KF's rig θz (+declination) and θy. Tool mounting:
/// the tool attitude's tool-axis azimuth (+declination) and inclination from
/// Up, valid only where both are (not near vertical).
/// Each angle comes with the 1 sigma its filter reports (the tool attitude's
/// sigma_*_deg, the SL-KF's or baseline KF's sqrt(var)), 0 where it has none.
struct ReportedAttitude {
  float azimuth_deg = 0.0f;      ///< [0, 360)
  float inclination_deg = 0.0f;
  bool valid = false;
  float sigma_azimuth_deg = 0.0f;
  float sigma_inclination_deg = 0.0f;
};
ReportedAttitude reported_attitude(const Tick& tick);

/// The toolfaces every link reports: the tool attitude's on the tool
/// mounting, the reporting unit's accelerometer and magnetometer toolface on
/// the rig.
struct ReportedToolface {
  float gravity_deg = 0.0f, magnetic_deg = 0.0f;
  bool gravity_valid = false, magnetic_valid = false;
  float sigma_gravity_deg = 0.0f;  ///< the tool attitude's 1 sigma; 0 on the rig (none)
};
ReportedToolface reported_toolface(const Tick& tick);

comms::Telemetry telemetry_from_tick(const Tick& tick, uint32_t tick_index, uint32_t link_flags);

/// Survey values from one tick (same source as telemetry). Position stays
/// "not available" (flag clear) until the well path is computed on the probe.
struct SurveyInputs {
  uint16_t station = 0;
  float md_m = 0.0f;
  float gtotal_ref_g = 1.0f, gtotal_tol_g = 0.003f;
  float btotal_ref_mgauss = 561.25f, btotal_tol_mgauss = 3.0f;
  float dip_ref_deg = 73.31f, dip_tol_deg = 0.45f;
  bool true_azimuth = false;
  bool requested = true;
};
comms::Survey survey_from_tick(const Tick& tick, const SurveyInputs& in);
/// The survey message of a station the loop completed this tick
/// (Tick::survey_made): the station's md and its still-window averaged
/// angles, the well path position after it (survey_flags::kPositionValid
/// unless the path refused the station), QC of this tick's measurements.
comms::Survey survey_from_station(const Tick& tick, const SurveyInputs& in);

struct LinkSettings {
  /// build_version in status (≤ 15 characters, truncated).
  const char* build_version = "0.1.0";
  /// The fusion applies a declination, so azimuths are true (health bit 7,
  /// survey flag bit 1). The fusion takes D and the declination from the
  /// link through apply_link_settings().
  bool azimuth_is_true = false;
  /// Bytes read from the port per tick at most: bounds the work a flood of
  /// garbage can cause (≈ 5.6 ms of line at 115200 baud per 4.9 ms tick, so
  /// the real line never outruns it).
  size_t rx_budget_bytes = 256;
  /// Minimum time between two tx-overflow events (they would otherwise add
  /// to the overflow they report).
  uint32_t overflow_event_period_ms = 1000;
  /// calibration-commit's store; null: the commands are refused (kWrongState).
  CalibrationStore* calibration_store = nullptr;
};

/// What the link did, for reports and tests. Never decremented.
struct LinkCounters {
  uint32_t commands_acked = 0;
  uint32_t commands_nacked = 0;
  uint32_t telemetry_queued = 0;  ///< accepted by the TX queue
  uint32_t status_queued = 0;
  uint32_t surveys_queued = 0;
  uint32_t events_queued = 0;
  uint32_t replies_queued = 0;    ///< acks + nacks accepted by the TX queue
  uint32_t rx_read_errors = 0;    ///< port read() failed (hang-up, I/O error)
  uint32_t tx_write_errors = 0;   ///< port write() failed
  bool operator==(const LinkCounters&) const = default;
};

/// The settings the surface controls, as the loop should use them.
struct LinkSettingsInEffect {
  float md_m = 0.0f;             ///< last set-md (valid with md_valid)
  bool md_valid = false;
  float d_m = 0.6f;              ///< IMU separation (set-d, key d_m)
  float rho_a_m = 0.4f;          ///< key rho_a_m
  float rho_b_m = 1.0f;          ///< key rho_b_m
  /// Keys offset_a_y_m, offset_a_z_m, offset_b_y_m, offset_b_z_m.
  float offsets_m[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  float btotal_mgauss = 561.25f; ///< geomagnetic reference
  float dip_deg = 73.31f;
  float declination_deg = 0.0f;
  uint16_t telemetry_decimation = comms::kDefaultTelemetryDecimation;
  bool streaming = true;
};

class SurfaceLink {
 public:
  using Queue = comms::DefaultTxQueue;

  /// `port` may be null (no link: everything is queued and dropped there,
  /// so the counters still tell what would have been sent).
  explicit SurfaceLink(hal::SerialPort* port, const LinkSettings& settings = {});

  /// Once per loop tick, in the loop's thread. Never blocks.
  void on_tick(const Tick& tick, const LinkInputs& in);
  /// A loop event (unit up, failed, recovered, re-init), queued now. `text`
  /// may be null (≤ 23 characters are sent).
  void on_loop_event(const LoopEvent& e, int64_t t_ns, const char* text = nullptr);
  /// Read, decode and apply pending commands and drain the queue without a
  /// tick (on_tick does this too). Commands that need a tick (take-survey)
  /// are served at the next tick.
  void service(int64_t t_ns);

  // ---- Settings the loop reads -------------------------------------------
  LinkSettingsInEffect settings() const;
  const comms::ConfigStore& config() const { return config_; }
  /// A start-up value of a configuration key (the board's probe.toml), as a
  /// write-config would set it but without a reply; kNone when taken.
  comms::NackReason configure(comms::ConfigKey key, float value) {
    return config_.write(static_cast<uint8_t>(key), value);
  }
  /// Incremented whenever a command changed a setting (set-md, set-d,
  /// set-reference, decimation, streaming, set-mounting, write-config): the loop compares
  /// it with the value it last applied.
  uint32_t generation() const { return generation_; }
  /// set-mounting (and write-config of the `mounting` key): each accepted
  /// request counts once, also one for the mounting already in effect, and
  /// apply_link_settings() hands it to the loop (ProbeLoop::set_mounting).
  /// The `mounting` key (read-config) follows the loop: every tick sets it
  /// to Tick::mounting, so it reads the mounting the loop runs (the one a
  /// request asked for between that request and the next tick).
  uint32_t mounting_requests() const { return mounting_requests_; }
  fusion::Mounting requested_mounting() const { return requested_mounting_; }
  bool calibrating() const { return calibrating_; }
  /// Counts each calibration-commit the store took: the loop reloads its
  /// calibration from storage when it moves.
  uint32_t calibration_loads() const { return calibration_loads_; }
  comms::CalibrationKind calibration_kind() const { return calibration_kind_; }

  // ---- Link state, for reports and tests ---------------------------------
  const LinkCounters& counters() const { return counters_; }
  /// Command receiver counters since boot (not reset by reset-counters).
  const comms::RxCounters& rx_counters() const { return rx_.counters(); }
  const comms::TxCounters& tx_counters() const { return tx_.counters(); }
  const Queue& tx_queue() const { return tx_; }
  /// Sequence number the next up-link frame will carry.
  uint16_t next_seq() const { return sender_.next_seq(); }
  uint16_t surveys_taken() const { return station_; }

 private:
  template <class M>
  bool queue(const M& m);
  void begin(int64_t t_ns);
  void queue_event(int64_t t_ns, comms::EventKind kind, uint8_t unit, uint16_t code, const char* text);
  void read_commands(int64_t t_ns);
  void handle(const comms::FrameView& f, int64_t t_ns);
  /// Apply a parsed command: true with `ack` filled, false with `nack`.
  bool apply(const comms::Command& c, int64_t t_ns, comms::Ack& ack, comms::Nack& nack);
  void drain();
  comms::Status make_status(int64_t t_ns, const LinkInputs& in) const;
  void reset_counters();
  void baseline_loop(const LinkInputs& in);
  void track_health(const Tick& tick);

  hal::SerialPort* port_;
  LinkSettings settings_;
  comms::FrameSender sender_{};
  comms::FrameReceiver rx_{};
  Queue tx_{};
  comms::ConfigStore config_{};
  LinkCounters counters_{};

  // Surface-controlled state.
  float md_m_ = 0.0f;
  bool md_valid_ = false;
  uint32_t generation_ = 0;
  uint32_t mounting_requests_ = 0;
  fusion::Mounting requested_mounting_ = fusion::Mounting::kTool;
  bool calibrating_ = false;
  comms::CalibrationKind calibration_kind_ = comms::CalibrationKind::kMagnetometer;
  int64_t calibration_end_ns_ = 0;
  uint16_t calibration_duration_s_ = 0;
  bool survey_pending_ = false;
  // calibration-data pieces since the last commit, and their bytes.
  uint8_t staged_blob_[comms::kCalibrationBlobBytes] = {};
  uint8_t staged_pieces_ = 0;  ///< bit i: piece i arrived
  uint32_t calibration_loads_ = 0;
  bool apply_calibration(const comms::Command& c, comms::Ack& ack, comms::Nack& nack);
  /// The QC references and flags of a survey frame, from the link's config.
  SurveyInputs survey_inputs(uint16_t station, bool requested) const;
  uint16_t station_ = 0;

  // Scheduling.
  bool started_ = false;
  uint32_t ticks_since_telemetry_ = UINT32_MAX;  ///< so the first tick sends
  int64_t next_status_ns_ = 0;
  int64_t last_overflow_event_ns_ = 0;
  bool overflow_event_sent_ = false;
  uint32_t dropped_reported_ = 0;

  // Health since the last telemetry frame, and edge detection for events.
  uint32_t overruns_seen_ = 0;
  uint32_t crc_errors_seen_ = 0;
  bool had_inputs_ = false;  ///< last_inputs_ holds a tick's loop counters
  bool single_imu_ = false;
  bool have_single_imu_ = false;
  float temp_c_[kUnits] = {0.0f, 0.0f};

  // reset-counters baselines: status reports counts since the last reset.
  comms::RxCounters rx_base_{};
  uint32_t tx_dropped_base_ = 0;
  uint32_t nacked_base_ = 0;
  uint32_t overruns_base_ = 0;
  uint32_t missed_edges_base_ = 0;
  comms::ImuCounters imu_base_[kUnits]{};
  bool reset_pending_ = false;  ///< loop counters are baselined at the next tick
  LinkInputs last_inputs_{};
};

/// What apply_link_settings() has already handed over.
struct AppliedLinkSettings {
  bool primed = false;        ///< the link's start values are recorded
  uint32_t generation = 0;
  float d_m = 0.0f;           ///< the link's values when last looked at
  float rho_a_m = 0.0f, rho_b_m = 0.0f;
  float offsets_m[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  float declination_deg = 0.0f;
  bool md_valid = false;      ///< the last set-md handed to the loop
  float md_m = 0.0f;
  uint32_t mounting_requests = 0;  ///< SurfaceLink::mounting_requests() handed over
};
/// Hand what the surface set (set-d, set-reference's declination) to the
/// loop, once per change. The first call only records the link's values: the
/// loop keeps its own configuration (probe.toml) until the surface changes
/// one, and then only that one is handed over. True when the loop took new
/// values. A new set-md depth is a measured-depth event: it goes to the loop
/// as a depth reading and a survey station request
/// (ProbeLoop::set_measured_depth(md, true)); the station is framed when the
/// loop has made it (SurfaceLink::on_tick, survey_from_station). The field
/// reference stays with the link (QC). Every set-mounting the link accepted
/// since the last call goes to the loop (ProbeLoop::set_mounting; the first
/// call too: a request is never a start value), the last one winning; it
/// counts as taken when the mounting changed.
bool apply_link_settings(const SurfaceLink& link, ProbeLoop& loop, AppliedLinkSettings& applied);

/// The step every link shares (the RS485 link above, Modbus holding
/// registers): given the geometry and declination a link holds now, hand the
/// ones that changed since the last call to the loop; the first call only
/// records. A new rho_A or rho_B moves that IMU alone; a new D (set-d) puts
/// IMU B at rho_A + D (after a new rho_A of the same call, and over a new
/// rho_B). A link without rho keys (Modbus) passes the defaults -1; one
/// without the offsets from the tool axis passes none (null), else the four
/// of LinkSettingsInEffect::offsets_m, each handed over alone when it changed.
enum class HandOver : uint8_t { kUnchanged, kApplied, kRefused };
HandOver hand_over_runtime(ProbeLoop& loop, AppliedLinkSettings& applied, float d_m, float declination_deg,
                           float rho_a_m = -1.0f, float rho_b_m = -1.0f, const float* offsets_m = nullptr);

}  // namespace firmware
