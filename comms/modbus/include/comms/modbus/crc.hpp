#pragma once
// CRC-16/MODBUS: poly 0x8005 reflected (0xA001), init 0xFFFF, no xorout.
// Modbus over Serial Line V1.02 §2.5.1.2 and §6.2.2 (Appendix B): the CRC is
// appended low byte first, the only little-endian field of an RTU frame.
// Check value 0x4B37 over "123456789" (shared/reference/linux-hal.md §5).
#include <cstddef>
#include <cstdint>

#include "comms/crc16.hpp"

namespace modbus {

inline constexpr uint16_t kCrcInit = 0xFFFF;
inline constexpr uint16_t kCrcPolyReflected = 0xA001;

/// One byte into a running CRC (LSB first, by nibbles: comms/crc16.hpp's
/// 16-entry table rather than the spec's 512-byte one).
constexpr uint16_t crc_update(uint16_t crc, uint8_t byte) {
  return comms::crc16_nibble_update<kCrcPolyReflected, true>(crc, byte);
}

template <class Byte>
constexpr uint16_t crc(const Byte* data, size_t n, uint16_t c = kCrcInit) {
  return comms::crc16_nibbles<kCrcPolyReflected, true>(data, n, c);
}

static_assert(crc("123456789", 9) == 0x4B37, "CRC-16/MODBUS check value");
static_assert(comms::crc16_nibbles_agree<kCrcPolyReflected, true>(0xFFFF) &&
                  comms::crc16_nibbles_agree<kCrcPolyReflected, true>(0x0000),
              "nibbles equal bits");
// Spec example (§6.2.2 uses 02 07 → CRC 0x1241, sent as 41 12).
static_assert(crc("\x02\x07", 2) == 0x1241, "Modbus serial line spec Appendix B example");

/// Append the CRC of out[0..n) at out[n], out[n+1] (low byte first).
/// Returns n + 2. `out` must hold n + 2 bytes.
inline size_t append_crc(uint8_t* out, size_t n) {
  const uint16_t c = crc(out, n);
  out[n] = static_cast<uint8_t>(c & 0xFFu);
  out[n + 1] = static_cast<uint8_t>(c >> 8);
  return n + 2;
}

/// True when the last two bytes of frame[0..n) are the CRC of the rest.
inline bool crc_ok(const uint8_t* frame, size_t n) {
  if (n < 3) return false;
  const uint16_t c = crc(frame, n - 2);
  return frame[n - 2] == static_cast<uint8_t>(c & 0xFFu) && frame[n - 1] == static_cast<uint8_t>(c >> 8);
}

}  // namespace modbus
