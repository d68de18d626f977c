#pragma once
// Helpers for the Modbus tests: build request ADUs (CRC appended) and pick
// responses apart.
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "comms/modbus/crc.hpp"
#include "comms/modbus/slave.hpp"

namespace modbus_test {

using Bytes = std::vector<uint8_t>;

inline Bytes adu(std::initializer_list<uint8_t> body) {
  Bytes b(body);
  const uint16_t c = modbus::crc(b.data(), b.size());
  b.push_back(static_cast<uint8_t>(c & 0xFF));
  b.push_back(static_cast<uint8_t>(c >> 8));
  return b;
}

inline Bytes with_crc(Bytes b) {
  const uint16_t c = modbus::crc(b.data(), b.size());
  b.push_back(static_cast<uint8_t>(c & 0xFF));
  b.push_back(static_cast<uint8_t>(c >> 8));
  return b;
}

inline Bytes bytes(const modbus::Response& r) { return Bytes(r.bytes, r.bytes + r.size); }

inline uint16_t be16(const Bytes& b, size_t at) { return static_cast<uint16_t>((b[at] << 8) | b[at + 1]); }

}  // namespace modbus_test
