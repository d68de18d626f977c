#include "probe_sim/imu_model.hpp"

#include <algorithm>
#include <cmath>

namespace probe::sim {

UnitSpec default_unit_spec(int unit) {
  UnitSpec u;
  u.unit_seed = kDefaultUnitSeed[unit == 0 ? 0 : 1];
  // Gyro: Table 3.3.1 (0.27 deg/s RMS, ARW 0.66 deg/sqrt(h), 14.5 deg/h), +-1000
  // deg/s, 0.04 deg/s per LSB.
  SensorSpec& g = u.gyro;
  g.noise.white_rms = 0.27;
  g.noise.random_walk = 0.66 / 60.0;
  g.noise.bias_instability = 14.5 / 3600.0;
  g.bias_sigma = 0.02;
  g.scale_factor_sigma = 0.002;
  g.misalignment_sigma_deg = 0.05;
  g.tempco = 0.002;
  g.range = 1000.0;
  g.lsb = 0.04;
  // Accelerometer: 5.1 mg RMS, VRW 0.11 m/s/sqrt(h), 0.25 mg; +-18 g; 1/1200 g.
  SensorSpec& a = u.accel;
  a.noise.white_rms = 5.1e-3;
  a.noise.random_walk = 0.11 / 60.0 / 9.80665;
  a.noise.bias_instability = 0.25e-3;
  a.bias_sigma = 0.5e-3;
  a.scale_factor_sigma = 0.002;
  a.misalignment_sigma_deg = 0.05;
  a.tempco = 0.02e-3;
  a.range = 18.0;
  a.lsb = 1.0 / 1200.0;
  // Magnetometer: 2.4 mgauss RMS; +-1.9 gauss; 0.1429 mgauss per LSB.
  SensorSpec& m = u.mag;
  m.noise.white_rms = 2.4;
  m.range = 1900.0;
  m.lsb = 0.1429;
  m.tempco = 0.0;
  // Per-unit constants. Unit A carries the thesis's calibration results:
  // hard iron eq 3.3.9 and soft iron eq 3.3.18 (the thesis writes nT; we read
  // the numbers as mgauss, the device unit, since 38 nT would be 0.07 % of the
  // field and below the noise, see README.md). Unit B: values of the same size.
  if (unit == 0) {
    g.bias = {0.11, -0.07, 0.05};
    a.bias = {1.2e-3, -0.8e-3, 1.6e-3};
    m.hard_iron = {37.9665, -4.0040, -6.2920};
    m.soft_iron = Mat3::diag({1.0694, 1.0766, 1.0751});
  } else {
    g.bias = {-0.08, 0.10, -0.06};
    a.bias = {-1.0e-3, 1.4e-3, -0.6e-3};
    m.hard_iron = {-21.43, 30.12, 11.87};
    m.soft_iron = Mat3::diag({1.0722, 1.0617, 1.0808});
  }
  return u;
}

namespace {
// Unit constants come from the unit's identity (unit_seed), so one calibration
// holds for every run of the probe; the stream name carries no slot letter, so
// a unit keeps its errors if it is mounted in the other slot. The turn-on bias
// is the run-to-run bias repeatability and comes from the run seed.
void resolve_sensor(SensorSpec& s, uint64_t seed, uint64_t unit_seed, const std::string& slot,
                    const std::string& sensor) {
  RandomStream turn_on(seed, slot + "." + sensor + "/turn_on");
  for (int i = 0; i < 3; ++i) s.bias[i] += s.bias_sigma * turn_on.normal();
  RandomStream r(unit_seed, sensor + "/constants");
  for (int i = 0; i < 3; ++i) s.scale_factor[i] += s.scale_factor_sigma * r.normal();
  for (double& m : s.misalignment_deg) m += s.misalignment_sigma_deg * r.normal();
  for (int i = 0; i < 3; ++i) s.hard_iron[i] += s.hard_iron_sigma * r.normal();
  for (int i = 0; i < 3; ++i) s.soft_iron.row[static_cast<size_t>(i)][i] += s.soft_iron_sigma * r.normal();
  s.bias_sigma = s.scale_factor_sigma = s.misalignment_sigma_deg = 0.0;
  s.hard_iron_sigma = s.soft_iron_sigma = 0.0;
}

Mat3 sensitivity(const SensorSpec& s) {
  Mat3 M = Mat3::identity();
  const auto& m = s.misalignment_deg;
  for (int i = 0; i < 3; ++i) M.row[static_cast<size_t>(i)][i] += s.scale_factor[i];
  M.row[0].y = m[0] * kRadPerDeg;
  M.row[0].z = m[1] * kRadPerDeg;
  M.row[1].x = m[2] * kRadPerDeg;
  M.row[1].z = m[3] * kRadPerDeg;
  M.row[2].x = m[4] * kRadPerDeg;
  M.row[2].y = m[5] * kRadPerDeg;
  return M;
}

const char* unit_name(int unit) { return unit == 0 ? "a" : "b"; }
}  // namespace

UnitSpec resolve_unit_spec(const UnitSpec& spec, uint64_t seed, int unit) {
  UnitSpec u = spec;
  const std::string n = unit_name(unit);
  resolve_sensor(u.gyro, seed, u.unit_seed, n, "gyro");
  resolve_sensor(u.accel, seed, u.unit_seed, n, "accel");
  resolve_sensor(u.mag, seed, u.unit_seed, n, "mag");
  return u;
}

double saturate_quantize(double v, double range, double lsb) {
  if (range > 0.0) v = std::clamp(v, -range, range);
  if (lsb > 0.0) v = std::nearbyint(v / lsb) * lsb;
  return v;
}

ImuModel::ImuModel(const UnitSpec& spec, uint64_t seed, int unit, double dt_s, bool errors)
    : spec_(spec), errors_(errors), temp_rng_(seed, std::string(unit_name(unit)) + ".temp/noise") {
  const std::string n = unit_name(unit);
  const char* axis[3] = {"x", "y", "z"};
  g_.M = sensitivity(spec.gyro);
  a_.M = sensitivity(spec.accel);
  m_.M = spec.mag.soft_iron * sensitivity(spec.mag);
  for (size_t i = 0; i < 3; ++i) {
    g_.noise[i] = ChannelNoise(spec.gyro.noise, dt_s, seed, n + ".gyro." + axis[i]);
    a_.noise[i] = ChannelNoise(spec.accel.noise, dt_s, seed, n + ".accel." + axis[i]);
    m_.noise[i] = ChannelNoise(spec.mag.noise, dt_s, seed, n + ".mag." + axis[i]);
  }
}

double ImuModel::temperature_c(double t_s) const {
  const TempSpec& T = spec_.temp;
  const double rise = T.self_heating_tau_s > 0.0 ? 1.0 - std::exp(-std::max(0.0, t_s) / T.self_heating_tau_s) : 1.0;
  const double base = T.ambient_c + T.self_heating_c * rise;
  if (T.ramp_c == 0.0) return base;
  double f = 1.0;
  if (t_s <= T.ramp_start_s) f = 0.0;
  else if (t_s < T.ramp_end_s) f = (t_s - T.ramp_start_s) / (T.ramp_end_s - T.ramp_start_s);
  return base + T.ramp_c * f;
}

Vec3 ImuModel::triad(Triad& tr, const SensorSpec& s, const Vec3& in, double dT) {
  Vec3 v = tr.M * in + s.bias + s.hard_iron + (s.tempco * dT) * Vec3{1, 1, 1};
  for (int i = 0; i < 3; ++i) v[i] += tr.noise[static_cast<size_t>(i)].next();
  return v;
}

UnitSample ImuModel::apply(double t_s, const PhysicalInput& in) {
  UnitSample out;
  const double T = temperature_c(t_s);
  if (!errors_) {
    const Vec3 g = in.rate_dps + in.shock_gyro_dps;
    const Vec3 a = in.accel_g + in.shock_accel_g;
    const Vec3 m = in.field_mgauss + in.shock_mag_mgauss;
    out.gyro_dps = g.to_array();
    out.accel_g = a.to_array();
    out.mag_mgauss = m.to_array();
    out.temp_c = T;
    return out;
  }
  const double dT = T - spec_.temp.reference_c;
  const Vec3 g = triad(g_, spec_.gyro, in.rate_dps, dT) + in.shock_gyro_dps;
  const Vec3 a = triad(a_, spec_.accel, in.accel_g, dT) + in.shock_accel_g;
  const Vec3 m = triad(m_, spec_.mag, in.field_mgauss, dT) + in.shock_mag_mgauss;
  for (size_t i = 0; i < 3; ++i) {
    const int k = static_cast<int>(i);
    out.gyro_dps[i] = saturate_quantize(g[k], spec_.gyro.range, spec_.gyro.lsb);
    out.accel_g[i] = saturate_quantize(a[k], spec_.accel.range, spec_.accel.lsb);
    out.mag_mgauss[i] = saturate_quantize(m[k], spec_.mag.range, spec_.mag.lsb);
  }
  // TEMP_OUT: 12-bit two's complement, 0 LSB = 31 degC.
  const double t_meas = T + spec_.temp.white_rms_c * temp_rng_.normal();
  out.temp_c = 31.0 + saturate_quantize(t_meas - 31.0, 2047.0 * spec_.temp.lsb_c, spec_.temp.lsb_c);
  return out;
}

}  // namespace probe::sim
