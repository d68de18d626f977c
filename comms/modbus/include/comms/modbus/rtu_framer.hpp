#pragma once
// Receive-side RTU framing by silent intervals (Modbus over Serial Line
// V1.02 §2.5.1.1, Figures 13 and 14):
//   - a frame ends after at least 3.5 character times of silence (t3.5);
//   - a silence of more than 1.5 character times (t1.5) between two
//     characters of one frame makes the frame incomplete: it is discarded
//     when it ends, whatever its CRC;
//   - after power-up the receiver waits for t3.5 of silence before it accepts
//     a frame (the "initial" state): a frame already in flight is not picked
//     up halfway through;
//   - above 19200 baud the two timers are fixed at 750 µs and 1.750 ms.
//
// The caller stamps each byte with the time it finished arriving (`feed(byte,
// t_us)`, a UART receive interrupt's view) and calls `poll(now_us)` often
// enough to notice the end of a frame. Times are uint32 µs and wrap; all
// arithmetic is on differences, so poll() must run at least once every 2^31
// µs (35 min) while a frame is open (any loop does).
//
// Fixed buffers (two ADUs of 256 bytes: the frame being received and the one
// handed to the caller), no heap.
#include <cstddef>
#include <cstdint>

namespace modbus {

/// The largest RTU ADU: address + PDU (253) + CRC (§2.5.1.1 / Application
/// Protocol §4.1).
inline constexpr size_t kMaxAdu = 256;
/// Address + function + CRC: nothing shorter can be a request.
inline constexpr size_t kMinAdu = 4;

struct RtuTiming {
  uint32_t char_us = 0;   ///< one character (start + data + parity + stop bits)
  uint32_t t1_5_us = 0;   ///< inter-character limit inside a frame
  uint32_t t3_5_us = 0;   ///< end-of-frame silence
};

/// Timers for a line at `baud` with `bits_per_char` bits per character
/// (11 by the spec: 8E1 or 8N2, §2.5.1; 10 for the 8N1 lines the probe's
/// surface link also uses). Rounded up to whole µs. Above 19200 baud
/// t1.5 = 750 µs and t3.5 = 1750 µs (§2.5.1.1). baud 0 is treated as 1.
constexpr RtuTiming rtu_timing(uint32_t baud, uint32_t bits_per_char = 11) {
  if (baud == 0) baud = 1;
  if (bits_per_char == 0) bits_per_char = 11;
  const uint64_t b = baud;
  const uint64_t bits = bits_per_char;
  RtuTiming t;
  t.char_us = static_cast<uint32_t>((bits * 1'000'000u + b - 1) / b);
  if (baud > 19200) {
    t.t1_5_us = 750;
    t.t3_5_us = 1750;
  } else {
    // 1.5 and 3.5 characters: bits * 1e6 * 3 / (2 baud) and * 7 / (2 baud).
    t.t1_5_us = static_cast<uint32_t>((bits * 3'000'000u + 2 * b - 1) / (2 * b));
    t.t3_5_us = static_cast<uint32_t>((bits * 7'000'000u + 2 * b - 1) / (2 * b));
  }
  return t;
}

static_assert(rtu_timing(9600).t3_5_us == 4011 && rtu_timing(9600).t1_5_us == 1719);
static_assert(rtu_timing(19200).t3_5_us == 2006 && rtu_timing(38400).t3_5_us == 1750);

/// What happened to each candidate frame. Counters are never decremented.
struct RxCounters {
  uint32_t frames_ok = 0;      ///< CRC good, no timing or length fault ("bus message count", §6.1.2)
  uint32_t crc_errors = 0;     ///< well-timed, long enough, CRC wrong ("bus communication error count")
  uint32_t bad_frames = 0;     ///< gap_errors + overruns + too_short
  uint32_t gap_errors = 0;     ///< a silence > t1.5 inside the frame (discarded, §2.5.1.1)
  uint32_t overruns = 0;       ///< more than kMaxAdu bytes before t3.5 of silence
  uint32_t too_short = 0;      ///< fewer than kMinAdu bytes
  uint32_t initial_discarded = 0;  ///< bytes dropped while waiting for the first t3.5 of silence
};

/// A complete frame with a good CRC: address, PDU and the two CRC bytes.
/// `data` stays valid until the next feed()/poll() call that returns a frame.
struct RtuFrame {
  const uint8_t* data = nullptr;
  size_t size = 0;
};

class RtuFramer {
 public:
  explicit RtuFramer(const RtuTiming& timing) : timing_(timing) {}

  /// Enter the initial state at `now_us`: nothing is accepted before t3.5 of
  /// silence from now. A framer that was never reset starts in that state at
  /// its first feed() or poll().
  void reset(uint32_t now_us);

  /// A byte finished arriving at `t_us`. When the silence before it closes
  /// the frame in progress and that frame is good, returns true with it in
  /// `out`; the byte then starts the next frame.
  bool feed(uint8_t byte, uint32_t t_us, RtuFrame& out);

  /// Nothing arrived up to `now_us`. Returns true with the frame in progress
  /// in `out` when t3.5 of silence has ended it and it is good.
  bool poll(uint32_t now_us, RtuFrame& out);

  /// True while waiting for the first t3.5 of silence, or while a frame is
  /// being received (the line is not idle).
  bool busy() const { return state_ != State::kIdle; }
  const RtuTiming& timing() const { return timing_; }
  const RxCounters& counters() const { return counters_; }

 private:
  enum class State : uint8_t { kUnstarted, kInitial, kIdle, kReceiving };
  bool close(RtuFrame& out);
  /// Silence between a character that ended at last_t_us_ and one that
  /// ended at t_us (the new character's own time on the wire is not silence).
  uint32_t silence_before(uint32_t t_us) const;

  RtuTiming timing_;
  State state_ = State::kUnstarted;
  uint32_t last_t_us_ = 0;
  bool gap_error_ = false;
  bool overrun_ = false;
  size_t len_ = 0;
  uint8_t rx_[kMaxAdu]{};
  uint8_t done_[kMaxAdu]{};
  RxCounters counters_{};
};

}  // namespace modbus
