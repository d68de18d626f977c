#pragma once
// Byte-oriented serial port: the RS485/TTL surface link. Half duplex: the
// driver says when it transmits so the backend can drive DE/RE.
#include <cstddef>
#include <cstdint>

#include "hal/status.hpp"

namespace hal {

enum class SerialDirection : uint8_t { kReceive, kTransmit };

class SerialPort {
 protected:
  // Not owned through this interface: a protected non-virtual destructor keeps
  // the MCU image free of deleting destructors (and so of operator delete).
  ~SerialPort() = default;

 public:
  /// Queue bytes for transmission without blocking; returns how many were
  /// accepted in `written` (may be fewer than `len` when the line is slow).
  virtual Status write(const uint8_t* data, size_t len, size_t& written) = 0;
  /// Read what has arrived, waiting at most `timeout_us` for the first byte.
  virtual Status read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) = 0;
  /// Half-duplex direction (no-op for auto-direction transceivers and ptys).
  virtual Status set_direction(SerialDirection dir) = 0;
};

}  // namespace hal
