#pragma once
// The probe's Modbus register map (comms/modbus/README.md has the table;
// every address here is a PDU address, 0-based: input register 0 is
// "30001" and holding register 0 is "40001" in the old 1-based numbering).
//
// Encoding choices (README "Encoding"):
//   - every angle is one uint16 in 0.01 deg (azimuth and toolfaces
//     0..35999, inclination 0..18000), signed angles (dip, declination) one
//     int16 in 0.01 deg: one register per value, so a value can never be
//     read torn across two registers;
//   - a value that is not valid reads 0xFFFF (unsigned) or 0x8000 (signed),
//     and its status bit is clear;
//   - 32-bit counters are two registers, high word at the lower address
//     (libmodbus's MODBUS_GET_INT32_FROM_INT16 order; mbpoll needs -B).
// Probe path: no heap, no exceptions, float only.
#include <array>
#include <cstddef>
#include <cstdint>
#include <climits>

#include "comms/modbus/slave.hpp"

namespace modbus {

/// The firmware's values for one refresh, in DESIGN.md §4 units. Filled by
/// the firmware (fw_host::to_probe_values); comms/modbus does not know the
/// firmware's types.
struct ProbeValues {
  uint32_t tick = 0;                 ///< ticks published since start
  uint32_t t_ms = 0;                 ///< tick time since boot
  float azimuth_deg = 0.0f;          bool azimuth_valid = false;
  float inclination_deg = 0.0f;      bool inclination_valid = false;
  float gravity_toolface_deg = 0.0f; bool gravity_toolface_valid = false;
  float magnetic_toolface_deg = 0.0f; bool magnetic_toolface_valid = false;
  float rate_dps[3] = {0.0f, 0.0f, 0.0f}; bool rate_valid = false;
  float gtotal_g = 0.0f;             ///< total gravity (|f| at rest)
  float btotal_mgauss = 0.0f;        ///< total field
  float dip_deg = 0.0f;              bool field_valid = false;  ///< gtotal, btotal, dip
  float temp_c[2] = {0.0f, 0.0f};    bool temp_valid[2] = {false, false};
  uint16_t status = 0;               ///< status:: bits the firmware sets (valid bits are added)
  uint32_t imu_crc_errors[2] = {0, 0};
  uint32_t overruns = 0;
  uint32_t missed_edges = 0;
};

/// Status register bits. 0..13 mean what the RS485 stream's telemetry flags
/// mean (comms/rs485 README, `health::`), so both links read alike; 14 and
/// 15 are Modbus-only.
namespace status {
inline constexpr uint16_t kImuAValid = 1u << 0;
inline constexpr uint16_t kImuBValid = 1u << 1;
inline constexpr uint16_t kSingleImu = 1u << 2;
inline constexpr uint16_t kAzimuthValid = 1u << 3;
inline constexpr uint16_t kInclinationValid = 1u << 4;
inline constexpr uint16_t kMagDisturbed = 1u << 5;
inline constexpr uint16_t kShock = 1u << 6;
inline constexpr uint16_t kTrueAzimuth = 1u << 7;
inline constexpr uint16_t kPositionValid = 1u << 8;
inline constexpr uint16_t kCalibrationMissing = 1u << 9;
inline constexpr uint16_t kCalibrating = 1u << 10;
inline constexpr uint16_t kOverrun = 1u << 11;
inline constexpr uint16_t kCrcErrors = 1u << 12;
inline constexpr uint16_t kNonFiniteGuarded = 1u << 13;
inline constexpr uint16_t kToolfaceValid = 1u << 14;  ///< gravity and magnetic toolface both valid
inline constexpr uint16_t kFieldValid = 1u << 15;     ///< gtotal, btotal, dip valid
}  // namespace status

/// Input registers (FC 04).
namespace input {
inline constexpr uint16_t kAzimuth = 0;           ///< u16, 0.01 deg, [0, 35999]
inline constexpr uint16_t kInclination = 1;       ///< u16, 0.01 deg, [0, 18000]
inline constexpr uint16_t kGravityToolface = 2;   ///< u16, 0.01 deg
inline constexpr uint16_t kMagneticToolface = 3;  ///< u16, 0.01 deg
inline constexpr uint16_t kRateX = 4;             ///< i16, 0.1 deg/s (ADIS16448 ±1000 deg/s fits)
inline constexpr uint16_t kRateY = 5;
inline constexpr uint16_t kRateZ = 6;
inline constexpr uint16_t kGtotal = 7;            ///< u16, mg (0.001 g)
inline constexpr uint16_t kBtotal = 8;            ///< u16, 0.1 mgauss (10 nT)
inline constexpr uint16_t kDip = 9;               ///< i16, 0.01 deg
inline constexpr uint16_t kTempA = 10;            ///< i16, 0.01 degC
inline constexpr uint16_t kTempB = 11;
inline constexpr uint16_t kStatus = 12;           ///< status:: bits
inline constexpr uint16_t kReserved13 = 13;       ///< reads 0
inline constexpr uint16_t kTick = 14;             ///< u32 (14 high, 15 low)
inline constexpr uint16_t kTimeMs = 16;           ///< u32 ms since boot
inline constexpr uint16_t kModbusCrcErrors = 18;  ///< u32
inline constexpr uint16_t kModbusBadFrames = 20;  ///< u32: gap + overrun + too short
inline constexpr uint16_t kModbusExceptions = 22; ///< u32
inline constexpr uint16_t kModbusRequests = 24;   ///< u32: requests for this slave (incl. broadcast)
inline constexpr uint16_t kImuACrcErrors = 26;    ///< u32
inline constexpr uint16_t kImuBCrcErrors = 28;    ///< u32
inline constexpr uint16_t kOverruns = 30;         ///< u32 loop overruns
inline constexpr uint16_t kMissedEdges = 32;      ///< u32 data-ready edges missed
inline constexpr uint16_t kMapVersion = 34;       ///< u16 = kRegisterMapVersion
inline constexpr uint16_t kCount = 35;
}  // namespace input

inline constexpr uint16_t kRegisterMapVersion = 1;

/// Holding registers (FC 03, 06, 16). All writable; ranges in `holding_spec`.
namespace holding {
inline constexpr uint16_t kSlaveAddress = 0;    ///< 1..247 (takes effect after the reply)
inline constexpr uint16_t kBaudCode = 1;        ///< 0..7 = 9600 … 921600 (next start)
inline constexpr uint16_t kDMm = 2;             ///< u16 mm, 1..10000 (0 < D ≤ 10 m)
inline constexpr uint16_t kBtotalRef = 3;       ///< u16 0.1 mgauss, 2000..7000 (200..700 mgauss)
inline constexpr uint16_t kDipRef = 4;          ///< i16 0.01 deg, −9000..9000
inline constexpr uint16_t kDeclination = 5;     ///< i16 0.01 deg, −18000..18000
inline constexpr uint16_t kDecimation = 6;      ///< u16 ticks per input-register refresh, 1..1024
inline constexpr uint16_t kCount = 7;
}  // namespace holding

/// The baud rate a baud code stands for; 0 for an unknown code.
uint32_t baud_from_code(uint16_t code);
/// The code of a baud rate; 0xFFFF when the rate is not one of the eight.
uint16_t baud_code(uint32_t baud);

struct HoldingSpec {
  int32_t min = 0, max = 0;  ///< inclusive, in register units
  bool is_signed = false;    ///< the register is an int16
  uint16_t deflt = 0;        ///< power-on value (raw register)
};
/// nullptr for an address outside the holding map.
const HoldingSpec* holding_spec(uint16_t addr);

/// The probe's settings held in the holding registers, in SI units.
struct ProbeSettings {
  uint8_t slave_address = 1;
  uint32_t baud = 115200;
  float d_m = 0.6f;
  float btotal_mgauss = 561.3f;
  float dip_deg = 73.31f;
  float declination_deg = 0.0f;
  uint16_t decimation = 1;
};

/// Bits of ProbeRegisters::take_changes(): which holding registers a master
/// wrote since the last call (bit n = holding register n).
using ChangeMask = uint16_t;

class ProbeRegisters final : public RegisterBank {
 public:
  ProbeRegisters();

  /// Fill the input registers from the firmware's values and the link's
  /// counters. Non-finite or invalid values become the "not valid" codes and
  /// set status::kNonFiniteGuarded when a value was NaN/Inf.
  void refresh(const ProbeValues& v, const RxCounters& rx, const SlaveCounters& slave);

  Exception read_input(uint16_t addr, uint16_t n, uint16_t* out) const override;
  Exception read_holding(uint16_t addr, uint16_t n, uint16_t* out) const override;
  Exception write_holding(uint16_t addr, uint16_t n, const uint16_t* values) override;
  uint8_t slave_address() const override { return static_cast<uint8_t>(holding_[holding::kSlaveAddress]); }

  /// Set the power-on slave address (1..247); false (nothing changed) otherwise.
  bool set_slave_address(uint8_t addr);
  ProbeSettings settings() const;
  ChangeMask take_changes();

  uint16_t input(uint16_t addr) const { return addr < input::kCount ? input_[addr] : 0; }
  uint16_t holding(uint16_t addr) const { return addr < holding::kCount ? holding_[addr] : 0; }

 private:
  std::array<uint16_t, input::kCount> input_{};
  std::array<uint16_t, holding::kCount> holding_{};
  ChangeMask changes_ = 0;
};

/// Register encodings (exposed for the tests and the CAN link, which uses
/// the same units). `non_finite` is set (never cleared) when the value was
/// NaN/Inf; such a value encodes as "not valid".
uint16_t encode_angle_cdeg(float deg, bool valid, bool& non_finite);        ///< wrapped into [0, 360)
uint16_t encode_unsigned(float value, float scale, bool valid, bool& non_finite);  ///< round(value·scale), clamped 0..65534
int16_t encode_signed(float value, float scale, bool valid, bool& non_finite);     ///< clamped −32767..32767
inline constexpr uint16_t kInvalidU16 = 0xFFFF;
inline constexpr int16_t kInvalidI16 = INT16_MIN;

}  // namespace modbus
