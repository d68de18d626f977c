// Built-in deterministic sample source: a level sensor turning about its z
// axis, for runs without a sample CSV and for the Cortex-M4 image.
#include <cmath>

#include "mathf/trig.hpp"
#include "hal/sim/sample.hpp"

namespace hal::sim {

namespace {
// Earth field of the thesis's site (DESIGN §4, Calgary): total 56125 nT,
// horizontal 16115 nT, pointing down. 1 mgauss = 100 nT.
constexpr float kFieldTotalMgauss = 561.25f;
constexpr float kFieldHorizontalMgauss = 161.15f;
constexpr float kDegToRad = 3.14159265358979f / 180.0f;
constexpr int64_t kNsPerS = 1'000'000'000;
}  // namespace

bool BuiltinSource::sample_at(int64_t t_ns, PhysicalSample& out) {
  // End of the run: [0, duration_s) has data (times before 0 hold t = 0).
  // Seconds and fraction apart, so a float duration converts to ns without
  // double and without float's 24-bit limit on the whole value.
  if (!(duration_s_ > 0.0f)) return false;
  if (duration_s_ < 9.0e9f) {
    const int64_t whole_s = static_cast<int64_t>(duration_s_);
    const float frac_s = duration_s_ - static_cast<float>(whole_s);
    const int64_t duration_ns = whole_s * kNsPerS + static_cast<int64_t>(std::lround(frac_s * 1.0e9f));
    if (t_ns >= duration_ns) return false;
  }
  const int64_t t = t_ns < 0 ? 0 : t_ns;
  // Turned angle rate·t, reduced modulo 360° from whole seconds and the
  // nanosecond remainder so a long run keeps its precision in float.
  const float whole = static_cast<float>(t / kNsPerS);
  const float frac = static_cast<float>(t % kNsPerS) * 1.0e-9f;
  const float turned_deg = std::fmod(rate_dps_ * whole, 360.0f) + rate_dps_ * frac;
  // Sensor z points up (DESIGN §4, horizontal arm: z_s to the sky), so a
  // positive rate about z turns x_s anticlockwise seen from above: the
  // heading of x_s is psi = -rate·t (DESIGN §4: omega_z = -dtheta_z/dt there).
  const float psi = -turned_deg * kDegToRad;
  out.gyro_dps[0] = 0.0f;
  out.gyro_dps[1] = 0.0f;
  out.gyro_dps[2] = rate_dps_;  // Earth rate not included
  // Specific force of a sensor at rest points up: +1 g on the upward z_s.
  out.accel_g[0] = 0.0f;
  out.accel_g[1] = 0.0f;
  out.accel_g[2] = 1.0f;
  // Field in NED is (Bh, 0, Bv) with Bv > 0 (down). x_s = (cos psi, sin psi, 0),
  // y_s = (sin psi, -cos psi, 0), z_s = (0, 0, -1) (DESIGN §4 with theta_y = 90°).
  const float vertical = std::sqrt(kFieldTotalMgauss * kFieldTotalMgauss -
                                   kFieldHorizontalMgauss * kFieldHorizontalMgauss);
  float sin_psi, cos_psi;
  mathf::sincos_rad(psi, sin_psi, cos_psi);  // mathf/trig.hpp: no newlib sinf/cosf in the M4 image
  out.mag_mgauss[0] = kFieldHorizontalMgauss * cos_psi;
  out.mag_mgauss[1] = kFieldHorizontalMgauss * sin_psi;
  out.mag_mgauss[2] = -vertical;
  out.baro_mbar = 1013.25f;
  out.temp_c = temp_c_;
  return true;
}

}  // namespace hal::sim
