#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>

#include "comms/bandwidth.hpp"
#include "test_util.hpp"

using namespace comms;

namespace {

/// Encode a message whose every payload byte is non-zero: the COBS worst
/// case. Returns the real encoded size.
template <class M>
size_t worst_case_encoded(M m, uint8_t fill) {
  // Overwrite the serialised payload with a zero-free pattern and encode that:
  // COBS overhead depends only on where zeros are.
  uint8_t payload[kMaxPayload];
  const size_t n = serialise(m, payload, sizeof payload);
  EXPECT_EQ(n, wire_size<M>());
  std::memset(payload, fill, n);
  uint8_t out[kMaxWireFrame];
  // Sequence and id are non-zero too; the CRC bytes may still be 0 for some
  // fills, so try fills until the frame has no zero.
  const auto r = encode_frame(static_cast<uint8_t>(M::kId), 0x0101, payload, n, out, sizeof out);
  EXPECT_TRUE(r.ok());
  return r.size;
}

template <class M>
void expect_real_size_is_budgeted() {
  size_t worst = 0;
  for (int fill = 1; fill < 256; ++fill) {
    const size_t s = worst_case_encoded(M{}, static_cast<uint8_t>(fill));
    EXPECT_LE(s, message_wire_size<M>());
    if (s > worst) worst = s;
  }
  EXPECT_EQ(worst, message_wire_size<M>()) << "the budget is reached, not just bounded";
}

}  // namespace

TEST(Bandwidth, BudgetedSizesAreTheRealWorstCase) {
  expect_real_size_is_budgeted<Telemetry>();
  expect_real_size_is_budgeted<Survey>();
  expect_real_size_is_budgeted<Status>();
  expect_real_size_is_budgeted<Event>();
  expect_real_size_is_budgeted<Ack>();
  expect_real_size_is_budgeted<Nack>();
}

TEST(Bandwidth, DefaultRateFits115200Below80Percent) {
  const TrafficPlan plan;  // defaults: telemetry 204.8/8 = 25.6 Hz, status 1 Hz, budgets
  EXPECT_EQ(plan.telemetry_decimation, kDefaultTelemetryDecimation);
  EXPECT_EQ(plan.telemetry_decimation, 8);
  const float load = line_load(kDefaultBaud, plan);
  std::printf("line load at 115200 8N1, telemetry %.1f Hz: %.1f %% (%.0f B/s)\n",
              static_cast<double>(plan.loop_hz / static_cast<float>(plan.telemetry_decimation)),
              static_cast<double>(100.0f * load), static_cast<double>(line_bytes_per_s(plan)));
  EXPECT_LT(load, kMaxLineLoad);
  // By hand from the frame sizes: 25.6*97 + 210 + 63 + 4*45 + 10*17 = 3106.2 B/s.
  EXPECT_NEAR(line_bytes_per_s(plan), 3106.2f, 0.5f);
  EXPECT_NEAR(load, 31062.0f / 115200.0f, 1e-4f);
}

TEST(Bandwidth, FasterTelemetryLimits) {
  TrafficPlan plan;
  plan.telemetry_decimation = 4;  // 51.2 Hz still fits
  EXPECT_LT(line_load(115200, plan), kMaxLineLoad);
  plan.telemetry_decimation = 2;  // 102.4 Hz does not
  EXPECT_GT(line_load(115200, plan), kMaxLineLoad);
  EXPECT_EQ(min_decimation_for(115200, TrafficPlan{}), 3);
  EXPECT_EQ(min_decimation_for(921600, TrafficPlan{}), 1);
  // At 9600 baud the sporadic budgets alone (623 B/s = 64.9 %) leave room for
  // telemetry only at a low rate.
  const uint16_t slow = min_decimation_for(9600, TrafficPlan{});
  EXPECT_GT(slow, 8);
  TrafficPlan at_slow;
  at_slow.telemetry_decimation = slow;
  EXPECT_LT(line_load(9600, at_slow), kMaxLineLoad);
  at_slow.telemetry_decimation = static_cast<uint16_t>(slow - 1);
  EXPECT_GE(line_load(9600, at_slow), kMaxLineLoad);
  EXPECT_GT(line_load(0, TrafficPlan{}), 1.0f);
}
