#pragma once
// Per-unit sensor calibration and its non-volatile blob (thesis §3.3).
//
// Probe path: float, fixed size, no heap, no exceptions, never NaN/Inf.
// `probe-calib` (tools/probe-calib, host) computes the parameters; the
// firmware reads up to kMaxBlobSize bytes from hal::NvStorage, calls load()
// and reports its status, flags and identity (CRC-32, fit quality); apply()
// runs on every sample.
//
// Error models (sensor axes, DESIGN.md §4 units):
//   gyro   raw = M_g ω + b_g                      (deg/s)
//   accel  raw = M_a f + b_a                      (g)
//   mag    raw = S B + h      eq 3.3.6 with the full 3×3 soft iron S of
//                             eq 3.3.4 and the hard iron h of eq 3.3.2 (mgauss)
// The calibration stores the inverse maps, so apply() needs no inversion:
//   ω = C_g (raw − b_g),  f = C_a (raw − b_a),  B = W (raw − h),  W = S⁻¹.
// (W is what eq 3.3.12–3.3.14 compute on the diagonal: a correction factor
// that multiplies; eq 3.3.6 divides by S_ii. W_ii = 1/S_ii.)
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace fusion::calib {

using Vec3 = std::array<float, 3>;
/// Row-major 3×3: m[row][col].
using Mat3 = std::array<std::array<float, 3>, 3>;

constexpr Mat3 kIdentity3{{{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}}};

struct GyroCalibration {
  Vec3 bias_dps{};                     ///< b_g, subtracted first
  Mat3 scale_misalignment = kIdentity3;  ///< C_g = M_g⁻¹
};
struct AccelCalibration {
  Vec3 bias_g{};
  Mat3 scale_misalignment = kIdentity3;  ///< C_a = M_a⁻¹
};
struct MagCalibration {
  Vec3 hard_iron_mgauss{};             ///< h (eq 3.3.2)
  Mat3 soft_iron = kIdentity3;         ///< W = S⁻¹ (eq 3.3.4 inverted)
};

struct UnitCalibration {
  GyroCalibration gyro;
  AccelCalibration accel;
  MagCalibration mag;
  static constexpr UnitCalibration identity() { return UnitCalibration{}; }
};

/// One unit's three triads, raw in or calibrated out.
struct ImuVectors {
  Vec3 gyro_dps{};
  Vec3 accel_g{};
  Vec3 mag_mgauss{};
};

/// Bits returned by apply(): the triad had a non-finite input and its output
/// is zero (never NaN).
enum ApplyFlag : uint8_t {
  kApplyGyroInvalid = 1u << 0,
  kApplyAccelInvalid = 1u << 1,
  kApplyMagInvalid = 1u << 2,
};

/// Inputs are clamped to ±kApplyInputLimit first (far beyond the ADIS16448's
/// ±1000 deg/s, ±18 g, ±1900 mgauss), so any finite input gives a finite
/// output with parameters that passed check_parameters().
constexpr float kApplyInputLimit = 1.0e6f;

/// Calibrated = matrix · (raw − offset) per triad. Returns ApplyFlag bits.
uint8_t apply(const UnitCalibration& cal, const ImuVectors& raw, ImuVectors& out);

/// One unit's mounting (DESIGN.md §4): the tool frame's axes as signed sensor
/// axes, tool[k] = sign[k] · sensor[axis[k]]. A proper rotation: each sensor
/// axis once, right-handed (24 maps); identity by default.
struct AxisMap {
  std::array<uint8_t, 3> axis{0, 1, 2};  ///< 0 = x, 1 = y, 2 = z
  std::array<int8_t, 3> sign{1, 1, 1};   ///< +1 or −1
  bool operator==(const AxisMap&) const = default;
};
/// nullptr when `m` is a proper rotation, else a fixed reason.
const char* check_axis_map(const AxisMap& m);
/// `cal` with its output in the tool frame: each triad's matrix becomes P·C
/// (the offsets stay in sensor axes, where they are subtracted), so apply()
/// gives tool-frame vectors at no cost per sample. `m` must pass check_axis_map.
UnitCalibration in_tool_axes(const UnitCalibration& cal, const AxisMap& m);

/// Which method produced the magnetometer calibration (stored in the blob).
enum class MagMethod : uint8_t {
  kNone = 0,       ///< identity
  kHorizontal2d,   ///< §3.3.2 2D horizontal calibration (eq 3.3.7)
  kMinMax,         ///< §3.3.2 3D min/max (eq 3.3.8–3.3.17)
  kEllipsoid,      ///< least-squares ellipsoid fit
};

/// A fit quality that was not measured: the unit or triad was not fitted,
/// or the blob is version 1, which has no fit quality.
constexpr float kNoFit = -1.0f;
constexpr float kMaxMagResidual_mgauss = 2000.0f;  ///< fit quality limits (check_parameters)
constexpr float kMaxAccelResidual_g = 2.0f;

/// How well one unit's fit matched the data it was fitted to (probe-calib).
struct FitQuality {
  float mag_residual_rms_mgauss = kNoFit;  ///< RMS of |B_cal| - B_ref over the samples fitted
  float accel_residual_rms_g = kNoFit;     ///< RMS of |f_cal| - 1 g over the rest means
  bool operator==(const FitQuality&) const = default;
};

/// Both units' calibration, as stored.
struct CalibrationSet {
  std::array<UnitCalibration, 2> unit{};  ///< 0 = IMU A, 1 = IMU B
  uint8_t calibrated_units = 0;           ///< bit 0: A, bit 1: B (others are identity)
  MagMethod method = MagMethod::kNone;
  float reference_field_mgauss = 561.25f; ///< |B| the soft iron was scaled to (DESIGN §4)
  std::array<FitQuality, 2> fit{};        ///< per unit; kNoFit from a version 1 blob
  static constexpr CalibrationSet identity() { return CalibrationSet{}; }
};

// ---- sanity limits (check_parameters) --------------------------------------
constexpr float kMaxGyroBias_dps = 50.0f;
constexpr float kMaxAccelBias_g = 0.5f;
constexpr float kMaxHardIron_mgauss = 1900.0f;  ///< the magnetometer's range
constexpr float kMinSingularValue = 0.5f;       ///< scale factors within 0.5..2
constexpr float kMaxSingularValue = 2.0f;
constexpr float kMinReferenceField_mgauss = 100.0f;
constexpr float kMaxReferenceField_mgauss = 2000.0f;

/// nullptr if the unit's parameters are usable, else a fixed reason
/// ("accel: matrix scale outside 0.5..2"). Every value finite; biases within
/// the limits above; each matrix with singular values in [0.5, 2] and a
/// positive-definite symmetric part (no axis flip, no turn beyond 90°).
const char* check_parameters(const UnitCalibration& cal);
/// The same for a whole set (units, mask, method, reference field, fit
/// quality: kNoFit or finite in [0, kMaxMagResidual_mgauss] / [0, kMaxAccelResidual_g]).
const char* check_parameters(const CalibrationSet& set);

// ---- blob ------------------------------------------------------------------
// Little-endian, explicit byte layout (fusion/README.md "Calibration"),
// version 2 (what serialize() writes):
//   0   4  magic "PCAL"
//   4   2  version (kBlobVersion)
//   6   2  length of the whole blob (kBlobSize)
//   8   1  calibrated_units mask
//   9   1  MagMethod
//  10   2  reserved, 0
//  12   4  reference_field_mgauss (IEEE-754 float)
//  16 144  unit A: gyro bias[3], gyro C[9] (row-major), accel bias[3],
//          accel C[9], mag hard iron[3], mag W[9]: 36 floats
// 160 144  unit B, same
// 304  16  fit quality: unit A mag residual RMS (mgauss), accel residual RMS
//          (g), then unit B's; kNoFit (-1) where not fitted
// 320   4  CRC-32 (IEEE 802.3, reflected 0xEDB88320, init and final xor
//          0xFFFFFFFF) of bytes [0, 320)
// Version 1 (still read) is the same without the fit quality: 308 bytes,
// its CRC-32 at 304 over [0, 304); it loads with kNoFit for every unit.
constexpr uint16_t kBlobVersion = 2;
constexpr uint16_t kBlobVersion1 = 1;
constexpr size_t kFloatsPerUnit = 36;
constexpr size_t kHeaderSize = 16;
constexpr size_t kUnitSize = kFloatsPerUnit * 4;
constexpr size_t kFitOffset = kHeaderSize + 2 * kUnitSize;
constexpr size_t kFitSize = 2 * 2 * 4;
constexpr size_t kCrcOffset = kFitOffset + kFitSize;
constexpr size_t kBlobSize = kCrcOffset + 4;
constexpr size_t kCrcOffsetV1 = kFitOffset;
constexpr size_t kBlobSizeV1 = kCrcOffsetV1 + 4;
constexpr size_t kMaxBlobSize = kBlobSize;  ///< the longest version: what a reader reads
static_assert(kUnitSize == 144 && kCrcOffset == 320 && kBlobSize == 324 && kBlobSizeV1 == 308,
              "blob layout changed: bump kBlobVersion");
constexpr std::array<uint8_t, 4> kBlobMagic{'P', 'C', 'A', 'L'};

/// The length of the blob `bytes` begins with, from its header: kBlobSizeV1
/// or kBlobSize when the magic, version and length field agree, else 0.
size_t blob_length(std::span<const uint8_t> bytes);

enum class BlobStatus : uint8_t {
  kOk = 0,
  kMissing,        ///< empty, or every byte erased (0xFF; 0x00 for blank EEPROM)
  kTruncated,      ///< fewer bytes than the header or its length field says
  kBadMagic,       ///< not a calibration blob
  kWrongVersion,   ///< a format this firmware does not read
  kBadLength,      ///< length field is not the length of its version
  kBadCrc,         ///< bytes changed since written
  kBadParameters,  ///< CRC fine but values non-finite or absurd (check_parameters)
  kBufferTooSmall, ///< serialize(): output shorter than kBlobSize
};

/// Flags a loaded calibration carries into health/telemetry.
enum CalibrationFlag : uint8_t {
  kCalibrationMissing = 1u << 0,  ///< no blob: identity calibration in use
  kCalibrationCorrupt = 1u << 1,  ///< blob rejected: identity calibration in use
};

const char* to_string(BlobStatus s);
/// kOk → 0, kMissing → kCalibrationMissing, any rejection → kCalibrationCorrupt.
uint8_t status_flags(BlobStatus s);

/// Writes kBlobSize bytes (version 2). kBadParameters (nothing written) if the set fails
/// check_parameters(); kBufferTooSmall if out is short.
BlobStatus serialize(const CalibrationSet& set, std::span<uint8_t> out);

/// Reads a blob; `bytes` may be longer than the blob (a whole storage page):
/// the rest is ignored. On anything but kOk, `out` is the identity set.
BlobStatus parse(std::span<const uint8_t> bytes, CalibrationSet& out);

/// Result of loading, ready for the firmware's health report.
struct LoadedCalibration {
  CalibrationSet set;
  BlobStatus status = BlobStatus::kMissing;
  uint8_t flags = kCalibrationMissing;
  /// The blob's identity: CRC-32 of its bytes (the length its header gives,
  /// or every byte read when that is not known; 0 when missing), the value
  /// calibration-commit carries and probe-calib show prints.
  uint32_t crc32 = 0;
  uint16_t version = 0;  ///< the blob's version (0 when missing or unreadable)
};
LoadedCalibration load(std::span<const uint8_t> bytes);

/// CRC-32 (IEEE 802.3) of `data`; crc32("123456789") = 0xCBF43926.
/// `previous`: the CRC-32 of the bytes before `data`, to go on over data
/// read in pieces (crc32(b, crc32(a)) = crc32(a then b)).
uint32_t crc32(std::span<const uint8_t> data, uint32_t previous = 0);

}  // namespace fusion::calib
