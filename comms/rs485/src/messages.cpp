#include "comms/commands.hpp"
#include "comms/messages.hpp"

namespace comms {

const char* to_string(MessageId id) {
  switch (id) {
    case MessageId::kTelemetry: return "telemetry";
    case MessageId::kSurvey: return "survey";
    case MessageId::kStatus: return "status";
    case MessageId::kEvent: return "event";
    case MessageId::kAck: return "ack";
    case MessageId::kNack: return "nack";
    case MessageId::kSetMeasuredDepth: return "set-md";
    case MessageId::kSetD: return "set-d";
    case MessageId::kSetGeomagneticReference: return "set-reference";
    case MessageId::kSetDecimation: return "set-decimation";
    case MessageId::kStartStreaming: return "start-streaming";
    case MessageId::kStopStreaming: return "stop-streaming";
    case MessageId::kTakeSurvey: return "take-survey";
    case MessageId::kStartCalibration: return "start-calibration";
    case MessageId::kStopCalibration: return "stop-calibration";
    case MessageId::kReadConfig: return "read-config";
    case MessageId::kWriteConfig: return "write-config";
    case MessageId::kResetCounters: return "reset-counters";
    case MessageId::kPing: return "ping";
    case MessageId::kSetMounting: return "set-mounting";
    case MessageId::kCalibrationData: return "calibration-data";
    case MessageId::kCalibrationCommit: return "calibration-commit";
  }
  return "?";
}

const char* to_string(EventKind k) {
  switch (k) {
    case EventKind::kBoot: return "boot";
    case EventKind::kUnitUp: return "unit-up";
    case EventKind::kUnitFailed: return "unit-failed";
    case EventKind::kUnitRecovered: return "unit-recovered";
    case EventKind::kUnitReinit: return "unit-reinit";
    case EventKind::kCalibrationMissing: return "calibration-missing";
    case EventKind::kCalibrationStarted: return "calibration-started";
    case EventKind::kCalibrationDone: return "calibration-done";
    case EventKind::kCalibrationAborted: return "calibration-aborted";
    case EventKind::kSingleImu: return "single-imu";
    case EventKind::kDualImu: return "dual-imu";
    case EventKind::kMagDisturbance: return "mag-disturbance";
    case EventKind::kConfigChanged: return "config-changed";
    case EventKind::kCountersReset: return "counters-reset";
    case EventKind::kTxOverflow: return "tx-overflow";
  }
  return "?";
}

const char* to_string(NackReason r) {
  switch (r) {
    case NackReason::kNone: return "none";
    case NackReason::kUnknownCommand: return "unknown-command";
    case NackReason::kBadLength: return "bad-length";
    case NackReason::kNotFinite: return "not-finite";
    case NackReason::kOutOfRange: return "out-of-range";
    case NackReason::kUnknownKey: return "unknown-key";
    case NackReason::kReadOnlyKey: return "read-only-key";
    case NackReason::kNotInteger: return "not-integer";
    case NackReason::kBadValue: return "bad-value";
    case NackReason::kBusy: return "busy";
    case NackReason::kWrongState: return "wrong-state";
  }
  return "?";
}

const char* to_string(CalibrationState s) {
  switch (s) {
    case CalibrationState::kNotReported: return "not reported";
    case CalibrationState::kOk: return "ok";
    case CalibrationState::kMissing: return "missing";
    case CalibrationState::kCorrupt: return "corrupt";
  }
  return "?";
}

}  // namespace comms
