#pragma once
// Commands (surface → probe): payload layouts, the configuration keys, and the
// parser. Parsing and applying are separate steps:
//
//   ParseResult r = parse_command(frame);         // validates every field
//   if (!r.ok()) send(r.nack);                    // nothing was changed
//   else         firmware applies r.command, then acks (or nacks kBusy...)
//
// parse_command() reads only the frame; it has no access to any state, so a
// malformed or out-of-range command cannot change anything. Ranges are in
// README.md and in the constants below.
#include <cstddef>
#include <cstdint>

#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "comms/wire.hpp"

namespace comms {

// ---- Ranges (inclusive unless stated) -------------------------------------
inline constexpr float kMdMinM = 0.0f;
inline constexpr float kMdMaxM = 20000.0f;
inline constexpr float kDMaxM = 10.0f;          ///< D in (0, 10] m
inline constexpr float kRhoMaxM = 100.0f;       ///< rho_A in [0, 100] m, rho_B in (0, 100] m
inline constexpr float kAxisOffsetMaxM = 0.5f;  ///< an IMU's offset from the tool axis, [-0.5, 0.5] m per axis
inline constexpr float kBTotalMinMgauss = 200.0f;  ///< Earth's field is ~220–670 mgauss
inline constexpr float kBTotalMaxMgauss = 700.0f;
inline constexpr float kDipMaxDeg = 90.0f;      ///< dip in [−90, 90]
inline constexpr float kDeclinationMaxDeg = 180.0f;  ///< declination in [−180, 180]
inline constexpr uint16_t kDecimationMin = 1;
inline constexpr uint16_t kDecimationMax = 1024;
inline constexpr uint16_t kCalibrationMaxS = 3600;  ///< capture duration 1..3600 s

// ---- Payloads -------------------------------------------------------------
struct SetMeasuredDepth {
  float md_m = 0.0f;  ///< [0, 20000] m: drill-string length from the surface
  bool operator==(const SetMeasuredDepth&) const = default;
};
struct SetD {
  float d_m = 0.0f;   ///< IMU separation, (0, 10] m
  bool operator==(const SetD&) const = default;
};
struct SetGeomagneticReference {
  float btotal_mgauss = 0.0f;     ///< [200, 700]
  float dip_deg = 0.0f;           ///< [−90, 90]
  float declination_deg = 0.0f;   ///< [−180, 180], east positive
  bool operator==(const SetGeomagneticReference&) const = default;
};
struct SetDecimation {
  uint16_t decimation = 8;  ///< telemetry every N loop ticks, 1..1024
  bool operator==(const SetDecimation&) const = default;
};
enum class CalibrationKind : uint8_t {
  kMagnetometer = 1,   ///< hard/soft iron: rotate the tool through attitudes
  kAccelerometer = 2,  ///< multi-position static
  kGyroBias = 3,       ///< static bias capture
};
constexpr CalibrationKind min_wire_value(CalibrationKind) { return CalibrationKind::kMagnetometer; }
constexpr CalibrationKind max_wire_value(CalibrationKind) { return CalibrationKind::kGyroBias; }
struct StartCalibration {
  CalibrationKind kind = CalibrationKind::kMagnetometer;
  uint16_t duration_s = 60;  ///< 1..3600
  bool operator==(const StartCalibration&) const = default;
};
/// The fusion's mounting (DESIGN.md §4): which constraints it may use.
/// set-mounting's payload and the `mounting` key's value; the same order as
/// fusion::Mounting (comms does not depend on fusion).
enum class Mounting : uint8_t {
  kRig = 0,   ///< the lab arm: no roll, the thesis's 2-DOF sources, SLF and SL-KF
  kTool = 1,  ///< a tool in a borehole: the full-attitude filters
};
constexpr Mounting min_wire_value(Mounting) { return Mounting::kRig; }
constexpr Mounting max_wire_value(Mounting) { return Mounting::kTool; }
const char* to_string(Mounting m);  ///< "rig", "tool" ("?" out of range)
struct SetMounting {
  Mounting mounting = Mounting::kTool;
  bool operator==(const SetMounting&) const = default;
};
/// A new calibration blob travels in pieces (it is longer than one frame):
/// calibration-data puts kCalibrationChunkBytes at `offset` (a multiple of
/// the piece size below kCalibrationBlobBytes; the last piece's bytes past
/// the blob are ignored), calibration-commit installs them when every piece
/// arrived and the CRC-32 of the blob's bytes (the length its header gives)
/// is `crc32`, the blob parses and the store took it. Both blob versions
/// (308 and 324 bytes) take the same seven pieces.
inline constexpr uint16_t kCalibrationChunkBytes = 48;
inline constexpr uint16_t kCalibrationBlobBytes = 324;  ///< fusion::calib::kMaxBlobSize
inline constexpr uint8_t kCalibrationChunks =
    static_cast<uint8_t>((kCalibrationBlobBytes + kCalibrationChunkBytes - 1) / kCalibrationChunkBytes);
struct CalibrationData {
  uint16_t offset = 0;
  uint8_t bytes[kCalibrationChunkBytes] = {};
  bool operator==(const CalibrationData&) const = default;
};
struct CalibrationCommit {
  uint32_t crc32 = 0;
  bool operator==(const CalibrationCommit&) const = default;
};
/// calibration-commit's nack detail (reason kWrongState or kBadValue).
enum CalibrationCommitDetail : uint8_t {
  kCommitMissingPiece = 1,  ///< kWrongState: a piece was not sent since the last commit
  kCommitCrc = 2,           ///< kBadValue: the pieces' CRC-32 is not crc32
  kCommitBlob = 3,          ///< kBadValue: the blob does not parse (magic, version, CRC, limits)
  kCommitStore = 4,         ///< kWrongState: no store, or the store failed (the old blob stays)
};

/// Configuration keys (read-config / write-config). Every value travels as a
/// float; integer keys must hold an integral value.
enum class ConfigKey : uint8_t {
  kDM = 1,                  ///< IMU separation D, (0, 10] m
  kTelemetryDecimation = 2, ///< 1..1024 (integer)
  kBTotalMgauss = 3,        ///< [200, 700]
  kDipDeg = 4,              ///< [−90, 90]
  kDeclinationDeg = 5,      ///< [−180, 180]
  kStatusPeriodS = 6,       ///< [0.1, 3600]
  kBaud = 7,                ///< 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600
  kModbusAddress = 8,       ///< 1..247 (integer)
  kStreaming = 9,           ///< 0 or 1 (integer)
  kGTotalRefG = 10,         ///< survey QC reference |g|, [0.9, 1.1]
  kGTotalTolG = 11,         ///< survey QC tolerance, (0, 0.1]
  kBTotalTolMgauss = 12,    ///< (0, 100]
  kDipTolDeg = 13,          ///< (0, 10]
  kProtocolVersion = 14,    ///< read-only: kFrameVersion
  kMounting = 15,           ///< 0 rig, 1 tool (integer): the mounting the loop runs (set-mounting)
  kRhoAM = 16,              ///< centre of rotation to IMU A, [0, 100] m (IMU B stays)
  kRhoBM = 17,              ///< centre of rotation to IMU B, (0, 100] m (IMU A stays)
  kOffsetAYM = 18,          ///< IMU A's offset from the tool axis along y_s, [-0.5, 0.5] m
  kOffsetAZM = 19,          ///< ... along z_s
  kOffsetBYM = 20,          ///< IMU B's, along y_s
  kOffsetBZM = 21,          ///< ... along z_s
};
inline constexpr uint8_t kConfigKeyCount = 21;
const char* to_string(ConfigKey k);

struct ConfigKeySpec {
  ConfigKey key;
  const char* name;     ///< "d_m", "telemetry_decimation", ...
  float min;
  float max;
  bool min_exclusive;   ///< range is (min, max]
  bool integer;
  bool read_only;
  float default_value;
};
/// The spec of `key`, or null when the key is unknown.
const ConfigKeySpec* config_key_spec(uint8_t key);
/// Validate a value for a key: kNone, or the nack reason.
NackReason validate_config_value(uint8_t key, float value);

struct ReadConfig {
  uint8_t key = 0;
  bool operator==(const ReadConfig&) const = default;
};
struct WriteConfig {
  uint8_t key = 0;
  float value = 0.0f;
  bool operator==(const WriteConfig&) const = default;
};

template <class Io, LayoutOf<SetMeasuredDepth> M>
constexpr void layout(Io& io, M& m) {
  io.f32(m.md_m);
}
template <class Io, LayoutOf<SetD> M>
constexpr void layout(Io& io, M& m) {
  io.f32(m.d_m);
}
template <class Io, LayoutOf<SetGeomagneticReference> M>
constexpr void layout(Io& io, M& m) {
  io.f32(m.btotal_mgauss);
  io.f32(m.dip_deg);
  io.f32(m.declination_deg);
}
template <class Io, LayoutOf<SetDecimation> M>
constexpr void layout(Io& io, M& m) {
  io.u16(m.decimation);
}
template <class Io, LayoutOf<StartCalibration> M>
constexpr void layout(Io& io, M& m) {
  io.e8(m.kind);
  io.u16(m.duration_s);
}
template <class Io, LayoutOf<SetMounting> M>
constexpr void layout(Io& io, M& m) {
  io.e8(m.mounting);
}
template <class Io, LayoutOf<CalibrationData> M>
constexpr void layout(Io& io, M& m) {
  io.u16(m.offset);
  for (auto& b : m.bytes) io.u8(b);
}
template <class Io, LayoutOf<CalibrationCommit> M>
constexpr void layout(Io& io, M& m) {
  io.u32(m.crc32);
}
template <class Io, LayoutOf<ReadConfig> M>
constexpr void layout(Io& io, M& m) {
  io.u8(m.key);
}
template <class Io, LayoutOf<WriteConfig> M>
constexpr void layout(Io& io, M& m) {
  io.u8(m.key);
  io.f32(m.value);
}

static_assert(wire_size<SetMeasuredDepth>() == 4);
static_assert(wire_size<SetD>() == 4);
static_assert(wire_size<SetGeomagneticReference>() == 12);
static_assert(wire_size<SetDecimation>() == 2);
static_assert(wire_size<StartCalibration>() == 3);
static_assert(wire_size<SetMounting>() == 1);
static_assert(wire_size<ReadConfig>() == 1);
static_assert(wire_size<WriteConfig>() == 5);
static_assert(wire_size<CalibrationData>() == 2 + kCalibrationChunkBytes);
static_assert(wire_size<CalibrationCommit>() == 4);

/// A validated command. Only the member matching `id` is meaningful; the
/// commands without payload (start/stop streaming, take survey, stop
/// calibration, reset counters, ping) carry none.
struct Command {
  MessageId id = MessageId::kPing;
  uint16_t seq = 0;  ///< the command frame's sequence (echoed in ack/nack)
  SetMeasuredDepth set_md{};
  SetD set_d{};
  SetGeomagneticReference set_reference{};
  SetDecimation set_decimation{};
  StartCalibration start_calibration{};
  ReadConfig read_config{};
  WriteConfig write_config{};
  SetMounting set_mounting{};
  CalibrationData calibration_data{};
  CalibrationCommit calibration_commit{};
  bool operator==(const Command&) const = default;
};

struct ParseResult {
  Command command{};  ///< valid when ok()
  Nack nack{};        ///< ready to send when !ok()
  bool ok() const { return nack.reason == NackReason::kNone; }
};

/// Validate a command frame's id and payload. Pure: touches no state.
ParseResult parse_command(uint8_t message_id, uint16_t seq, const uint8_t* payload, size_t len);
inline ParseResult parse_command(const FrameView& f) {
  return parse_command(f.message_id, f.seq, f.payload, f.length);
}

/// Payload of a command (the surface side, and tests). Returns the size
/// (0 is a valid size for payload-less commands); `ok` false when the command
/// cannot be serialised (NaN field, buffer too small).
struct CommandPayload {
  uint8_t bytes[64] = {};
  size_t size = 0;
  bool ok = false;
};
CommandPayload serialise_command(const Command& c);

/// Frame a command with the sender's next sequence number.
EncodeResult encode_command(FrameSender& sender, const Command& c, uint8_t* out, size_t cap);

/// The acknowledgement for an applied command (key/value filled for config
/// commands from what the caller now has in effect).
Ack make_ack(const Command& c, uint8_t key = 0, float value = 0.0f);
/// A nack for a command that parsed but could not be applied (kBusy...).
Nack make_nack(const Command& c, NackReason reason, uint8_t detail = 0);

/// The configurable values the link can read and write, with validated
/// writes: write() checks the same spec as parse_command() and changes
/// nothing on failure. The firmware owns one and reads its settings from it.
class ConfigStore {
 public:
  ConfigStore();
  /// Value of `key`; false when the key is unknown.
  bool read(uint8_t key, float& value) const;
  NackReason write(uint8_t key, float value);
  float get(ConfigKey key) const { return values_[static_cast<uint8_t>(key) - 1]; }

    enum class Applied : uint8_t {
    kNotConfig,  ///< not a configuration command: nothing done, the firmware acts
    kAck,        ///< applied; `ack` filled
    kNack,       ///< refused, nothing changed; `nack` filled
  };
  /// Apply a parsed configuration command (set-d, set-geomagnetic-reference,
  /// set-decimation, start/stop-streaming, set-mounting, read-config,
  /// write-config).
  /// All-or-nothing: a set-geomagnetic-reference with one bad field changes
  /// none of the three.
  Applied apply(const Command& c, Ack& ack, Nack& nack);

 private:
  float values_[kConfigKeyCount];
};

}  // namespace comms
