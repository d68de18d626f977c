#pragma once
// hal::NvStorage on a memory-mapped non-volatile region: the probe's
// calibration sectors. Reads copy from the region. Writes are refused
// (kNotSupported) unless the region is writable by plain stores
// (Access::kStores: qemu's SSRAM1, FRAM, battery-backed SRAM): programming
// flash is the part's own procedure (erase a sector, program, verify),
// which a port adds with its flash controller behind the same interface.
// On qemu's mps2-an386 the region lies in SSRAM1 ("flash" here) above the
// image, and a test puts a blob there with qemu's generic loader.
#include <cstddef>
#include <cstdint>

#include "hal/storage.hpp"

namespace cortexm {

class MemoryNvStorage final : public hal::NvStorage {
 public:
  enum class Access : uint8_t { kReadOnly, kStores };
  MemoryNvStorage(uintptr_t base, size_t size_bytes, Access access = Access::kReadOnly)
      : base_(base), size_(size_bytes), access_(access) {}
  size_t size() const override { return size_; }
  hal::Status read(size_t offset, uint8_t* data, size_t len) override;
  hal::Status write(size_t offset, const uint8_t* data, size_t len) override;

 private:
  uintptr_t base_;
  size_t size_;
  Access access_;
};

}  // namespace cortexm
