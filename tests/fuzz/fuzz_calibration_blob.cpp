// libFuzzer target: the calibration blob (fusion/calibration.cpp), what the
// probe loads from its storage at start and what a link command writes.
// Input: byte 0 picks the mode (mod 2), the rest is
//   - 0: the blob bytes, raw (any length, any content);
//   - 1: a valid blob from the simulated-probe-like parameters the bytes
//     perturb (floats taken from the input), re-sealed with its CRC, so the
//     parameter checks (biases, matrix singular values, the mask) are
//     reached past the CRC, which random bytes alone never pass.
// Checks, and traps when one breaks:
//  1. no crash under ASan/UBSan; parse() and load() agree on the status;
//  2. on anything but kOk the set is the identity;
//  3. a blob that parses passes check_parameters(), serializes back to the
//     same 324 bytes (a version 1 blob: to a version 2 blob of the same
//     set), and calibrates any finite sample to finite values.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "fusion/calibration.hpp"

using namespace fusion::calib;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

bool same(const CalibrationSet& a, const CalibrationSet& b) {
  uint8_t x[kBlobSize], y[kBlobSize];
  CalibrationSet aa = a, bb = b;
  if (serialize(aa, x) != BlobStatus::kOk || serialize(bb, y) != BlobStatus::kOk) return false;
  return std::memcmp(x, y, kBlobSize) == 0;
}

void exercise(std::span<const uint8_t> bytes) {
  CalibrationSet set;
  const BlobStatus st = parse(bytes, set);
  const LoadedCalibration loaded = load(bytes);
  check(loaded.status == st);
  check(loaded.flags == status_flags(st));
  if (st != BlobStatus::kOk) {
    check(same(set, CalibrationSet::identity()));
    return;
  }
  check(check_parameters(set) == nullptr);
  uint8_t again[kBlobSize];
  check(serialize(set, again) == BlobStatus::kOk);
  if (loaded.version == kBlobVersion) {
    check(std::memcmp(again, bytes.data(), kBlobSize) == 0);
  } else {
    CalibrationSet back;
    check(loaded.version == kBlobVersion1 && parse(again, back) == BlobStatus::kOk && same(back, set));
  }
  const ImuVectors raw{{12.5f, -900.0f, 0.1f}, {0.98f, -17.0f, 3.0f}, {400.0f, -1800.0f, 20.0f}};
  for (const UnitCalibration& u : set.unit) {
    ImuVectors out;
    check(apply(u, raw, out) == 0);
    for (int k = 0; k < 3; ++k) {
      check(std::isfinite(out.gyro_dps[k]) && std::isfinite(out.accel_g[k]) && std::isfinite(out.mag_mgauss[k]));
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t mode = data[0] % 2;
  const uint8_t* in = data + 1;
  const size_t n = size - 1;
  if (mode == 0) {
    exercise(std::span<const uint8_t>(in, n));
    return 0;
  }
  // A plausible set, perturbed by floats from the input, sealed.
  CalibrationSet set;
  set.calibrated_units = 3;
  set.method = MagMethod::kEllipsoid;
  float* fields[] = {&set.unit[0].gyro.bias_dps[0], &set.unit[0].accel.bias_g[1], &set.unit[0].mag.hard_iron_mgauss[2],
                     &set.unit[1].gyro.scale_misalignment[0][1], &set.unit[1].accel.scale_misalignment[2][2],
                     &set.unit[1].mag.soft_iron[1][0], &set.reference_field_mgauss,
                     &set.fit[0].mag_residual_rms_mgauss, &set.fit[1].accel_residual_rms_g};
  for (size_t i = 0; i < sizeof fields / sizeof fields[0] && (i + 1) * 4 <= n; ++i) {
    float v;
    std::memcpy(&v, in + 4 * i, 4);
    *fields[i] += v;
  }
  uint8_t blob[kBlobSize + 8] = {};
  if (serialize(set, std::span<uint8_t>(blob, kBlobSize)) != BlobStatus::kOk) return 0;  // refused parameters
  // Trailing storage bytes after the blob are ignored by parse().
  exercise(std::span<const uint8_t>(blob, sizeof blob));
  return 0;
}
