// libFuzzer target: the surface-link frame receiver (comms/rs485).
// Beyond "no crash under ASan/UBSan" it checks the receiver's promises and
// traps when one breaks:
//  1. raw bytes: every frame it emits is well-formed and re-encodes to a
//     frame that decodes to the same thing; byte and frame counts add up;
//  2. resync: whatever garbage came before, garbage + 0x00 + a good frame
//     yields that frame;
//  3. round trip: the input cut into payloads, framed and fed back in
//     arbitrary chunk sizes, comes back exactly, with no error counted;
//  4. header checks behind the CRC: the input cut into raw frames (header +
//     payload) that get a valid CRC, so random data reaches the version and
//     length checks; the verdict must match an independent oracle.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "comms/cobs.hpp"
#include "comms/crc16.hpp"
#include "comms/frame.hpp"
#include "comms/messages.hpp"

using namespace comms;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

void check_frame(const FrameView& f) {
  check(f.version == kFrameVersion);
  check(f.length <= kMaxPayload);
  check(f.length == 0 || f.payload != nullptr);
  // Touch every payload byte (ASan sees an out-of-bounds view).
  volatile uint8_t sink = 0;
  for (size_t i = 0; i < f.length; ++i) sink = static_cast<uint8_t>(sink ^ f.payload[i]);
  // Re-encode and decode: identical.
  uint8_t wire[kMaxWireFrame];
  const EncodeResult e = encode_frame(f.message_id, f.seq, f.payload, f.length, wire, sizeof wire);
  check(e.ok());
  check(e.size <= frame_wire_size(f.length));
  FrameReceiver again;
  size_t n = 0;
  again.feed(wire, e.size, [&](const FrameView& g) {
    ++n;
    check(g.message_id == f.message_id && g.seq == f.seq && g.length == f.length);
    check(std::memcmp(g.payload, f.payload, f.length) == 0);
  });
  check(n == 1);
  // Exercise the up-link parsers on whatever arrived.
  Telemetry t;
  Survey s;
  Status st;
  Event ev;
  Ack a;
  Nack nk;
  (void)parse_message(f, t);
  (void)parse_message(f, s);
  (void)parse_message(f, st);
  (void)parse_message(f, ev);
  (void)parse_message(f, a);
  (void)parse_message(f, nk);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // 1. Raw stream, in chunks whose sizes come from the data itself.
  FrameReceiver rx;
  size_t zeros = 0;
  for (size_t i = 0; i < size; ++i) zeros += data[i] == 0;
  size_t frames = 0;
  for (size_t i = 0; i < size;) {
    const size_t chunk = 1 + data[i] % 17;
    const size_t n = chunk < size - i ? chunk : size - i;
    frames += rx.feed(data + i, n, [&](const FrameView& f) { check_frame(f); });
    i += n;
  }
  const RxCounters& c = rx.counters();
  check(c.bytes == size);
  check(c.frames_ok == frames);
  check(c.frames_ok + c.bad_frames() <= zeros + 1);

  // 2. Resync: the same garbage, then a delimiter and a good frame.
  const uint8_t payload[] = {0x10, 0x00, 0x20};
  uint8_t good[kMaxWireFrame];
  const EncodeResult g = encode_frame(0x01, 0x1234, payload, sizeof payload, good, sizeof good);
  check(g.ok());
  FrameReceiver rs;
  rs.feed(data, size, [](const FrameView&) {});
  const uint8_t delimiter = 0;
  rs.feed(&delimiter, 1, [](const FrameView&) {});
  size_t last = 0;
  bool found = false;
  rs.feed(good, g.size, [&](const FrameView& f) {
    ++last;
    found = f.message_id == 0x01 && f.seq == 0x1234 && f.length == sizeof payload &&
            std::memcmp(f.payload, payload, sizeof payload) == 0;
  });
  check(last == 1 && found);

  // 3. Round trip: cut the input into payloads (first byte of each piece is
  // its length), frame them with one sender, feed in odd-sized chunks.
  static uint8_t stream[64 * kMaxWireFrame];
  size_t stream_len = 0;
  struct Piece {
    size_t offset, length;
  };
  Piece pieces[64];
  size_t count = 0;
  FrameSender tx(static_cast<uint16_t>(size * 977u));
  for (size_t i = 0; i < size && count < 64;) {
    const size_t want = data[i] % (kMaxPayload + 1);
    const size_t start = i + 1;
    const size_t len = start + want <= size ? want : size - (start < size ? start : size);
    const EncodeResult r = tx.encode(static_cast<uint8_t>(count), data + (start < size ? start : size), len,
                                     stream + stream_len, sizeof stream - stream_len);
    check(r.ok());
    stream_len += r.size;
    pieces[count++] = {start < size ? start : size, len};
    i = start + len;
  }
  FrameReceiver rr;
  size_t k = 0;
  for (size_t i = 0; i < stream_len;) {
    const size_t chunk = 1 + (i * 31u) % 300;
    const size_t n = chunk < stream_len - i ? chunk : stream_len - i;
    rr.feed(stream + i, n, [&](const FrameView& f) {
      check(k < count);
      check(f.message_id == static_cast<uint8_t>(k));
      check(f.length == pieces[k].length);
      check(std::memcmp(f.payload, data + pieces[k].offset, f.length) == 0);
      ++k;
    });
    i += n;
  }
  check(k == count);
  check(rr.counters().bad_frames() == 0 && rr.counters().seq_gaps == 0 &&
        rr.counters().seq_backwards == 0);

  // 4. Raw frames with a valid CRC: piece = [n][n bytes of header+payload].
  FrameReceiver rh;
  for (size_t i = 0; i < size;) {
    const size_t want = data[i] % (kMaxRawFrame - kCrcSize + 8);  // a little past the maximum
    const size_t start = i + 1;
    if (start + want > size) break;
    uint8_t raw[kMaxRawFrame + 8];
    std::memcpy(raw, data + start, want);
    const uint16_t crc = crc16(raw, want);
    raw[want] = static_cast<uint8_t>(crc);
    raw[want + 1] = static_cast<uint8_t>(crc >> 8);
    uint8_t enc[cobs_max_encoded_size(sizeof raw) + 1];
    const CobsResult ce = cobs_encode(raw, want + 2, enc, sizeof enc - 1);
    check(ce.ok);
    enc[ce.size] = 0;
    const RxCounters before = rh.counters();
    bool got = false;
    rh.feed(enc, ce.size + 1, [&](const FrameView& f) {
      got = true;
      check(f.length == want - kHeaderSize);
      check(std::memcmp(f.payload, raw + kHeaderSize, f.length) == 0);
    });
    // Oracle, written from the README's frame format.
    const bool too_long = ce.size > kMaxEncodedFrame;
    const bool short_frame = want < kHeaderSize;
    const bool bad_version = !short_frame && raw[0] != kFrameVersion;
    const bool bad_length = !short_frame && raw[4] != want - kHeaderSize;
    const bool accept = !too_long && !short_frame && !bad_version && !bad_length;
    check(got == accept);
    const RxCounters d = rh.counters().since(before);
    check(d.frames_ok + d.bad_frames() == 1);
    if (too_long) check(d.overflow_errors == 1);
    else if (short_frame) check(d.length_errors == 1);
    else if (bad_version) check(d.version_errors == 1);
    else if (bad_length) check(d.length_errors == 1);
    i = start + want;
  }
  return 0;
}
