// libFuzzer target: the CAN tool bus (comms/can/tool_bus.cpp), the probe's
// command decoder and the tool side's reply, telemetry and status decoders.
// Input: byte 0 = node (mod 128), byte 1 = which id (mod 5: the command,
// telemetry, status, reply id of the node, or an id from bytes 2-3), byte 4
// = len (mod 70) and flags (bit 7 extended, bit 6 FD), then the data bytes.
// Checks, and traps when one breaks:
//  1. parse_command: for_us exactly on command_id(node) without the
//     extended flag; an accepted command is the frame's code, sequence and
//     fields within their documented ranges, and encode() gives back the
//     same frame, byte for byte; a refused one has a nack echoing the code
//     and sequence the frame carries and a finite value;
//  2. the decoders accept only a classic 8-byte frame on their own id, a
//     decoded reply has a known result and a finite value, and encoding what
//     was decoded gives the frame back.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "comms/can/tool_bus.hpp"

using namespace canbus;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

bool same_frame(const hal::CanFrame& a, const hal::CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.extended == b.extended && a.fd == b.fd &&
         std::memcmp(a.data.data(), b.data.data(), a.len <= 64 ? a.len : 64) == 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 5) return 0;
  const auto node = static_cast<uint8_t>(data[0] % (kMaxNode + 1));
  hal::CanFrame f;
  switch (data[1] % 5) {
    case 0: f.id = command_id(node); break;
    case 1: f.id = telemetry_id(node); break;
    case 2: f.id = status_id(node); break;
    case 3: f.id = reply_id(node); break;
    default: f.id = static_cast<uint32_t>(data[2] | (data[3] << 8)) & 0x7FFu; break;
  }
  f.extended = (data[4] & 0x80) != 0;
  f.fd = (data[4] & 0x40) != 0;
  f.len = static_cast<uint8_t>((data[4] & 0x3F) % (f.fd ? 65 : 9));
  const size_t n = size - 5 < f.data.size() ? size - 5 : f.data.size();
  std::memcpy(f.data.data(), data + 5, n);

  const CommandParse p = parse_command(f, node);
  check(p.for_us == (f.id == command_id(node) && !f.extended));
  if (p.for_us && p.result == Result::kOk) {
    check(!f.fd && (f.len == 2 || f.len == 4 || f.len == 6));
    check(static_cast<uint8_t>(p.command.code) == f.data[0] && p.command.sequence == f.data[1]);
    if (p.command.code == CommandCode::kSetDecimation) {
      check(p.command.decimation >= 1 && p.command.decimation <= kMaxDecimation);
    }
    if (p.command.code == CommandCode::kSetMeasuredDepth) {
      check(std::isfinite(p.command.md_m) && p.command.md_m >= 0.0f && p.command.md_m <= kMaxMeasuredDepthM);
    }
    hal::CanFrame again;
    check(encode(p.command, again, node));
    check(same_frame(again, f));
  } else if (p.for_us) {
    check(p.result != Result::kOk && p.nack.result == p.result);
    check(p.nack.code == (f.len >= 1 && !f.fd ? f.data[0] : 0));
    check(p.nack.sequence == (f.len >= 2 && !f.fd ? f.data[1] : 0));
    check(std::isfinite(p.nack.value));
    Reply back;
    check(decode(encode(p.nack, node), back, node));
    check(back.code == p.nack.code && back.sequence == p.nack.sequence && back.result == p.nack.result);
  }

  const bool classic8 = !f.extended && !f.fd && f.len == 8;
  Telemetry t;
  if (decode(f, t, node)) {
    check(classic8 && f.id == telemetry_id(node));
    check(same_frame(encode(t, node), f));
  }
  Status st;
  if (decode(f, st, node)) {
    check(classic8 && f.id == status_id(node));
    check(same_frame(encode(st, node), f));
  }
  Reply r;
  if (decode(f, r, node)) {
    check(classic8 && f.id == reply_id(node));
    check(static_cast<uint8_t>(r.result) <= static_cast<uint8_t>(Result::kBadFrame) && std::isfinite(r.value));
    const hal::CanFrame e = encode(r, node);
    check(e.data[0] == f.data[0] && e.data[1] == f.data[1] && e.data[2] == f.data[2]);
    check(std::memcmp(&e.data[4], &f.data[4], 4) == 0);  // byte 3 is written 0, whatever came
  }
  return 0;
}
