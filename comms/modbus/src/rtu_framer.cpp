#include "comms/modbus/rtu_framer.hpp"

#include <cstring>

#include "comms/modbus/crc.hpp"

namespace modbus {

void RtuFramer::reset(uint32_t now_us) {
  state_ = State::kInitial;
  last_t_us_ = now_us;
  len_ = 0;
  gap_error_ = false;
  overrun_ = false;
}

uint32_t RtuFramer::silence_before(uint32_t t_us) const {
  const uint32_t dt = t_us - last_t_us_;  // wraps correctly (unsigned)
  // A time before last_t_us_ (dt ≥ 2^31) is a caller stamping out of order
  // (several bytes of one read stamped with one clock read): no silence.
  if (dt >= 0x8000'0000u) return 0;
  return dt > timing_.char_us ? dt - timing_.char_us : 0;
}

bool RtuFramer::close(RtuFrame& out) {
  // The frame in progress has ended (≥ t3.5 of silence). Checks in a fixed
  // order; each bad frame is counted in exactly one class.
  state_ = State::kIdle;
  const size_t n = len_;
  len_ = 0;
  const bool gap = gap_error_, overrun = overrun_;
  gap_error_ = overrun_ = false;
  if (overrun) {
    ++counters_.overruns;
    ++counters_.bad_frames;
    return false;
  }
  if (gap) {
    ++counters_.gap_errors;
    ++counters_.bad_frames;
    return false;
  }
  if (n < kMinAdu) {
    ++counters_.too_short;
    ++counters_.bad_frames;
    return false;
  }
  if (!crc_ok(rx_, n)) {
    ++counters_.crc_errors;
    return false;
  }
  ++counters_.frames_ok;
  std::memcpy(done_, rx_, n);
  out.data = done_;
  out.size = n;
  return true;
}

bool RtuFramer::poll(uint32_t now_us, RtuFrame& out) {
  if (state_ == State::kUnstarted) {
    reset(now_us);
    return false;
  }
  const uint32_t dt = now_us - last_t_us_;
  if (dt >= 0x8000'0000u || dt < timing_.t3_5_us) return false;
  // poll's time is not a character's end: the whole interval is silence.
  switch (state_) {
    case State::kInitial: state_ = State::kIdle; return false;
    case State::kReceiving: return close(out);
    default: return false;
  }
}

bool RtuFramer::feed(uint8_t byte, uint32_t t_us, RtuFrame& out) {
  bool emitted = false;
  if (state_ == State::kUnstarted) {
    // Nothing is known about the line before this byte: it may be the middle
    // of a frame. Wait for t3.5 of silence after it (§2.5.1.1, Figure 14).
    reset(t_us);
    ++counters_.initial_discarded;
    return false;
  }
  const uint32_t silence = silence_before(t_us);
  switch (state_) {
    case State::kInitial:
      if (silence < timing_.t3_5_us) {
        // Still inside whatever was on the line: restart the wait.
        ++counters_.initial_discarded;
        last_t_us_ = t_us;
        return false;
      }
      state_ = State::kIdle;
      break;
    case State::kReceiving:
      if (silence >= timing_.t3_5_us) {
        emitted = close(out);  // the silence ended that frame; this byte starts a new one
      } else if (silence > timing_.t1_5_us) {
        gap_error_ = true;  // §2.5.1.1: frame incomplete, discard at its end
      }
      break;
    default: break;
  }
  if (state_ == State::kIdle) {
    state_ = State::kReceiving;
    len_ = 0;
  }
  if (len_ < kMaxAdu) {
    rx_[len_++] = byte;
  } else {
    overrun_ = true;
  }
  last_t_us_ = t_us;
  return emitted;
}

}  // namespace modbus
