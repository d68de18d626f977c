#include <array>

#include "hal/trace/format.hpp"
#include "mathf/little_endian.hpp"

namespace hal::trace {
namespace {

// Tables for the reflected IEEE polynomial; the same CRC as zlib's crc32(),
// so `python3 -c "import zlib"` can check a trace by hand.
//
// Slicing-by-8 (Kounavis and Berry, "A Systematic Approach to Building High
// Performance Software-Based CRC Generators", 2005): kTables[k][b] is the CRC
// of byte b followed by k zero bytes, so eight bytes fold into the CRC with
// eight independent lookups instead of eight dependent ones. A replay reads
// ~216 trace bytes a tick; the byte-wise loop was ~4 % of a trace replay's
// instructions. Host only (hal_trace is not on the probe), so the 8 KiB of
// tables cost nothing on the board.
using Tables = std::array<std::array<uint32_t, 256>, 8>;

constexpr Tables make_tables() {
  Tables t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][i] = c;
  }
  for (uint32_t i = 0; i < 256; ++i) {
    for (size_t k = 1; k < 8; ++k) t[k][i] = t[0][t[k - 1][i] & 0xFFu] ^ (t[k - 1][i] >> 8);
  }
  return t;
}

constexpr Tables kTables = make_tables();

using namespace mathf::le;  // the formats' little-endian fields

}  // namespace

uint32_t crc32_update(uint32_t crc, const uint8_t* data, size_t len) {
  uint32_t c = ~crc;
  while (len >= 8) {
    const uint32_t lo = get_u32(data) ^ c;
    const uint32_t hi = get_u32(data + 4);
    c = kTables[7][lo & 0xFFu] ^ kTables[6][(lo >> 8) & 0xFFu] ^ kTables[5][(lo >> 16) & 0xFFu] ^
        kTables[4][lo >> 24] ^ kTables[3][hi & 0xFFu] ^ kTables[2][(hi >> 8) & 0xFFu] ^
        kTables[1][(hi >> 16) & 0xFFu] ^ kTables[0][hi >> 24];
    data += 8;
    len -= 8;
  }
  for (size_t i = 0; i < len; ++i) c = kTables[0][(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return ~c;
}

}  // namespace hal::trace
