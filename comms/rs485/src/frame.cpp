#include "comms/frame.hpp"

namespace comms {

const char* to_string(EncodeError e) {
  switch (e) {
    case EncodeError::kNone: return "ok";
    case EncodeError::kPayloadTooLarge: return "payload too large";
    case EncodeError::kBufferTooSmall: return "buffer too small";
    case EncodeError::kBadPayload: return "bad payload";
  }
  return "?";
}

const char* to_string(RxError e) {
  switch (e) {
    case RxError::kNone: return "ok";
    case RxError::kCobs: return "cobs";
    case RxError::kLength: return "length";
    case RxError::kCrc: return "crc";
    case RxError::kVersion: return "version";
    case RxError::kOverflow: return "overflow";
  }
  return "?";
}

EncodeResult encode_frame(uint8_t message_id, uint16_t seq, const uint8_t* payload, size_t len,
                          uint8_t* out, size_t cap, uint8_t version) {
  if (len > kMaxPayload) return {0, EncodeError::kPayloadTooLarge};
  if (len > 0 && payload == nullptr) return {0, EncodeError::kBadPayload};
  if (cap < 1) return {0, EncodeError::kBufferTooSmall};
  // Leave room for the delimiter; COBS straight into the caller's buffer.
  CobsEncoder enc(out, cap - 1);
  const uint8_t header[kHeaderSize] = {version, message_id, static_cast<uint8_t>(seq),
                                       static_cast<uint8_t>(seq >> 8), static_cast<uint8_t>(len)};
  uint16_t crc = crc16(header, kHeaderSize);
  enc.put(header, kHeaderSize);
  crc = crc16(payload, len, crc);
  enc.put(payload, len);
  enc.put(static_cast<uint8_t>(crc));
  enc.put(static_cast<uint8_t>(crc >> 8));
  const CobsResult r = enc.finish();
  if (!r.ok) return {0, EncodeError::kBufferTooSmall};
  out[r.size] = 0x00;
  return {r.size + 1, EncodeError::kNone};
}

EncodeResult FrameSender::encode(uint8_t message_id, const uint8_t* payload, size_t len,
                                 uint8_t* out, size_t cap) {
  const EncodeResult r = encode_frame(message_id, next_seq_, payload, len, out, cap);
  if (r.ok()) next_seq_ = static_cast<uint16_t>(next_seq_ + 1);
  return r;
}

RxCounters RxCounters::since(const RxCounters& b) const {
  RxCounters d;
  d.bytes = bytes - b.bytes;
  d.frames_ok = frames_ok - b.frames_ok;
  d.cobs_errors = cobs_errors - b.cobs_errors;
  d.crc_errors = crc_errors - b.crc_errors;
  d.length_errors = length_errors - b.length_errors;
  d.version_errors = version_errors - b.version_errors;
  d.overflow_errors = overflow_errors - b.overflow_errors;
  d.seq_gaps = seq_gaps - b.seq_gaps;
  d.frames_missed = frames_missed - b.frames_missed;
  d.seq_backwards = seq_backwards - b.seq_backwards;
  return d;
}

void FrameReceiver::drop(RxError e) {
  last_error_ = e;
  switch (e) {
    case RxError::kCobs: ++counters_.cobs_errors; break;
    case RxError::kLength: ++counters_.length_errors; break;
    case RxError::kCrc: ++counters_.crc_errors; break;
    case RxError::kVersion: ++counters_.version_errors; break;
    case RxError::kOverflow: ++counters_.overflow_errors; break;
    case RxError::kNone: break;
  }
}

bool FrameReceiver::push(uint8_t byte) {
  ++counters_.bytes;
  if (byte != 0x00) {
    if (discarding_) return false;
    if (fill_ >= kMaxEncodedFrame) {
      // Too long to be a frame: count once, skip to the next delimiter.
      drop(RxError::kOverflow);
      discarding_ = true;
      fill_ = 0;
      return false;
    }
    encoded_[fill_++] = byte;
    return false;
  }
  // Delimiter: whatever was collected is one frame candidate.
  if (discarding_) {
    discarding_ = false;
    return false;
  }
  if (fill_ == 0) return false;  // idle fill
  const bool good = end_of_frame();
  fill_ = 0;
  return good;
}

bool FrameReceiver::end_of_frame() {
  const CobsResult d = cobs_decode(encoded_, fill_, raw_, kMaxRawFrame);
  if (!d.ok) {
    drop(RxError::kCobs);
    return false;
  }
  const size_t n = d.size;
  if (n < kHeaderSize + kCrcSize) {
    drop(RxError::kLength);
    return false;
  }
  const uint16_t want = crc16(raw_, n - kCrcSize);
  const auto got = static_cast<uint16_t>(raw_[n - 2] | (raw_[n - 1] << 8));
  if (want != got) {
    drop(RxError::kCrc);
    return false;
  }
  if (raw_[0] != kFrameVersion) {
    drop(RxError::kVersion);
    return false;
  }
  const size_t length = raw_[4];
  if (length != n - kHeaderSize - kCrcSize) {
    drop(RxError::kLength);
    return false;
  }
  const auto seq = static_cast<uint16_t>(raw_[2] | (raw_[3] << 8));
  if (have_seq_ && seq != expected_seq_) {
    // Distance forward modulo 2^16: less than half the range is a gap (frames
    // lost), the rest is a step back (repeat, reorder, sender restart).
    const auto ahead = static_cast<uint16_t>(seq - expected_seq_);
    if (ahead < 0x8000u) {
      ++counters_.seq_gaps;
      counters_.frames_missed += ahead;
    } else {
      ++counters_.seq_backwards;
    }
  }
  have_seq_ = true;
  expected_seq_ = static_cast<uint16_t>(seq + 1);
  ++counters_.frames_ok;
  frame_.version = raw_[0];
  frame_.message_id = raw_[1];
  frame_.seq = seq;
  frame_.length = length;
  frame_.payload = raw_ + kHeaderSize;
  return true;
}

}  // namespace comms
