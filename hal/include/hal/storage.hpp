#pragma once
// Non-volatile storage (calibration and configuration blobs). Byte addressed;
// writes replace the bytes in place. Callers protect their blobs with a CRC.
#include <cstddef>
#include <cstdint>

#include "hal/status.hpp"

namespace hal {

class NvStorage {
 protected:
  // Not owned through this interface: a protected non-virtual destructor keeps
  // the MCU image free of deleting destructors (and so of operator delete).
  ~NvStorage() = default;

 public:
  virtual size_t size() const = 0;
  virtual Status read(size_t offset, uint8_t* data, size_t len) = 0;
  virtual Status write(size_t offset, const uint8_t* data, size_t len) = 0;
};

}  // namespace hal
