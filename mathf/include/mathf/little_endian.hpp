#pragma once
// Little-endian fields of the probe's binary formats (calibration blob,
// sample pack, SPI trace), independent of the host's byte order and struct
// layout: one definition for every writer and reader. Header-only, no heap.
#include <bit>
#include <cstdint>

namespace mathf::le {

inline void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v & 0xFFu);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>((v >> (8 * i)) & 0xFFu);
}
inline void put_u64(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<uint8_t>((v >> (8 * i)) & 0xFFu);
}
inline void put_f32(uint8_t* p, float v) { put_u32(p, std::bit_cast<uint32_t>(v)); }
inline void put_f64(uint8_t* p, double v) { put_u64(p, std::bit_cast<uint64_t>(v)); }

inline uint16_t get_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
inline uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}
inline uint64_t get_u64(const uint8_t* p) {
  return static_cast<uint64_t>(get_u32(p)) | (static_cast<uint64_t>(get_u32(p + 4)) << 32);
}
inline float get_f32(const uint8_t* p) { return std::bit_cast<float>(get_u32(p)); }
inline double get_f64(const uint8_t* p) { return std::bit_cast<double>(get_u64(p)); }

}  // namespace mathf::le
