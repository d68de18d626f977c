#pragma once
// CRC-16 bit by bit, for both of the probe's links: the surface link's
// CRC-16/CCITT-FALSE (here) and Modbus RTU's CRC-16/MODBUS
// (comms/modbus/crc.hpp) differ only in polynomial and bit order, so one
// routine computes both. constexpr so each check value is pinned at compile
// time.
#include <cstddef>
#include <cstdint>

namespace comms {

/// One byte into a running CRC-16 with polynomial `Poly`. `Reflected`: bits
/// go LSB first (`Poly` is then the reflected polynomial), else MSB first.
/// Bitwise: ~10 cycles/bit on the M4 is cheap at our frame rates, and it
/// needs no 512-byte table in flash.
template <uint16_t Poly, bool Reflected>
constexpr uint16_t crc16_bitwise_update(uint16_t crc, uint8_t byte) {
  // The bit that leaves the register on each shift.
  constexpr uint16_t kOutBit = Reflected ? 0x0001u : 0x8000u;
  crc = static_cast<uint16_t>(crc ^ (Reflected ? byte : static_cast<uint16_t>(byte << 8)));
  for (int bit = 0; bit < 8; ++bit) {
    const bool out = (crc & kOutBit) != 0;
    crc = static_cast<uint16_t>(Reflected ? crc >> 1 : crc << 1);
    if (out) crc = static_cast<uint16_t>(crc ^ Poly);
  }
  return crc;
}

/// CRC over `n` bytes (uint8_t or char), continuing from `crc`.
template <uint16_t Poly, bool Reflected, class Byte>
constexpr uint16_t crc16_bitwise(const Byte* data, size_t n, uint16_t crc) {
  for (size_t i = 0; i < n; ++i)
    crc = crc16_bitwise_update<Poly, Reflected>(crc, static_cast<uint8_t>(data[i]));
  return crc;
}

// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, no xorout.
// Check value 0x29B1 over "123456789" (shared/reference/linux-hal.md §5).
inline constexpr uint16_t kCrc16Init = 0xFFFF;
inline constexpr uint16_t kCrc16Poly = 0x1021;

/// One byte into a running CRC-16/CCITT-FALSE (MSB first).
constexpr uint16_t crc16_update(uint16_t crc, uint8_t byte) {
  return crc16_bitwise_update<kCrc16Poly, false>(crc, byte);
}

/// CRC-16/CCITT-FALSE over `n` bytes (uint8_t or char), continuing from `crc`.
template <class Byte>
constexpr uint16_t crc16(const Byte* data, size_t n, uint16_t crc = kCrc16Init) {
  return crc16_bitwise<kCrc16Poly, false>(data, n, crc);
}

static_assert(crc16("123456789", 9) == 0x29B1, "CRC-16/CCITT-FALSE check value");

}  // namespace comms
