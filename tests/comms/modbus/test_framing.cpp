// CRC-16/MODBUS and the 3.5-character receive framing (Modbus over Serial
// Line V1.02 §2.5.1.1): timer values and boundaries, inter-character gaps,
// the initial state, overruns, short frames, CRC errors and time wrap-around.
#include <gtest/gtest.h>

#include "comms/modbus/crc.hpp"
#include "comms/modbus/rtu_framer.hpp"
#include "modbus_test_util.hpp"

using namespace modbus;
using modbus_test::adu;
using modbus_test::Bytes;

namespace {

// Feed `b` back to back (one character apart) starting at t0; returns the time
// of the last byte. Any frame the feed closes is appended to `frames`.
uint32_t feed_all(RtuFramer& f, const Bytes& b, uint32_t t0, std::vector<Bytes>& frames) {
  uint32_t t = t0;
  for (size_t i = 0; i < b.size(); ++i) {
    RtuFrame out;
    if (f.feed(b[i], t, out)) frames.emplace_back(out.data, out.data + out.size);
    if (i + 1 < b.size()) t += f.timing().char_us;
  }
  return t;
}

RtuFramer idle_framer(const RtuTiming& t, uint32_t& now) {
  RtuFramer f(t);
  f.reset(now);
  RtuFrame out;
  now += t.t3_5_us;
  EXPECT_FALSE(f.poll(now, out));
  EXPECT_FALSE(f.busy());
  return f;
}

}  // namespace

TEST(ModbusCrc, CheckValueAndKnownRequest) {
  EXPECT_EQ(crc("123456789", 9), 0x4B37);
  // Read holding register 0, quantity 1, slave 1: the CRC every Modbus tool
  // shows for this request is 84 0A on the wire (low byte first).
  const Bytes r = adu({0x01, 0x03, 0x00, 0x00, 0x00, 0x01});
  ASSERT_EQ(r.size(), 8u);
  EXPECT_EQ(r[6], 0x84);
  EXPECT_EQ(r[7], 0x0A);
  EXPECT_TRUE(crc_ok(r.data(), r.size()));
  Bytes bad = r;
  bad[3] ^= 0x01;
  EXPECT_FALSE(crc_ok(bad.data(), bad.size()));
}

TEST(ModbusTiming, TimersFromBaudAndTheFixedValuesAbove19200) {
  // ≤ 19200: 1.5 and 3.5 characters of 11 bits, rounded up to whole µs.
  EXPECT_EQ(rtu_timing(9600).char_us, 1146u);   // 11/9600 s = 1145.8 µs
  EXPECT_EQ(rtu_timing(9600).t1_5_us, 1719u);   // 1718.75
  EXPECT_EQ(rtu_timing(9600).t3_5_us, 4011u);   // 4010.4
  EXPECT_EQ(rtu_timing(19200).t1_5_us, 860u);   // still computed at exactly 19200
  EXPECT_EQ(rtu_timing(19200).t3_5_us, 2006u);
  // > 19200: fixed 750 µs / 1.75 ms whatever the rate.
  for (uint32_t b : {19201u, 38400u, 115200u, 921600u}) {
    EXPECT_EQ(rtu_timing(b).t1_5_us, 750u) << b;
    EXPECT_EQ(rtu_timing(b).t3_5_us, 1750u) << b;
  }
  // An 8N1 line has 10-bit characters.
  EXPECT_EQ(rtu_timing(9600, 10).t3_5_us, 3646u);  // 3645.8
  EXPECT_EQ(rtu_timing(115200, 10).char_us, 87u);
  // Degenerate input does not divide by zero.
  EXPECT_GT(rtu_timing(0).t3_5_us, 0u);
}

TEST(ModbusFraming, FrameEndsExactlyAtT35OfSilence) {
  const RtuTiming t = rtu_timing(9600);
  uint32_t now = 1000;
  RtuFramer f = idle_framer(t, now);
  std::vector<Bytes> frames;
  const Bytes req = adu({0x01, 0x03, 0x00, 0x00, 0x00, 0x01});
  const uint32_t last = feed_all(f, req, now + 10, frames);
  EXPECT_TRUE(frames.empty());
  RtuFrame out;
  EXPECT_FALSE(f.poll(last + t.t3_5_us - 1, out)) << "one µs short of t3.5: the frame is still open";
  EXPECT_TRUE(f.busy());
  ASSERT_TRUE(f.poll(last + t.t3_5_us, out));
  EXPECT_EQ(Bytes(out.data, out.data + out.size), req);
  EXPECT_EQ(f.counters().frames_ok, 1u);
  EXPECT_FALSE(f.poll(last + 2 * t.t3_5_us, out)) << "a frame is delivered once";
}

TEST(ModbusFraming, NextByteAfterT35StartsANewFrameAndClosesThePrevious) {
  const RtuTiming t = rtu_timing(19200);
  uint32_t now = 0;
  RtuFramer f = idle_framer(t, now);
  std::vector<Bytes> frames;
  const Bytes a = adu({0x01, 0x04, 0x00, 0x00, 0x00, 0x02});
  const Bytes b = adu({0x01, 0x06, 0x00, 0x02, 0x02, 0xBC});
  const uint32_t last_a = feed_all(f, a, now, frames);
  // The second frame's first byte ends one character after a silence of
  // exactly t3.5: that silence closed frame a.
  const uint32_t last_b = feed_all(f, b, last_a + t.char_us + t.t3_5_us, frames);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0], a);
  RtuFrame out;
  ASSERT_TRUE(f.poll(last_b + t.t3_5_us, out));
  EXPECT_EQ(Bytes(out.data, out.data + out.size), b);
  EXPECT_EQ(f.counters().frames_ok, 2u);
  EXPECT_EQ(f.counters().bad_frames, 0u);
}

TEST(ModbusFraming, SilenceJustBelowT35BetweenFramesMergesThemIntoABadFrame) {
  const RtuTiming t = rtu_timing(9600);
  uint32_t now = 0;
  RtuFramer f = idle_framer(t, now);
  std::vector<Bytes> frames;
  const Bytes a = adu({0x01, 0x04, 0x00, 0x00, 0x00, 0x02});
  const uint32_t last_a = feed_all(f, a, now, frames);
  // t3.5 − 1 µs of silence: not a frame end, but more than t1.5, so the
  // merged candidate is discarded (not decoded as one long frame).
  const uint32_t last_b = feed_all(f, a, last_a + t.char_us + t.t3_5_us - 1, frames);
  RtuFrame out;
  EXPECT_FALSE(f.poll(last_b + t.t3_5_us, out));
  EXPECT_TRUE(frames.empty());
  EXPECT_EQ(f.counters().gap_errors, 1u);
  EXPECT_EQ(f.counters().bad_frames, 1u);
  EXPECT_EQ(f.counters().frames_ok, 0u);
}

TEST(ModbusFraming, GapAboveT15InsideAFrameDiscardsItEvenWithAGoodCrc) {
  const RtuTiming t = rtu_timing(9600);
  const Bytes req = adu({0x01, 0x03, 0x00, 0x00, 0x00, 0x01});
  for (const uint32_t gap : {t.t1_5_us, t.t1_5_us + 1}) {
    uint32_t now = 5000;
    RtuFramer f = idle_framer(t, now);
    std::vector<Bytes> frames;
    uint32_t last = feed_all(f, Bytes(req.begin(), req.begin() + 3), now, frames);
    last = feed_all(f, Bytes(req.begin() + 3, req.end()), last + t.char_us + gap, frames);
    RtuFrame out;
    const bool got = f.poll(last + t.t3_5_us, out);
    if (gap == t.t1_5_us) {
      EXPECT_TRUE(got) << "exactly t1.5 is allowed (the limit is 'more than 1.5')";
      EXPECT_EQ(f.counters().gap_errors, 0u);
    } else {
      EXPECT_FALSE(got) << "a silence > t1.5 makes the frame incomplete (§2.5.1.1)";
      EXPECT_EQ(f.counters().gap_errors, 1u);
      EXPECT_EQ(f.counters().bad_frames, 1u);
      EXPECT_EQ(f.counters().crc_errors, 0u) << "counted as a bad frame, not a CRC error";
    }
  }
}

TEST(ModbusFraming, AboveT19200TheFixedTimersApply) {
  const RtuTiming t = rtu_timing(115200, 10);
  const Bytes req = adu({0x01, 0x03, 0x00, 0x00, 0x00, 0x01});
  uint32_t now = 0;
  RtuFramer f = idle_framer(t, now);
  std::vector<Bytes> frames;
  // 751 µs of silence inside the frame: > 750 µs, discarded, though it is
  // only 8.6 characters at 115200.
  uint32_t last = feed_all(f, Bytes(req.begin(), req.begin() + 4), now, frames);
  last = feed_all(f, Bytes(req.begin() + 4, req.end()), last + t.char_us + 751, frames);
  RtuFrame out;
  EXPECT_FALSE(f.poll(last + 1750, out));
  EXPECT_EQ(f.counters().gap_errors, 1u);
  // And the next frame, 1.75 ms later, is fine.
  last = feed_all(f, req, last + 1750 + t.char_us, frames);
  EXPECT_FALSE(f.poll(last + 1749, out));
  ASSERT_TRUE(f.poll(last + 1750, out));
  EXPECT_EQ(f.counters().frames_ok, 1u);
}

TEST(ModbusFraming, InitialStateIgnoresAFrameAlreadyInFlight) {
  const RtuTiming t = rtu_timing(9600);
  RtuFramer f(t);
  std::vector<Bytes> frames;
  const Bytes req = adu({0x01, 0x03, 0x00, 0x00, 0x00, 0x01});
  // Powered up in the middle of a frame: its tail must not become a frame.
  f.reset(0);
  uint32_t last = feed_all(f, Bytes(req.begin() + 2, req.end()), 100, frames);
  RtuFrame out;
  EXPECT_FALSE(f.poll(last + t.t3_5_us, out));
  EXPECT_EQ(f.counters().initial_discarded, req.size() - 2);
  EXPECT_EQ(f.counters().bad_frames + f.counters().crc_errors, 0u) << "the initial state counts nothing as a frame";
  // Now idle: the next complete frame is taken.
  last = feed_all(f, req, last + 2 * t.t3_5_us, frames);
  ASSERT_TRUE(f.poll(last + t.t3_5_us, out));
  EXPECT_EQ(Bytes(out.data, out.data + out.size), req);
}

TEST(ModbusFraming, OverrunShortAndCrcErrorsAreCountedInOneClassEach) {
  const RtuTiming t = rtu_timing(19200);
  uint32_t now = 0;
  RtuFramer f = idle_framer(t, now);
  std::vector<Bytes> frames;
  RtuFrame out;
  uint32_t last = feed_all(f, Bytes(300, 0x55), now, frames);
  EXPECT_FALSE(f.poll(last + t.t3_5_us, out));
  EXPECT_EQ(f.counters().overruns, 1u);
  last = feed_all(f, Bytes{0x01, 0x03, 0x00}, last + 2 * t.t3_5_us, frames);
  EXPECT_FALSE(f.poll(last + t.t3_5_us, out));
  EXPECT_EQ(f.counters().too_short, 1u);
  Bytes bad = adu({0x01, 0x03, 0x00, 0x00, 0x00, 0x01});
  bad.back() ^= 0x80;
  last = feed_all(f, bad, last + 2 * t.t3_5_us, frames);
  EXPECT_FALSE(f.poll(last + t.t3_5_us, out));
  EXPECT_EQ(f.counters().crc_errors, 1u);
  EXPECT_EQ(f.counters().bad_frames, 2u);  // overrun + short; the CRC error is its own class
  EXPECT_EQ(f.counters().frames_ok, 0u);
  EXPECT_TRUE(frames.empty());
  // The largest legal ADU (256 bytes) is not an overrun.
  Bytes big(254, 0x11);
  big = modbus_test::with_crc(big);
  ASSERT_EQ(big.size(), kMaxAdu);
  last = feed_all(f, big, last + 2 * t.t3_5_us, frames);
  ASSERT_TRUE(f.poll(last + t.t3_5_us, out));
  EXPECT_EQ(out.size, kMaxAdu);
}

TEST(ModbusFraming, TimeWrapsAround) {
  const RtuTiming t = rtu_timing(9600);
  uint32_t now = 0xFFFF'FFFFu - t.t3_5_us - 3000;  // the 32-bit µs counter wraps inside the frame
  RtuFramer f = idle_framer(t, now);
  std::vector<Bytes> frames;
  const Bytes req = adu({0x01, 0x03, 0x00, 0x00, 0x00, 0x01});
  const uint32_t last = feed_all(f, req, now, frames);
  ASSERT_LT(last, now) << "the test must actually wrap";
  RtuFrame out;
  EXPECT_FALSE(f.poll(last + t.t3_5_us - 1, out));
  ASSERT_TRUE(f.poll(last + t.t3_5_us, out));
  EXPECT_EQ(f.counters().gap_errors, 0u);
}

TEST(ModbusFraming, BytesStampedWithOneReadTimeAreOneFrame) {
  // The host stamps every byte of one read() with the same time.
  const RtuTiming t = rtu_timing(115200, 10);
  uint32_t now = 0;
  RtuFramer f = idle_framer(t, now);
  const Bytes req = adu({0x01, 0x04, 0x00, 0x00, 0x00, 0x23});
  RtuFrame out;
  for (uint8_t b : req) EXPECT_FALSE(f.feed(b, now + 50, out));
  ASSERT_TRUE(f.poll(now + 50 + t.t3_5_us, out));
  EXPECT_EQ(Bytes(out.data, out.data + out.size), req);
}
