#pragma once
// The CAN tool bus: the probe's telemetry subset and its commands as classic
// CAN frames (11-bit ids, ≤ 8 data bytes). Ids follow CANopen's
// predefined connection set layout (function code + node id: 0x180+N
// "TPDO1", 0x280+N "TPDO2", 0x580+N / 0x600+N the SDO reply / request
// pair) so the probe can share a bus with CANopen tools without clashing,
// but the payloads are our own, not CANopen objects. Multi-byte fields are
// little-endian, as CANopen's are. README.md has the table.
// Probe path: no heap, no exceptions.
#include <cstddef>
#include <cstdint>

#include "hal/can.hpp"

namespace canbus {

inline constexpr uint8_t kDefaultNode = 1;
inline constexpr uint8_t kMaxNode = 127;  ///< 7-bit node id, as CANopen's

inline constexpr uint32_t kTelemetryBase = 0x180;  ///< + node: angles, probe → tool
inline constexpr uint32_t kStatusBase = 0x280;     ///< + node: status, probe → tool
inline constexpr uint32_t kReplyBase = 0x580;      ///< + node: ack / nack, probe → tool
inline constexpr uint32_t kCommandBase = 0x600;    ///< + node: command, tool → probe

constexpr uint32_t telemetry_id(uint8_t node) { return kTelemetryBase + node; }
constexpr uint32_t status_id(uint8_t node) { return kStatusBase + node; }
constexpr uint32_t reply_id(uint8_t node) { return kReplyBase + node; }
constexpr uint32_t command_id(uint8_t node) { return kCommandBase + node; }

/// Not-valid code of an angle field (the Modbus map's).
inline constexpr uint16_t kInvalidAngle = 0xFFFF;

/// 0x180+N, DLC 8: four uint16 angles in 0.01 deg.
struct Telemetry {
  uint16_t azimuth_cdeg = kInvalidAngle;          ///< [0, 35999]
  uint16_t inclination_cdeg = kInvalidAngle;      ///< [0, 18000]
  uint16_t gravity_toolface_cdeg = kInvalidAngle;
  uint16_t magnetic_toolface_cdeg = kInvalidAngle;
  bool operator==(const Telemetry&) const = default;
};

/// 0x280+N, DLC 8: status bits (the Modbus status register's), the tick of
/// the values, a counter that steps by one per telemetry set (gaps show lost
/// frames), and the number of commands refused so far (mod 256).
struct Status {
  uint16_t status = 0;
  uint32_t tick = 0;
  uint8_t sequence = 0;
  uint8_t nacks = 0;
  bool operator==(const Status&) const = default;
};

enum class CommandCode : uint8_t {
  kPing = 0x01,            ///< DLC 2; ack value 1 (protocol version)
  kSetDecimation = 0x02,   ///< DLC 4: u16 ticks per telemetry set @2, 1..1024
  kStartStreaming = 0x03,  ///< DLC 2
  kStopStreaming = 0x04,   ///< DLC 2
  kSetMeasuredDepth = 0x05,///< DLC 6: f32 md_m @2, [0, 20000] m
  kResetCounters = 0x06,   ///< DLC 2
  kRequestStatus = 0x07,   ///< DLC 2: a status frame now, then the ack
};

enum class Result : uint8_t {
  kOk = 0,
  kUnknownCommand = 1,
  kBadLength = 2,   ///< DLC differs from the command's
  kOutOfRange = 3,
  kNotFinite = 4,
  kBadFrame = 5,    ///< extended id, FD or remote frame on the command id
};

inline constexpr uint16_t kMaxDecimation = 1024;
inline constexpr float kMaxMeasuredDepthM = 20000.0f;
inline constexpr uint8_t kProtocolVersion = 1;

struct Command {
  CommandCode code = CommandCode::kPing;
  uint8_t sequence = 0;     ///< chosen by the tool, echoed in the reply
  uint16_t decimation = 0;  ///< kSetDecimation
  float md_m = 0.0f;        ///< kSetMeasuredDepth
};

/// 0x580+N, DLC 8: code, sequence, result, 0, f32 value now in effect.
struct Reply {
  uint8_t code = 0;
  uint8_t sequence = 0;
  Result result = Result::kOk;
  float value = 0.0f;
};

hal::CanFrame encode(const Telemetry& t, uint8_t node = kDefaultNode);
hal::CanFrame encode(const Status& s, uint8_t node = kDefaultNode);
hal::CanFrame encode(const Reply& r, uint8_t node = kDefaultNode);
/// False when the command's fields are out of range (nothing to send).
bool encode(const Command& c, hal::CanFrame& out, uint8_t node = kDefaultNode);

/// Decoders: false when the frame is not that message for `node` (id, DLC,
/// extended/FD flag).
bool decode(const hal::CanFrame& f, Telemetry& out, uint8_t node = kDefaultNode);
bool decode(const hal::CanFrame& f, Status& out, uint8_t node = kDefaultNode);
bool decode(const hal::CanFrame& f, Reply& out, uint8_t node = kDefaultNode);

struct CommandParse {
  bool for_us = false;   ///< the frame is on this node's command id
  Result result = Result::kOk;
  Command command{};
  /// The reply to send when result != kOk (code and sequence echoed when the
  /// frame has them).
  Reply nack{};
};
/// Parse a frame on the bus: frames not on command_id(node) give for_us
/// false; bad commands give a ready nack; nothing is ever applied here.
CommandParse parse_command(const hal::CanFrame& f, uint8_t node = kDefaultNode);

}  // namespace canbus
