// firmware::CalibrationSlots: a blob stored over the link replaces the old
// one whole or not at all. The region here is memory that takes a write up
// to a byte budget and then loses power (the rest of that write and every
// later one never happen), the way a power cut stops flash programming.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "firmware/calibration_store.hpp"
#include "firmware/probe_loop.hpp"
#include "fusion/calibration.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/adis16448_sim.hpp"

namespace fc = fusion::calib;
using firmware::CalibrationSlots;

namespace {

/// Non-volatile memory whose power goes after `budget` more written bytes.
class CuttableRegion final : public hal::NvStorage {
 public:
  explicit CuttableRegion(size_t n) : bytes(n, 0xFF) {}
  size_t size() const override { return bytes.size(); }
  hal::Status read(size_t offset, uint8_t* data, size_t len) override {
    if (offset > bytes.size() || len > bytes.size() - offset) return hal::Status::kInvalidArgument;
    std::memcpy(data, bytes.data() + offset, len);
    return hal::Status::kOk;
  }
  hal::Status write(size_t offset, const uint8_t* data, size_t len) override {
    if (offset > bytes.size() || len > bytes.size() - offset) return hal::Status::kInvalidArgument;
    const size_t n = std::min(len, budget);
    std::memcpy(bytes.data() + offset, data, n);
    budget -= n;
    written += n;
    return n == len ? hal::Status::kOk : hal::Status::kIoError;
  }
  std::vector<uint8_t> bytes;
  size_t budget = SIZE_MAX;
  size_t written = 0;
};

/// A valid blob whose unit A gyro bias x is `bias` (tells blobs apart).
std::vector<uint8_t> blob_with(float bias) {
  fc::CalibrationSet s;
  s.calibrated_units = 0x1;
  s.method = fc::MagMethod::kEllipsoid;
  s.unit[0].gyro.bias_dps = {bias, 0.0f, 0.0f};
  s.fit[0] = {2.25f, 0.0002f};
  std::vector<uint8_t> b(fc::kBlobSize);
  EXPECT_EQ(fc::serialize(s, b), fc::BlobStatus::kOk);
  return b;
}

/// What a probe booting on `region` loads, as ProbeLoop::load_calibration reads it.
fc::LoadedCalibration boot(CuttableRegion& region) {
  CalibrationSlots slots(region);
  std::vector<uint8_t> bytes(fc::kMaxBlobSize);
  EXPECT_EQ(slots.read(0, bytes.data(), bytes.size()), hal::Status::kOk);
  return fc::load(bytes);
}

float bias_of(const fc::LoadedCalibration& l) { return l.set.unit[0].gyro.bias_dps[0]; }

constexpr size_t kRegionBytes = 2 * 4096;

}  // namespace

TEST(CalibrationSlots, ErasedRegionReadsAsMissing) {
  CuttableRegion region(kRegionBytes);
  EXPECT_EQ(boot(region).status, fc::BlobStatus::kMissing);
  EXPECT_EQ(CalibrationSlots(region).in_use().slot, -1);
  EXPECT_EQ(CalibrationSlots(region).size(), 4096u - CalibrationSlots::kHeaderBytes);
}

TEST(CalibrationSlots, EachStoreGoesToTheOtherSlotAndWinsBySequence) {
  CuttableRegion region(kRegionBytes);
  CalibrationSlots slots(region);
  for (int k = 1; k <= 5; ++k) {
    const std::vector<uint8_t> b = blob_with(0.1f * static_cast<float>(k));
    ASSERT_TRUE(slots.store(b.data(), b.size())) << k;
    const CalibrationSlots::InUse u = slots.in_use();
    EXPECT_EQ(u.slot, (k - 1) % 2) << k;  // 0, 1, 0, 1, ...
    EXPECT_EQ(u.sequence, static_cast<uint32_t>(k));
    EXPECT_EQ(u.length, fc::kBlobSize);
    const fc::LoadedCalibration l = boot(region);
    ASSERT_EQ(l.status, fc::BlobStatus::kOk);
    EXPECT_EQ(bias_of(l), 0.1f * static_cast<float>(k));
    EXPECT_EQ(l.crc32, fc::crc32(b));  // the blob's identity, not the slot's
  }
}

TEST(CalibrationSlots, TheLaterSequenceWinsAcrossTheWrap) {
  // Sequence numbers compare modulo 2^32: 0 is later than 0xFFFFFFFF.
  CuttableRegion region(kRegionBytes);
  CalibrationSlots slots(region);
  const std::vector<uint8_t> a = blob_with(0.1f), b = blob_with(0.2f);
  ASSERT_TRUE(slots.store(a.data(), a.size()));
  // Slot 0 to 0xFFFFFFFF, its CRC made again (the sequence is under it).
  region.bytes[4] = region.bytes[5] = region.bytes[6] = region.bytes[7] = 0xFF;
  uint32_t crc = fc::crc32(std::span<const uint8_t>(region.bytes.data(), 12));
  crc = fc::crc32(std::span<const uint8_t>(region.bytes.data() + 16, a.size()), crc);
  for (int i = 0; i < 4; ++i) region.bytes[12 + static_cast<size_t>(i)] = static_cast<uint8_t>(crc >> (8 * i));
  ASSERT_EQ(slots.in_use().sequence, 0xFFFFFFFFu);
  ASSERT_TRUE(slots.store(b.data(), b.size()));
  EXPECT_EQ(slots.in_use().slot, 1);
  EXPECT_EQ(slots.in_use().sequence, 0u);
  EXPECT_EQ(bias_of(boot(region)), 0.2f);
}

TEST(CalibrationSlots, APowerCutAtEveryByteKeepsTheOldBlob) {
  // The old blob is in slot 1 and an older one in slot 0, so the write
  // goes over a slot that held a valid blob (the worst case: its old header
  // and payload are half replaced).
  const std::vector<uint8_t> older = blob_with(0.1f), old = blob_with(0.2f), fresh = blob_with(0.3f);
  CuttableRegion start(kRegionBytes);
  {
    CalibrationSlots slots(start);
    ASSERT_TRUE(slots.store(older.data(), older.size()));
    ASSERT_TRUE(slots.store(old.data(), old.size()));
    ASSERT_EQ(slots.in_use().slot, 1);
  }
  const size_t total = fresh.size() + CalibrationSlots::kHeaderBytes;
  for (size_t cut = 0; cut <= total; ++cut) {
    CuttableRegion region = start;
    region.budget = cut;
    region.written = 0;
    const bool stored = CalibrationSlots(region).store(fresh.data(), fresh.size());
    ASSERT_EQ(region.written, cut);
    const fc::LoadedCalibration l = boot(region);  // power back: what the probe loads
    ASSERT_EQ(l.status, fc::BlobStatus::kOk) << "cut after " << cut << " bytes";
    if (cut < total) {
      EXPECT_FALSE(stored) << cut;
      ASSERT_EQ(bias_of(l), 0.2f) << "cut after " << cut << " of " << total << " bytes";
      EXPECT_EQ(CalibrationSlots(region).in_use().slot, 1) << cut;
    } else {
      EXPECT_TRUE(stored);
      EXPECT_EQ(bias_of(l), 0.3f);
      EXPECT_EQ(CalibrationSlots(region).in_use().slot, 0);
    }
  }
}

TEST(CalibrationSlots, APowerCutOnTheFirstStoreLeavesAnErasedRegionMissing) {
  const std::vector<uint8_t> fresh = blob_with(0.3f);
  const size_t total = fresh.size() + CalibrationSlots::kHeaderBytes;
  for (size_t cut = 0; cut < total; ++cut) {
    CuttableRegion region(kRegionBytes);
    region.budget = cut;
    EXPECT_FALSE(CalibrationSlots(region).store(fresh.data(), fresh.size()));
    EXPECT_EQ(boot(region).status, fc::BlobStatus::kMissing) << cut;
  }
}

TEST(CalibrationSlots, APlainBlobInSlotZeroIsReadAndTheFirstStoreGoesBesideIt) {
  // A blob put at the region's start with no slot header (a programmer,
  // qemu's loader): sequence 0, its own checks judge it.
  CuttableRegion region(kRegionBytes);
  const std::vector<uint8_t> plain = blob_with(0.1f), fresh = blob_with(0.2f);
  std::copy(plain.begin(), plain.end(), region.bytes.begin());
  CalibrationSlots slots(region);
  EXPECT_TRUE(slots.in_use().plain);
  EXPECT_EQ(bias_of(boot(region)), 0.1f);
  ASSERT_TRUE(slots.store(fresh.data(), fresh.size()));
  EXPECT_EQ(slots.in_use().slot, 1);
  EXPECT_FALSE(slots.in_use().plain);
  EXPECT_EQ(bias_of(boot(region)), 0.2f);
  // The plain blob stays whole beside it until the next store takes slot 0.
  EXPECT_TRUE(std::equal(plain.begin(), plain.end(), region.bytes.begin()));
  const std::vector<uint8_t> third = blob_with(0.3f);
  ASSERT_TRUE(slots.store(third.data(), third.size()));
  EXPECT_EQ(slots.in_use().slot, 0);
  EXPECT_EQ(slots.in_use().sequence, 2u);
  EXPECT_EQ(bias_of(boot(region)), 0.3f);
}

TEST(CalibrationSlots, APlainBlobCutShortReadsCorruptNotOld) {
  // Without a slot header the blob's own CRC is the only check: a torn
  // plain blob is reported corrupt (identity in use), never half applied.
  CuttableRegion region(kRegionBytes);
  const std::vector<uint8_t> plain = blob_with(0.1f);
  std::copy(plain.begin(), plain.begin() + 200, region.bytes.begin());
  const fc::LoadedCalibration l = boot(region);
  EXPECT_EQ(l.status, fc::BlobStatus::kBadCrc);
  EXPECT_EQ(l.flags, fc::kCalibrationCorrupt);
}

TEST(CalibrationSlots, RefusesWhatDoesNotFitAndWritesThroughStoreOnly) {
  CuttableRegion region(kRegionBytes);
  CalibrationSlots slots(region);
  std::vector<uint8_t> big(4096, 0x55);
  EXPECT_FALSE(slots.store(big.data(), big.size()));
  EXPECT_FALSE(slots.store(nullptr, 10));
  EXPECT_EQ(region.written, 0u);
  const uint8_t b = 0;
  EXPECT_EQ(slots.write(0, &b, 1), hal::Status::kNotSupported);
  uint8_t out[8];
  EXPECT_EQ(slots.read(slots.size() - 4, out, sizeof out), hal::Status::kInvalidArgument);
}

TEST(CalibrationSlots, TheLoopLoadsTheSlotInUse) {
  // ProbeLoop::load_calibration reads through the slots as through any storage.
  CuttableRegion region(kRegionBytes);
  CalibrationSlots slots(region);
  const std::vector<uint8_t> a = blob_with(0.1f), b = blob_with(0.4f);
  ASSERT_TRUE(slots.store(a.data(), a.size()));
  ASSERT_TRUE(slots.store(b.data(), b.size()));
  // Empty chip selects: load_calibration touches neither clock nor bus.
  hal::sim::SimClock clock;
  hal::sim::SimSpiBus bus(clock);
  firmware::ProbeLoop loop(clock, {&bus.device(0), nullptr, nullptr}, {&bus.device(1), nullptr, nullptr});
  ASSERT_EQ(loop.load_calibration(&slots), fc::BlobStatus::kOk);
  EXPECT_EQ(loop.calibration().set.unit[0].gyro.bias_dps[0], 0.4f);
  EXPECT_EQ(loop.calibration().crc32, fc::crc32(b));
}
