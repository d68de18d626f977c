#pragma once
// The surface-link frame (README.md "Frame format"):
//
//   raw   = version u8 | message id u8 | sequence u16 LE | length u8 |
//           payload[length] | CRC-16/CCITT-FALSE u16 LE over header+payload
//   wire  = COBS(raw) | 0x00
//
// Fixed buffers, no heap, no exceptions. Every decode check (COBS, length,
// CRC, version, sequence) lives in FrameReceiver::push and nowhere else.
#include <cstddef>
#include <cstdint>

#include "comms/cobs.hpp"
#include "comms/crc16.hpp"

namespace comms {

inline constexpr uint8_t kFrameVersion = 1;
inline constexpr size_t kHeaderSize = 5;    ///< version, id, seq (2), length
inline constexpr size_t kCrcSize = 2;
/// Largest payload. Chosen so a raw frame (≤ 247 bytes) fits one COBS block:
/// every frame's COBS overhead is exactly one byte.
inline constexpr size_t kMaxPayload = 240;
inline constexpr size_t kMaxRawFrame = kHeaderSize + kMaxPayload + kCrcSize;
inline constexpr size_t kMaxEncodedFrame = cobs_max_encoded_size(kMaxRawFrame);
/// Bytes on the wire for the largest frame, delimiter included.
inline constexpr size_t kMaxWireFrame = kMaxEncodedFrame + 1;
static_assert(kMaxRawFrame == 247 && kMaxRawFrame <= 254, "one COBS block per frame");
static_assert(kMaxWireFrame == 249);
static_assert(kMaxPayload <= 0xFF, "length is one byte");

/// Bytes on the wire (worst-case COBS, delimiter included) for a payload size.
constexpr size_t frame_wire_size(size_t payload_len) {
  return cobs_max_encoded_size(kHeaderSize + payload_len + kCrcSize) + 1;
}

enum class EncodeError : uint8_t {
  kNone = 0,
  kPayloadTooLarge,  ///< length > kMaxPayload
  kBufferTooSmall,   ///< out cannot hold the encoded frame
  kBadPayload,       ///< the message could not be serialised (NaN, bad enum...)
};
const char* to_string(EncodeError e);

struct EncodeResult {
  size_t size = 0;  ///< bytes written including the 0x00 delimiter
  EncodeError error = EncodeError::kNone;
  constexpr bool ok() const { return error == EncodeError::kNone; }
};

/// Encode one frame into `out` (capacity `cap`), delimiter included. A
/// buffer of kMaxWireFrame bytes always suffices.
EncodeResult encode_frame(uint8_t message_id, uint16_t seq, const uint8_t* payload, size_t len,
                          uint8_t* out, size_t cap, uint8_t version = kFrameVersion);

/// The sending end of one stream: stamps consecutive sequence numbers
/// (wrapping at 16 bits). A sequence number is used only when the frame was
/// encoded, so a gap at the receiver always means a frame lost after encoding
/// (a TX-queue drop or the line).
class FrameSender {
 public:
  explicit FrameSender(uint16_t first_seq = 0) : next_seq_(first_seq) {}
  EncodeResult encode(uint8_t message_id, const uint8_t* payload, size_t len, uint8_t* out,
                      size_t cap);
  uint16_t next_seq() const { return next_seq_; }

 private:
  uint16_t next_seq_;
};

/// A decoded frame. `payload` points into the receiver and stays valid until
/// the next byte is pushed.
struct FrameView {
  uint8_t version = 0;
  uint8_t message_id = 0;
  uint16_t seq = 0;
  const uint8_t* payload = nullptr;
  size_t length = 0;
};

/// Why a frame was dropped.
enum class RxError : uint8_t {
  kNone = 0,
  kCobs,      ///< malformed COBS (bad code byte, truncated block)
  kLength,    ///< shorter than header+CRC, or length field ≠ payload size
  kCrc,       ///< CRC mismatch
  kVersion,   ///< unknown frame version (CRC good)
  kOverflow,  ///< more than kMaxEncodedFrame bytes before a delimiter
};
const char* to_string(RxError e);

/// Link-quality counters of one receiving stream. Never decremented: to
/// "reset" them, keep a baseline and report `since(baseline)`.
struct RxCounters {
  /// Every byte pushed. 64 bits: a surface reading a link for weeks passes
  /// 4 GiB (at 115200 baud, in about 4.3 days); not sent on the wire.
  uint64_t bytes = 0;
  uint32_t frames_ok = 0;
  uint32_t cobs_errors = 0;
  uint32_t crc_errors = 0;
  uint32_t length_errors = 0;
  uint32_t version_errors = 0;
  uint32_t overflow_errors = 0;
  uint32_t seq_gaps = 0;         ///< times the sequence jumped forward
  uint32_t frames_missed = 0;    ///< sequence numbers skipped by those jumps
  uint32_t seq_backwards = 0;    ///< repeats, reordering or a sender restart
  uint32_t bad_frames() const {
    return cobs_errors + crc_errors + length_errors + version_errors + overflow_errors;
  }
  /// Counts accumulated since `baseline` (unsigned wrap-safe).
  RxCounters since(const RxCounters& baseline) const;
  bool operator==(const RxCounters&) const = default;
};

/// Streaming receiver: push bytes as they arrive; each 0x00 ends a frame
/// candidate. A bad candidate is counted by class and dropped; the receiver
/// is then already in sync for the next frame (the delimiter that ended the
/// bad one is the start of the next). Empty candidates (0x00 0x00) are idle
/// fill, not errors: a sender may lead with 0x00 to flush a partial frame.
class FrameReceiver {
 public:
  /// Push one byte. True when it completed a good frame, available through
  /// frame() until the next push.
  bool push(uint8_t byte);
  const FrameView& frame() const { return frame_; }

  /// Push a chunk; calls `on_frame(const FrameView&)` for every good frame.
  /// Returns the number of good frames.
  template <class Handler>
  size_t feed(const uint8_t* data, size_t n, Handler&& on_frame) {
    size_t frames = 0;
    for (size_t i = 0; i < n; ++i) {
      if (push(data[i])) {
        ++frames;
        on_frame(frame_);
      }
    }
    return frames;
  }

  const RxCounters& counters() const { return counters_; }
  /// Why the last dropped frame was dropped.
  RxError last_error() const { return last_error_; }
  /// The sequence expected next (meaningful once a frame was received).
  uint16_t expected_seq() const { return expected_seq_; }
  /// Forget the expected sequence (e.g. after the peer announced a restart):
  /// the next good frame sets it without counting a gap.
  void resync_sequence() { have_seq_ = false; }

 private:
  void drop(RxError e);
  bool end_of_frame();

  uint8_t encoded_[kMaxEncodedFrame] = {};
  uint8_t raw_[kMaxRawFrame] = {};
  size_t fill_ = 0;
  bool discarding_ = false;  ///< overflowed: skip to the next delimiter
  bool have_seq_ = false;
  uint16_t expected_seq_ = 0;
  RxError last_error_ = RxError::kNone;
  RxCounters counters_{};
  FrameView frame_{};
};

}  // namespace comms
