#pragma once
// CRC-16/MODBUS: poly 0x8005 reflected (0xA001), init 0xFFFF, no xorout.
// Modbus over Serial Line V1.02 §2.5.1.2 and §6.2.2 (Appendix B): the CRC is
// appended low byte first, the only little-endian field of an RTU frame.
// Check value 0x4B37 over "123456789" (shared/reference/linux-hal.md §5).
#include <cstddef>
#include <cstdint>

namespace modbus {

inline constexpr uint16_t kCrcInit = 0xFFFF;
inline constexpr uint16_t kCrcPolyReflected = 0xA001;

/// One byte into a running CRC (LSB first, bitwise). Bitwise rather than the
/// spec's 512-byte table: at most 256 bytes per frame, a few thousand cycles
/// on the M4, and no table in flash.
constexpr uint16_t crc_update(uint16_t crc, uint8_t byte) {
  crc = static_cast<uint16_t>(crc ^ byte);
  for (int bit = 0; bit < 8; ++bit) {
    const bool lsb = (crc & 1u) != 0;
    crc = static_cast<uint16_t>(crc >> 1);
    if (lsb) crc = static_cast<uint16_t>(crc ^ kCrcPolyReflected);
  }
  return crc;
}

template <class Byte>
constexpr uint16_t crc(const Byte* data, size_t n, uint16_t c = kCrcInit) {
  for (size_t i = 0; i < n; ++i) c = crc_update(c, static_cast<uint8_t>(data[i]));
  return c;
}

static_assert(crc("123456789", 9) == 0x4B37, "CRC-16/MODBUS check value");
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
