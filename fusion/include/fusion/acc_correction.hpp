#pragma once
// Dynamic-acceleration correction for slow rotation (thesis §3.3.2
// "Accelerometer Correction Procedures", eq 3.3.19-3.3.32, Fig 3.3.5-3.3.8).
// Probe path: float, no heap, no exceptions, every output finite for every
// input (DESIGN.md §3). Shape: Settings -> init -> update -> output(), with
// flags saying why the correction is or is not trusted.
//
// Per tick: the kinematic prediction k_gyro of the arm's dynamic
// acceleration from both gyros, the error terms Err1-Err3 (eq 3.3.20-3.3.32,
// signed) against the accelerometers, one ANFIS residual model per axis
// (acc_corr_{x,y,z}, trained_acc_corr_models()), and the corrected dynamic
// accelerations a_A, a_B = rho_i (k_gyro + g r / D) with the rotation radii
// of eq 3.3.24. Output::trusted says whether to use them (both units
// present and unsaturated, no shock ringing, the gyros agreeing, settled);
// without trained tables the output is the kinematic prediction
// (kAccCorrNoModel, still trusted). The centre of rotation is taken as
// fixed. Physics, choices and the trust gates: fusion/README.md
// "Dynamic-acceleration correction (acc_correction.hpp)".
#include <array>
#include <cstdint>

#include "fusion/angles.hpp"
#include "fusion/geometry.hpp"
#include "mathf/vec3f.hpp"

namespace fusion {

using mathf::Vec3f;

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
    Geometry geometry{};                ///< rho_A, rho_B (D = rho_B - rho_A)
    float dt_s = kTickDt_s_f;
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
  /// Geometry change at run time (set-d, the rho keys): nothing else is
  /// reset. An invalid geometry (geometry_valid) changes nothing: false.
  bool set_geometry(const Geometry& geometry);
  void update(const AccCorrectionInput& in);
  const AccCorrectionOutput& output() const { return out_; }
  const Settings& settings() const { return s_; }

 private:
  void reset_filters();
  // The steps of update(), in order. Inline: each is called once, in
  // acc_correction.cpp (where it is defined), and folds back into update().
  /// The body's angular acceleration from the ring of mean gyro rates w
  /// (rad/s^2; zero and kAccCorrWarmup until the window is full).
  inline Vec3f angular_acceleration(const Vec3f& w, uint32_t& flags);
  /// The low-passed features and the gates (innovation, gyro disagreement, settling).
  inline void filter_features(const Vec3f& err1, const Vec3f& err2, const Vec3f& gyro_disagree_dps, uint32_t& flags);
  /// The ANFIS residual per axis (Fig 3.3.6) into out_, returned in g.
  inline Vec3f model_residuals(uint32_t& flags);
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
