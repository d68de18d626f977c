#pragma once
// Where a calibration loaded over the link goes, and the MCU's two-slot
// store behind it. Probe path: no heap, no exceptions.
#include <cstddef>
#include <cstdint>

#include "hal/storage.hpp"

namespace firmware {

/// Where calibration-commit installs a new calibration blob: the probe's
/// non-volatile storage, written so that a power cut mid-write keeps the old
/// blob (a file renamed into place on the board, the other of two slots on
/// the MCU). False: nothing changed.
class CalibrationStore {
 protected:
  ~CalibrationStore() = default;

 public:
  virtual bool store(const uint8_t* blob, size_t len) = 0;
};

/// Two slots for the calibration blob in one non-volatile region: a new blob
/// goes into the slot not in use with the next sequence number and a CRC-32
/// over the slot, and is the one read only once it is whole. A write cut at
/// any byte leaves a slot that fails its CRC, and a slot that fails it is
/// ignored, so the old blob stays the one read.
///
/// The region: slot 0 at 0, slot 1 at size()/2 (on a flash part each slot
/// is its own erase sector, so erasing one never touches the other). A slot:
///    0  4  magic "PSLT"
///    4  4  sequence number (little-endian; the later one wins, modulo 2^32)
///    8  4  length of the payload
///   12  4  CRC-32 (fusion::calib::crc32) of bytes [0, 12) and the payload
///   16  …  the payload: the calibration blob
/// The payload is written first and the header last. A plain blob at slot 0
/// (no slot header: a calibration put there by a programmer or by qemu's
/// loader) is read as sequence 0, the blob's own checks judging it.
///
/// As a hal::NvStorage it is the blob in use (what ProbeLoop::load_calibration
/// reads): the winning slot's payload from offset 0, erased (0xFF) when
/// neither slot holds one; write() is refused, store() is the way in.
class CalibrationSlots final : public hal::NvStorage, public CalibrationStore {
 public:
  static constexpr size_t kHeaderBytes = 16;
  explicit CalibrationSlots(hal::NvStorage& region) : region_(region) {}

  size_t size() const override;  ///< a slot's payload room
  hal::Status read(size_t offset, uint8_t* data, size_t len) override;
  hal::Status write(size_t, const uint8_t*, size_t) override { return hal::Status::kNotSupported; }
  /// The blob into the slot not in use; true once it reads back as the one
  /// in use. False (the old blob stays in use): too long, or the region
  /// refused or failed a write.
  bool store(const uint8_t* blob, size_t len) override;

  /// The slot in use, as the region holds it now.
  struct InUse {
    int slot = -1;          ///< 0 or 1; −1: neither holds a blob
    bool plain = false;     ///< slot 0 holds a plain blob (no slot header)
    uint32_t sequence = 0;  ///< 0 for a plain blob
    size_t length = 0;      ///< payload bytes (a plain blob: the slot's room)
  };
  InUse in_use() const;

 private:
  size_t slot_bytes() const { return region_.size() / 2; }
  /// Slot `i` as a sequence-numbered slot whose CRC holds; false otherwise.
  bool valid_slot(int i, uint32_t& sequence, size_t& length) const;
  hal::NvStorage& region_;
};

}  // namespace firmware
