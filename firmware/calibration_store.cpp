#include "firmware/calibration_store.hpp"

#include <span>

#include "fusion/calibration.hpp"

namespace firmware {
namespace {

constexpr uint8_t kSlotMagic[4] = {'P', 'S', 'L', 'T'};

uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}
void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
bool starts_with(const uint8_t* p, const uint8_t* magic) {
  return p[0] == magic[0] && p[1] == magic[1] && p[2] == magic[2] && p[3] == magic[3];
}

}  // namespace

size_t CalibrationSlots::size() const {
  const size_t slot = slot_bytes();
  return slot > kHeaderBytes ? slot - kHeaderBytes : 0;
}

bool CalibrationSlots::valid_slot(int i, uint32_t& sequence, size_t& length) const {
  const size_t base = static_cast<size_t>(i) * slot_bytes();
  uint8_t head[kHeaderBytes];
  if (size() == 0 || region_.read(base, head, sizeof head) != hal::Status::kOk) return false;
  if (!starts_with(head, kSlotMagic)) return false;
  const uint32_t len = get_u32(head + 8);
  if (len > size()) return false;
  // The CRC over the header's first 12 bytes and the payload, in pieces: no
  // buffer the size of a slot.
  uint32_t crc = fusion::calib::crc32(std::span<const uint8_t>(head, 12));
  uint8_t piece[64];
  for (size_t at = 0; at < len;) {
    const size_t n = len - at < sizeof piece ? len - at : sizeof piece;
    if (region_.read(base + kHeaderBytes + at, piece, n) != hal::Status::kOk) return false;
    crc = fusion::calib::crc32(std::span<const uint8_t>(piece, n), crc);
    at += n;
  }
  if (crc != get_u32(head + 12)) return false;
  sequence = get_u32(head + 4);
  length = len;
  return true;
}

CalibrationSlots::InUse CalibrationSlots::in_use() const {
  InUse r;
  uint32_t seq[2] = {0, 0};
  size_t len[2] = {0, 0};
  const bool ok[2] = {valid_slot(0, seq[0], len[0]), valid_slot(1, seq[1], len[1])};
  if (ok[0] && ok[1]) {
    // The later of the two, modulo 2^32: the one written after the other.
    const int later = static_cast<int32_t>(seq[1] - seq[0]) > 0 ? 1 : 0;
    return {later, false, seq[later], len[later]};
  }
  if (ok[0] || ok[1]) {
    const int i = ok[0] ? 0 : 1;
    return {i, false, seq[i], len[i]};
  }
  uint8_t head[4];
  if (slot_bytes() >= fusion::calib::kBlobSizeV1 && region_.read(0, head, sizeof head) == hal::Status::kOk &&
      starts_with(head, fusion::calib::kBlobMagic.data())) {
    r = {0, true, 0, slot_bytes()};
  }
  return r;
}

hal::Status CalibrationSlots::read(size_t offset, uint8_t* data, size_t len) {
  if (data == nullptr || offset > size() || len > size() - offset) return hal::Status::kInvalidArgument;
  const InUse u = in_use();
  if (u.slot < 0) {
    for (size_t i = 0; i < len; ++i) data[i] = 0xFF;  // as erased storage reads
    return hal::Status::kOk;
  }
  const size_t base = u.plain ? 0 : static_cast<size_t>(u.slot) * slot_bytes() + kHeaderBytes;
  return region_.read(base + offset, data, len);
}

bool CalibrationSlots::store(const uint8_t* blob, size_t len) {
  if (blob == nullptr || len == 0 || len > size()) return false;
  const InUse now = in_use();
  // A plain blob lives in slot 0, so the first slotted one goes to slot 1.
  const int target = now.slot == 0 ? 1 : 0;
  const uint32_t sequence = now.slot < 0 ? 1u : now.sequence + 1u;
  uint8_t head[kHeaderBytes];
  for (size_t i = 0; i < 4; ++i) head[i] = kSlotMagic[i];
  put_u32(head + 4, sequence);
  put_u32(head + 8, static_cast<uint32_t>(len));
  const uint32_t crc = fusion::calib::crc32(std::span<const uint8_t>(blob, len),
                                            fusion::calib::crc32(std::span<const uint8_t>(head, 12)));
  put_u32(head + 12, crc);
  const size_t base = static_cast<size_t>(target) * slot_bytes();
  // Payload first, header last: until the header is whole the slot fails its
  // CRC and the old blob stays in use.
  if (region_.write(base + kHeaderBytes, blob, len) != hal::Status::kOk) return false;
  if (region_.write(base, head, sizeof head) != hal::Status::kOk) return false;
  const InUse after = in_use();
  return after.slot == target && after.sequence == sequence;
}

}  // namespace firmware
