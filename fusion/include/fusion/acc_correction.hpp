#pragma once
// Dynamic-acceleration correction for slow rotation (thesis §3.3.2
// "Accelerometer Correction Procedures", eq 3.3.19-3.3.32, Fig 3.3.5-3.3.8;
// issue 5). Probe path: float, no heap, no exceptions, every output finite
// for every input (DESIGN.md §3). Shape: Settings -> init -> update ->
// output(), with flags saying why the correction is or is not trusted.
//
// Physics (general form, DESIGN.md §10). Both IMUs sit on the arm x_s at
// rho_A and rho_B = rho_A + D from a centre of rotation that does not
// accelerate. With body rate w and angular acceleration alpha, in sensor
// axes, the dynamic (gravity-free) acceleration of unit i is a_i = rho_i k,
//   k = ( -(w_y^2 + w_z^2),  alpha_z + w_x w_y,  -alpha_y + w_x w_z )  [rad/s^2]
// (eq 3.3.19 for x, eq 3.3.25/3.3.26 for y/z; the thesis's forms are the
// horizontal-arm case without the w_x cross terms). Both units have the same
// orientation, so f_B - f_A = a_B - a_A = D k: gravity cancels.
//
// Per tick this computes
//   k_gyro   the kinematic prediction of k from the gyros (mean of the two
//            units' bias-corrected rates; alpha a smoothed derivative, below);
//   Err1_j   (f_B - f_A)_j - D k_gyro_j / g               eq 3.3.20, 3.3.27, 3.3.28
//   Err2_j   (a_SA + a_SB)_j - (2 rho_A + D) k_gyro_j / g  eq 3.3.22, 3.3.29, 3.3.30
//   Err3_j   (a_SA + a_SB)_j - (2 rho_B - D) k_gyro_j / g  eq 3.3.23, 3.3.31, 3.3.32
// where a_Si = f_i - up_i is unit i's accelerometer with gravity removed by
// the caller's gravity estimate (the OrientationCore's carried gravity of the
// previous tick), all in g. Then one ANFIS model per axis j (3 calls a tick,
// Fig 3.3.6) maps (Err1_j, Err2_j, W_gyro) to the residual
//   r_j = (a_B - a_A)_j - D k_gyro_j / g    [g]
// and the corrected accelerations are a_i = rho_i (k_gyro + g r / D), with
// the rotation radii of eq 3.3.24 recomputed from them (Fig 3.3.8).
//
// Choices where the thesis is ambiguous or silent:
// * Signed errors, not |.|: eq 3.3.20-3.3.32 print absolute values, which
//   lose the sign of the tangential terms (eq 3.3.25/3.3.26 are signed) and
//   fold the noise of a near-zero centripetal difference onto one side.
// * Err3 equals Err2 when the radii are the configured geometry
//   (2 rho_B - D = 2 rho_A + D); the thesis differs only because it takes the
//   radii from eq 3.3.24 of the raw accelerations, which at slow rotation is
//   0/0. Err3 is computed and reported, but is not a model input (it would
//   be a duplicate column); the third input is the gyro's perpendicular rate
//   W_gyro (dps), the regime the thesis's 140 deg/s threshold is about.
// * What the model outputs: the residual of the kinematic prediction, not the
//   acceleration itself. A first-order Sugeno model is a blend of linear
//   functions of its inputs; the inputs are errors, so it cannot rebuild the
//   signal, only correct it. Teaching signal: the simulator's true a_B - a_A
//   (tools/probe-sim, truth columns *_dyn_*_g), minus D k_gyro / g.
// * The radii: eq 3.3.24 on the corrected x accelerations, R_i = -a_ix g/W^2,
//   only where W >= radius_min_rate_dps (0/0 below). With the corrected
//   accelerations built as rho_i k they reproduce the configured geometry;
//   they are reported as the thesis's Fig 3.3.8 check of consistency.
// * alpha: difference of the means of the newest and the oldest half of a
//   window of alpha_window ticks of the mean gyro rate (default 32 ticks,
//   0.156 s, lag 76 ms): a one-tick derivative of 0.27 deg/s gyro noise is
//   55 deg/s^2 of noise, i.e. 0.1 g at rho_B = 1 m, ten times the rig's
//   dynamic acceleration. The lag is noted as a limit for fast profiles.
// * Model inputs are low-passed (feature_tc_s, 0.05 s: the accelerometer's
//   5 mg white noise per tick would otherwise dominate) and clipped to
//   +-kFeatureClip_g; the residual to +-kResidualClip_g.
// * Trust (Output::trusted): both units present with finite, unsaturated
//   samples (|f| < saturation_g on every axis: the ADIS16448's 18 g range),
//   the alpha window full, |low-passed Err1| (vector, innovation_tc_s) below
//   innovation_max_g (shock ringing: the two units see different
//   vibration), the two gyros agreeing within gyro_disagree_max_dps (the
//   rectified shock pulse differs between the units), and all of that for
//   settle_s. The model residual is applied only when it came from the
//   rules (not the fallback); without trained tables the output is the
//   kinematic prediction and kAccCorrNoModel says so (still trusted: the
//   kinematics are exact physics, the model only refines them).
// * The centre of rotation is taken as fixed: a translating centre (linear
//   stage, drill string) adds a common acceleration to both units that the
//   difference does not see; Err2 does see it (it is not subtracted).
#include <array>
#include <cstdint>

#include "fusion/vec3f.hpp"

namespace fusion {

/// AccCorrection flag bits (Output::flags). kAccCorrInformational do not untrust.
inline constexpr uint32_t kAccCorrNeedsBothUnits = 1u << 0;  ///< a unit absent this tick
inline constexpr uint32_t kAccCorrBadInput = 1u << 1;        ///< non-finite input (state reset)
inline constexpr uint32_t kAccCorrSaturated = 1u << 2;       ///< an accelerometer axis at its range
inline constexpr uint32_t kAccCorrWarmup = 1u << 3;          ///< alpha window not yet full
inline constexpr uint32_t kAccCorrInnovation = 1u << 4;      ///< |Err1| above innovation_max_g (shock, ringing)
inline constexpr uint32_t kAccCorrGyroDisagree = 1u << 5;    ///< |w_A - w_B| above gyro_disagree_max_dps
inline constexpr uint32_t kAccCorrSettling = 1u << 6;        ///< a gate tripped less than settle_s ago
inline constexpr uint32_t kAccCorrNoGravity = 1u << 7;       ///< info: no gravity estimate, Err2/Err3 = 0
inline constexpr uint32_t kAccCorrNoModel = 1u << 8;         ///< info: no trained table: kinematic prediction only
inline constexpr uint32_t kAccCorrModelClamped = 1u << 9;    ///< info: a model input outside its trained range
inline constexpr uint32_t kAccCorrModelFallback = 1u << 10;  ///< info: a model gave its fallback: residual 0
inline constexpr uint32_t kAccCorrInformational =
    kAccCorrNoGravity | kAccCorrNoModel | kAccCorrModelClamped | kAccCorrModelFallback;

/// Model input count and order (the columns of anfis/data/acc_corr_*.csv).
inline constexpr std::size_t kAccCorrFeatureCount = 3;
enum AccCorrFeature : std::size_t { kAccCorrErr1 = 0, kAccCorrErr2 = 1, kAccCorrPerpRate = 2 };
inline constexpr float kFeatureClip_g = 1.0f;
inline constexpr float kResidualClip_g = 0.5f;

/// One model call: residual r_j [g] from the three features; adds
/// kAccCorrModelClamped / kAccCorrModelFallback to flags.
using AccCorrModelFn = float (*)(const std::array<float, kAccCorrFeatureCount>& x, uint32_t& flags);
struct AccCorrModels {
  std::array<AccCorrModelFn, 3> axis{};  ///< x_s, y_s, z_s; nullptr = untrained
};
/// The tables compiled from anfis/generated/acc_corr_{x,y,z}.hpp (empty slots
/// when they do not exist yet: scripts/train-models.sh from scratch).
const AccCorrModels& trained_acc_corr_models();

struct AccCorrectionInput {
  Vec3f accel_a_g, accel_b_g;    ///< calibrated specific force, sensor axes
  Vec3f rate_a_dps, rate_b_dps;  ///< body rates, bias removed where known
  Vec3f up_a, up_b;              ///< unit "up" (gravity direction of +1 g specific force), sensor axes
  bool up_valid = false;         ///< false: no gravity estimate (Err2/Err3 reported 0)
  bool valid_a = false, valid_b = false;
};

struct AccCorrectionOutput {
  Vec3f dyn_a_g, dyn_b_g;          ///< corrected dynamic accelerations a_A, a_B (g)
  Vec3f raw_dyn_a_g, raw_dyn_b_g;  ///< f_i - up_i (g): what the accelerometer says (0 without gravity)
  Vec3f k_radps2;                  ///< corrected k = (a_B - a_A) g / D
  Vec3f k_gyro_radps2;             ///< kinematic prediction from the gyros
  Vec3f k_meas_radps2;             ///< (f_B - f_A) g / D (raw, eq 3.3.19)
  float perp_rate_dps = 0.0f;      ///< W = sqrt(max(0, -k_x)) of the corrected k
  float gyro_perp_rate_dps = 0.0f; ///< W of the gyro rates
  std::array<float, 3> err1_g{}, err2_g{}, err3_g{};  ///< per axis (eq 3.3.20-3.3.32, signed)
  std::array<float, 3> residual_g{};                  ///< model output per axis
  std::array<std::array<float, kAccCorrFeatureCount>, 3> features{};  ///< model inputs per axis
  bool features_valid = false;     ///< features computed this tick (both units, finite)
  float radius_a_m = 0.0f, radius_b_m = 0.0f;  ///< eq 3.3.24 on the corrected a_x
  bool radius_valid = false;       ///< W >= radius_min_rate_dps
  bool trusted = false;            ///< flags_trusted(flags) and the output is usable
  uint32_t flags = kAccCorrNeedsBothUnits | kAccCorrWarmup;
};

inline constexpr bool acc_corr_trusted(uint32_t flags) { return (flags & ~kAccCorrInformational) == 0; }

class AccCorrection {
 public:
  struct Settings {
    float d_m = 0.6f;                   ///< IMU A to IMU B along the arm
    float rho_a_m = 0.4f;               ///< centre of rotation to IMU A
    float dt_s = 1.0f / 204.8f;
    uint32_t alpha_window = 32;         ///< ticks of the alpha derivative (even, 4..kMaxWindow)
    float feature_tc_s = 0.05f;         ///< low-pass of the model inputs
    float innovation_tc_s = 0.02f;      ///< low-pass of |Err1| for the trust gate
    float innovation_max_g = 0.02f;     ///< 2.5 mg per axis of low-passed noise: 8 sigma of the norm
    float gyro_disagree_max_dps = 3.0f; ///< noise 0.38 deg/s per axis of w_A - w_B
    float settle_s = 0.25f;             ///< gates must pass this long before trust
    float saturation_g = 17.5f;         ///< ADIS16448 range 18 g, minus margin
    float radius_min_rate_dps = 5.0f;   ///< eq 3.3.24 only above this W
    bool use_models = true;             ///< false: kinematic prediction only (a test knob)
  };
  static constexpr uint32_t kMaxWindow = 64;

  /// Invalid settings are replaced by the defaults: returns false then.
  bool init(const Settings& settings, const AccCorrModels& models = trained_acc_corr_models());
  /// Geometry change at run time (set-d): nothing else is reset.
  void set_geometry(float d_m, float rho_a_m);
  void update(const AccCorrectionInput& in);
  const AccCorrectionOutput& output() const { return out_; }
  const Settings& settings() const { return s_; }

 private:
  void reset_filters();
  Settings s_;
  AccCorrModels models_;
  AccCorrectionOutput out_;
  std::array<Vec3f, kMaxWindow> w_ring_{};
  uint32_t head_ = 0, count_ = 0;
  std::array<std::array<float, 2>, 3> feat_lp_{};  // low-passed Err1, Err2 per axis
  Vec3f innov_lp_, disagree_lp_;                    // low-passed Err1 vector (g), w_A - w_B (dps)
  bool have_lp_ = false;
  uint32_t quiet_ = 0;  // ticks since a gate last tripped
};

}  // namespace fusion
