#pragma once
// ADIS16448 error model of one unit (thesis §3.3.1, Table 3.3.1, eq 3.3.1-3.3.18).
//
// out_gyro  = sat_q( M_g w + b_g + k_g (T - T_ref) + n_g + shock_g )
// out_accel = sat_q( M_a f + b_a + k_a (T - T_ref) + n_a + shock_a )
// out_mag   = sat_q( S (B_earth + B_dist) + h + k_m (T - T_ref) + n_m + shock_m )
// where M = I + diag(scale_factor) + misalignment (off-diagonal, small angles),
// S is the soft-iron matrix and h the hard-iron offset (eq 3.3.6: the measured
// field lies on the ellipsoid ((B_s - h)/S_ii)^2 summed = B^2), n the noise
// processes of noise.hpp, and sat_q clamps to the range and rounds to the LSB
// (the output register resolution) as the device's int16 registers do.
#include <array>
#include <string>

#include "probe/csv.hpp"
#include "probe_sim/noise.hpp"
#include "probe_sim/rng.hpp"
#include "probe_sim/vec3.hpp"

namespace probe::sim {

/// One sensor triad (gyro, accelerometer or magnetometer), output units.
struct SensorSpec {
  ChannelNoiseSpec noise;
  Vec3 bias;                              ///< constant per-unit bias
  double bias_sigma = 0.0;                ///< turn-on bias, drawn per run from the run seed
  Vec3 scale_factor;                      ///< fractional scale-factor error per axis
  double scale_factor_sigma = 0.0;        ///< drawn once per unit from its unit_seed
  std::array<double, 6> misalignment_deg{};  ///< xy, xz, yx, yz, zx, zy
  double misalignment_sigma_deg = 0.0;
  double tempco = 0.0;                    ///< bias temperature coefficient, unit/degC
  double range = 0.0;                     ///< saturation, +-unit (0 = none)
  double lsb = 0.0;                       ///< quantization step (0 = none)
  // Magnetometer only (zero / identity elsewhere).
  Vec3 hard_iron;
  double hard_iron_sigma = 0.0;
  Mat3 soft_iron = Mat3::identity();
  double soft_iron_sigma = 0.0;           ///< drawn on the diagonal, fraction
};

struct TempSpec {
  double ambient_c = 22.0;
  double self_heating_c = 3.0;       ///< rise after power-on, exponential
  double self_heating_tau_s = 600.0;
  double reference_c = 22.0;         ///< temperature at which biases are given
  double white_rms_c = 0.05;
  double lsb_c = 0.07386;            ///< TEMP_OUT LSB, 0 LSB = 31 degC
  /// A temperature ramp (a tool going down the hole): ramp_c added linearly
  /// from ramp_start_s to ramp_end_s, held after. 0 = none.
  double ramp_c = 0.0;
  double ramp_start_s = 0.0;
  double ramp_end_s = 0.0;
};

/// Default unit identities (serials) of units A and B: the seed of the
/// per-unit constants, so they are the same in every run of the probe.
constexpr uint64_t kDefaultUnitSeed[2] = {16448001u, 16448002u};

struct UnitSpec {
  bool present = true;
  /// Identity of the physical unit (its serial): seeds the per-unit constants
  /// drawn from the sigmas (scale factor, misalignment, hard and soft iron).
  uint64_t unit_seed = 0;
  SensorSpec gyro, accel, mag;
  TempSpec temp;
};

/// ADIS16448 defaults for unit 0 (A) or 1 (B): Table 3.3.1 noise, the
/// datasheet ranges and LSBs, and the per-unit constants chosen in README.md.
UnitSpec default_unit_spec(int unit);

/// Draws the unit's constants (sigma-drawn scale factor, misalignment, hard and
/// soft iron) from `spec.unit_seed`, the same for every run of that unit, and
/// the turn-on biases (run-to-run repeatability) from the run seed; returns the
/// spec with them folded into the explicit values and the sigmas set to zero,
/// so that writing it out and reading it back reproduces the run.
UnitSpec resolve_unit_spec(const UnitSpec& spec, uint64_t seed, int unit);

/// Ideal physical inputs of one unit at one tick.
struct PhysicalInput {
  Vec3 rate_dps, accel_g, field_mgauss;
  Vec3 shock_gyro_dps, shock_accel_g, shock_mag_mgauss;
};

class ImuModel {
 public:
  /// `spec` must be resolved (resolve_unit_spec). `errors` false: ideal sensor.
  ImuModel(const UnitSpec& spec, uint64_t seed, int unit, double dt_s, bool errors);
  UnitSample apply(double t_s, const PhysicalInput& in);
  /// True die temperature at t (before noise and quantization).
  double temperature_c(double t_s) const;

 private:
  struct Triad {
    Mat3 M;
    std::array<ChannelNoise, 3> noise;
  };
  Vec3 triad(Triad& tr, const SensorSpec& s, const Vec3& in, double dT);
  UnitSpec spec_;
  bool errors_;
  Triad g_, a_, m_;
  RandomStream temp_rng_;
};

/// Clamp to +-range and round to a multiple of lsb (either may be 0 = off).
double saturate_quantize(double v, double range, double lsb);

}  // namespace probe::sim
