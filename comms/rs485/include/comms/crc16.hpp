#pragma once
// CRC-16 for both of the probe's links: the surface link's
// CRC-16/CCITT-FALSE (here) and Modbus RTU's CRC-16/MODBUS
// (comms/modbus/crc.hpp) differ only in polynomial and bit order, so one
// routine computes both: a nibble at a time from a 16-entry table that the
// bitwise definition builds. constexpr so each check value is pinned at
// compile time.
#include <array>
#include <cstddef>
#include <cstdint>

namespace comms {

/// The register after four shifts from `r`, each moving out one bit and
/// folding in `Poly` where that bit was set.
template <uint16_t Poly, bool Reflected>
constexpr uint16_t crc16_shift4(uint16_t r) {
  constexpr uint16_t kOutBit = Reflected ? 0x0001u : 0x8000u;
  for (int bit = 0; bit < 4; ++bit) {
    const bool out = (r & kOutBit) != 0;
    r = static_cast<uint16_t>(Reflected ? r >> 1 : r << 1);
    if (out) r = static_cast<uint16_t>(r ^ Poly);
  }
  return r;
}

/// One byte into a running CRC-16 with polynomial `Poly`, bit by bit (the
/// definition, eight shifts). `Reflected`: bits go LSB first (`Poly` is then
/// the reflected polynomial), else MSB first.
template <uint16_t Poly, bool Reflected>
constexpr uint16_t crc16_bitwise_update(uint16_t crc, uint8_t byte) {
  crc = static_cast<uint16_t>(crc ^ (Reflected ? byte : static_cast<uint16_t>(byte << 8)));
  return crc16_shift4<Poly, Reflected>(crc16_shift4<Poly, Reflected>(crc));
}

/// What four shifts add for each value of the nibble that leaves the
/// register (the CRC is linear in the register): 32 bytes of flash, and a
/// quarter of the bitwise loop's instructions on the M4, where the surface
/// link's CRC runs over every frame it sends.
template <uint16_t Poly, bool Reflected>
inline constexpr std::array<uint16_t, 16> kCrc16Nibbles = [] {
  std::array<uint16_t, 16> t{};
  for (uint16_t i = 0; i < 16; ++i)
    t[i] = crc16_shift4<Poly, Reflected>(Reflected ? i : static_cast<uint16_t>(i << 12));
  return t;
}();

/// One byte into a running CRC, a nibble at a time; equal to
/// crc16_bitwise_update (static_asserts below and in comms/modbus/crc.hpp).
template <uint16_t Poly, bool Reflected>
constexpr uint16_t crc16_nibble_update(uint16_t crc, uint8_t byte) {
  const auto& t = kCrc16Nibbles<Poly, Reflected>;
  if constexpr (Reflected) {
    crc = static_cast<uint16_t>(crc ^ byte);
    crc = static_cast<uint16_t>((crc >> 4) ^ t[crc & 0xFu]);
    return static_cast<uint16_t>((crc >> 4) ^ t[crc & 0xFu]);
  } else {
    crc = static_cast<uint16_t>(crc ^ static_cast<uint16_t>(byte << 8));
    crc = static_cast<uint16_t>(static_cast<uint16_t>(crc << 4) ^ t[crc >> 12]);
    return static_cast<uint16_t>(static_cast<uint16_t>(crc << 4) ^ t[crc >> 12]);
  }
}

/// CRC over `n` bytes (uint8_t or char), continuing from `crc`.
template <uint16_t Poly, bool Reflected, class Byte>
constexpr uint16_t crc16_bitwise(const Byte* data, size_t n, uint16_t crc) {
  for (size_t i = 0; i < n; ++i)
    crc = crc16_bitwise_update<Poly, Reflected>(crc, static_cast<uint8_t>(data[i]));
  return crc;
}

/// The same by nibbles.
template <uint16_t Poly, bool Reflected, class Byte>
constexpr uint16_t crc16_nibbles(const Byte* data, size_t n, uint16_t crc) {
  for (size_t i = 0; i < n; ++i)
    crc = crc16_nibble_update<Poly, Reflected>(crc, static_cast<uint8_t>(data[i]));
  return crc;
}

/// The nibble form equals the bitwise one for every byte from a register.
template <uint16_t Poly, bool Reflected>
constexpr bool crc16_nibbles_agree(uint16_t reg) {
  for (unsigned b = 0; b < 256; ++b) {
    const auto byte = static_cast<uint8_t>(b);
    if (crc16_nibble_update<Poly, Reflected>(reg, byte) != crc16_bitwise_update<Poly, Reflected>(reg, byte))
      return false;
  }
  return true;
}

// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, no xorout.
// Check value 0x29B1 over "123456789" (shared/reference/linux-hal.md §5).
inline constexpr uint16_t kCrc16Init = 0xFFFF;
inline constexpr uint16_t kCrc16Poly = 0x1021;

/// One byte into a running CRC-16/CCITT-FALSE (MSB first).
constexpr uint16_t crc16_update(uint16_t crc, uint8_t byte) {
  return crc16_nibble_update<kCrc16Poly, false>(crc, byte);
}

/// CRC-16/CCITT-FALSE over `n` bytes (uint8_t or char), continuing from `crc`.
template <class Byte>
constexpr uint16_t crc16(const Byte* data, size_t n, uint16_t crc = kCrc16Init) {
  return crc16_nibbles<kCrc16Poly, false>(data, n, crc);
}

static_assert(crc16("123456789", 9) == 0x29B1, "CRC-16/CCITT-FALSE check value");
static_assert(crc16_bitwise<kCrc16Poly, false>("123456789", 9, kCrc16Init) == 0x29B1, "bitwise definition");
static_assert(crc16_nibbles_agree<kCrc16Poly, false>(0xFFFF) && crc16_nibbles_agree<kCrc16Poly, false>(0x1D0F) &&
                  crc16_nibbles_agree<kCrc16Poly, false>(0x0000),
              "nibbles equal bits");

}  // namespace comms
