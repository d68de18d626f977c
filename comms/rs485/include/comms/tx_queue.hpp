#pragma once
// Bounded transmit queue: a fixed ring of encoded frames. push() never
// blocks: a frame that does not fit whole is dropped and counted, so the
// 204.8 Hz loop never waits for a slow line. Only whole frames enter the
// ring and bytes leave it strictly in order, so the line never carries a
// partial frame (a frame may be in flight across several drain() calls, but
// it is always completed).
#include <cstddef>
#include <cstdint>

#include "comms/frame.hpp"
#include "hal/status.hpp"

namespace comms {

struct TxCounters {
  uint32_t frames_queued = 0;   ///< frames accepted by push()
  uint32_t frames_dropped = 0;  ///< refused: no room (or not a frame)
  uint32_t bytes_dropped = 0;
  uint32_t bytes_sent = 0;      ///< handed to the port
  uint32_t high_water = 0;      ///< most bytes ever queued
  bool operator==(const TxCounters&) const = default;
};

template <size_t Capacity>
class TxQueue {
  static_assert(Capacity >= kMaxWireFrame, "must hold the largest frame");

 public:
  /// Queue one encoded frame (must end with its 0x00 delimiter). False and
  /// counted when it does not fit whole.
  bool push(const uint8_t* frame, size_t len) {
    if (frame == nullptr || len == 0 || frame[len - 1] != 0x00 || len > free()) {
      ++counters_.frames_dropped;
      counters_.bytes_dropped += static_cast<uint32_t>(len);
      return false;
    }
    for (size_t i = 0; i < len; ++i) buf_[(head_ + used_ + i) % Capacity] = frame[i];
    used_ += len;
    ++counters_.frames_queued;
    if (used_ > counters_.high_water) counters_.high_water = static_cast<uint32_t>(used_);
    return true;
  }
  bool push(const EncodeResult& r, const uint8_t* frame) {
    if (!r.ok()) {
      ++counters_.frames_dropped;
      return false;
    }
    return push(frame, r.size);
  }

  /// The oldest queued bytes that are contiguous in memory.
  size_t peek(const uint8_t*& data) const {
    data = buf_ + head_;
    const size_t to_end = Capacity - head_;
    return used_ < to_end ? used_ : to_end;
  }
  /// Remove `n` bytes the port accepted (n ≤ what peek() returned).
  void consume(size_t n) {
    if (n > used_) n = used_;
    head_ = (head_ + n) % Capacity;
    used_ -= n;
    counters_.bytes_sent += static_cast<uint32_t>(n);
  }

  /// Hand queued bytes to a non-blocking port (anything with
  /// `hal::Status write(const uint8_t*, size_t, size_t& written)`, e.g.
  /// hal::SerialPort) until it takes fewer than offered or the queue is
  /// empty. Returns the bytes written.
  template <class Port>
  size_t drain(Port& port) {
    size_t total = 0;
    while (used_ > 0) {
      const uint8_t* data = nullptr;
      const size_t n = peek(data);
      size_t written = 0;
      const hal::Status s = port.write(data, n, written);
      if (written > n) written = n;
      consume(written);
      total += written;
      if (s != hal::Status::kOk || written < n) break;
    }
    return total;
  }

  size_t size() const { return used_; }
  size_t free() const { return Capacity - used_; }
  bool empty() const { return used_ == 0; }
  static constexpr size_t capacity() { return Capacity; }
  const TxCounters& counters() const { return counters_; }

 private:
  uint8_t buf_[Capacity] = {};
  size_t head_ = 0;
  size_t used_ = 0;
  TxCounters counters_{};
};

/// Default size: about 90 ms of a 115200-baud line, > 12 telemetry frames.
inline constexpr size_t kDefaultTxQueueBytes = 1024;
using DefaultTxQueue = TxQueue<kDefaultTxQueueBytes>;

}  // namespace comms
