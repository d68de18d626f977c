#include <gtest/gtest.h>

#include <random>

#include "comms/tx_queue.hpp"
#include "hal/serial.hpp"
#include "test_util.hpp"

using namespace comms;
using comms_test::Bytes;

namespace {

/// A slow line: accepts at most `per_call` bytes per write.
class SlowPort final : public hal::SerialPort {
 public:
  explicit SlowPort(size_t per_call) : per_call_(per_call) {}
  hal::Status write(const uint8_t* data, size_t len, size_t& written) override {
    written = len < per_call_ ? len : per_call_;
    wire.insert(wire.end(), data, data + written);
    return hal::Status::kOk;
  }
  hal::Status read(uint8_t*, size_t, size_t& got, uint32_t) override {
    got = 0;
    return hal::Status::kTimeout;
  }
  hal::Status set_direction(hal::SerialDirection) override { return hal::Status::kOk; }
  Bytes wire;

 private:
  size_t per_call_;
};

}  // namespace

TEST(TxQueue, DropsWholeFramesAndCountsThem) {
  TxQueue<300> q;
  FrameSender tx;
  Telemetry t;
  uint8_t out[kMaxWireFrame];
  int accepted = 0;
  int dropped = 0;
  uint32_t dropped_bytes = 0;
  for (int i = 0; i < 10; ++i) {
    t.tick = static_cast<uint32_t>(i);
    const auto r = encode_message(tx, t, out, sizeof out);
    ASSERT_TRUE(r.ok());
    if (q.push(out, r.size)) {
      ++accepted;
    } else {
      ++dropped;
      dropped_bytes += static_cast<uint32_t>(r.size);
    }
  }
  EXPECT_EQ(accepted, 300 / static_cast<int>(frame_wire_size(wire_size<Telemetry>())));
  EXPECT_EQ(q.counters().frames_queued, static_cast<uint32_t>(accepted));
  EXPECT_EQ(q.counters().frames_dropped, static_cast<uint32_t>(dropped));
  EXPECT_EQ(q.counters().bytes_dropped, dropped_bytes);
  EXPECT_LE(q.size(), q.capacity());

  // Everything queued reaches the line as whole frames; the drops show as one
  // sequence gap of `dropped` frames at the receiver... here drops were all at
  // the end, so the receiver sees none of them yet.
  SlowPort port(7);
  while (!q.empty()) q.drain(port);
  FrameReceiver rx;
  const auto got = comms_test::feed_all(rx, port.wire);
  EXPECT_EQ(static_cast<int>(got.size()), accepted);
  EXPECT_EQ(rx.counters().bad_frames(), 0u);
  // The next frame after the drops reveals them as a gap.
  const auto r = encode_message(tx, t, out, sizeof out);
  ASSERT_TRUE(q.push(out, r.size));
  while (!q.empty()) q.drain(port);
  comms_test::feed_all(rx, Bytes(port.wire.end() - static_cast<long>(r.size), port.wire.end()));
  EXPECT_EQ(rx.counters().seq_gaps, 1u);
  EXPECT_EQ(rx.counters().frames_missed, static_cast<uint32_t>(dropped));
}

TEST(TxQueue, RefusesNonFrames) {
  TxQueue<kMaxWireFrame> q;
  const uint8_t no_delimiter[] = {1, 2, 3};
  EXPECT_FALSE(q.push(no_delimiter, sizeof no_delimiter));
  EXPECT_FALSE(q.push(nullptr, 0));
  EXPECT_FALSE(q.push(EncodeResult{0, EncodeError::kBadPayload}, no_delimiter));
  EXPECT_EQ(q.counters().frames_dropped, 3u);
  EXPECT_TRUE(q.empty());
}

TEST(TxQueue, WrapsAroundUnderASlowLineWithoutLosingOrder) {
  std::mt19937 rng(4);
  TxQueue<512> q;
  FrameSender tx;
  SlowPort port(13);
  int pushed = 0;
  for (int i = 0; i < 2000; ++i) {
    const Bytes p = comms_test::random_bytes(rng, 1 + static_cast<size_t>(i) % 90, 10);
    uint8_t out[kMaxWireFrame];
    const auto r = tx.encode(0x01, p.data(), p.size(), out, sizeof out);
    if (q.push(r, out)) ++pushed;
    q.drain(port);  // a slow line: 13 bytes per tick
  }
  while (!q.empty()) q.drain(port);
  EXPECT_EQ(pushed + static_cast<int>(q.counters().frames_dropped), 2000);
  EXPECT_GT(q.counters().frames_dropped, 0u);
  // One more frame into the empty queue, so no drop hides at the end.
  {
    const uint8_t p[] = {1};
    uint8_t out[kMaxWireFrame];
    ASSERT_TRUE(q.push(tx.encode(0x01, p, 1, out, sizeof out), out));
    ++pushed;
    while (!q.empty()) q.drain(port);
  }
  FrameReceiver rx;
  const auto got = comms_test::feed_all(rx, port.wire);
  EXPECT_EQ(static_cast<int>(got.size()), pushed);
  EXPECT_EQ(rx.counters().bad_frames(), 0u) << "never a partial frame on the wire";
  // Every drop is seen as missing sequence numbers at the receiver.
  EXPECT_EQ(rx.counters().frames_missed, q.counters().frames_dropped);
  EXPECT_EQ(q.counters().bytes_sent, port.wire.size());
  EXPECT_LE(q.counters().high_water, 512u);
}
