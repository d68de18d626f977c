#pragma once
// Impact-hammer shocks on the arm (thesis §4.1.3, Fig 4.1.6-4.1.9). The model
// (README.md "Shock") is phenomenological, sized to the thesis's figures:
//
//  * Each hit (peak force F, N) excites the arm's bending modes. At IMU i, d_i
//    from the impact point, the structural coupling is exp(-d_i / L) with its
//    own decay length for vibration (accelerometer, magnetometer) and for the
//    gyro effects (the angular motion of a bending arm is less local).
//  * Accelerometer: F * accel_gain * c_acc * sum_m w_m e^{-zeta w t} sin(w_d t)
//    along the hit direction, plus a cross-axis part; with the default gain
//    the 300-500 N hits reach 27-46 g at IMU A and saturate the +-18 g range
//    (Fig 4.1.9's jerks), IMU B only on the larger hits. A small persistent
//    accelerometer bias shift per hit.
//  * Gyro: the bending rotation about x_s x h (h = hit direction) plus a
//    torsion part about x_s. Its oscillation is the derivative of a damped
//    sine angle, so it integrates to zero; the *rectified* part (the
//    vibration-rectification error of a MEMS gyro under shock) is a net angle
//    step per hit, delivered as a raised-cosine rate pulse, and a persistent
//    bias shift per hit. Together they make the integrated gyro azimuth drift
//    about 10 deg in case1 (Fig 4.1.8).
//  * Magnetometer: a small damped oscillation along h (Fig 4.1.7 lower plot).
// The ADIS16448 samples at 819.2 Hz and averages 4 samples into each 204.8 Hz
// output; the simulator evaluates these transients at the four internal
// instants and averages them the same way, so modes above Nyquist alias as
// they would on the device.
#include <array>
#include <vector>

#include "probe_sim/vec3.hpp"

namespace probe::sim {

struct ShockMode {
  double freq_hz = 48.0;
  double damping = 0.04;  ///< zeta
  double weight = 1.0;
};

struct ShockModelSpec {
  double accel_gain_g_per_n = 0.15;
  double accel_decay_length_m = 0.3;
  double accel_cross_axis = 0.3;            ///< cross-axis fraction
  double accel_bias_shift_mg_per_kn = 0.5;
  double gyro_gain_dps_per_n = 0.2;         ///< peak oscillation rate per N
  double gyro_decay_length_m = 1.0;
  double torsion_fraction = 0.6;            ///< torsion (about x_s) / bending
  double rectified_angle_deg_per_kn = 5.0;  ///< net angle step per hit
  double rectified_duration_s = 0.05;
  double gyro_bias_shift_dps_per_kn = 0.14; ///< persistent bias shift per hit
  double bias_shift_recovery_s = 0.0;       ///< 0: the shift persists
  double mag_gain_mgauss_per_n = 0.01;
  std::vector<ShockMode> modes{{48.0, 0.04, 1.0}, {131.0, 0.06, 0.5}};
};

struct ShockHit {
  double t_s = 0.0;
  double force_n = 0.0;                 ///< peak force (Fig 4.1.6)
  std::array<double, 2> distance_m{0.15, 0.45};  ///< impact point to IMU A, IMU B
  Vec3 direction{0, 1, 0};              ///< hit direction in sensor axes
};

/// Shock effects on one IMU at one instant, in output units.
struct ShockEffect {
  Vec3 gyro_dps, accel_g, mag_mgauss;
};

class ShockModel {
 public:
  ShockModel(ShockModelSpec spec, std::vector<ShockHit> hits);
  /// Instantaneous effect on IMU `unit` (0 = A, 1 = B) at time t.
  ShockEffect at(double t_s, int unit) const;
  bool empty() const { return hits_.empty(); }

 private:
  ShockModelSpec spec_;
  std::vector<ShockHit> hits_;
  double weight_sum_ = 1.0;
};

}  // namespace probe::sim
