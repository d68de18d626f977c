#pragma once
// Result codes shared by every HAL interface. The probe path has no
// exceptions: every call that can fail returns one of these.
#include <cstdint>

namespace hal {

enum class Status : uint8_t {
  kOk = 0,
  kTimeout,          ///< nothing happened before the deadline
  kBusError,         ///< the transfer did not complete (controller/ioctl error)
  kInvalidArgument,  ///< caller error: bad length, rate, pointer
  kNotSupported,     ///< the backend cannot do this (e.g. CAN FD on classic)
  kIoError,          ///< device I/O failed (open, read, write)
  kEndOfStream,      ///< a simulated or replayed source has no more data
  kDiverged,         ///< replay: the driver's MOSI differs from the recording
};

/// Short fixed name for logs and reports ("ok", "timeout", ...).
const char* to_string(Status s);

}  // namespace hal
