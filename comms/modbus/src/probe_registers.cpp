#include "comms/modbus/probe_registers.hpp"

#include <cmath>

namespace modbus {

namespace {

constexpr uint32_t kBauds[] = {9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600};

// Ranges mirror the RS485 command set's (comms/rs485 README "Commands"), in
// register units. Defaults: DESIGN.md §4 (D = 0.6 m, Calgary field).
constexpr HoldingSpec kHolding[holding::kCount] = {
    {1, 247, false, 1},            // slave address (Serial Line §2.2)
    {0, 7, false, 4},              // baud code, 4 = 115200
    {1, 10000, false, 600},        // D, mm
    {2000, 7000, false, 5613},     // B total, 0.1 mgauss (561.25 rounds to 561.3)
    {-9000, 9000, true, 7331},     // dip, 0.01 deg
    {-18000, 18000, true, 0},      // declination, 0.01 deg
    {1, 1024, false, 1},           // refresh decimation
};

int32_t as_value(const HoldingSpec& s, uint16_t raw) {
  return s.is_signed ? static_cast<int32_t>(static_cast<int16_t>(raw)) : static_cast<int32_t>(raw);
}

void put_u32(std::array<uint16_t, input::kCount>& r, uint16_t at, uint32_t v) {
  r[at] = static_cast<uint16_t>(v >> 16);
  r[at + 1] = static_cast<uint16_t>(v & 0xFFFFu);
}

// True when `x` goes out as the register's "not valid" code: not valid, or
// not finite (a valid value that is not finite also sets `non_finite`).
bool not_encodable(float x, bool valid, bool& non_finite) {
  if (std::isfinite(x)) return !valid;
  non_finite = non_finite || valid;
  return true;
}

}  // namespace

uint32_t baud_from_code(uint16_t code) { return code < 8 ? kBauds[code] : 0; }

uint16_t baud_code(uint32_t baud) {
  for (uint16_t i = 0; i < 8; ++i)
    if (kBauds[i] == baud) return i;
  return 0xFFFF;
}

const HoldingSpec* holding_spec(uint16_t addr) { return addr < holding::kCount ? &kHolding[addr] : nullptr; }

uint16_t encode_angle_cdeg(float deg, bool valid, bool& non_finite) {
  if (not_encodable(deg, valid, non_finite)) return kInvalidU16;
  float w = std::fmod(deg, 360.0f);
  if (w < 0.0f) w += 360.0f;
  // Round to 0.01 deg; 359.996 rounds to 36000, which is 0 on the circle.
  auto c = static_cast<uint32_t>(std::lround(w * 100.0f));
  if (c >= 36000u) c -= 36000u;
  return static_cast<uint16_t>(c);
}

uint16_t encode_unsigned(float value, float scale, bool valid, bool& non_finite) {
  const float x = value * scale;
  if (not_encodable(x, valid, non_finite)) return kInvalidU16;
  if (x <= 0.0f) return 0;
  if (x >= 65534.0f) return 65534;  // 0xFFFF stays "not valid"
  return static_cast<uint16_t>(std::lround(x));
}

int16_t encode_signed(float value, float scale, bool valid, bool& non_finite) {
  const float x = value * scale;
  if (not_encodable(x, valid, non_finite)) return kInvalidI16;
  if (x <= -32767.0f) return -32767;  // −32768 stays "not valid"
  if (x >= 32767.0f) return 32767;
  return static_cast<int16_t>(std::lround(x));
}

ProbeRegisters::ProbeRegisters() {
  for (uint16_t i = 0; i < holding::kCount; ++i) holding_[i] = kHolding[i].deflt;
  input_.fill(0);
  input_[input::kAzimuth] = input_[input::kInclination] = kInvalidU16;
  input_[input::kGravityToolface] = input_[input::kMagneticToolface] = kInvalidU16;
  input_[input::kMapVersion] = kRegisterMapVersion;
}

void ProbeRegisters::refresh(const ProbeValues& v, const RxCounters& rx, const SlaveCounters& slave) {
  bool nf = false;
  auto& r = input_;
  r[input::kAzimuth] = encode_angle_cdeg(v.azimuth_deg, v.azimuth_valid, nf);
  // Inclination is [0, 180], not a circle: clamp rather than wrap.
  const float inc = std::isfinite(v.inclination_deg) ? std::fmin(std::fmax(v.inclination_deg, 0.0f), 180.0f)
                                                     : v.inclination_deg;
  r[input::kInclination] = encode_unsigned(inc, 100.0f, v.inclination_valid, nf);
  r[input::kGravityToolface] = encode_angle_cdeg(v.gravity_toolface_deg, v.gravity_toolface_valid, nf);
  r[input::kMagneticToolface] = encode_angle_cdeg(v.magnetic_toolface_deg, v.magnetic_toolface_valid, nf);
  for (int k = 0; k < 3; ++k)
    r[input::kRateX + k] = static_cast<uint16_t>(encode_signed(v.rate_dps[k], 10.0f, v.rate_valid, nf));
  r[input::kGtotal] = encode_unsigned(v.gtotal_g, 1000.0f, v.field_valid, nf);
  r[input::kBtotal] = encode_unsigned(v.btotal_mgauss, 10.0f, v.field_valid, nf);
  r[input::kDip] = static_cast<uint16_t>(encode_signed(v.dip_deg, 100.0f, v.field_valid, nf));
  for (int u = 0; u < 2; ++u)
    r[input::kTempA + u] = static_cast<uint16_t>(encode_signed(v.temp_c[u], 100.0f, v.temp_valid[u], nf));

  // Valid bits follow what was actually encoded, so a bit is never set over
  // a "not valid" code.
  uint16_t st = static_cast<uint16_t>(v.status & ~(status::kAzimuthValid | status::kInclinationValid |
                                                   status::kToolfaceValid | status::kFieldValid));
  if (r[input::kAzimuth] != kInvalidU16) st |= status::kAzimuthValid;
  if (r[input::kInclination] != kInvalidU16) st |= status::kInclinationValid;
  if (r[input::kGravityToolface] != kInvalidU16 && r[input::kMagneticToolface] != kInvalidU16)
    st |= status::kToolfaceValid;
  if (r[input::kGtotal] != kInvalidU16 && r[input::kBtotal] != kInvalidU16 &&
      r[input::kDip] != static_cast<uint16_t>(kInvalidI16))
    st |= status::kFieldValid;
  if (nf) st |= status::kNonFiniteGuarded;
  r[input::kStatus] = st;
  r[input::kReserved13] = 0;
  put_u32(r, input::kTick, v.tick);
  put_u32(r, input::kTimeMs, v.t_ms);
  put_u32(r, input::kModbusCrcErrors, rx.crc_errors);
  put_u32(r, input::kModbusBadFrames, rx.bad_frames);
  put_u32(r, input::kModbusExceptions, slave.exceptions);
  put_u32(r, input::kModbusRequests, slave.slave_messages);
  put_u32(r, input::kImuACrcErrors, v.imu_crc_errors[0]);
  put_u32(r, input::kImuBCrcErrors, v.imu_crc_errors[1]);
  put_u32(r, input::kOverruns, v.overruns);
  put_u32(r, input::kMissedEdges, v.missed_edges);
  r[input::kMapVersion] = kRegisterMapVersion;
}

Exception ProbeRegisters::read_input(uint16_t addr, uint16_t n, uint16_t* out) const {
  if (n == 0 || static_cast<uint32_t>(addr) + n > input::kCount) return Exception::kIllegalDataAddress;
  for (uint16_t i = 0; i < n; ++i) out[i] = input_[addr + i];
  return Exception::kNone;
}

Exception ProbeRegisters::read_holding(uint16_t addr, uint16_t n, uint16_t* out) const {
  if (n == 0 || static_cast<uint32_t>(addr) + n > holding::kCount) return Exception::kIllegalDataAddress;
  for (uint16_t i = 0; i < n; ++i) out[i] = holding_[addr + i];
  return Exception::kNone;
}

Exception ProbeRegisters::write_holding(uint16_t addr, uint16_t n, const uint16_t* values) {
  if (n == 0 || static_cast<uint32_t>(addr) + n > holding::kCount) return Exception::kIllegalDataAddress;
  // Validate everything first: a refused value leaves every register as it was.
  for (uint16_t i = 0; i < n; ++i) {
    const HoldingSpec& s = kHolding[addr + i];
    const int32_t v = as_value(s, values[i]);
    if (v < s.min || v > s.max) return Exception::kIllegalDataValue;
  }
  for (uint16_t i = 0; i < n; ++i) {
    holding_[addr + i] = values[i];
    changes_ = static_cast<ChangeMask>(changes_ | (1u << (addr + i)));
  }
  return Exception::kNone;
}

bool ProbeRegisters::set_slave_address(uint8_t addr) {
  if (addr < kMinSlaveAddress || addr > kMaxSlaveAddress) return false;
  holding_[holding::kSlaveAddress] = addr;
  return true;
}

ChangeMask ProbeRegisters::take_changes() {
  const ChangeMask c = changes_;
  changes_ = 0;
  return c;
}

ProbeSettings ProbeRegisters::settings() const {
  ProbeSettings s;
  s.slave_address = slave_address();
  s.baud = baud_from_code(holding_[holding::kBaudCode]);
  s.d_m = static_cast<float>(holding_[holding::kDMm]) * 0.001f;
  s.btotal_mgauss = static_cast<float>(holding_[holding::kBtotalRef]) * 0.1f;
  s.dip_deg = static_cast<float>(static_cast<int16_t>(holding_[holding::kDipRef])) * 0.01f;
  s.declination_deg = static_cast<float>(static_cast<int16_t>(holding_[holding::kDeclination])) * 0.01f;
  s.decimation = holding_[holding::kDecimation];
  return s;
}

}  // namespace modbus
