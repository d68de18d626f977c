#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <random>

#include "comms/crc16.hpp"
#include "comms/frame.hpp"
#include "test_util.hpp"

using namespace comms;
using comms_test::Bytes;
using comms_test::feed_all;
using comms_test::frame_bytes;

TEST(Crc16, CheckValue) {
  const char* check = "123456789";
  EXPECT_EQ(crc16(check, std::strlen(check)), 0x29B1);
  const uint8_t empty[1] = {};
  EXPECT_EQ(crc16(empty, 0), 0xFFFF) << "init, no xorout";
  // Running CRC equals one-shot CRC.
  uint16_t crc = kCrc16Init;
  for (size_t i = 0; i < 9; ++i) crc = crc16_update(crc, static_cast<uint8_t>(check[i]));
  EXPECT_EQ(crc, 0x29B1);
}

TEST(Frame, LayoutIsAsDocumented) {
  // A zero-free frame so the COBS output is the raw frame behind one code byte.
  const Bytes payload{0x11, 0x22, 0x33};
  const Bytes wire = frame_bytes(0x05, 0x0201, payload);
  const uint8_t raw[] = {kFrameVersion, 0x05, 0x01, 0x02, 0x03, 0x11, 0x22, 0x33};
  const uint16_t crc = crc16(raw, sizeof raw);
  ASSERT_NE(static_cast<uint8_t>(crc), 0);
  ASSERT_NE(static_cast<uint8_t>(crc >> 8), 0);
  const Bytes want{0x0B, kFrameVersion, 0x05, 0x01, 0x02, 0x03, 0x11, 0x22, 0x33,
                   static_cast<uint8_t>(crc), static_cast<uint8_t>(crc >> 8), 0x00};
  EXPECT_EQ(wire, want);
  EXPECT_EQ(wire.size(), frame_wire_size(payload.size()));
}

TEST(Frame, EncodeErrors) {
  uint8_t payload[kMaxPayload + 1] = {};
  uint8_t out[kMaxWireFrame];
  EXPECT_EQ(encode_frame(1, 0, payload, kMaxPayload + 1, out, sizeof out).error,
            EncodeError::kPayloadTooLarge);
  EXPECT_TRUE(encode_frame(1, 0, payload, kMaxPayload, out, sizeof out).ok());
  EXPECT_EQ(encode_frame(1, 0, payload, 10, out, 12).error, EncodeError::kBufferTooSmall);
  EXPECT_EQ(encode_frame(1, 0, payload, 10, out, 0).error, EncodeError::kBufferTooSmall);
  EXPECT_EQ(encode_frame(1, 0, nullptr, 10, out, sizeof out).error, EncodeError::kBadPayload);
  // Exactly the worst-case size is enough for a zero-free payload.
  uint8_t ones[20];
  std::memset(ones, 0xA5, sizeof ones);
  uint8_t tight[frame_wire_size(20)];
  EXPECT_TRUE(encode_frame(0x21, 0x2121, ones, sizeof ones, tight, sizeof tight).ok());
}

TEST(Frame, ReceiveRoundTripAllSizes) {
  std::mt19937 rng(3);
  FrameReceiver rx;
  FrameSender tx;
  Bytes stream;
  std::vector<Bytes> sent;
  for (size_t n = 0; n <= kMaxPayload; ++n) {
    Bytes p = comms_test::random_bytes(rng, n, 20);
    uint8_t out[kMaxWireFrame];
    const auto r = tx.encode(0x01, p.data(), p.size(), out, sizeof out);
    ASSERT_TRUE(r.ok());
    ASSERT_LE(r.size, frame_wire_size(n));
    stream.insert(stream.end(), out, out + r.size);
    sent.push_back(p);
  }
  const auto got = feed_all(rx, stream);
  ASSERT_EQ(got.size(), sent.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].payload, sent[i]);
    EXPECT_EQ(got[i].seq, i);
  }
  EXPECT_EQ(rx.counters().frames_ok, sent.size());
  EXPECT_EQ(rx.counters().bad_frames(), 0u);
  EXPECT_EQ(rx.counters().seq_gaps, 0u);
  EXPECT_EQ(rx.counters().bytes, stream.size());
}

TEST(Frame, ByteAtATimeEqualsChunks) {
  const Bytes f = frame_bytes(0x03, 9, {1, 2, 0, 4});
  FrameReceiver rx;
  int frames = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    const bool done = rx.push(f[i]);
    EXPECT_EQ(done, i + 1 == f.size());
    if (done) {
      ++frames;
      EXPECT_EQ(rx.frame().message_id, 0x03);
      EXPECT_EQ(rx.frame().seq, 9);
      EXPECT_EQ(Bytes(rx.frame().payload, rx.frame().payload + rx.frame().length), (Bytes{1, 2, 0, 4}));
    }
  }
  EXPECT_EQ(frames, 1);
}

TEST(Frame, IdleDelimitersAreNotErrors) {
  FrameReceiver rx;
  Bytes s{0, 0, 0};
  const Bytes f = frame_bytes(1, 0, {7});
  s.insert(s.end(), f.begin(), f.end());
  s.push_back(0);
  EXPECT_EQ(feed_all(rx, s).size(), 1u);
  EXPECT_EQ(rx.counters().bad_frames(), 0u);
}

TEST(Frame, EachErrorClassCountedThenResync) {
  const Bytes good = frame_bytes(0x02, 100, {1, 2, 3, 4, 5});

  struct Case {
    const char* name;
    Bytes garbage;
    RxError want;
  };
  // Bad COBS: code byte promises more bytes than arrive.
  const Bytes bad_cobs{0x09, 0x11, 0x22};
  // Too short to hold header + CRC.
  const Bytes short_frame{0x03, 0x11, 0x22};
  // Good COBS, wrong CRC (flip a payload bit of a valid frame).
  Bytes bad_crc(good.begin(), good.end() - 1);
  bad_crc[7] ^= 0x01;
  // Unknown version with a valid CRC.
  Bytes bad_version = frame_bytes(0x02, 100, {1, 2, 3});
  {
    uint8_t out[kMaxWireFrame];
    const uint8_t p[] = {1, 2, 3};
    const auto r = encode_frame(0x02, 100, p, 3, out, sizeof out, 9);
    bad_version.assign(out, out + r.size - 1);
  }
  // Length field disagreeing with the payload (valid CRC): build the raw
  // frame by hand.
  Bytes bad_length;
  {
    uint8_t raw[] = {kFrameVersion, 0x02, 1, 0, 9, 0xAA, 0xBB, 0, 0};
    const uint16_t crc = crc16(raw, 7);
    raw[7] = static_cast<uint8_t>(crc);
    raw[8] = static_cast<uint8_t>(crc >> 8);
    uint8_t enc[16];
    const auto r = cobs_encode(raw, sizeof raw, enc, sizeof enc);
    bad_length.assign(enc, enc + r.size);
  }
  // Overflow: more non-zero bytes than any frame.
  const Bytes overflow(kMaxEncodedFrame + 50, 0x55);

  const Case cases[] = {
      {"cobs", bad_cobs, RxError::kCobs},         {"short", short_frame, RxError::kLength},
      {"crc", bad_crc, RxError::kCrc},            {"version", bad_version, RxError::kVersion},
      {"length", bad_length, RxError::kLength},   {"overflow", overflow, RxError::kOverflow},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    FrameReceiver rx;
    Bytes s = c.garbage;
    s.push_back(0x00);  // the garbage ends at a delimiter...
    s.insert(s.end(), good.begin(), good.end());  // ...and the next good frame follows
    const auto got = feed_all(rx, s);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].payload, (Bytes{1, 2, 3, 4, 5}));
    EXPECT_EQ(rx.counters().bad_frames(), 1u);
    EXPECT_EQ(rx.last_error(), c.want);
    const RxCounters& k = rx.counters();
    const uint32_t by_class[] = {k.cobs_errors, k.length_errors, k.crc_errors, k.version_errors,
                                 k.overflow_errors};
    const RxError order[] = {RxError::kCobs, RxError::kLength, RxError::kCrc, RxError::kVersion,
                             RxError::kOverflow};
    for (int i = 0; i < 5; ++i) EXPECT_EQ(by_class[i], order[i] == c.want ? 1u : 0u) << i;
  }
}

TEST(Frame, TruncatedFramesLoseOnlyThemselves) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const Bytes p = comms_test::random_bytes(rng, 1 + static_cast<size_t>(trial) % 60, 15);
    const Bytes f = frame_bytes(0x01, 1, p);
    // Cut the frame short (drop its tail, delimiter included), then a good one.
    std::uniform_int_distribution<size_t> cut(1, f.size() - 2);
    Bytes s(f.begin(), f.begin() + static_cast<long>(cut(rng)));
    s.push_back(0x00);
    const Bytes next = frame_bytes(0x01, 2, {9, 9});
    s.insert(s.end(), next.begin(), next.end());
    FrameReceiver rx;
    const auto got = feed_all(rx, s);
    ASSERT_EQ(got.size(), 1u) << trial;
    EXPECT_EQ(got[0].seq, 2);
    EXPECT_EQ(rx.counters().bad_frames(), 1u) << trial;
  }
}

TEST(Frame, FlippedBitsAreCaughtAndCounted) {
  std::mt19937 rng(5);
  int caught = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const Bytes p = comms_test::random_bytes(rng, 40, 10);
    Bytes f = frame_bytes(0x01, static_cast<uint16_t>(trial), p);
    // Flip one bit in the encoded body (not the delimiter). A flip that makes
    // a 0x00 splits the frame in two candidates: both must be dropped.
    std::uniform_int_distribution<size_t> pos(0, f.size() - 2);
    std::uniform_int_distribution<int> bit(0, 7);
    f[pos(rng)] ^= static_cast<uint8_t>(1 << bit(rng));
    const Bytes next = frame_bytes(0x01, 1000, {1, 2, 3});
    f.insert(f.end(), next.begin(), next.end());
    FrameReceiver rx;
    const auto got = feed_all(rx, f);
    ASSERT_EQ(got.size(), 1u) << "only the untouched frame survives, trial " << trial;
    EXPECT_EQ(got[0].seq, 1000);
    EXPECT_GE(rx.counters().bad_frames(), 1u);
    EXPECT_LE(rx.counters().bad_frames(), 2u);
    caught += static_cast<int>(rx.counters().bad_frames());
  }
  EXPECT_GE(caught, 500);
}

TEST(Frame, ResyncAfterRandomGarbage) {
  std::mt19937 rng(9);
  FrameSender tx;
  FrameReceiver rx;
  Bytes s;
  int good_sent = 0;
  for (int i = 0; i < 300; ++i) {
    if (i % 3 == 0) {
      // Random garbage, up to 600 bytes (can exceed a frame: overflow), with
      // and without zeros.
      std::uniform_int_distribution<size_t> len(1, 600);
      const Bytes g = comms_test::random_bytes(rng, len(rng), i % 2 ? 0 : 5);
      s.insert(s.end(), g.begin(), g.end());
      s.push_back(0x00);  // garbage ends somewhere; a delimiter eventually comes
    }
    const Bytes p = comms_test::random_bytes(rng, 30, 10);
    uint8_t out[kMaxWireFrame];
    const auto r = tx.encode(0x01, p.data(), p.size(), out, sizeof out);
    s.insert(s.end(), out, out + r.size);
    ++good_sent;
  }
  const auto got = feed_all(rx, s);
  // Random garbage has a 1 in 65536 chance per candidate of passing the CRC;
  // with the checks on version and length it does not happen with this seed.
  EXPECT_EQ(static_cast<int>(got.size()), good_sent);
  EXPECT_EQ(rx.counters().frames_ok, static_cast<uint32_t>(good_sent));
  EXPECT_GE(rx.counters().bad_frames(), 100u);
  EXPECT_EQ(rx.counters().seq_gaps, 0u);
}

TEST(Frame, SequenceGapsCountedAndWrap) {
  FrameReceiver rx;
  auto send = [&](uint16_t seq) { return feed_all(rx, frame_bytes(1, seq, {1})).size(); };
  EXPECT_EQ(send(10), 1u);  // first frame sets the expectation
  EXPECT_EQ(rx.counters().seq_gaps, 0u);
  send(11);
  send(14);  // 12, 13 lost
  EXPECT_EQ(rx.counters().seq_gaps, 1u);
  EXPECT_EQ(rx.counters().frames_missed, 2u);
  // Wrap at 16 bits: 65534, 65535, 0, 1 is continuous.
  FrameReceiver w;
  for (uint16_t s : {uint16_t{65534}, uint16_t{65535}, uint16_t{0}, uint16_t{1}})
    feed_all(w, frame_bytes(1, s, {1}));
  EXPECT_EQ(w.counters().seq_gaps, 0u);
  EXPECT_EQ(w.counters().frames_ok, 4u);
  // A gap across the wrap: 65535 → 2 misses 0 and 1.
  feed_all(w, frame_bytes(1, 65535, {1}));  // backwards from 2 (expected)
  EXPECT_EQ(w.counters().seq_backwards, 1u);
  feed_all(w, frame_bytes(1, 2, {1}));
  EXPECT_EQ(w.counters().seq_gaps, 1u);
  EXPECT_EQ(w.counters().frames_missed, 2u);
  // A repeat is a step back, not 65535 lost frames.
  feed_all(w, frame_bytes(1, 2, {1}));
  EXPECT_EQ(w.counters().seq_backwards, 2u);
  EXPECT_EQ(w.counters().frames_missed, 2u);
  // After resync_sequence() the next frame sets the expectation silently.
  w.resync_sequence();
  feed_all(w, frame_bytes(1, 40000, {1}));
  EXPECT_EQ(w.counters().seq_gaps, 1u);
  EXPECT_EQ(w.expected_seq(), 40001);
}

TEST(Frame, SenderSequenceWrapsAndSkipsFailedEncodes) {
  FrameSender tx(65535);
  uint8_t out[kMaxWireFrame];
  const uint8_t p[1] = {1};
  EXPECT_TRUE(tx.encode(1, p, 1, out, sizeof out).ok());
  EXPECT_EQ(tx.next_seq(), 0);
  EXPECT_FALSE(tx.encode(1, p, 1, out, 3).ok());
  EXPECT_EQ(tx.next_seq(), 0) << "a failed encode uses no sequence number";
}

TEST(Frame, TheByteCountDoesNotWrapPast4GiB) {
  // A surface on a link for days passes 2^32 bytes: the count goes on, and a
  // baseline taken before 4 GiB still gives the bytes since it.
  static_assert(std::numeric_limits<decltype(RxCounters::bytes)>::max() >= (uint64_t{1} << 63));
  RxCounters base, now;
  base.bytes = (uint64_t{1} << 32) - 10;
  now.bytes = (uint64_t{1} << 32) + 5;
  EXPECT_EQ(now.since(base).bytes, 15u);
  now.bytes = (uint64_t{3} << 32) + 7;
  EXPECT_EQ(now.since(base).bytes, (uint64_t{2} << 32) + 17);
  FrameReceiver rx;
  feed_all(rx, frame_bytes(1, 0, {1}));
  const uint64_t one_frame = rx.counters().bytes;
  EXPECT_GT(one_frame, 0u);
  EXPECT_EQ(rx.counters().since(RxCounters{}).bytes, one_frame);
}

TEST(Frame, CountersNeverDecreaseAndBaselineWorks) {
  FrameReceiver rx;
  feed_all(rx, frame_bytes(1, 0, {1}));
  const RxCounters base = rx.counters();
  feed_all(rx, Bytes{0x09, 0x11, 0x00});
  feed_all(rx, frame_bytes(1, 5, {1}));
  const RxCounters d = rx.counters().since(base);
  EXPECT_EQ(d.frames_ok, 1u);
  EXPECT_EQ(d.cobs_errors, 1u);
  EXPECT_EQ(d.seq_gaps, 1u);
  EXPECT_EQ(d.frames_missed, 4u);
  EXPECT_GE(rx.counters().frames_ok, base.frames_ok);
}
