#include "command_text.hpp"

#include "probe/number_text.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <vector>

namespace surface {
namespace {

using comms::MessageId;

std::vector<std::string> words(const std::string& text) {
  std::vector<std::string> w;
  std::istringstream in(text);
  std::string s;
  while (in >> s) w.push_back(s);
  return w;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// A physical value: a plain decimal number that is the whole word (no hex,
/// inf, nan or denormal: probe/number_text.hpp).
bool number(const std::string& s, double& v) { return probe::parse_decimal(s, v); }

/// A whole-number word in [lo, hi].
bool integer(const std::string& s, long lo, long hi, long& v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  v = std::strtol(s.c_str(), &end, 10);
  return end != s.c_str() && *end == '\0' && errno == 0 && v >= lo && v <= hi;
}

/// A float argument; doubles beyond float range are refused, not turned to Inf.
bool f32_arg(const std::string& s, float& out) {
  double v = 0;
  if (!number(s, v) || std::fabs(v) > 3.0e38) return false;
  out = static_cast<float>(v);
  return true;
}

/// B total: plain or "nT" is nanotesla (what IGRF/WMM publish); "mG" or
/// "mgauss" is the wire unit. 1 mgauss = 100 nT.
bool btotal_arg(const std::string& s, float& mgauss) {
  std::string num = s, unit;
  const size_t cut = s.find_first_not_of("0123456789.+-eE");
  if (cut != std::string::npos) {
    num = s.substr(0, cut);
    unit = lower(s.substr(cut));
  }
  float v = 0;
  if (!f32_arg(num, v)) return false;
  if (unit.empty() || unit == "nt") {
    mgauss = v / 100.0f;
    return true;
  }
  if (unit == "mg" || unit == "mgauss") {
    mgauss = v;
    return true;
  }
  return false;
}

/// A configuration key by name ("d_m") or number ("1").
bool key_arg(const std::string& s, uint8_t& key) {
  long n = 0;
  if (integer(s, 1, comms::kConfigKeyCount, n)) {
    key = static_cast<uint8_t>(n);
    return true;
  }
  for (uint8_t k = 1; k <= comms::kConfigKeyCount; ++k) {
    if (lower(s) == comms::config_key_spec(k)->name) {
      key = k;
      return true;
    }
  }
  return false;
}

std::string key_names() {
  std::string s;
  for (uint8_t k = 1; k <= comms::kConfigKeyCount; ++k) {
    if (!s.empty()) s += ", ";
    s += comms::config_key_spec(k)->name;
  }
  return s;
}

std::string fmt(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g", static_cast<double>(v));  // float: 7 digits, 70.1 not 70.0999985
  return buf;
}

/// What the probe's parser says about the framed command (pure, no state):
/// the reason text, or empty when it would be accepted.
std::string probe_verdict(const comms::Command& c) {
  const comms::CommandPayload p = comms::serialise_command(c);
  if (!p.ok) return "cannot be encoded";
  const comms::ParseResult r = comms::parse_command(static_cast<uint8_t>(c.id), 0, p.bytes, p.size);
  if (r.ok()) return {};
  std::string why = comms::to_string(r.nack.reason);
  if (r.nack.reason == comms::NackReason::kOutOfRange) {
    switch (c.id) {
      case MessageId::kSetMeasuredDepth: return why + " (md in [0, 20000] m)";
      case MessageId::kSetD: return why + " (D in (0, 10] m)";
      case MessageId::kSetGeomagneticReference:
        return why + " (B in [20000, 70000] nT = [200, 700] mG, dip in [-90, 90], declination in [-180, 180] deg)";
      case MessageId::kSetDecimation: return why + " (decimation in 1..1024 ticks)";
      case MessageId::kStartCalibration: return why + " (duration in 1..3600 s)";
      default: break;
    }
  }
  if (c.id == MessageId::kWriteConfig || c.id == MessageId::kReadConfig) {
    const comms::ConfigKeySpec* spec = comms::config_key_spec(r.nack.detail);
    if (spec != nullptr && r.nack.reason == comms::NackReason::kOutOfRange) {
      why += std::string(" (") + spec->name + " in " + (spec->min_exclusive ? "(" : "[") + fmt(spec->min) +
             ", " + fmt(spec->max) + "])";
    }
  }
  return why;
}

}  // namespace

const char* command_text_usage() {
  return "ping | version; set-md M_m; set-d D_m; set-ref B_nT DIP_deg DECL_deg (B also as 561.25mG); "
         "set-decimation N; start | stop (streaming); survey; start-cal mag|acc|gyro SECONDS; stop-cal; "
         "read-config KEY; write-config KEY VALUE; set-mounting rig|tool; reset-counters";
}

CommandText parse_command_text(const std::string& text) {
  CommandText r;
  const std::vector<std::string> w = words(text);
  if (w.empty()) {
    r.error = "empty command (" + std::string(command_text_usage()) + ")";
    return r;
  }
  const std::string name = lower(w[0]);
  comms::Command& c = r.command;
  size_t want = 0;  // arguments
  std::string forms;
  auto bad = [&](const std::string& why) {
    r.ok = false;
    r.error = "'" + probe::quote_text(text) + "': " + why;
    return r;
  };

  if (name == "ping" || name == "version") {
    c.id = MessageId::kPing;
  } else if (name == "set-md") {
    c.id = MessageId::kSetMeasuredDepth;
    want = 1;
    forms = "set-md MD_m";
  } else if (name == "set-d") {
    c.id = MessageId::kSetD;
    want = 1;
    forms = "set-d D_m";
  } else if (name == "set-ref" || name == "set-reference") {
    c.id = MessageId::kSetGeomagneticReference;
    want = 3;
    forms = "set-ref B_nT DIP_deg DECLINATION_deg";
  } else if (name == "set-decimation" || name == "set-dec") {
    c.id = MessageId::kSetDecimation;
    want = 1;
    forms = "set-decimation N";
  } else if (name == "start" || name == "start-streaming") {
    c.id = MessageId::kStartStreaming;
  } else if (name == "stop" || name == "stop-streaming") {
    c.id = MessageId::kStopStreaming;
  } else if (name == "survey" || name == "take-survey") {
    c.id = MessageId::kTakeSurvey;
  } else if (name == "start-cal" || name == "start-calibration") {
    c.id = MessageId::kStartCalibration;
    want = 2;
    forms = "start-cal mag|acc|gyro SECONDS";
  } else if (name == "stop-cal" || name == "stop-calibration") {
    c.id = MessageId::kStopCalibration;
  } else if (name == "read-config" || name == "read") {
    c.id = MessageId::kReadConfig;
    want = 1;
    forms = "read-config KEY";
  } else if (name == "write-config" || name == "write") {
    c.id = MessageId::kWriteConfig;
    want = 2;
    forms = "write-config KEY VALUE";
  } else if (name == "set-mounting") {
    c.id = MessageId::kSetMounting;
    want = 1;
    forms = "set-mounting rig|tool";
  } else if (name == "reset-counters" || name == "reset") {
    c.id = MessageId::kResetCounters;
  } else {
    return bad("unknown command '" + probe::quote_text(w[0]) + "' (" + command_text_usage() + ")");
  }
  if (w.size() - 1 != want) {
    return bad(want == 0 ? probe::quote_text(w[0]) + " takes no arguments"
                         : "expected " + forms + " (" + std::to_string(want) + " argument" +
                               (want > 1 ? "s" : "") + ", got " + std::to_string(w.size() - 1) + ")");
  }

  switch (c.id) {
    case MessageId::kSetMeasuredDepth:
      if (!f32_arg(w[1], c.set_md.md_m)) return bad("'" + probe::quote_text(w[1]) + "' is not a number (metres)");
      break;
    case MessageId::kSetD:
      if (!f32_arg(w[1], c.set_d.d_m)) return bad("'" + probe::quote_text(w[1]) + "' is not a number (metres)");
      break;
    case MessageId::kSetGeomagneticReference:
      if (!btotal_arg(w[1], c.set_reference.btotal_mgauss))
        return bad("'" + probe::quote_text(w[1]) + "' is not a field strength (nT, or mG with the suffix)");
      if (!f32_arg(w[2], c.set_reference.dip_deg)) return bad("'" + probe::quote_text(w[2]) + "' is not a number (dip, deg)");
      if (!f32_arg(w[3], c.set_reference.declination_deg))
        return bad("'" + probe::quote_text(w[3]) + "' is not a number (declination, deg)");
      break;
    case MessageId::kSetDecimation: {
      long n = 0;
      if (!integer(w[1], 0, 65535, n)) return bad("'" + probe::quote_text(w[1]) + "' is not a whole number of ticks");
      c.set_decimation.decimation = static_cast<uint16_t>(n);
      break;
    }
    case MessageId::kStartCalibration: {
      const std::string k = lower(w[1]);
      long n = 0;
      if (k == "mag" || k == "magnetometer" || k == "1") {
        c.start_calibration.kind = comms::CalibrationKind::kMagnetometer;
      } else if (k == "acc" || k == "accelerometer" || k == "2") {
        c.start_calibration.kind = comms::CalibrationKind::kAccelerometer;
      } else if (k == "gyro" || k == "gyro-bias" || k == "3") {
        c.start_calibration.kind = comms::CalibrationKind::kGyroBias;
      } else {
        return bad("'" + probe::quote_text(w[1]) + "' is not a calibration kind (mag, acc, gyro)");
      }
      if (!integer(w[2], 0, 65535, n)) return bad("'" + probe::quote_text(w[2]) + "' is not a whole number of seconds");
      c.start_calibration.duration_s = static_cast<uint16_t>(n);
      break;
    }
    case MessageId::kSetMounting: {
      const std::string m = lower(w[1]);
      if (m == "rig") {
        c.set_mounting.mounting = comms::Mounting::kRig;
      } else if (m == "tool") {
        c.set_mounting.mounting = comms::Mounting::kTool;
      } else {
        return bad("'" + probe::quote_text(w[1]) + "' is not a mounting (rig, tool)");
      }
      break;
    }
    case MessageId::kReadConfig:
      if (!key_arg(w[1], c.read_config.key)) return bad("unknown key '" + probe::quote_text(w[1]) + "' (" + key_names() + ")");
      break;
    case MessageId::kWriteConfig:
      if (!key_arg(w[1], c.write_config.key)) return bad("unknown key '" + probe::quote_text(w[1]) + "' (" + key_names() + ")");
      if (!f32_arg(w[2], c.write_config.value)) return bad("'" + probe::quote_text(w[2]) + "' is not a number");
      break;
    default:
      break;
  }
  const std::string verdict = probe_verdict(c);
  if (!verdict.empty()) return bad("the probe would refuse it: " + verdict);
  r.ok = true;
  return r;
}

std::string describe_ack(const comms::Command& c, const comms::Ack& a) {
  std::string s = "seq " + std::to_string(a.command_seq);
  const comms::ConfigKeySpec* spec = comms::config_key_spec(a.key);
  switch (c.id) {
    case MessageId::kPing: return s + ", protocol version " + fmt(a.value);
    case MessageId::kSetMeasuredDepth: return s + ", md_m = " + fmt(a.value);
    case MessageId::kTakeSurvey: return s + ", station " + fmt(a.value);
    case MessageId::kStartCalibration: return s + ", capture for " + fmt(a.value) + " s";
    case MessageId::kSetGeomagneticReference:
      return s + ", btotal_mgauss = " + fmt(a.value) + " (dip and declination set too)";
    default: break;
  }
  if (spec != nullptr && spec->key == comms::ConfigKey::kMounting && (a.value == 0.0f || a.value == 1.0f)) {
    return s + ", mounting = " + comms::to_string(static_cast<comms::Mounting>(static_cast<uint8_t>(a.value)));
  }
  if (spec != nullptr) return s + ", " + spec->name + " = " + fmt(a.value);
  return s;
}

std::string describe_nack(const comms::Nack& n) {
  std::string s = "seq " + std::to_string(n.command_seq) + ": " + comms::to_string(n.reason);
  const comms::ConfigKeySpec* spec = comms::config_key_spec(n.detail);
  if ((n.command_id == static_cast<uint8_t>(MessageId::kReadConfig) ||
       n.command_id == static_cast<uint8_t>(MessageId::kWriteConfig)) &&
      spec != nullptr) {
    return s + " (key " + spec->name + ")";
  }
  return s + " (detail " + std::to_string(n.detail) + ")";
}

}  // namespace surface
