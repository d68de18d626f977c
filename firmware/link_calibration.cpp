// The surface link's calibration: calibration-data / -commit (staging,
// checks, the store) and the identity status carries.
#include <algorithm>
#include <cstring>
#include <span>

#include "firmware/surface_link.hpp"

namespace firmware {

using comms::MessageId;
using comms::NackReason;

void set_calibration_identity(comms::Status& st, const fusion::calib::LoadedCalibration& cal) {
  using fusion::calib::BlobStatus;
  st.calibration_state = cal.status == BlobStatus::kOk        ? comms::CalibrationState::kOk
                         : cal.status == BlobStatus::kMissing ? comms::CalibrationState::kMissing
                                                              : comms::CalibrationState::kCorrupt;
  st.calibration_reason = static_cast<uint8_t>(cal.status);
  st.calibration_version = static_cast<uint8_t>(cal.version);
  st.calibration_crc32 = cal.crc32;
  for (int u = 0; u < kUnits; ++u) {
    const fusion::calib::FitQuality& f = cal.set.fit[static_cast<size_t>(u)];
    st.calibration_fit[u] = {f.mag_residual_rms_mgauss, f.accel_residual_rms_g};
  }
}

static_assert(comms::kCalibrationBlobBytes == fusion::calib::kMaxBlobSize, "the link's blob is the loop's");
static_assert(comms::kCalibrationChunks ==
                  (fusion::calib::kBlobSizeV1 + comms::kCalibrationChunkBytes - 1) / comms::kCalibrationChunkBytes,
              "a version 1 blob takes every piece too");
static_assert(comms::kNoFitQuality == fusion::calib::kNoFit, "status carries the blob's not-fitted value");
static_assert(comms::kCalibrationChunks <= 8, "staged_pieces_ has a bit per piece");

bool SurfaceLink::apply_calibration(const comms::Command& c, comms::Ack& ack, comms::Nack& nack) {
  if (settings_.calibration_store == nullptr) {
    nack = comms::make_nack(c, NackReason::kWrongState, comms::kCommitStore);
    return false;
  }
  if (c.id == MessageId::kCalibrationData) {
    const comms::CalibrationData& d = c.calibration_data;  // offset checked by parse_command
    const size_t n = std::min<size_t>(comms::kCalibrationChunkBytes, comms::kCalibrationBlobBytes - d.offset);
    std::memcpy(staged_blob_ + d.offset, d.bytes, n);
    staged_pieces_ = static_cast<uint8_t>(staged_pieces_ | (1u << (d.offset / comms::kCalibrationChunkBytes)));
    ack = comms::make_ack(c, 0, static_cast<float>(d.offset));
    return true;
  }
  constexpr uint8_t kAllPieces = static_cast<uint8_t>((1u << comms::kCalibrationChunks) - 1u);
  // The blob's own length (version 1: 308 bytes, 2: 324); bytes past it in
  // the last piece are not the blob's.
  const size_t len = fusion::calib::blob_length(std::span<const uint8_t>(staged_blob_, comms::kCalibrationBlobBytes));
  const std::span<const uint8_t> blob(staged_blob_, len != 0 ? len : comms::kCalibrationBlobBytes);
  uint8_t detail = 0;
  NackReason why = NackReason::kNone;
  fusion::calib::CalibrationSet parsed;
  if (staged_pieces_ != kAllPieces) {
    why = NackReason::kWrongState;
    detail = comms::kCommitMissingPiece;
  } else if (fusion::calib::crc32(blob) != c.calibration_commit.crc32) {
    why = NackReason::kBadValue;
    detail = comms::kCommitCrc;
  } else if (len == 0 || fusion::calib::parse(blob, parsed) != fusion::calib::BlobStatus::kOk) {
    why = NackReason::kBadValue;
    detail = comms::kCommitBlob;
  } else if (!settings_.calibration_store->store(staged_blob_, len)) {
    why = NackReason::kWrongState;
    detail = comms::kCommitStore;
  }
  staged_pieces_ = 0;  // a commit, taken or not, starts the next blob afresh
  if (why != NackReason::kNone) {
    nack = comms::make_nack(c, why, detail);
    return false;
  }
  ++calibration_loads_;
  ack = comms::make_ack(c, 0, static_cast<float>(calibration_loads_));
  return true;
}

}  // namespace firmware
