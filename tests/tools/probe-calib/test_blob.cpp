// fusion/calibration: apply(), sanity limits and the blob (every corruption
// class gives identity + a flag, never a crash).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "fusion/calibration.hpp"

namespace fc = fusion::calib;

namespace {

fc::CalibrationSet sample_set() {
  fc::CalibrationSet s;
  s.calibrated_units = 0x3;
  s.method = fc::MagMethod::kEllipsoid;
  s.reference_field_mgauss = 561.25f;
  for (size_t u = 0; u < 2; ++u) {
    fc::UnitCalibration& c = s.unit[u];
    const float k = u == 0 ? 1.0f : -1.0f;
    c.gyro.bias_dps = {0.11f * k, -0.07f, 0.05f};
    c.gyro.scale_misalignment = {{{1.002f, 0.0009f, -0.0004f}, {-0.0007f, 0.998f, 0.0011f}, {0.0003f, -0.0008f, 1.001f}}};
    c.accel.bias_g = {1.2e-3f, -0.8e-3f * k, 1.6e-3f};
    c.accel.scale_misalignment = {{{0.999f, 0.0002f, 0.0001f}, {0.0002f, 1.003f, -0.0003f}, {0.0001f, -0.0003f, 0.997f}}};
    c.mag.hard_iron_mgauss = {37.9665f * k, -4.004f, -6.292f};
    c.mag.soft_iron = {{{1.0f / 1.0694f, 0.004f, 0.0f}, {0.004f, 1.0f / 1.0766f, 0.0f}, {0.0f, 0.0f, 1.0f / 1.0751f}}};
  }
  return s;
}

std::vector<uint8_t> blob_of(const fc::CalibrationSet& s) {
  std::vector<uint8_t> b(fc::kBlobSize);
  EXPECT_EQ(fc::serialize(s, b), fc::BlobStatus::kOk);
  return b;
}

void fix_crc(std::vector<uint8_t>& b) {
  const uint32_t c = fc::crc32(std::span<const uint8_t>(b.data(), fc::kCrcOffset));
  for (size_t i = 0; i < 4; ++i) b[fc::kCrcOffset + i] = static_cast<uint8_t>(c >> (8 * i));
}

bool is_identity(const fc::CalibrationSet& s) {
  const fc::CalibrationSet id = fc::CalibrationSet::identity();
  return std::memcmp(&s.unit, &id.unit, sizeof s.unit) == 0 && s.calibrated_units == 0 &&
         s.method == fc::MagMethod::kNone;
}

bool same(const fc::CalibrationSet& a, const fc::CalibrationSet& b) {
  return std::memcmp(&a.unit, &b.unit, sizeof a.unit) == 0 && a.calibrated_units == b.calibrated_units &&
         a.method == b.method && a.reference_field_mgauss == b.reference_field_mgauss;
}

}  // namespace

TEST(CalibrationBlob, Crc32CheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(fc::crc32(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(s), 9)), 0xCBF43926u);
}

TEST(CalibrationBlob, RoundTripIsExact) {
  const fc::CalibrationSet s = sample_set();
  const std::vector<uint8_t> b = blob_of(s);
  EXPECT_EQ(std::memcmp(b.data(), "PCAL", 4), 0);
  EXPECT_EQ(b[4] | (b[5] << 8), fc::kBlobVersion);
  EXPECT_EQ(static_cast<size_t>(b[6] | (b[7] << 8)), fc::kBlobSize);
  fc::CalibrationSet back;
  ASSERT_EQ(fc::parse(b, back), fc::BlobStatus::kOk);
  EXPECT_TRUE(same(s, back));
  // Little-endian floats at their documented offsets: unit A's gyro bias x at 16.
  float x;
  const uint32_t bits = static_cast<uint32_t>(b[16]) | (b[17] << 8) | (b[18] << 16) | (static_cast<uint32_t>(b[19]) << 24);
  std::memcpy(&x, &bits, 4);
  EXPECT_EQ(x, 0.11f);
  // A whole storage page with the rest erased reads the same.
  std::vector<uint8_t> page(1024, 0xFF);
  std::copy(b.begin(), b.end(), page.begin());
  const fc::LoadedCalibration l = fc::load(page);
  EXPECT_EQ(l.status, fc::BlobStatus::kOk);
  EXPECT_EQ(l.flags, 0);
  EXPECT_TRUE(same(s, l.set));
}

TEST(CalibrationBlob, ErasedOrEmptyIsMissing) {
  for (size_t n : {size_t{0}, size_t{1}, fc::kBlobSize, size_t{4096}}) {
    for (uint8_t fill : {uint8_t{0xFF}, uint8_t{0x00}}) {
      std::vector<uint8_t> b(n, fill);
      const fc::LoadedCalibration l = fc::load(b);
      EXPECT_EQ(l.status, fc::BlobStatus::kMissing) << n;
      EXPECT_EQ(l.flags, fc::kCalibrationMissing);
      EXPECT_TRUE(is_identity(l.set));
    }
  }
}

TEST(CalibrationBlob, EveryBitFlipIsDetected) {
  const std::vector<uint8_t> good = blob_of(sample_set());
  size_t n = 0;
  for (size_t i = 0; i < good.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<uint8_t> b = good;
      b[i] = static_cast<uint8_t>(b[i] ^ (1u << bit));
      const fc::LoadedCalibration l = fc::load(b);
      ASSERT_NE(l.status, fc::BlobStatus::kOk) << "byte " << i << " bit " << bit;
      ASSERT_EQ(l.flags, fc::kCalibrationCorrupt) << "byte " << i;
      ASSERT_TRUE(is_identity(l.set));
      ++n;
    }
    std::vector<uint8_t> b = good;  // and the whole byte
    b[i] = static_cast<uint8_t>(~b[i]);
    ASSERT_EQ(fc::load(b).flags, fc::kCalibrationCorrupt) << "byte " << i;
  }
  EXPECT_EQ(n, 8 * fc::kBlobSize);
}

TEST(CalibrationBlob, EveryTruncationIsDetected) {
  const std::vector<uint8_t> good = blob_of(sample_set());
  for (size_t len = 0; len < good.size(); ++len) {
    const fc::LoadedCalibration l = fc::load(std::span<const uint8_t>(good.data(), len));
    if (len == 0) {
      EXPECT_EQ(l.status, fc::BlobStatus::kMissing);
    } else {
      EXPECT_EQ(l.status, fc::BlobStatus::kTruncated) << len;
      EXPECT_EQ(l.flags, fc::kCalibrationCorrupt);
    }
    EXPECT_TRUE(is_identity(l.set));
  }
  // A blob cut short and padded with erased flash: the CRC catches it.
  std::vector<uint8_t> b = good;
  std::fill(b.begin() + 100, b.end(), 0xFF);
  EXPECT_EQ(fc::load(b).status, fc::BlobStatus::kBadCrc);
}

TEST(CalibrationBlob, WrongVersionLengthMagic) {
  std::vector<uint8_t> b = blob_of(sample_set());
  b[4] = 3;
  fix_crc(b);  // a valid blob of a version this firmware does not know
  EXPECT_EQ(fc::load(b).status, fc::BlobStatus::kWrongVersion);
  EXPECT_EQ(fc::load(b).flags, fc::kCalibrationCorrupt);
  b = blob_of(sample_set());
  b[6] = static_cast<uint8_t>(b[6] + 4);
  fix_crc(b);
  EXPECT_EQ(fc::load(b).status, fc::BlobStatus::kBadLength);
  b = blob_of(sample_set());
  b[0] = 'X';
  EXPECT_EQ(fc::load(b).status, fc::BlobStatus::kBadMagic);
  EXPECT_TRUE(is_identity(fc::load(b).set));
}

TEST(CalibrationBlob, AbsurdParametersWithAGoodCrcAreCorrupt) {
  auto put = [](std::vector<uint8_t>& b, size_t off, float v) {
    uint32_t u;
    std::memcpy(&u, &v, 4);
    for (size_t i = 0; i < 4; ++i) b[off + i] = static_cast<uint8_t>(u >> (8 * i));
  };
  const size_t gyro_m = fc::kHeaderSize + 3 * 4;           // unit A gyro C[0][0]
  const size_t mag_w = fc::kHeaderSize + 27 * 4;           // unit A mag W[0][0]
  const size_t b_hard = fc::kHeaderSize + fc::kUnitSize + 24 * 4;  // unit B hard iron x
  struct Case {
    size_t off;
    float v;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (const Case c : {Case{gyro_m, nan}, Case{gyro_m, inf}, Case{gyro_m, 2.5f}, Case{gyro_m, 0.3f},
                       Case{gyro_m, -1.0f}, Case{mag_w, -0.93f}, Case{mag_w, 0.0f}, Case{b_hard, 5000.0f},
                       Case{fc::kHeaderSize, 80.0f}, Case{12, 0.0f}, Case{12, nan}}) {
    std::vector<uint8_t> b = blob_of(sample_set());
    put(b, c.off, c.v);
    fix_crc(b);
    const fc::LoadedCalibration l = fc::load(b);
    EXPECT_EQ(l.status, fc::BlobStatus::kBadParameters) << c.off << " " << c.v;
    EXPECT_EQ(l.flags, fc::kCalibrationCorrupt);
    EXPECT_TRUE(is_identity(l.set));
  }
  std::vector<uint8_t> b = blob_of(sample_set());
  b[8] = 0x7;  // unit mask bit for a third unit
  fix_crc(b);
  EXPECT_EQ(fc::load(b).status, fc::BlobStatus::kBadParameters);
  b = blob_of(sample_set());
  b[9] = 9;  // unknown method
  fix_crc(b);
  EXPECT_EQ(fc::load(b).status, fc::BlobStatus::kBadParameters);
}

TEST(CalibrationBlob, SerializeRefusesBadSetsAndShortBuffers) {
  fc::CalibrationSet s = sample_set();
  std::vector<uint8_t> small(fc::kBlobSize - 1);
  EXPECT_EQ(fc::serialize(s, small), fc::BlobStatus::kBufferTooSmall);
  // Soft iron that is not positive definite; a mirrored axis; a 3x scale.
  s.unit[1].mag.soft_iron = {{{0.0f, 1.0f, 0.0f}, {1.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 1.0f}}};
  std::vector<uint8_t> b(fc::kBlobSize, 0xAB);
  EXPECT_EQ(fc::serialize(s, b), fc::BlobStatus::kBadParameters);
  EXPECT_EQ(b[0], 0xAB);  // nothing written
  EXPECT_NE(fc::check_parameters(s.unit[1]), nullptr);
  s = sample_set();
  s.unit[0].accel.scale_misalignment[2][2] = -1.0f;
  EXPECT_STREQ(fc::check_parameters(s.unit[0]),
               "accel: matrix flips or turns an axis (symmetric part not positive definite)");
  s = sample_set();
  s.unit[0].gyro.scale_misalignment[1][1] = 3.0f;
  EXPECT_STREQ(fc::check_parameters(s.unit[0]), "gyro: matrix scale outside 0.5..2");
  EXPECT_EQ(fc::check_parameters(fc::UnitCalibration::identity()), nullptr);
  EXPECT_EQ(fc::check_parameters(fc::CalibrationSet::identity()), nullptr);
}

TEST(CalibrationApply, InvertsTheModelAndNeverGivesNaN) {
  // raw = S B + h  ->  W (raw - h) = B with W = S^-1.
  fc::UnitCalibration c;
  c.mag.hard_iron_mgauss = {37.9665f, -4.004f, -6.292f};
  c.mag.soft_iron = {{{1.0f / 1.0694f, 0, 0}, {0, 1.0f / 1.0766f, 0}, {0, 0, 1.0f / 1.0751f}}};
  c.gyro.bias_dps = {0.1f, 0.2f, 0.3f};
  c.accel.bias_g = {0.001f, 0.0f, -0.002f};
  fc::ImuVectors raw, out;
  const float B[3] = {161.15f, 0.0f, 537.61f};
  for (size_t i = 0; i < 3; ++i) raw.mag_mgauss[i] = (i == 0 ? 1.0694f : i == 1 ? 1.0766f : 1.0751f) * B[i] + c.mag.hard_iron_mgauss[i];
  raw.gyro_dps = {0.1f, 0.2f, 0.3f};
  raw.accel_g = {0.001f, 0.0f, 0.998f};
  EXPECT_EQ(fc::apply(c, raw, out), 0);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(out.mag_mgauss[i], B[i], 1e-3f);
    EXPECT_NEAR(out.gyro_dps[i], 0.0f, 1e-6f);
  }
  EXPECT_NEAR(out.accel_g[2], 1.0f, 1e-6f);
  // Non-finite inputs: that triad is zero and flagged; huge inputs stay finite.
  raw.gyro_dps[1] = std::numeric_limits<float>::quiet_NaN();
  raw.mag_mgauss[2] = std::numeric_limits<float>::infinity();
  raw.accel_g = {3e38f, -3e38f, 3e38f};
  EXPECT_EQ(fc::apply(c, raw, out), fc::kApplyGyroInvalid | fc::kApplyMagInvalid);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(out.gyro_dps[i], 0.0f);
    EXPECT_EQ(out.mag_mgauss[i], 0.0f);
    EXPECT_TRUE(std::isfinite(out.accel_g[i]));
  }
}

namespace {
std::vector<uint8_t> file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST(CalibrationBlob, FitQualityRoundTripsInVersion2) {
  fc::CalibrationSet s = sample_set();
  s.fit[0] = {2.25f, 0.00021f};
  s.fit[1] = {2.23f, fc::kNoFit};  // unit B's accelerometer not fitted
  const std::vector<uint8_t> b = blob_of(s);
  ASSERT_EQ(b.size(), 324u);
  EXPECT_EQ(fc::blob_length(b), 324u);
  const fc::LoadedCalibration l = fc::load(b);
  ASSERT_EQ(l.status, fc::BlobStatus::kOk);
  EXPECT_EQ(l.version, 2);
  EXPECT_EQ(l.set.fit[0], s.fit[0]);
  EXPECT_EQ(l.set.fit[1], s.fit[1]);
  EXPECT_EQ(l.crc32, fc::crc32(b));  // the identity: CRC-32 of the whole blob
  // A fit quality that is neither -1 nor a residual is refused like any
  // absurd parameter, on both sides.
  for (float bad : {-0.5f, 5000.0f, std::numeric_limits<float>::quiet_NaN()}) {
    fc::CalibrationSet w = sample_set();
    w.fit[1].mag_residual_rms_mgauss = bad;
    std::vector<uint8_t> out(fc::kBlobSize);
    EXPECT_EQ(fc::serialize(w, out), fc::BlobStatus::kBadParameters) << bad;
    std::vector<uint8_t> forged = blob_of(sample_set());
    uint32_t bits;
    std::memcpy(&bits, &bad, 4);
    for (size_t i = 0; i < 4; ++i) forged[fc::kFitOffset + 8 + i] = static_cast<uint8_t>(bits >> (8 * i));
    fix_crc(forged);
    EXPECT_EQ(fc::load(forged).status, fc::BlobStatus::kBadParameters) << bad;
  }
}

TEST(CalibrationBlob, Version1IsStillReadWithoutFitQuality) {
  // The simulated probe's calibration in the version 1 layout, without fit
  // quality (tests/data/calibration/sim_probe_calib_v1.bin).
  const std::vector<uint8_t> v1 = file_bytes(PROBE_CALIB_V1_BLOB);
  ASSERT_EQ(v1.size(), fc::kBlobSizeV1);
  EXPECT_EQ(fc::blob_length(v1), fc::kBlobSizeV1);
  const fc::LoadedCalibration l = fc::load(v1);
  ASSERT_EQ(l.status, fc::BlobStatus::kOk);
  EXPECT_EQ(l.version, fc::kBlobVersion1);
  EXPECT_EQ(l.crc32, fc::crc32(v1));
  EXPECT_EQ(l.set.calibrated_units, 0x3);
  for (const fc::FitQuality& f : l.set.fit) {
    EXPECT_EQ(f.mag_residual_rms_mgauss, fc::kNoFit);
    EXPECT_EQ(f.accel_residual_rms_g, fc::kNoFit);
  }
  // The same parameters as the version 2 blob regenerated from the same run.
  const fc::LoadedCalibration v2 = fc::load(file_bytes(std::string(PROBE_CALIB_DIR) + "/sim_probe_calib.bin"));
  ASSERT_EQ(v2.status, fc::BlobStatus::kOk);
  EXPECT_EQ(v2.version, fc::kBlobVersion);
  EXPECT_TRUE(same(l.set, v2.set));
  EXPECT_GT(v2.set.fit[0].mag_residual_rms_mgauss, 0.0f);
  // Version 1 keeps its own checks: every bit flip and truncation is caught,
  // and a version 1 header with version 2's length (or the reverse) is a bad length.
  for (size_t i = 0; i < v1.size(); ++i) {
    std::vector<uint8_t> b = v1;
    b[i] = static_cast<uint8_t>(b[i] ^ 0x10u);
    ASSERT_EQ(fc::load(b).flags, fc::kCalibrationCorrupt) << "byte " << i;
  }
  for (size_t len = 1; len < v1.size(); ++len) {
    ASSERT_EQ(fc::load(std::span<const uint8_t>(v1.data(), len)).flags, fc::kCalibrationCorrupt) << len;
  }
  std::vector<uint8_t> b = v1;
  b[6] = static_cast<uint8_t>(fc::kBlobSize & 0xFF);
  EXPECT_EQ(fc::load(b).status, fc::BlobStatus::kBadLength);
  EXPECT_EQ(fc::blob_length(b), 0u);
  // In a storage page (erased after it) it reads the same: its own length.
  std::vector<uint8_t> page(4096, 0xFF);
  std::copy(v1.begin(), v1.end(), page.begin());
  EXPECT_EQ(fc::load(page).status, fc::BlobStatus::kOk);
  EXPECT_EQ(fc::load(page).crc32, fc::crc32(v1));
}

TEST(CalibrationBlob, Crc32GoesOnOverPieces) {
  const std::vector<uint8_t> b = blob_of(sample_set());
  const std::span<const uint8_t> all(b);
  for (size_t cut : {size_t{0}, size_t{1}, size_t{12}, size_t{200}, b.size()}) {
    EXPECT_EQ(fc::crc32(all.subspan(cut), fc::crc32(all.first(cut))), fc::crc32(all)) << cut;
  }
}
