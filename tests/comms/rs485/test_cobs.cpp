#include <gtest/gtest.h>

#include <random>

#include "comms/cobs.hpp"
#include "test_util.hpp"

using comms::cobs_decode;
using comms::cobs_encode;
using comms::cobs_max_encoded_size;
using comms_test::Bytes;

namespace {

Bytes encode(const Bytes& in) {
  Bytes out(cobs_max_encoded_size(in.size()));
  const auto r = cobs_encode(in.data(), in.size(), out.data(), out.size());
  EXPECT_TRUE(r.ok);
  out.resize(r.size);
  return out;
}

void expect_round_trip(const Bytes& in) {
  const Bytes enc = encode(in);
  EXPECT_LE(enc.size(), cobs_max_encoded_size(in.size()));
  for (uint8_t b : enc) ASSERT_NE(b, 0) << "encoded data must hold no delimiter";
  Bytes dec(in.size() + 1);
  const auto r = cobs_decode(enc.data(), enc.size(), dec.data(), dec.size());
  ASSERT_TRUE(r.ok);
  dec.resize(r.size);
  EXPECT_EQ(dec, in);
}

}  // namespace

TEST(Cobs, KnownVectors) {
  // Classic examples from the COBS paper / Wikipedia table.
  EXPECT_EQ(encode({}), (Bytes{0x01}));
  EXPECT_EQ(encode({0x00}), (Bytes{0x01, 0x01}));
  EXPECT_EQ(encode({0x00, 0x00}), (Bytes{0x01, 0x01, 0x01}));
  EXPECT_EQ(encode({0x11, 0x22, 0x00, 0x33}), (Bytes{0x03, 0x11, 0x22, 0x02, 0x33}));
  EXPECT_EQ(encode({0x11, 0x00, 0x00, 0x00}), (Bytes{0x02, 0x11, 0x01, 0x01, 0x01}));
}

TEST(Cobs, RoundTripRandom) {
  std::mt19937 rng(1);
  for (int n = 0; n < 600; n += 7) {
    expect_round_trip(comms_test::random_bytes(rng, static_cast<size_t>(n)));
    expect_round_trip(comms_test::random_bytes(rng, static_cast<size_t>(n), 50));
  }
}

TEST(Cobs, ZeroHeavy) {
  for (size_t n : {1u, 2u, 253u, 254u, 255u, 600u}) {
    const Bytes zeros(n, 0);
    expect_round_trip(zeros);
    // All zeros: every byte becomes a code byte, one extra at the start.
    EXPECT_EQ(encode(zeros).size(), n + 1);
  }
  Bytes alternating(300);
  for (size_t i = 0; i < alternating.size(); ++i) alternating[i] = (i % 2) ? 0 : 0x5A;
  expect_round_trip(alternating);
}

TEST(Cobs, LongRunsHitTheWorstCase) {
  // Runs without zeros around the 254-byte block limit: the encoder reaches
  // exactly the worst-case bound, which the bandwidth budget relies on.
  for (size_t n : {253u, 254u, 255u, 256u, 507u, 508u, 509u, 1000u}) {
    Bytes run(n);
    for (size_t i = 0; i < n; ++i) run[i] = static_cast<uint8_t>(1 + i % 255);
    expect_round_trip(run);
    EXPECT_EQ(encode(run).size(), cobs_max_encoded_size(n)) << n;
  }
  // A zero right after a full block.
  Bytes run(254, 0x42);
  run.push_back(0);
  run.push_back(0x43);
  expect_round_trip(run);
}

TEST(Cobs, EncodeRefusesSmallBuffer) {
  const Bytes in(10, 0x42);
  uint8_t out[10];
  EXPECT_FALSE(cobs_encode(in.data(), in.size(), out, sizeof out).ok);
  uint8_t fits[11];
  EXPECT_TRUE(cobs_encode(in.data(), in.size(), fits, sizeof fits).ok);
  const Bytes zeros(5, 0);
  uint8_t small[5];
  EXPECT_FALSE(cobs_encode(zeros.data(), zeros.size(), small, sizeof small).ok);
}

TEST(Cobs, DecodeRejectsMalformed) {
  uint8_t out[64];
  const Bytes zero_inside{0x03, 0x11, 0x00};
  EXPECT_FALSE(cobs_decode(zero_inside.data(), zero_inside.size(), out, sizeof out).ok);
  const Bytes zero_code{0x00};
  EXPECT_FALSE(cobs_decode(zero_code.data(), zero_code.size(), out, sizeof out).ok);
  const Bytes truncated{0x05, 0x11, 0x22};
  EXPECT_FALSE(cobs_decode(truncated.data(), truncated.size(), out, sizeof out).ok);
  const Bytes good{0x03, 0x11, 0x22, 0x02, 0x33};
  EXPECT_FALSE(cobs_decode(good.data(), good.size(), out, 3).ok) << "output too small";
  EXPECT_TRUE(cobs_decode(good.data(), good.size(), out, 4).ok);
}

TEST(Cobs, StreamingEncoderMatchesBufferEncoder) {
  std::mt19937 rng(7);
  const Bytes in = comms_test::random_bytes(rng, 700, 10);
  Bytes a(cobs_max_encoded_size(in.size()));
  comms::CobsEncoder enc(a.data(), a.size());
  for (uint8_t b : in) enc.put(b);
  const auto r = enc.finish();
  ASSERT_TRUE(r.ok);
  a.resize(r.size);
  EXPECT_EQ(a, encode(in));
}
