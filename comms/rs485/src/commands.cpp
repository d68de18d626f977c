#include "comms/commands.hpp"

namespace comms {
namespace {

// Geomagnetic defaults: the thesis's Calgary field (DESIGN.md §4): 56125 nT,
// dip atan(53761/16115) = 73.31°; declination 0 until the surface sets it.
constexpr ConfigKeySpec kSpecs[kConfigKeyCount] = {
    {ConfigKey::kDM, "d_m", 0.0f, kDMaxM, true, false, false, 0.6f},
    {ConfigKey::kTelemetryDecimation, "telemetry_decimation", 1.0f, 1024.0f, false, true, false, 8.0f},
    {ConfigKey::kBTotalMgauss, "btotal_mgauss", kBTotalMinMgauss, kBTotalMaxMgauss, false, false, false, 561.25f},
    {ConfigKey::kDipDeg, "dip_deg", -kDipMaxDeg, kDipMaxDeg, false, false, false, 73.31f},
    {ConfigKey::kDeclinationDeg, "declination_deg", -kDeclinationMaxDeg, kDeclinationMaxDeg, false, false, false, 0.0f},
    {ConfigKey::kStatusPeriodS, "status_period_s", 0.1f, 3600.0f, false, false, false, 1.0f},
    {ConfigKey::kBaud, "baud", 9600.0f, 921600.0f, false, true, false, 115200.0f},
    {ConfigKey::kModbusAddress, "modbus_address", 1.0f, 247.0f, false, true, false, 1.0f},
    {ConfigKey::kStreaming, "streaming", 0.0f, 1.0f, false, true, false, 1.0f},
    {ConfigKey::kGTotalRefG, "gtotal_ref_g", 0.9f, 1.1f, false, false, false, 1.0f},
    {ConfigKey::kGTotalTolG, "gtotal_tol_g", 0.0f, 0.1f, true, false, false, 0.003f},
    {ConfigKey::kBTotalTolMgauss, "btotal_tol_mgauss", 0.0f, 100.0f, true, false, false, 3.0f},
    {ConfigKey::kDipTolDeg, "dip_tol_deg", 0.0f, 10.0f, true, false, false, 0.45f},
    {ConfigKey::kProtocolVersion, "protocol_version", 0.0f, 255.0f, false, true, true,
     static_cast<float>(kFrameVersion)},
    // The firmware keeps it at the mounting the loop runs (the tool until
    // the first tick tells).
    {ConfigKey::kMounting, "mounting", 0.0f, 1.0f, false, true, false, static_cast<float>(Mounting::kTool)},
    // The geometry (rho_B - rho_A = D at the defaults). Each key is checked
    // alone; the loop refuses a combination with D outside [0.01, 100] m.
    {ConfigKey::kRhoAM, "rho_a_m", 0.0f, kRhoMaxM, false, false, false, 0.4f},
    {ConfigKey::kRhoBM, "rho_b_m", 0.0f, kRhoMaxM, true, false, false, 1.0f},
    // Each IMU's offset from the tool axis (fusion::Geometry::offset_*).
    {ConfigKey::kOffsetAYM, "offset_a_y_m", -kAxisOffsetMaxM, kAxisOffsetMaxM, false, false, false, 0.0f},
    {ConfigKey::kOffsetAZM, "offset_a_z_m", -kAxisOffsetMaxM, kAxisOffsetMaxM, false, false, false, 0.0f},
    {ConfigKey::kOffsetBYM, "offset_b_y_m", -kAxisOffsetMaxM, kAxisOffsetMaxM, false, false, false, 0.0f},
    {ConfigKey::kOffsetBZM, "offset_b_z_m", -kAxisOffsetMaxM, kAxisOffsetMaxM, false, false, false, 0.0f},
};

constexpr bool keys_in_order() {
  for (uint8_t i = 0; i < kConfigKeyCount; ++i)
    if (static_cast<uint8_t>(kSpecs[i].key) != i + 1) return false;
  return true;
}
static_assert(keys_in_order(), "kSpecs[i] is key i+1");

constexpr uint32_t kBauds[] = {9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600};

NackReason from_wire(WireError e) {
  switch (e) {
    case WireError::kNone: return NackReason::kNone;
    case WireError::kShort: return NackReason::kBadLength;
    case WireError::kNotFinite: return NackReason::kNotFinite;
    case WireError::kBadEnum:
    case WireError::kBadText: return NackReason::kBadValue;
  }
  return NackReason::kBadValue;
}

/// Read a payload of exactly the layout's size. `detail` gets the offending
/// field's byte offset.
template <class M>
NackReason read_payload(const uint8_t* p, size_t len, M& m, uint8_t& detail) {
  if (len != wire_size<M>()) return NackReason::kBadLength;
  Reader r(p, len);
  layout(r, m);
  r.finish();
  detail = static_cast<uint8_t>(r.error_offset());
  return from_wire(r.error());
}

bool in(float v, float lo, float hi) { return v >= lo && v <= hi; }

/// The commands that carry no payload.
bool takes_no_payload(MessageId id) {
  switch (id) {
    case MessageId::kStartStreaming:
    case MessageId::kStopStreaming:
    case MessageId::kTakeSurvey:
    case MessageId::kStopCalibration:
    case MessageId::kResetCounters:
    case MessageId::kPing:
      return true;
    default:
      return false;
  }
}

}  // namespace

const char* to_string(Mounting m) {
  switch (m) {
    case Mounting::kRig: return "rig";
    case Mounting::kTool: return "tool";
  }
  return "?";
}

const char* to_string(ConfigKey k) {
  const ConfigKeySpec* s = config_key_spec(static_cast<uint8_t>(k));
  return s != nullptr ? s->name : "?";
}

const ConfigKeySpec* config_key_spec(uint8_t key) {
  if (key < 1 || key > kConfigKeyCount) return nullptr;
  return &kSpecs[key - 1];
}

NackReason validate_config_value(uint8_t key, float value) {
  const ConfigKeySpec* s = config_key_spec(key);
  if (s == nullptr) return NackReason::kUnknownKey;
  if (s->read_only) return NackReason::kReadOnlyKey;
  if (!is_finite(value)) return NackReason::kNotFinite;
  const bool above_min = s->min_exclusive ? value > s->min : value >= s->min;
  if (!above_min || value > s->max) return NackReason::kOutOfRange;
  if (s->integer) {
    // In range, so the conversion is defined (|value| ≤ 921600).
    const auto whole = static_cast<int32_t>(value);
    if (static_cast<float>(whole) != value) return NackReason::kNotInteger;
    if (s->key == ConfigKey::kBaud) {
      bool known = false;
      for (uint32_t b : kBauds) known = known || static_cast<uint32_t>(whole) == b;
      if (!known) return NackReason::kBadValue;
    }
  }
  return NackReason::kNone;
}

namespace {
/// calibration-data (a piece at a multiple of the piece size inside the
/// blob) and calibration-commit.
NackReason parse_calibration_load(const uint8_t* payload, size_t len, Command& c, uint8_t& detail) {
  if (c.id == MessageId::kCalibrationCommit) return read_payload(payload, len, c.calibration_commit, detail);
  const NackReason why = read_payload(payload, len, c.calibration_data, detail);
  if (why != NackReason::kNone) return why;
  if (c.calibration_data.offset % kCalibrationChunkBytes != 0 || c.calibration_data.offset >= kCalibrationBlobBytes) {
    detail = 0;
    return NackReason::kOutOfRange;
  }
  return NackReason::kNone;
}
}  // namespace

ParseResult parse_command(uint8_t message_id, uint16_t seq, const uint8_t* payload, size_t len) {
  ParseResult r;
  r.nack.command_seq = seq;
  r.nack.command_id = message_id;
  r.nack.reason = NackReason::kNone;
  auto refuse = [&r](NackReason why, uint8_t detail) {
    r.nack.reason = why;
    r.nack.detail = detail;
    r.command = Command{};
    return r;
  };
  if (!is_command(message_id)) return refuse(NackReason::kUnknownCommand, 0);
  if (len > 0 && payload == nullptr) return refuse(NackReason::kBadLength, 0);

  Command& c = r.command;
  c.id = static_cast<MessageId>(message_id);
  c.seq = seq;
  uint8_t detail = 0;
  NackReason why = NackReason::kNone;
  switch (c.id) {
    case MessageId::kSetMeasuredDepth:
      why = read_payload(payload, len, c.set_md, detail);
      if (why == NackReason::kNone && !in(c.set_md.md_m, kMdMinM, kMdMaxM)) why = NackReason::kOutOfRange;
      break;
    case MessageId::kSetD:
      why = read_payload(payload, len, c.set_d, detail);
      if (why == NackReason::kNone)
        why = validate_config_value(static_cast<uint8_t>(ConfigKey::kDM), c.set_d.d_m);
      break;
    case MessageId::kSetGeomagneticReference: {
      why = read_payload(payload, len, c.set_reference, detail);
      if (why != NackReason::kNone) break;
      const SetGeomagneticReference& g = c.set_reference;
      if (!in(g.btotal_mgauss, kBTotalMinMgauss, kBTotalMaxMgauss)) {
        why = NackReason::kOutOfRange;
        detail = 0;
      } else if (!in(g.dip_deg, -kDipMaxDeg, kDipMaxDeg)) {
        why = NackReason::kOutOfRange;
        detail = 4;
      } else if (!in(g.declination_deg, -kDeclinationMaxDeg, kDeclinationMaxDeg)) {
        why = NackReason::kOutOfRange;
        detail = 8;
      }
      break;
    }
    case MessageId::kSetDecimation:
      why = read_payload(payload, len, c.set_decimation, detail);
      if (why == NackReason::kNone &&
          (c.set_decimation.decimation < kDecimationMin || c.set_decimation.decimation > kDecimationMax))
        why = NackReason::kOutOfRange;
      break;
    case MessageId::kStartCalibration:
      why = read_payload(payload, len, c.start_calibration, detail);
      if (why == NackReason::kNone &&
          (c.start_calibration.duration_s < 1 || c.start_calibration.duration_s > kCalibrationMaxS)) {
        why = NackReason::kOutOfRange;
        detail = 1;
      }
      break;
    case MessageId::kCalibrationData:
    case MessageId::kCalibrationCommit:
      why = parse_calibration_load(payload, len, c, detail);
      break;
    case MessageId::kSetMounting:
      // An unknown mounting is refused by the enum's wire range: kBadValue at 0.
      why = read_payload(payload, len, c.set_mounting, detail);
      break;
    case MessageId::kReadConfig:
      why = read_payload(payload, len, c.read_config, detail);
      if (why == NackReason::kNone && config_key_spec(c.read_config.key) == nullptr) {
        why = NackReason::kUnknownKey;
      }
      if (why != NackReason::kBadLength) detail = c.read_config.key;
      break;
    case MessageId::kWriteConfig:
      why = read_payload(payload, len, c.write_config, detail);
      if (why == NackReason::kNone) why = validate_config_value(c.write_config.key, c.write_config.value);
      // The key is the useful detail for every write-config refusal but a
      // wrong length (then nothing was read).
      if (why != NackReason::kBadLength) detail = len > 0 ? payload[0] : 0;
      break;
    default:
      // The commands without a payload; any other is not a command.
      if (!takes_no_payload(c.id)) {
        why = NackReason::kUnknownCommand;
      } else if (len != 0) {
        why = NackReason::kBadLength;
      }
      break;
  }
  if (why != NackReason::kNone) return refuse(why, detail);
  return r;
}

CommandPayload serialise_command(const Command& c) {
  CommandPayload p;
  WireError e = WireError::kNone;
  switch (c.id) {
    case MessageId::kSetMeasuredDepth: p.size = serialise(c.set_md, p.bytes, sizeof p.bytes, &e); break;
    case MessageId::kSetD: p.size = serialise(c.set_d, p.bytes, sizeof p.bytes, &e); break;
    case MessageId::kSetGeomagneticReference:
      p.size = serialise(c.set_reference, p.bytes, sizeof p.bytes, &e);
      break;
    case MessageId::kSetDecimation: p.size = serialise(c.set_decimation, p.bytes, sizeof p.bytes, &e); break;
    case MessageId::kStartCalibration:
      p.size = serialise(c.start_calibration, p.bytes, sizeof p.bytes, &e);
      break;
    case MessageId::kSetMounting: p.size = serialise(c.set_mounting, p.bytes, sizeof p.bytes, &e); break;
    case MessageId::kCalibrationData:
      p.size = serialise(c.calibration_data, p.bytes, sizeof p.bytes, &e);
      break;
    case MessageId::kCalibrationCommit:
      p.size = serialise(c.calibration_commit, p.bytes, sizeof p.bytes, &e);
      break;
    case MessageId::kReadConfig: p.size = serialise(c.read_config, p.bytes, sizeof p.bytes, &e); break;
    case MessageId::kWriteConfig: p.size = serialise(c.write_config, p.bytes, sizeof p.bytes, &e); break;
    default:
      if (!takes_no_payload(c.id)) return p;  // not a command
      p.size = 0;
      break;
  }
  p.ok = e == WireError::kNone;
  return p;
}

// Payload buffer of CommandPayload holds the largest command.
static_assert(wire_size<SetGeomagneticReference>() <= sizeof(CommandPayload{}.bytes));
static_assert(wire_size<CalibrationData>() <= sizeof(CommandPayload{}.bytes));

EncodeResult encode_command(FrameSender& sender, const Command& c, uint8_t* out, size_t cap) {
  const CommandPayload p = serialise_command(c);
  if (!p.ok) return {0, EncodeError::kBadPayload};
  return sender.encode(static_cast<uint8_t>(c.id), p.bytes, p.size, out, cap);
}

Ack make_ack(const Command& c, uint8_t key, float value) {
  Ack a;
  a.command_seq = c.seq;
  a.command_id = static_cast<uint8_t>(c.id);
  a.key = key;
  a.value = is_finite(value) ? value : 0.0f;
  if (c.id == MessageId::kPing && key == 0) {
    a.key = static_cast<uint8_t>(ConfigKey::kProtocolVersion);
    a.value = static_cast<float>(kFrameVersion);
  }
  return a;
}

Nack make_nack(const Command& c, NackReason reason, uint8_t detail) {
  Nack n;
  n.command_seq = c.seq;
  n.command_id = static_cast<uint8_t>(c.id);
  n.reason = reason;
  n.detail = detail;
  return n;
}

ConfigStore::ConfigStore() {
  for (uint8_t i = 0; i < kConfigKeyCount; ++i) values_[i] = kSpecs[i].default_value;
}

bool ConfigStore::read(uint8_t key, float& value) const {
  if (config_key_spec(key) == nullptr) return false;
  value = values_[key - 1];
  return true;
}

NackReason ConfigStore::write(uint8_t key, float value) {
  const NackReason why = validate_config_value(key, value);
  if (why == NackReason::kNone) values_[key - 1] = value;
  return why;
}

ConfigStore::Applied ConfigStore::apply(const Command& c, Ack& ack, Nack& nack) {
  auto one = [&](ConfigKey key, float value) {
    const auto k = static_cast<uint8_t>(key);
    const NackReason why = write(k, value);
    if (why != NackReason::kNone) {
      nack = make_nack(c, why, k);
      return Applied::kNack;
    }
    ack = make_ack(c, k, value);
    return Applied::kAck;
  };
  switch (c.id) {
    case MessageId::kSetD: return one(ConfigKey::kDM, c.set_d.d_m);
    case MessageId::kSetDecimation:
      return one(ConfigKey::kTelemetryDecimation, static_cast<float>(c.set_decimation.decimation));
    case MessageId::kStartStreaming: return one(ConfigKey::kStreaming, 1.0f);
    case MessageId::kStopStreaming: return one(ConfigKey::kStreaming, 0.0f);
    case MessageId::kSetMounting:
      return one(ConfigKey::kMounting, static_cast<float>(c.set_mounting.mounting));
    case MessageId::kSetGeomagneticReference: {
      const SetGeomagneticReference& g = c.set_reference;
      const ConfigKey keys[3] = {ConfigKey::kBTotalMgauss, ConfigKey::kDipDeg, ConfigKey::kDeclinationDeg};
      const float values[3] = {g.btotal_mgauss, g.dip_deg, g.declination_deg};
      for (int i = 0; i < 3; ++i) {
        const NackReason why = validate_config_value(static_cast<uint8_t>(keys[i]), values[i]);
        if (why != NackReason::kNone) {
          nack = make_nack(c, why, static_cast<uint8_t>(keys[i]));
          return Applied::kNack;
        }
      }
      for (int i = 0; i < 3; ++i) values_[static_cast<uint8_t>(keys[i]) - 1] = values[i];
      ack = make_ack(c, static_cast<uint8_t>(ConfigKey::kBTotalMgauss), g.btotal_mgauss);
      return Applied::kAck;
    }
    case MessageId::kReadConfig: {
      float v = 0.0f;
      if (!read(c.read_config.key, v)) {
        nack = make_nack(c, NackReason::kUnknownKey, c.read_config.key);
        return Applied::kNack;
      }
      ack = make_ack(c, c.read_config.key, v);
      return Applied::kAck;
    }
    case MessageId::kWriteConfig: {
      const NackReason why = write(c.write_config.key, c.write_config.value);
      if (why != NackReason::kNone) {
        nack = make_nack(c, why, c.write_config.key);
        return Applied::kNack;
      }
      ack = make_ack(c, c.write_config.key, c.write_config.value);
      return Applied::kAck;
    }
    default: return Applied::kNotConfig;
  }
}

}  // namespace comms
