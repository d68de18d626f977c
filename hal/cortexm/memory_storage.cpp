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

hal::Status MemoryNvStorage::write(size_t offset, const uint8_t* data, size_t len) {
  if (access_ != Access::kStores) return hal::Status::kNotSupported;
  if (data == nullptr || offset > size_ || len > size_ - offset) return hal::Status::kInvalidArgument;
  volatile uint8_t* dst = reinterpret_cast<volatile uint8_t*>(base_ + offset);
  for (size_t i = 0; i < len; ++i) dst[i] = data[i];
  return hal::Status::kOk;
}

}  // namespace cortexm
