#pragma once
// Helpers shared by the comms tests.
#include <cstdint>
#include <random>
#include <vector>

#include "comms/frame.hpp"
#include "comms/messages.hpp"

namespace comms_test {

using Bytes = std::vector<uint8_t>;

inline Bytes random_bytes(std::mt19937& rng, size_t n, int zero_percent = 0) {
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> pct(0, 99);
  Bytes b(n);
  for (auto& x : b) x = (pct(rng) < zero_percent) ? 0 : static_cast<uint8_t>(byte(rng));
  return b;
}

/// Encode one frame into a vector (delimiter included).
inline Bytes frame_bytes(uint8_t id, uint16_t seq, const Bytes& payload) {
  uint8_t out[comms::kMaxWireFrame];
  const auto r = comms::encode_frame(id, seq, payload.data(), payload.size(), out, sizeof out);
  return r.ok() ? Bytes(out, out + r.size) : Bytes{};
}

template <class M>
Bytes message_frame(comms::FrameSender& s, const M& m) {
  uint8_t out[comms::kMaxWireFrame];
  const auto r = comms::encode_message(s, m, out, sizeof out);
  return r.ok() ? Bytes(out, out + r.size) : Bytes{};
}

/// Feed bytes, collecting (id, seq, payload) of every good frame.
struct Collected {
  uint8_t id;
  uint16_t seq;
  Bytes payload;
};
inline std::vector<Collected> feed_all(comms::FrameReceiver& rx, const Bytes& bytes) {
  std::vector<Collected> out;
  rx.feed(bytes.data(), bytes.size(), [&](const comms::FrameView& f) {
    out.push_back({f.message_id, f.seq, Bytes(f.payload, f.payload + f.length)});
  });
  return out;
}

}  // namespace comms_test
