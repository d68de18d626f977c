#include "comms/can/tool_bus.hpp"

#include <cmath>
#include <cstring>

namespace canbus {

namespace {

void put16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v & 0xFFu);
  p[1] = static_cast<uint8_t>(v >> 8);
}
void put32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>((v >> (8 * i)) & 0xFFu);
}
uint16_t get16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
uint32_t get32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}
uint32_t f32_bits(float v) {
  uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}
float bits_f32(uint32_t b) {
  float v;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

hal::CanFrame frame(uint32_t id, uint8_t len) {
  hal::CanFrame f;
  f.id = id;
  f.len = len;
  return f;
}

bool classic(const hal::CanFrame& f, uint32_t id, uint8_t len) {
  return !f.extended && !f.fd && f.id == id && f.len == len;
}

uint8_t expected_dlc(uint8_t code) {
  switch (static_cast<CommandCode>(code)) {
    case CommandCode::kPing:
    case CommandCode::kStartStreaming:
    case CommandCode::kStopStreaming:
    case CommandCode::kResetCounters:
    case CommandCode::kRequestStatus: return 2;
    case CommandCode::kSetDecimation: return 4;
    case CommandCode::kSetMeasuredDepth: return 6;
  }
  return 0;
}

}  // namespace

hal::CanFrame encode(const Telemetry& t, uint8_t node) {
  hal::CanFrame f = frame(telemetry_id(node), 8);
  put16(&f.data[0], t.azimuth_cdeg);
  put16(&f.data[2], t.inclination_cdeg);
  put16(&f.data[4], t.gravity_toolface_cdeg);
  put16(&f.data[6], t.magnetic_toolface_cdeg);
  return f;
}

hal::CanFrame encode(const Status& s, uint8_t node) {
  hal::CanFrame f = frame(status_id(node), 8);
  put16(&f.data[0], s.status);
  put32(&f.data[2], s.tick);
  f.data[6] = s.sequence;
  f.data[7] = s.nacks;
  return f;
}

hal::CanFrame encode(const Reply& r, uint8_t node) {
  hal::CanFrame f = frame(reply_id(node), 8);
  f.data[0] = r.code;
  f.data[1] = r.sequence;
  f.data[2] = static_cast<uint8_t>(r.result);
  f.data[3] = 0;
  // A non-finite value never crosses the bus (DESIGN.md §3).
  put32(&f.data[4], f32_bits(std::isfinite(r.value) ? r.value : 0.0f));
  return f;
}

bool encode(const Command& c, hal::CanFrame& out, uint8_t node) {
  const auto code = static_cast<uint8_t>(c.code);
  const uint8_t dlc = expected_dlc(code);
  if (dlc == 0) return false;
  out = frame(command_id(node), dlc);
  out.data[0] = code;
  out.data[1] = c.sequence;
  if (c.code == CommandCode::kSetDecimation) {
    if (c.decimation < 1 || c.decimation > kMaxDecimation) return false;
    put16(&out.data[2], c.decimation);
  } else if (c.code == CommandCode::kSetMeasuredDepth) {
    if (!std::isfinite(c.md_m) || c.md_m < 0.0f || c.md_m > kMaxMeasuredDepthM) return false;
    put32(&out.data[2], f32_bits(c.md_m));
  }
  return true;
}

bool decode(const hal::CanFrame& f, Telemetry& out, uint8_t node) {
  if (!classic(f, telemetry_id(node), 8)) return false;
  out.azimuth_cdeg = get16(&f.data[0]);
  out.inclination_cdeg = get16(&f.data[2]);
  out.gravity_toolface_cdeg = get16(&f.data[4]);
  out.magnetic_toolface_cdeg = get16(&f.data[6]);
  return true;
}

bool decode(const hal::CanFrame& f, Status& out, uint8_t node) {
  if (!classic(f, status_id(node), 8)) return false;
  out.status = get16(&f.data[0]);
  out.tick = get32(&f.data[2]);
  out.sequence = f.data[6];
  out.nacks = f.data[7];
  return true;
}

bool decode(const hal::CanFrame& f, Reply& out, uint8_t node) {
  if (!classic(f, reply_id(node), 8)) return false;
  if (f.data[2] > static_cast<uint8_t>(Result::kBadFrame)) return false;
  out.code = f.data[0];
  out.sequence = f.data[1];
  out.result = static_cast<Result>(f.data[2]);
  out.value = bits_f32(get32(&f.data[4]));
  if (!std::isfinite(out.value)) return false;
  return true;
}

CommandParse parse_command(const hal::CanFrame& f, uint8_t node) {
  CommandParse p;
  // An extended frame with the same numeric id is a different message.
  if (f.id != command_id(node) || f.extended) return p;
  p.for_us = true;
  auto refuse = [&](Result r) {
    p.result = r;
    p.nack.code = f.len >= 1 && !f.fd ? f.data[0] : 0;
    p.nack.sequence = f.len >= 2 && !f.fd ? f.data[1] : 0;
    p.nack.result = r;
    p.nack.value = 0.0f;
    return p;
  };
  if (f.fd || f.len > 8) return refuse(Result::kBadFrame);
  if (f.len < 2) return refuse(Result::kBadLength);
  const uint8_t dlc = expected_dlc(f.data[0]);
  if (dlc == 0) return refuse(Result::kUnknownCommand);
  if (f.len != dlc) return refuse(Result::kBadLength);
  Command c;
  c.code = static_cast<CommandCode>(f.data[0]);
  c.sequence = f.data[1];
  if (c.code == CommandCode::kSetDecimation) {
    c.decimation = get16(&f.data[2]);
    if (c.decimation < 1 || c.decimation > kMaxDecimation) return refuse(Result::kOutOfRange);
  } else if (c.code == CommandCode::kSetMeasuredDepth) {
    c.md_m = bits_f32(get32(&f.data[2]));
    if (!std::isfinite(c.md_m)) return refuse(Result::kNotFinite);
    if (c.md_m < 0.0f || c.md_m > kMaxMeasuredDepthM) return refuse(Result::kOutOfRange);
  }
  p.command = c;
  return p;
}

}  // namespace canbus
