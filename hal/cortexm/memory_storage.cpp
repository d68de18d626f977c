#include "cortexm/memory_storage.hpp"

namespace cortexm {

hal::Status MemoryNvStorage::read(size_t offset, uint8_t* data, size_t len) {
  if (data == nullptr || offset > size_ || len > size_ - offset) return hal::Status::kInvalidArgument;
  // Byte reads through a volatile pointer: the region is a device's memory,
  // not an object the compiler may assume unchanged.
  const volatile uint8_t* src = reinterpret_cast<const volatile uint8_t*>(base_ + offset);
  for (size_t i = 0; i < len; ++i) data[i] = src[i];
  return hal::Status::kOk;
}

hal::Status MemoryNvStorage::write(size_t, const uint8_t*, size_t) { return hal::Status::kNotSupported; }

}  // namespace cortexm
