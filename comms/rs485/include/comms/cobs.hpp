#pragma once
// Consistent Overhead Byte Stuffing (Cheshire & Baker). The encoded data holds
// no 0x00, so 0x00 delimits frames and a receiver resyncs at the next zero.
// Overhead: at most 1 + floor(n/254) bytes (exactly that when the data has no
// zero byte), so a frame's line time is known in advance.
#include <cstddef>
#include <cstdint>

namespace comms {

/// Worst-case COBS-encoded size of `n` bytes (without the 0x00 delimiter).
constexpr size_t cobs_max_encoded_size(size_t n) { return n + 1 + n / 254; }

struct CobsResult {
  size_t size = 0;  ///< bytes written
  bool ok = false;  ///< false: output too small, or (decode) malformed input
};

/// Encode `n` bytes into `out` (capacity `cap`). No delimiter is appended.
CobsResult cobs_encode(const uint8_t* in, size_t n, uint8_t* out, size_t cap);

/// Decode one COBS block sequence (without its delimiter). Fails on a 0x00
/// inside the input, on a code byte that runs past the end (truncated), or
/// when `out` is too small.
CobsResult cobs_decode(const uint8_t* in, size_t n, uint8_t* out, size_t cap);

/// Streaming encoder: put() bytes one at a time straight into the output
/// buffer (no intermediate copy of the frame), then finish().
class CobsEncoder {
 public:
  CobsEncoder(uint8_t* out, size_t cap) : out_(out), cap_(cap), ok_(cap >= 1) {}
  void put(uint8_t byte);
  void put(const uint8_t* data, size_t n) {
    for (size_t i = 0; i < n; ++i) put(data[i]);
  }
  /// Close the last block. Returns the encoded size (no delimiter).
  CobsResult finish();

 private:
  /// Writes the current block's code byte and opens the next block after it
  /// (its code byte's place taken); out of room: not ok.
  void close_block();

  uint8_t* out_;
  size_t cap_;
  size_t code_pos_ = 0;  ///< where the current block's code byte goes
  size_t write_ = 1;     ///< next data byte position
  uint8_t code_ = 1;     ///< 1 + data bytes in the current block
  bool ok_;
};

}  // namespace comms
