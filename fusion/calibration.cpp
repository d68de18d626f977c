// Per-unit calibration: apply, sanity limits, blob (thesis §3.3; header).
#include "fusion/calibration.hpp"

#include <cmath>

#include "mathf/little_endian.hpp"

namespace fusion::calib {

namespace {

bool finite3(const Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

float clamp_input(float v) {
  if (v > kApplyInputLimit) return kApplyInputLimit;
  if (v < -kApplyInputLimit) return -kApplyInputLimit;
  return v;
}

/// out = M (raw - offset); false (out zero) if raw is not finite.
bool correct(const Mat3& M, const Vec3& offset, const Vec3& raw, Vec3& out) {
  if (!finite3(raw)) {
    out = {0.0f, 0.0f, 0.0f};
    return false;
  }
  Vec3 d;
  for (size_t i = 0; i < 3; ++i) d[i] = clamp_input(raw[i]) - offset[i];
  for (size_t r = 0; r < 3; ++r) out[r] = M[r][0] * d[0] + M[r][1] * d[1] + M[r][2] * d[2];
  return true;
}

/// Sylvester's criterion: the symmetric A is positive definite iff its
/// leading principal minors are all positive.
bool positive_definite(const Mat3& A) {
  const float m1 = A[0][0];
  const float m2 = A[0][0] * A[1][1] - A[0][1] * A[1][0];
  const float m3 = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                   A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                   A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
  return m1 > 0.0f && m2 > 0.0f && m3 > 0.0f;
}

/// Reason the matrix is unusable, or nullptr. Singular values σ of M lie in
/// [lo, hi] iff MᵀM − lo² I and hi² I − MᵀM are both positive semidefinite;
/// the (strict) definite test rejects the boundary, which is harmless.
const char* check_matrix(const Mat3& M, const char* not_finite, const char* flip, const char* scale) {
  for (const auto& row : M) {
    if (!finite3(row)) return not_finite;
  }
  Mat3 sym;
  for (size_t r = 0; r < 3; ++r) {
    for (size_t c = 0; c < 3; ++c) sym[r][c] = 0.5f * (M[r][c] + M[c][r]);
  }
  if (!positive_definite(sym)) return flip;
  Mat3 lower, upper;
  for (size_t r = 0; r < 3; ++r) {
    for (size_t c = 0; c < 3; ++c) {
      const float g = M[0][r] * M[0][c] + M[1][r] * M[1][c] + M[2][r] * M[2][c];  // (MᵀM)_rc
      const float id = r == c ? 1.0f : 0.0f;
      lower[r][c] = g - kMinSingularValue * kMinSingularValue * id;
      upper[r][c] = kMaxSingularValue * kMaxSingularValue * id - g;
    }
  }
  if (!positive_definite(lower) || !positive_definite(upper)) return scale;
  return nullptr;
}

const char* check_offset(const Vec3& v, float limit, const char* not_finite, const char* too_big) {
  if (!finite3(v)) return not_finite;
  for (float x : v) {
    if (std::fabs(x) > limit) return too_big;
  }
  return nullptr;
}

// ---- little-endian bytes ---------------------------------------------------
using namespace mathf::le;  // the formats' little-endian fields

/// The 36 floats of one unit in blob order, through one visitor for both ways.
template <class U, class F>
void visit_unit(U& u, F&& f) {
  for (size_t i = 0; i < 3; ++i) f(u.gyro.bias_dps[i]);
  for (size_t r = 0; r < 3; ++r) {
    for (size_t c = 0; c < 3; ++c) f(u.gyro.scale_misalignment[r][c]);
  }
  for (size_t i = 0; i < 3; ++i) f(u.accel.bias_g[i]);
  for (size_t r = 0; r < 3; ++r) {
    for (size_t c = 0; c < 3; ++c) f(u.accel.scale_misalignment[r][c]);
  }
  for (size_t i = 0; i < 3; ++i) f(u.mag.hard_iron_mgauss[i]);
  for (size_t r = 0; r < 3; ++r) {
    for (size_t c = 0; c < 3; ++c) f(u.mag.soft_iron[r][c]);
  }
}

bool all_bytes(std::span<const uint8_t> b, uint8_t v) {
  for (uint8_t x : b) {
    if (x != v) return false;
  }
  return true;
}

}  // namespace

uint8_t apply(const UnitCalibration& cal, const ImuVectors& raw, ImuVectors& out) {
  uint8_t flags = 0;
  if (!correct(cal.gyro.scale_misalignment, cal.gyro.bias_dps, raw.gyro_dps, out.gyro_dps)) flags |= kApplyGyroInvalid;
  if (!correct(cal.accel.scale_misalignment, cal.accel.bias_g, raw.accel_g, out.accel_g)) flags |= kApplyAccelInvalid;
  if (!correct(cal.mag.soft_iron, cal.mag.hard_iron_mgauss, raw.mag_mgauss, out.mag_mgauss)) flags |= kApplyMagInvalid;
  return flags;
}

const char* check_axis_map(const AxisMap& m) {
  unsigned seen = 0;
  for (size_t k = 0; k < 3; ++k) {
    if (m.axis[k] > 2 || (m.sign[k] != 1 && m.sign[k] != -1)) return "axis map: axis or sign out of range";
    seen |= 1u << m.axis[k];
  }
  if (seen != 7u) return "axis map: a sensor axis is used twice";
  // det P = sign0·sign1·sign2 · (parity of the permutation): +1 is right-handed.
  const int parity = (m.axis[0] == 0 || m.axis[1] == 1 || m.axis[2] == 2) && !(m.axis == std::array<uint8_t, 3>{0, 1, 2})
                         ? -1
                         : 1;
  if (m.sign[0] * m.sign[1] * m.sign[2] * parity != 1) return "axis map: left-handed (a mirror, not a mounting)";
  return nullptr;
}

UnitCalibration in_tool_axes(const UnitCalibration& cal, const AxisMap& m) {
  auto turn = [&m](const Mat3& c) {
    Mat3 r{};
    for (size_t k = 0; k < 3; ++k) {
      for (size_t j = 0; j < 3; ++j) r[k][j] = static_cast<float>(m.sign[k]) * c[m.axis[k]][j];
    }
    return r;
  };
  UnitCalibration out = cal;
  out.gyro.scale_misalignment = turn(cal.gyro.scale_misalignment);
  out.accel.scale_misalignment = turn(cal.accel.scale_misalignment);
  out.mag.soft_iron = turn(cal.mag.soft_iron);
  return out;
}

const char* check_parameters(const UnitCalibration& cal) {
  if (const char* e = check_offset(cal.gyro.bias_dps, kMaxGyroBias_dps, "gyro: bias not finite",
                                   "gyro: bias beyond 50 deg/s")) {
    return e;
  }
  if (const char* e = check_matrix(cal.gyro.scale_misalignment, "gyro: matrix not finite",
                                   "gyro: matrix flips or turns an axis (symmetric part not positive definite)",
                                   "gyro: matrix scale outside 0.5..2")) {
    return e;
  }
  if (const char* e = check_offset(cal.accel.bias_g, kMaxAccelBias_g, "accel: bias not finite",
                                   "accel: bias beyond 0.5 g")) {
    return e;
  }
  if (const char* e = check_matrix(cal.accel.scale_misalignment, "accel: matrix not finite",
                                   "accel: matrix flips or turns an axis (symmetric part not positive definite)",
                                   "accel: matrix scale outside 0.5..2")) {
    return e;
  }
  if (const char* e = check_offset(cal.mag.hard_iron_mgauss, kMaxHardIron_mgauss, "mag: hard iron not finite",
                                   "mag: hard iron beyond 1900 mgauss")) {
    return e;
  }
  return check_matrix(cal.mag.soft_iron, "mag: soft iron not finite",
                      "mag: soft iron not positive definite", "mag: soft iron scale outside 0.5..2");
}

namespace {
bool fit_ok(float v, float limit) { return v == kNoFit || (std::isfinite(v) && v >= 0.0f && v <= limit); }
}  // namespace

const char* check_parameters(const CalibrationSet& set) {
  if ((set.calibrated_units & ~0x3u) != 0) return "unit mask has bits other than A and B";
  for (const FitQuality& f : set.fit) {
    if (!fit_ok(f.mag_residual_rms_mgauss, kMaxMagResidual_mgauss) ||
        !fit_ok(f.accel_residual_rms_g, kMaxAccelResidual_g)) {
      return "fit quality not -1 (not fitted) nor within 0..2000 mgauss / 0..2 g";
    }
  }
  if (static_cast<uint8_t>(set.method) > static_cast<uint8_t>(MagMethod::kEllipsoid)) return "unknown method";
  if (!std::isfinite(set.reference_field_mgauss) || set.reference_field_mgauss < kMinReferenceField_mgauss ||
      set.reference_field_mgauss > kMaxReferenceField_mgauss) {
    return "reference field outside 100..2000 mgauss";
  }
  for (const UnitCalibration& u : set.unit) {
    if (const char* e = check_parameters(u)) return e;
  }
  return nullptr;
}

const char* to_string(BlobStatus s) {
  switch (s) {
    case BlobStatus::kOk: return "ok";
    case BlobStatus::kMissing: return "missing (erased or empty)";
    case BlobStatus::kTruncated: return "truncated";
    case BlobStatus::kBadMagic: return "bad magic (not a calibration blob)";
    case BlobStatus::kWrongVersion: return "wrong version";
    case BlobStatus::kBadLength: return "bad length field";
    case BlobStatus::kBadCrc: return "CRC mismatch";
    case BlobStatus::kBadParameters: return "parameters out of limits";
    case BlobStatus::kBufferTooSmall: return "buffer too small";
  }
  return "unknown";
}

uint8_t status_flags(BlobStatus s) {
  if (s == BlobStatus::kOk) return 0;
  if (s == BlobStatus::kMissing) return kCalibrationMissing;
  return kCalibrationCorrupt;
}

uint32_t crc32(std::span<const uint8_t> data, uint32_t previous) {
  // Nibble table (16 words of flash) for the reflected polynomial 0xEDB88320.
  static constexpr uint32_t kTable[16] = {
      0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u, 0x4DB26158u, 0x5005713Cu,
      0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu, 0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu};
  uint32_t crc = previous ^ 0xFFFFFFFFu;
  for (uint8_t b : data) {
    crc ^= b;
    crc = (crc >> 4) ^ kTable[crc & 0x0Fu];
    crc = (crc >> 4) ^ kTable[crc & 0x0Fu];
  }
  return crc ^ 0xFFFFFFFFu;
}

BlobStatus serialize(const CalibrationSet& set, std::span<uint8_t> out) {
  if (out.size() < kBlobSize) return BlobStatus::kBufferTooSmall;
  if (check_parameters(set) != nullptr) return BlobStatus::kBadParameters;
  uint8_t* p = out.data();
  for (size_t i = 0; i < 4; ++i) p[i] = kBlobMagic[i];
  put_u16(p + 4, kBlobVersion);
  put_u16(p + 6, static_cast<uint16_t>(kBlobSize));
  p[8] = set.calibrated_units;
  p[9] = static_cast<uint8_t>(set.method);
  put_u16(p + 10, 0);
  put_f32(p + 12, set.reference_field_mgauss);
  size_t off = kHeaderSize;
  for (const UnitCalibration& u : set.unit) {
    visit_unit(u, [&](const float& v) {
      put_f32(p + off, v);
      off += 4;
    });
  }
  for (const FitQuality& f : set.fit) {
    put_f32(p + off, f.mag_residual_rms_mgauss);
    put_f32(p + off + 4, f.accel_residual_rms_g);
    off += 8;
  }
  put_u32(p + kCrcOffset, crc32(std::span<const uint8_t>(p, kCrcOffset)));
  return BlobStatus::kOk;
}

namespace {
/// The length version `v` has, 0 for a version this firmware does not read.
size_t length_of_version(uint16_t v) {
  if (v == kBlobVersion) return kBlobSize;
  if (v == kBlobVersion1) return kBlobSizeV1;
  return 0;
}
}  // namespace

size_t blob_length(std::span<const uint8_t> bytes) {
  if (bytes.size() < 8) return 0;
  const uint8_t* p = bytes.data();
  for (size_t i = 0; i < 4; ++i) {
    if (p[i] != kBlobMagic[i]) return 0;
  }
  const size_t len = length_of_version(get_u16(p + 4));
  return len != 0 && get_u16(p + 6) == len ? len : 0;
}

BlobStatus parse(std::span<const uint8_t> bytes, CalibrationSet& out) {
  out = CalibrationSet::identity();
  const size_t n = bytes.size();
  const std::span<const uint8_t> head = bytes.first(n < kMaxBlobSize ? n : kMaxBlobSize);
  if (n == 0 || all_bytes(head, 0xFFu) || all_bytes(head, 0x00u)) return BlobStatus::kMissing;
  const uint8_t* p = bytes.data();
  for (size_t i = 0; i < 4 && i < n; ++i) {
    if (p[i] != kBlobMagic[i]) return BlobStatus::kBadMagic;
  }
  if (n < 8) return BlobStatus::kTruncated;
  const uint16_t version = get_u16(p + 4);
  const size_t len = length_of_version(version);
  if (len == 0) return BlobStatus::kWrongVersion;
  if (get_u16(p + 6) != len) return BlobStatus::kBadLength;
  if (n < len) return BlobStatus::kTruncated;
  const size_t crc_at = len - 4;
  if (crc32(bytes.first(crc_at)) != get_u32(p + crc_at)) return BlobStatus::kBadCrc;
  CalibrationSet s;
  s.calibrated_units = p[8];
  s.method = static_cast<MagMethod>(p[9]);
  if (get_u16(p + 10) != 0) return BlobStatus::kBadParameters;
  s.reference_field_mgauss = get_f32(p + 12);
  size_t off = kHeaderSize;
  for (UnitCalibration& u : s.unit) {
    visit_unit(u, [&](float& v) {
      v = get_f32(p + off);
      off += 4;
    });
  }
  if (version == kBlobVersion) {
    for (FitQuality& f : s.fit) {
      f.mag_residual_rms_mgauss = get_f32(p + off);
      f.accel_residual_rms_g = get_f32(p + off + 4);
      off += 8;
    }
  }
  if (check_parameters(s) != nullptr) return BlobStatus::kBadParameters;
  out = s;
  return BlobStatus::kOk;
}

LoadedCalibration load(std::span<const uint8_t> bytes) {
  LoadedCalibration r;
  r.status = parse(bytes, r.set);
  r.flags = status_flags(r.status);
  if (r.status != BlobStatus::kMissing) {
    const size_t len = blob_length(bytes);
    const size_t n = len != 0 && len <= bytes.size() ? len : (bytes.size() < kMaxBlobSize ? bytes.size() : kMaxBlobSize);
    r.crc32 = crc32(bytes.first(n));
    if (len != 0) r.version = get_u16(bytes.data() + 4);
  }
  return r;
}

}  // namespace fusion::calib
