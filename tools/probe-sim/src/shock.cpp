#include "probe_sim/shock.hpp"

#include <cmath>

namespace probe::sim {

ShockModel::ShockModel(ShockModelSpec spec, std::vector<ShockHit> hits)
    : spec_(std::move(spec)), hits_(std::move(hits)) {
  double w = 0.0;
  for (const auto& m : spec_.modes) w += std::fabs(m.weight);
  weight_sum_ = w > 0.0 ? w : 1.0;
}

ShockEffect ShockModel::at(double t, int unit) const {
  ShockEffect e;
  const Vec3 x_s{1, 0, 0};
  for (const ShockHit& h : hits_) {
    const double tau = t - h.t_s;
    if (tau < 0.0) continue;
    const double d = h.distance_m[static_cast<size_t>(unit)];
    const double c_acc = std::exp(-d / spec_.accel_decay_length_m);
    const double c_gyr = std::exp(-d / spec_.gyro_decay_length_m);
    const double kn = h.force_n / 1000.0;
    const Vec3 dir = normalized(h.direction);
    // Axes: bending about x_s x h, torsion about x_s; cross-axis directions.
    Vec3 bend = cross(x_s, dir);
    if (norm(bend) < 1e-9) bend = {0, 1, 0};
    bend = normalized(bend);
    const Vec3 gyro_axis = normalized(bend + spec_.torsion_fraction * x_s);
    Vec3 p1 = x_s - dot(x_s, dir) * dir;
    p1 = norm(p1) < 1e-9 ? Vec3{0, 1, 0} : normalized(p1);
    const Vec3 p2 = cross(dir, p1);

    // Modal responses: displacement-like r (damped sines, unit weight sum),
    // an alternate-sign sum for the cross axes, and the zero-integral rate
    // shape q = d/dt[e^{-a t} sin(w_d t)] / w_d (q(0) = 1).
    double r = 0.0, r_alt = 0.0, q = 0.0;
    if (tau < 3.0) {  // all modes have died out long before
      double sign = 1.0;
      for (const ShockMode& m : spec_.modes) {
        const double w = 2.0 * kPi * m.freq_hz;
        const double a = m.damping * w;
        const double wd = w * std::sqrt(std::max(0.0, 1.0 - m.damping * m.damping));
        const double env = std::exp(-a * tau);
        const double s = std::sin(wd * tau), c = std::cos(wd * tau);
        r += m.weight * env * s;
        r_alt += sign * m.weight * env * s;
        q += m.weight * env * (c - (a / wd) * s);
        sign = -sign;
      }
      r /= weight_sum_;
      r_alt /= weight_sum_;
      q /= weight_sum_;
    }
    const double acc_amp = h.force_n * spec_.accel_gain_g_per_n * c_acc;
    e.accel_g += acc_amp * (r * dir + (spec_.accel_cross_axis * r_alt) * p1 +
                            (0.5 * spec_.accel_cross_axis * r) * p2);
    e.accel_g += (spec_.accel_bias_shift_mg_per_kn * 1e-3 * kn * c_acc) * dir;
    e.mag_mgauss += (h.force_n * spec_.mag_gain_mgauss_per_n * c_acc * r_alt) * dir;

    const double gyr_amp = h.force_n * spec_.gyro_gain_dps_per_n * c_gyr;
    double rate = gyr_amp * q;
    const double T = spec_.rectified_duration_s;
    const double step_deg = spec_.rectified_angle_deg_per_kn * kn * c_gyr;
    if (T > 0.0 && tau < T) rate += step_deg / T * (1.0 - std::cos(2.0 * kPi * tau / T));
    double shift = spec_.gyro_bias_shift_dps_per_kn * kn * c_gyr;
    if (spec_.bias_shift_recovery_s > 0.0) shift *= std::exp(-tau / spec_.bias_shift_recovery_s);
    rate += shift;
    e.gyro_dps += rate * gyro_axis;
  }
  return e;
}

}  // namespace probe::sim
