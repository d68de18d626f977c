#include "comms/cobs.hpp"

namespace comms {

void CobsEncoder::close_block() {
  out_[code_pos_] = code_;
  code_pos_ = write_;
  code_ = 1;
  if (write_ >= cap_) {
    ok_ = false;
    return;
  }
  ++write_;
}

void CobsEncoder::put(uint8_t byte) {
  if (!ok_) return;
  if (byte == 0) {
    // The zero is implied by the block end: close the block, open the next.
    close_block();
    return;
  }
  if (write_ >= cap_) {
    ok_ = false;
    return;
  }
  out_[write_++] = byte;
  ++code_;
  if (code_ == 0xFF) {
    // 254 data bytes: a full block with no implied zero.
    close_block();
  }
}

CobsResult CobsEncoder::finish() {
  if (!ok_) return {0, false};
  out_[code_pos_] = code_;
  return {write_, true};
}

CobsResult cobs_encode(const uint8_t* in, size_t n, uint8_t* out, size_t cap) {
  CobsEncoder enc(out, cap);
  enc.put(in, n);
  return enc.finish();
}

CobsResult cobs_decode(const uint8_t* in, size_t n, uint8_t* out, size_t cap) {
  size_t r = 0;
  size_t w = 0;
  while (r < n) {
    const uint8_t code = in[r++];
    if (code == 0) return {w, false};
    for (uint8_t i = 1; i < code; ++i) {
      if (r >= n) return {w, false};  // block runs past the end: truncated
      const uint8_t b = in[r++];
      if (b == 0) return {w, false};
      if (w >= cap) return {w, false};
      out[w++] = b;
    }
    if (code != 0xFF && r < n) {
      if (w >= cap) return {w, false};
      out[w++] = 0;
    }
  }
  return {w, true};
}

}  // namespace comms
