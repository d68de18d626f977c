#pragma once
// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, no xorout.
// Check value 0x29B1 over "123456789" (shared/reference/linux-hal.md §5).
// constexpr so the check value is pinned at compile time.
#include <cstddef>
#include <cstdint>

namespace comms {

inline constexpr uint16_t kCrc16Init = 0xFFFF;
inline constexpr uint16_t kCrc16Poly = 0x1021;

/// One byte into a running CRC (MSB first, bitwise: ~10 cycles/bit on the M4
/// is cheap at our frame rates, and it needs no 512-byte table).
constexpr uint16_t crc16_update(uint16_t crc, uint8_t byte) {
  crc = static_cast<uint16_t>(crc ^ static_cast<uint16_t>(byte << 8));
  for (int bit = 0; bit < 8; ++bit) {
    const bool msb = (crc & 0x8000u) != 0;
    crc = static_cast<uint16_t>(crc << 1);
    if (msb) crc = static_cast<uint16_t>(crc ^ kCrc16Poly);
  }
  return crc;
}

/// CRC over `n` bytes (uint8_t or char), continuing from `crc`.
template <class Byte>
constexpr uint16_t crc16(const Byte* data, size_t n, uint16_t crc = kCrc16Init) {
  for (size_t i = 0; i < n; ++i) crc = crc16_update(crc, static_cast<uint8_t>(data[i]));
  return crc;
}

static_assert(crc16("123456789", 9) == 0x29B1, "CRC-16/CCITT-FALSE check value");

}  // namespace comms
