#pragma once
// Message ids and the up-link messages (probe → surface). Each message is a
// struct with units in its field names and one `layout()` listing its fields
// in wire order; `serialise()` / `parse()` (comms/wire.hpp) walk that list
// byte by byte, little-endian. Sizes are pinned by static_assert below and
// tabulated in README.md. Commands (surface → probe) are in commands.hpp.
#include <cstddef>
#include <cstdint>

#include "comms/frame.hpp"
#include "comms/wire.hpp"

namespace comms {

/// Frame message ids: 0x01..0x3F up (probe → surface), 0x40..0x7F down.
enum class MessageId : uint8_t {
  kTelemetry = 0x01,
  kSurvey = 0x02,
  kStatus = 0x03,
  kEvent = 0x04,
  kAck = 0x05,
  kNack = 0x06,

  kSetMeasuredDepth = 0x40,
  kSetD = 0x41,
  kSetGeomagneticReference = 0x42,
  kSetDecimation = 0x43,
  kStartStreaming = 0x44,
  kStopStreaming = 0x45,
  kTakeSurvey = 0x46,
  kStartCalibration = 0x47,
  kStopCalibration = 0x48,
  kReadConfig = 0x49,
  kWriteConfig = 0x4A,
  kResetCounters = 0x4B,
  kPing = 0x4C,
  kSetMounting = 0x4D,
  kCalibrationData = 0x4E,    ///< one piece of a calibration blob (commands.hpp)
  kCalibrationCommit = 0x4F,  ///< install the pieces sent, checked by their CRC-32
};
const char* to_string(MessageId id);  ///< "telemetry", "set-md", ... ("?" unknown)
constexpr bool is_up_message(uint8_t id) { return id >= 0x01 && id <= 0x06; }
constexpr bool is_command(uint8_t id) { return id >= 0x40 && id <= 0x4F; }

inline constexpr int kImuCount = 2;       ///< 0 = IMU A, 1 = IMU B
inline constexpr int kAzimuthSources = 7; ///< see AzimuthSource
inline constexpr uint8_t kNoUnit = 0xFF;  ///< Event::unit when no IMU is concerned

/// The seven azimuth sources of thesis §4.1.1, in telemetry weight order.
enum class AzimuthSource : uint8_t {
  kMagA, kMagB, kGyroA, kGyroB, kAccTangential, kAccRatioA, kAccRatioB,
};

/// Telemetry::flags bits.
namespace health {
inline constexpr uint32_t kImuAValid = 1u << 0;        ///< IMU A sample used this tick
inline constexpr uint32_t kImuBValid = 1u << 1;
inline constexpr uint32_t kSingleImu = 1u << 2;        ///< degraded: one unit running
inline constexpr uint32_t kAzimuthValid = 1u << 3;     ///< false near vertical / no source
inline constexpr uint32_t kInclinationValid = 1u << 4;
inline constexpr uint32_t kMagDisturbed = 1u << 5;     ///< SLF deweights the magnetometers
inline constexpr uint32_t kShock = 1u << 6;            ///< rig: accelerometers above the shock gate; tool: a hit (content above 30 Hz beyond 1 g)
inline constexpr uint32_t kTrueAzimuth = 1u << 7;      ///< declination applied (else magnetic)
inline constexpr uint32_t kPositionValid = 1u << 8;    ///< DAD-KF position available
inline constexpr uint32_t kCalibrationMissing = 1u << 9;
inline constexpr uint32_t kCalibrating = 1u << 10;     ///< calibration capture running
inline constexpr uint32_t kOverrun = 1u << 11;         ///< a loop overrun since last telemetry
inline constexpr uint32_t kCrcErrors = 1u << 12;       ///< an IMU CRC error since last telemetry
inline constexpr uint32_t kNonFiniteGuarded = 1u << 13;///< a NaN/Inf was caught and replaced
inline constexpr uint32_t kAll = (1u << 14) - 1;
}  // namespace health

/// Fast stream, one per `decimation` loop ticks.
struct Telemetry {
  static constexpr MessageId kId = MessageId::kTelemetry;
  uint64_t t_us = 0;                  ///< tick time since boot
  uint32_t tick = 0;                  ///< loop tick index (204.8 Hz)
  float azimuth_deg = 0.0f;           ///< fused (SL-KF), [0, 360)
  float inclination_deg = 0.0f;       ///< [0, 180]
  float gravity_toolface_deg = 0.0f;  ///< [0, 360)
  float magnetic_toolface_deg = 0.0f; ///< [0, 360)
  float rate_dps[3] = {};             ///< body rates x, y, z (tool frame)
  float weight[kAzimuthSources] = {}; ///< SLF weight of each AzimuthSource, sum 1
  float slf_azimuth_deg = 0.0f;       ///< SLF output before the SL-KF
  uint32_t flags = 0;                 ///< health:: bits
  // Extension 1: the reported 1 sigma of azimuth, inclination and gravity
  // toolface, deg, (0, 180]; 0 where the angle is not valid or has none (and
  // in the older 76-byte form).
  float sigma_azimuth_deg = 0.0f;
  float sigma_inclination_deg = 0.0f;
  float sigma_toolface_deg = 0.0f;
  bool operator==(const Telemetry&) const = default;
};
template <class Io, LayoutOf<Telemetry> M>
constexpr void layout(Io& io, M& m) {
  io.u64(m.t_us);
  io.u32(m.tick);
  io.f32(m.azimuth_deg);
  io.f32(m.inclination_deg);
  io.f32(m.gravity_toolface_deg);
  io.f32(m.magnetic_toolface_deg);
  for (auto& r : m.rate_dps) io.f32(r);
  for (auto& w : m.weight) io.f32(w);
  io.f32(m.slf_azimuth_deg);
  io.u32(m.flags);
  if (!io.extension()) return;
  io.f32(m.sigma_azimuth_deg);
  io.f32(m.sigma_inclination_deg);
  io.f32(m.sigma_toolface_deg);
}

/// Survey QC verdict for one of Gtotal, Btotal, dip.
enum class QcVerdict : uint8_t { kNotChecked = 0, kPass = 1, kFail = 2 };
constexpr QcVerdict min_wire_value(QcVerdict) { return QcVerdict::kNotChecked; }
constexpr QcVerdict max_wire_value(QcVerdict) { return QcVerdict::kFail; }

/// Survey::flags bits.
namespace survey_flags {
inline constexpr uint8_t kPositionValid = 1u << 0;  ///< north/east/tvd are meaningful
inline constexpr uint8_t kTrueAzimuth = 1u << 1;    ///< declination applied
inline constexpr uint8_t kRequested = 1u << 2;      ///< taken on a take-survey command
inline constexpr uint8_t kDlsValid = 1u << 3;       ///< dls_deg_30m is meaningful (extension 1)
inline constexpr uint8_t kAll = 0x0F;
}  // namespace survey_flags

/// One survey station (on a measured-depth event or a take-survey command).
struct Survey {
  static constexpr MessageId kId = MessageId::kSurvey;
  uint64_t t_us = 0;
  uint16_t station = 0;          ///< survey counter since boot
  float md_m = 0.0f;             ///< measured depth of the station
  float inclination_deg = 0.0f;
  float azimuth_deg = 0.0f;
  float north_m = 0.0f;          ///< well-path position; valid with kPositionValid
  float east_m = 0.0f;
  float tvd_m = 0.0f;
  float gtotal_g = 0.0f;         ///< |g| measured
  float btotal_mgauss = 0.0f;    ///< |B| measured
  float dip_deg = 0.0f;          ///< magnetic dip measured
  QcVerdict gtotal_qc = QcVerdict::kNotChecked;
  QcVerdict btotal_qc = QcVerdict::kNotChecked;
  QcVerdict dip_qc = QcVerdict::kNotChecked;
  uint8_t flags = 0;             ///< survey_flags:: bits
  // Extension 1 (not sent by probes built before it: the 50-byte form
  // parses with it 0 and kDlsValid clear).
  float dls_deg_30m = 0.0f;      ///< dogleg severity from the previous station (the probe's path); valid with kDlsValid
  bool operator==(const Survey&) const = default;
};
template <class Io, LayoutOf<Survey> M>
constexpr void layout(Io& io, M& m) {
  io.u64(m.t_us);
  io.u16(m.station);
  io.f32(m.md_m);
  io.f32(m.inclination_deg);
  io.f32(m.azimuth_deg);
  io.f32(m.north_m);
  io.f32(m.east_m);
  io.f32(m.tvd_m);
  io.f32(m.gtotal_g);
  io.f32(m.btotal_mgauss);
  io.f32(m.dip_deg);
  io.e8(m.gtotal_qc);
  io.e8(m.btotal_qc);
  io.e8(m.dip_qc);
  io.u8(m.flags);
  if (!io.extension()) return;
  io.f32(m.dls_deg_30m);
}

/// Driver state of one IMU as reported (adis16448::State order).
enum class ImuState : uint8_t {
  kIdle, kPowerOn, kResetPulse, kResetRecovery, kCheckId, kSelfTest, kConfigure, kRunning, kFailed,
};
constexpr ImuState min_wire_value(ImuState) { return ImuState::kIdle; }
constexpr ImuState max_wire_value(ImuState) { return ImuState::kFailed; }

/// Error counters of one IMU per failure class (adis16448::Counters).
struct ImuCounters {
  ImuState state = ImuState::kIdle;
  uint32_t samples_ok = 0;
  uint32_t crc_errors = 0;
  uint32_t bus_errors = 0;
  uint32_t spi_failures = 0;
  uint32_t diag_errors = 0;
  uint32_t drdy_timeouts = 0;
  uint32_t repeated_samples = 0;
  uint32_t stuck_events = 0;
  uint32_t config_mismatches = 0;
  uint32_t bringup_failures = 0;
  uint32_t reinits = 0;
  uint32_t unit_failures = 0;
  uint32_t recoveries = 0;
  bool operator==(const ImuCounters&) const = default;
};
/// The counters of ImuCounters in wire order: one list for the layout and for
/// whoever treats every counter alike (the firmware's since-reset deltas).
inline constexpr uint32_t ImuCounters::* kImuCounterFields[] = {
    &ImuCounters::samples_ok,       &ImuCounters::crc_errors,        &ImuCounters::bus_errors,
    &ImuCounters::spi_failures,     &ImuCounters::diag_errors,       &ImuCounters::drdy_timeouts,
    &ImuCounters::repeated_samples, &ImuCounters::stuck_events,      &ImuCounters::config_mismatches,
    &ImuCounters::bringup_failures, &ImuCounters::reinits,           &ImuCounters::unit_failures,
    &ImuCounters::recoveries,
};
template <class Io, LayoutOf<ImuCounters> M>
constexpr void layout(Io& io, M& m) {
  io.e8(m.state);
  for (auto counter : kImuCounterFields) io.u32(m.*counter);
}

inline constexpr size_t kBuildVersionLength = 16;  ///< NUL-padded, ≤ 15 characters

/// The calibration the loop runs with (Status extension 1).
enum class CalibrationState : uint8_t {
  kNotReported = 0,  ///< a probe built before extension 1, or no loop behind the link
  kOk = 1,           ///< the blob loaded
  kMissing = 2,      ///< no blob (erased storage): identity in use
  kCorrupt = 3,      ///< a blob that failed its checks: identity in use
};
constexpr CalibrationState min_wire_value(CalibrationState) { return CalibrationState::kNotReported; }
constexpr CalibrationState max_wire_value(CalibrationState) { return CalibrationState::kCorrupt; }
const char* to_string(CalibrationState s);  ///< "not reported", "ok", "missing", "corrupt"
/// A fit quality that was not measured (Status::calibration_fit, fusion::calib::kNoFit).
inline constexpr float kNoFitQuality = -1.0f;

/// One unit's calibration fit quality as the blob carries it (probe-calib).
struct CalibrationFit {
  float mag_residual_rms_mgauss = kNoFitQuality;  ///< RMS of |B_cal| − B_ref of the fit
  float accel_residual_rms_g = kNoFitQuality;     ///< RMS of |f_cal| − 1 g at the fit's rests
  bool operator==(const CalibrationFit&) const = default;
};

/// Health report, by default once a second.
struct Status {
  static constexpr MessageId kId = MessageId::kStatus;
  uint64_t t_us = 0;
  ImuCounters imu[kImuCount] = {};
  // Loop timing against the 4.8828 ms period (firmware::LoopTiming).
  uint32_t ticks = 0;
  uint32_t overruns = 0;
  uint32_t missed_edges = 0;
  uint32_t max_work_us = 0;
  uint32_t max_jitter_us = 0;
  // Surface link.
  uint32_t rx_frames_ok = 0;
  uint32_t rx_bad_frames = 0;    ///< RxCounters::bad_frames()
  uint32_t rx_seq_gaps = 0;
  uint32_t tx_frames_dropped = 0;
  uint32_t commands_nacked = 0;
  float temp_c[kImuCount] = {};
  char build_version[kBuildVersionLength] = {};
  // Extension 1 (not sent by probes built before it: the 178-byte form
  // parses with calibration_state kNotReported): the calibration's identity.
  CalibrationState calibration_state = CalibrationState::kNotReported;
  uint8_t calibration_reason = 0;   ///< why not ok: fusion::calib::BlobStatus's code (0 ok, 1 missing, 2 truncated … 7 parameters)
  uint8_t calibration_version = 0;  ///< the blob's version, 0 unknown
  uint32_t calibration_crc32 = 0;   ///< CRC-32 of the blob's bytes (calibration-commit's), 0 missing
  CalibrationFit calibration_fit[kImuCount] = {};  ///< per unit; kNoFitQuality where not fitted (a version 1 blob)
  bool operator==(const Status&) const = default;
};
template <class Io, LayoutOf<Status> M>
constexpr void layout(Io& io, M& m) {
  io.u64(m.t_us);
  for (auto& c : m.imu) layout(io, c);
  io.u32(m.ticks);
  io.u32(m.overruns);
  io.u32(m.missed_edges);
  io.u32(m.max_work_us);
  io.u32(m.max_jitter_us);
  io.u32(m.rx_frames_ok);
  io.u32(m.rx_bad_frames);
  io.u32(m.rx_seq_gaps);
  io.u32(m.tx_frames_dropped);
  io.u32(m.commands_nacked);
  for (auto& t : m.temp_c) io.f32(t);
  io.text(m.build_version);
  if (!io.extension()) return;
  io.e8(m.calibration_state);
  io.u8(m.calibration_reason);
  io.u8(m.calibration_version);
  io.u32(m.calibration_crc32);
  for (auto& f : m.calibration_fit) {
    io.f32(f.mag_residual_rms_mgauss);
    io.f32(f.accel_residual_rms_g);
  }
}

enum class EventKind : uint8_t {
  kBoot = 1,
  kUnitUp = 2,
  kUnitFailed = 3,
  kUnitRecovered = 4,
  kUnitReinit = 5,
  kCalibrationMissing = 6,
  kCalibrationStarted = 7,
  kCalibrationDone = 8,
  kCalibrationAborted = 9,
  kSingleImu = 10,        ///< degraded to one unit
  kDualImu = 11,          ///< both units running again
  kMagDisturbance = 12,
  kConfigChanged = 13,
  kCountersReset = 14,
  kTxOverflow = 15,       ///< TX queue dropped frames
};
constexpr EventKind min_wire_value(EventKind) { return EventKind::kBoot; }
constexpr EventKind max_wire_value(EventKind) { return EventKind::kTxOverflow; }
const char* to_string(EventKind k);

inline constexpr size_t kEventTextLength = 24;  ///< NUL-padded, ≤ 23 characters

struct Event {
  static constexpr MessageId kId = MessageId::kEvent;
  uint64_t t_us = 0;
  EventKind kind = EventKind::kBoot;
  uint8_t unit = kNoUnit;       ///< 0 = IMU A, 1 = IMU B, kNoUnit
  uint16_t code = 0;            ///< kind-specific detail (e.g. config key)
  char text[kEventTextLength] = {};
  bool operator==(const Event&) const = default;
};
template <class Io, LayoutOf<Event> M>
constexpr void layout(Io& io, M& m) {
  io.u64(m.t_us);
  io.e8(m.kind);
  io.u8(m.unit);
  io.u16(m.code);
  io.text(m.text);
}

/// A command was applied. `key`/`value`: the configuration key and the value
/// now in effect for read/write-config (and set-d, set-decimation...: the key
/// they changed); protocol version for ping; 0 otherwise.
struct Ack {
  static constexpr MessageId kId = MessageId::kAck;
  uint16_t command_seq = 0;     ///< frame sequence of the command acked
  uint8_t command_id = 0;       ///< MessageId of the command
  uint8_t key = 0;
  float value = 0.0f;
  bool operator==(const Ack&) const = default;
};
template <class Io, LayoutOf<Ack> M>
constexpr void layout(Io& io, M& m) {
  io.u16(m.command_seq);
  io.u8(m.command_id);
  io.u8(m.key);
  io.f32(m.value);
}

/// Why a command was refused (README.md "Nack reasons"). The first group is
/// found by parse_command(); the second by whoever applies the command.
enum class NackReason : uint8_t {
  kNone = 0,            ///< not a nack (never sent)
  kUnknownCommand = 1,  ///< id is not a command (or is an up-link id)
  kBadLength = 2,       ///< payload size differs from the command's layout
  kNotFinite = 3,       ///< a float field is NaN or ±Inf
  kOutOfRange = 4,      ///< a field is outside its documented range
  kUnknownKey = 5,      ///< configuration key not defined
  kReadOnlyKey = 6,     ///< write to a read-only key
  kNotInteger = 7,      ///< an integer key written with a fractional value
  kBadValue = 8,        ///< enumerated value not allowed (calibration kind, baud...)
  // Found when applying:
  kBusy = 9,            ///< cannot now (a capture or survey is running)
  kWrongState = 10,     ///< nothing to stop / not available in this mode
};
constexpr NackReason min_wire_value(NackReason) { return NackReason::kUnknownCommand; }
constexpr NackReason max_wire_value(NackReason) { return NackReason::kWrongState; }
const char* to_string(NackReason r);

struct Nack {
  static constexpr MessageId kId = MessageId::kNack;
  uint16_t command_seq = 0;
  uint8_t command_id = 0;
  NackReason reason = NackReason::kUnknownCommand;
  uint8_t detail = 0;  ///< byte offset of the offending field, or the config key
  bool operator==(const Nack&) const = default;
};
template <class Io, LayoutOf<Nack> M>
constexpr void layout(Io& io, M& m) {
  io.u16(m.command_seq);
  io.u8(m.command_id);
  io.e8(m.reason);
  io.u8(m.detail);
}

// Payload sizes: pinned here and in README.md.
static_assert(base_wire_size<Telemetry>() == 76 && wire_size<Telemetry>() == 88);
static_assert(wire_size<Survey>() == 54 && base_wire_size<Survey>() == 50);
static_assert(base_wire_size<Status>() == 8 + 2 * 53 + 10 * 4 + 8 + 16);
static_assert(base_wire_size<Status>() == 178 && wire_size<Status>() == 178 + 3 + 4 + 16);
static_assert(wire_size<Event>() == 36);
static_assert(wire_size<Ack>() == 8);
static_assert(wire_size<Nack>() == 5);
static_assert(wire_size<Status>() <= kMaxPayload);

/// Copy a C string into a fixed text field (truncated, NUL-padded).
template <size_t N>
void set_text(char (&dst)[N], const char* src) {
  size_t i = 0;
  for (; src != nullptr && i + 1 < N && src[i] != '\0'; ++i) dst[i] = src[i];
  for (; i < N; ++i) dst[i] = '\0';
}

/// Serialise `m` and frame it with the sender's next sequence number.
template <class M>
EncodeResult encode_message(FrameSender& sender, const M& m, uint8_t* out, size_t cap) {
  uint8_t payload[kMaxPayload];
  const size_t n = serialise(m, payload, sizeof payload);
  if (n == 0 && wire_size<M>() != 0) return {0, EncodeError::kBadPayload};
  return sender.encode(static_cast<uint8_t>(M::kId), payload, n, out, cap);
}

/// Parse a received frame as message M (id and payload checked).
template <class M>
bool parse_message(const FrameView& f, M& m) {
  if (f.message_id != static_cast<uint8_t>(M::kId)) return false;
  return parse(f.payload, f.length, m) == WireError::kNone;
}

}  // namespace comms
