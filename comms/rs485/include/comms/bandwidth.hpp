#pragma once
// Line budget of the surface link: worst-case frame sizes from the real
// layouts, and the load they put on a UART line (8N1: 10 bits per byte).
#include <cstddef>
#include <cstdint>

#include "comms/frame.hpp"
#include "comms/messages.hpp"

namespace comms {

inline constexpr uint32_t kBitsPerByte8N1 = 10;  ///< start + 8 data + stop
inline constexpr float kLoopRateHz = 204.8f;     ///< DESIGN.md §4
inline constexpr uint32_t kDefaultBaud = 115200;
/// Telemetry every 8th tick: 25.6 Hz. README.md "Line load" has the budget;
/// decimation 4 (51.2 Hz) would still fit (< 50 %), 2 (102.4 Hz) would not.
inline constexpr uint16_t kDefaultTelemetryDecimation = 8;
inline constexpr float kMaxLineLoad = 0.80f;     ///< design limit for the stream

/// Bytes on the wire for message M (worst-case COBS, delimiter included).
template <class M>
constexpr size_t message_wire_size() {
  return frame_wire_size(wire_size<M>());
}

static_assert(message_wire_size<Telemetry>() == 97);
static_assert(message_wire_size<Status>() == 210);
static_assert(message_wire_size<Survey>() == 63);
static_assert(message_wire_size<Event>() == 45);
static_assert(message_wire_size<Ack>() == 17);
static_assert(message_wire_size<Nack>() == 14);

/// What the probe sends: telemetry at loop_hz / decimation plus budgets for
/// the sporadic messages (upper bounds, not averages).
struct TrafficPlan {
  float loop_hz = kLoopRateHz;
  uint16_t telemetry_decimation = kDefaultTelemetryDecimation;
  float status_hz = 1.0f;    ///< status_period_s = 1 s
  float survey_hz = 1.0f;    ///< budget: at most one station a second
  float event_hz = 4.0f;     ///< budget: event bursts (both units failing...)
  float reply_hz = 10.0f;    ///< acks/nacks: at most one per received command
};

/// Bytes per second the plan puts on the line (worst-case frame sizes).
float line_bytes_per_s(const TrafficPlan& plan);

/// Fraction of the line's capacity used at `baud` (8N1). 0 for baud 0 is
/// never returned: baud 0 gives 1e9 (the plan cannot fit).
float line_load(uint32_t baud, const TrafficPlan& plan);

/// Largest telemetry rate (lowest decimation ≥ 1) that keeps `plan` under
/// `max_load` at `baud`; 0 when even decimation 1024 does not fit.
uint16_t min_decimation_for(uint32_t baud, TrafficPlan plan, float max_load = kMaxLineLoad);

}  // namespace comms
