#include "comms/bandwidth.hpp"

#include "comms/commands.hpp"

namespace comms {

float line_bytes_per_s(const TrafficPlan& p) {
  const uint16_t decimation = p.telemetry_decimation == 0 ? uint16_t{1} : p.telemetry_decimation;
  const float telemetry_hz = p.loop_hz / static_cast<float>(decimation);
  // Acks and nacks share the reply budget; count the larger frame.
  constexpr size_t reply = message_wire_size<Ack>() > message_wire_size<Nack>()
                               ? message_wire_size<Ack>()
                               : message_wire_size<Nack>();
  return telemetry_hz * static_cast<float>(message_wire_size<Telemetry>()) +
         p.status_hz * static_cast<float>(message_wire_size<Status>()) +
         p.survey_hz * static_cast<float>(message_wire_size<Survey>()) +
         p.event_hz * static_cast<float>(message_wire_size<Event>()) +
         p.reply_hz * static_cast<float>(reply);
}

float line_load(uint32_t baud, const TrafficPlan& plan) {
  if (baud == 0) return 1e9f;
  const float bits_per_s = line_bytes_per_s(plan) * static_cast<float>(kBitsPerByte8N1);
  return bits_per_s / static_cast<float>(baud);
}

uint16_t min_decimation_for(uint32_t baud, TrafficPlan plan, float max_load) {
  for (uint16_t d = kDecimationMin; d <= kDecimationMax; ++d) {
    plan.telemetry_decimation = d;
    if (line_load(baud, plan) < max_load) return d;
  }
  return 0;
}

}  // namespace comms
