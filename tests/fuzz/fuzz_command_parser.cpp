// libFuzzer target: the surface-link command parser (comms/rs485).
// Input: byte 0 = message id, bytes 1-2 = sequence, the rest = payload.
// Checks, and traps when one breaks:
//  - an accepted command satisfies every documented range, re-checked here
//    independently of the parser, and serialises back to the same bytes;
//  - ConfigStore::apply never refuses a command the parser accepted;
//  - a refused command gets a valid nack echoing its id and sequence;
//  - framing the input and parsing the received frame gives the same answer.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "comms/commands.hpp"

using namespace comms;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

bool finite(float v) { return std::isfinite(v); }

void check_ranges(const Command& c) {
  switch (c.id) {
    case MessageId::kSetMeasuredDepth:
      check(finite(c.set_md.md_m) && c.set_md.md_m >= 0.0f && c.set_md.md_m <= 20000.0f);
      break;
    case MessageId::kSetD: check(finite(c.set_d.d_m) && c.set_d.d_m > 0.0f && c.set_d.d_m <= 10.0f); break;
    case MessageId::kSetGeomagneticReference: {
      const auto& g = c.set_reference;
      check(finite(g.btotal_mgauss) && g.btotal_mgauss >= 200.0f && g.btotal_mgauss <= 700.0f);
      check(finite(g.dip_deg) && g.dip_deg >= -90.0f && g.dip_deg <= 90.0f);
      check(finite(g.declination_deg) && g.declination_deg >= -180.0f && g.declination_deg <= 180.0f);
      break;
    }
    case MessageId::kSetDecimation:
      check(c.set_decimation.decimation >= 1 && c.set_decimation.decimation <= 1024);
      break;
    case MessageId::kStartCalibration: {
      const auto k = static_cast<uint8_t>(c.start_calibration.kind);
      check(k >= 1 && k <= 3);
      check(c.start_calibration.duration_s >= 1 && c.start_calibration.duration_s <= 3600);
      break;
    }
    case MessageId::kReadConfig: check(config_key_spec(c.read_config.key) != nullptr); break;
    case MessageId::kWriteConfig: {
      const ConfigKeySpec* s = config_key_spec(c.write_config.key);
      check(s != nullptr && !s->read_only);
      const float v = c.write_config.value;
      check(finite(v) && v <= s->max && (s->min_exclusive ? v > s->min : v >= s->min));
      if (s->integer) check(std::floor(v) == v);
      break;
    }
    default: check(is_command(static_cast<uint8_t>(c.id))); break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 3) return 0;
  const uint8_t id = data[0];
  const auto seq = static_cast<uint16_t>(data[1] | (data[2] << 8));
  const uint8_t* payload = data + 3;
  const size_t len = size - 3;

  const ParseResult r = parse_command(id, seq, len > 0 ? payload : nullptr, len);
  if (r.ok()) {
    check(static_cast<uint8_t>(r.command.id) == id && r.command.seq == seq);
    check_ranges(r.command);
    const CommandPayload p = serialise_command(r.command);
    check(p.ok && p.size == len && (len == 0 || std::memcmp(p.bytes, payload, len) == 0));
    ConfigStore store;
    Ack ack;
    Nack nack;
    check(store.apply(r.command, ack, nack) != ConfigStore::Applied::kNack);
  } else {
    const auto reason = static_cast<uint8_t>(r.nack.reason);
    check(reason >= 1 && reason <= 8);  // parse-level reasons only
    check(r.nack.command_id == id && r.nack.command_seq == seq);
    uint8_t out[16];
    check(serialise(r.nack, out, sizeof out) == wire_size<Nack>());
  }

  // Through the frame layer: same verdict.
  if (len <= kMaxPayload) {
    uint8_t wire[kMaxWireFrame];
    const EncodeResult e = encode_frame(id, seq, payload, len, wire, sizeof wire);
    check(e.ok());
    FrameReceiver rx;
    size_t n = 0;
    rx.feed(wire, e.size, [&](const FrameView& f) {
      ++n;
      const ParseResult again = parse_command(f);
      check(again.ok() == r.ok());
      check(again.nack == r.nack);
      if (r.ok()) check(again.command == r.command);
    });
    check(n == 1);
  }
  return 0;
}
