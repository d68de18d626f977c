#pragma once
// The supervised learning filter (SLF, thesis §4.1.2, Fig 4.1.3) and the
// rate fusion of Fig 4.2.3, on top of OrientationCore's sources. Settings ->
// init -> update -> output() (STYLE §9), probe path: float, no heap.
//
// Per tick and per source i, an ANFIS error model (first-order Sugeno on a
// precomputed table, anfis/) maps the RELATIVE DIFFERENCES between source i
// and the others (Fig 4.1.3 blocks a-c: the magnetometers, the gyroscopes and
// the dual accelerometers each as the centre value) to e_i, the expected
// |source - reference| (the teaching signal of §4.1.2, trained on probe-sim
// runs against the rig encoder truth). Block d turns the errors into weights.
//
// More: fusion/README.md "Header notes", slf.hpp.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fusion/orientation.hpp"

namespace fusion {

// ---- model inputs: fixed orders, shared with the training export ----------
//
// Every input is a non-negative magnitude d passed through u = d / (d + s):
// [0, inf) -> [0, 1), half-way at the feature's scale s. Raw differences span
// 0.1 to 180 deg with almost all data near 0, which would leave the ANFIS
// membership functions (and the clustering that places them) no resolution
// where the data is; the squash keeps the order, is bounded (so a missing
// peer, d = 180 deg, is simply "totally disagreeing"), and costs one division.
inline constexpr float kAngleScaleDeg = 2.0f;       ///< angle differences, dip anomaly, innovations, modelled errors
inline constexpr float kRateScaleDps = 5.0f;        ///< rate differences, modelled rate errors
inline constexpr float kFieldScaleMgauss = 20.0f;   ///< field-magnitude anomaly (Earth field ~561 mgauss)
inline constexpr float kGravityScaleG = 0.05f;      ///< | |f| - 1 g |
inline constexpr float kShockScaleG = 0.1f;         ///< peak-held shock indicator
inline constexpr float kShockDoseScaleGs = 1.0f;    ///< accumulated shock dose, g s
/// u = d / (d + s) for d >= 0 (negative or non-finite d: 0; +inf: 1).
inline float squash(float d, float s) {
  if (!(d > 0.0f)) return 0.0f;
  if (d > 3.0e38f) return 1.0f;
  return d / (d + s);
}

/// The azimuth error models (mag, gyro, acc_azimuth) learn and return the
/// squashed error u = e / (e + kAngleScaleDeg), not e itself: the weights
/// are 1/(e^2 + e0^2)^2, so what decides the fusion is whether a source is
/// 0.2 or 4 deg off, while |error| in training spans 0 to 180 deg and a
/// least-squares fit on e spends its few rules on the large errors (the
/// magnetometer model's RMSE on e is 3.7 deg). On u every octave near the
/// scale counts about the same. unsquash_error inverts it (u clamped below
/// 1: at most ~400 deg, far beyond any weight that matters).
inline float squashed_error(float e_deg) { return squash(e_deg, kAngleScaleDeg); }
inline float unsquash_error(float u) {
  if (!(u > 0.0f)) return 0.0f;
  if (u > 0.995f) u = 0.995f;
  return kAngleScaleDeg * u / (1.0f - u);
}

/// Magnetometer azimuth error model (mag_a, mag_b).
/// kMagShock (the peak-held shock indicator, as the gyro model's): after a
/// hit an undisturbed magnetometer can be off by 1-2 deg for a second
/// (its tilt compensation uses gravity carried through the hit), which the
/// field and dip anomalies do not show; without it the model cannot tell
/// that case from "the gyros have drifted" (both: every peer disagrees).
enum MagFeature : uint8_t {
  kMagDiffOtherMag, kMagDiffOwnGyro, kMagDiffOtherGyro, kMagFieldAnomaly, kMagDipAnomaly, kMagShock, kMagFeatureCount
};
/// Gyro azimuth error model (gyro_a, gyro_b). The two magnetometers' field
/// anomalies (squashed, as kMagFieldAnomaly) say which of the differences to
/// them measures the gyro's own drift: the one to an undisturbed magnetometer.
/// kGyroShockDose: the shock dose since start, the integral of
/// max(0, | |f| - 1 g | - Settings::shock_dose_threshold_g) dt over both
/// units (g s, squashed). The peak-held indicator forgets a hit within
/// seconds; the gyro integrals do not (a hit shifts a MEMS gyro's bias and
/// steps its angle, Fig 4.1.8), so their error grows with the hits taken.
enum GyroFeature : uint8_t {
  kGyroDiffOwnMag, kGyroDiffOtherMag, kGyroDiffOtherGyro, kGyroShock, kGyroOwnMagAnomaly, kGyroOtherMagAnomaly,
  kGyroShockDose, kGyroFeatureCount
};
/// Dual-accelerometer azimuth error model (acc_tangential, acc_ratio_a/b).
enum AccAzFeature : uint8_t { kAccDiffMagA, kAccDiffMagB, kAccDiffGyroA, kAccDiffGyroB, kAccAzFeatureCount };
/// Accelerometer inclination error model (acc_a, acc_b).
enum InclAccFeature : uint8_t { kIaDiffOtherAcc, kIaDiffOwnGyro, kIaDiffOtherGyro, kIaGravityAnomaly, kInclAccFeatureCount };
/// Gyro inclination error model.
enum InclGyroFeature : uint8_t { kIgDiffOwnAcc, kIgDiffOtherAcc, kIgDiffOtherGyro, kIgShock, kInclGyroFeatureCount };
/// Rate error models (one set for azimuth, one for inclination rates).
enum RateGyroFeature : uint8_t { kRgDiffOtherGyro, kRgDiffAngleRate, kRgShock, kRateGyroFeatureCount };
enum RateAngleFeature : uint8_t { kRaDiffGyroA, kRaDiffGyroB, kRaShock, kRateAngleFeatureCount };

using MagFeatures = std::array<float, kMagFeatureCount>;
using GyroFeatures = std::array<float, kGyroFeatureCount>;
using AccAzFeatures = std::array<float, kAccAzFeatureCount>;
using InclAccFeatures = std::array<float, kInclAccFeatureCount>;
using InclGyroFeatures = std::array<float, kInclGyroFeatureCount>;
using RateGyroFeatures = std::array<float, kRateGyroFeatureCount>;
using RateAngleFeatures = std::array<float, kRateAngleFeatureCount>;

/// Bits of an error model call (ModelFn's flags), mirrored from anfis::Flag.
inline constexpr uint8_t kModelClamped = 1u << 0;   ///< an input outside the trained range was clamped
inline constexpr uint8_t kModelFallback = 1u << 1;  ///< no rule fired / bad input: training mean used

/// The SLF's error models: each returns the modelled |error| (deg or deg/s)
/// and ORs kModel* bits into `flags`. Null pointer: no model for that kind.
struct SlfModels {
  float (*mag)(const MagFeatures&, uint8_t& flags) = nullptr;
  float (*gyro)(const GyroFeatures&, uint8_t& flags) = nullptr;
  float (*acc_azimuth)(const AccAzFeatures&, uint8_t& flags) = nullptr;
  float (*incl_acc)(const InclAccFeatures&, uint8_t& flags) = nullptr;
  float (*incl_gyro)(const InclGyroFeatures&, uint8_t& flags) = nullptr;
  float (*rate_az_gyro)(const RateGyroFeatures&, uint8_t& flags) = nullptr;
  float (*rate_az_angle)(const RateAngleFeatures&, uint8_t& flags) = nullptr;
  float (*rate_inc_gyro)(const RateGyroFeatures&, uint8_t& flags) = nullptr;
  float (*rate_inc_angle)(const RateAngleFeatures&, uint8_t& flags) = nullptr;
};

/// The compiled-in trained models (anfis/generated/, slf_models.cpp).
const SlfModels& trained_slf_models();

/// SlfOutput::flags bits.
inline constexpr uint32_t kSlfNoAzimuthSource = 1u << 0;     ///< no valid azimuth source: azimuth held
inline constexpr uint32_t kSlfNoInclinationSource = 1u << 1; ///< no valid inclination source: held
inline constexpr uint32_t kSlfNoRate = 1u << 2;              ///< no rate source (start-up): rates 0, invalid
inline constexpr uint32_t kSlfUntrained = 1u << 3;           ///< no models: equal weights
inline constexpr uint32_t kSlfModelClamped = 1u << 4;        ///< info: some model input was clamped this tick
inline constexpr uint32_t kSlfModelFallback = 1u << 5;       ///< info: some model gave its fallback this tick
inline constexpr uint32_t kSlfNoReference = 1u << 6;         ///< info: field reference not learned yet (anomaly = 0)
inline constexpr uint32_t kSlfPeerFloor = 1u << 7;           ///< info: a modelled azimuth error was raised to its peer bound
inline constexpr uint32_t kSlfFieldsDisturbed = 1u << 8;     ///< only magnetometers with fields off their reference: azimuth held, not valid

/// The peer bound on modelled errors (our addition to Fig 4.1.3, block d).
/// For any two sources s, p and the truth t, |s - p| <= |s - t| + |p - t|,
/// so a source's error is at least |s - p| - e_p for every peer p. An ANFIS
/// model that has not seen a source's failure mode (the dual-accelerometer
/// sources are rarely valid in training, and a hit can make one valid and
/// 27 deg off for a few ticks) may model a small error for it, and the
/// inverse-variance weights then hand it the fused azimuth. Each modelled
/// error e_s is therefore raised to the SECOND smallest of
/// (circular |s - p| - e_p) over its valid peers, using the models' own e_p,
/// and only when at least three peers are valid: one peer whose own error is
/// underestimated (a disturbed magnetometer) can then never raise a good
/// source, and the bound only says what two peers agree on. Returns true if
/// some error was raised.
template <std::size_t N>
bool apply_peer_floor(const std::array<float, N>& angle_deg, const std::array<bool, N>& valid,
                      std::array<float, N>& err) {
  const std::array<float, N> e0 = err;
  bool raised = false;
  for (std::size_t s = 0; s < N; ++s) {
    if (!valid[s]) continue;
    float lo1 = 3.0e38f, lo2 = 3.0e38f;  // the two smallest bounds
    int peers = 0;
    for (std::size_t p = 0; p < N; ++p) {
      if (p == s || !valid[p]) continue;
      ++peers;
      const float b = std::fabs(circular_diff_deg(angle_deg[s], angle_deg[p])) - (e0[p] > 0.0f ? e0[p] : 0.0f);
      if (b < lo1) {
        lo2 = lo1;
        lo1 = b;
      } else if (b < lo2) {
        lo2 = b;
      }
    }
    if (peers >= 3 && finite(lo2) && lo2 > err[s]) {
      err[s] = lo2;
      raised = true;
    }
  }
  return raised;
}

inline constexpr std::size_t kInclinationSlfSources = 4;  ///< acc_a, acc_b, gyro_a, gyro_b inclinations
inline constexpr std::size_t kRateSlfSources = 3;         ///< gyro_a, gyro_b, angle backward difference

struct SlfAxisRate {
  float rate_dps = 0.0f;
  bool valid = false;
  float modelled_error_dps = 0.0f;  ///< sum w_i e_i: the fused rate's expected |error|
  std::array<float, kRateSlfSources> weight{};
  std::array<float, kRateSlfSources> error_dps{};
  std::array<float, kRateSlfSources> rate_source_dps{};
  std::array<bool, kRateSlfSources> source_valid{};
};

struct SlfOutput {
  float azimuth_deg = 0.0f;     ///< rig theta_z (+declination), [0, 360)
  bool azimuth_valid = false;
  float inclination_deg = 0.0f; ///< rig theta_y, [0, 180]
  bool inclination_valid = false;
  /// Expected |error| of the fused angle, sum w_i e_i (deg): the SL-KF's R input.
  float azimuth_modelled_error_deg = 0.0f;
  float inclination_modelled_error_deg = 0.0f;
  /// Weights (sum 1 over valid sources, 0 for invalid) and modelled errors
  /// in AzimuthSource order (telemetry carries the weights).
  std::array<float, kAzimuthSourceCount> azimuth_weight{};
  std::array<float, kAzimuthSourceCount> azimuth_error_deg{};
  std::array<float, kInclinationSlfSources> inclination_weight{};
  std::array<float, kInclinationSlfSources> inclination_error_deg{};
  SlfAxisRate azimuth_rate, inclination_rate;
  float shock_g = 0.0f;   ///< the shock indicator the models saw
  uint32_t flags = kSlfNoAzimuthSource | kSlfNoInclinationSource | kSlfNoRate;
};

/// Every model input of one tick (what the training export writes); a
/// source's entry is meaningful only where its `*_valid` is true.
struct SlfFeatures {
  std::array<MagFeatures, kUnitCount> mag{};
  std::array<bool, kUnitCount> mag_valid{};
  std::array<GyroFeatures, kUnitCount> gyro{};
  std::array<bool, kUnitCount> gyro_valid{};
  std::array<AccAzFeatures, 3> acc{};  ///< tangential, ratio_a, ratio_b
  std::array<bool, 3> acc_valid{};
  std::array<InclAccFeatures, kUnitCount> incl_acc{};
  std::array<bool, kUnitCount> incl_acc_valid{};
  std::array<InclGyroFeatures, kUnitCount> incl_gyro{};
  std::array<bool, kUnitCount> incl_gyro_valid{};
  std::array<RateGyroFeatures, kUnitCount> rate_az_gyro{}, rate_inc_gyro{};
  RateAngleFeatures rate_az_angle{}, rate_inc_angle{};
  /// Source values the rates came from (for the teaching signal): [gyro_a, gyro_b, angle].
  std::array<float, kRateSlfSources> az_rate_dps{}, inc_rate_dps{};
  std::array<bool, kRateSlfSources> az_rate_valid{}, inc_rate_valid{};
};

class Slf {
 public:
  struct Settings {
    const SlfModels* models = &trained_slf_models();  ///< null: equal weights (kSlfUntrained)
    float dt_s = kTickDt_s_f;
    float error_floor_deg = 0.05f;        ///< e0 of the weights, angles
    float rate_error_floor_dps = 0.05f;   ///< e0 of the weights, rates
    uint32_t reference_samples = 1000;    ///< rest window for each unit's field/dip reference (~4.9 s)
    uint32_t rate_window_samples = 20;    ///< backward difference of the SLF angle (0.098 s)
    float shock_hold_s = 1.0f;            ///< decay time constant of the peak-held shock indicator
    float max_rate_dps = 1000.0f;         ///< a per-tick rate beyond the gyro range is not a rate
    bool peer_floor = true;               ///< apply_peer_floor to the azimuth errors (false: the thesis's block d alone)
    float shock_dose_threshold_g = 0.1f;  ///< | |f| - 1 g | above this counts into the shock dose (rig motion is < 0.07 g)
    /// An azimuth that only magnetometers give, each with its field off the
    /// unit's learnt reference (norm beyond mag_only_field_frac of it, or dip
    /// beyond mag_only_dip_deg), is not valid (kSlfFieldsDisturbed): no
    /// source says how far the disturbance turned them. The 24-hour fault
    /// soak had B back alone beside case1's magnet, its gyro source not yet
    /// re-anchored: the fused azimuth was B's magnetometer, 41 deg off, with
    /// its field 2 % and 6 deg of dip off (the re-anchor's own tests are
    /// OrientationCore::Settings::reanchor_field_frac and reanchor_dip_deg).
    /// A field that moves where the gyro sees no turn while the unit's gyro
    /// source waits to re-anchor (UnitOutput::field_moving: a magnet coming
    /// or going, its norm and dip inside these tests) counts as off too.
    float mag_only_field_frac = 0.03f;
    float mag_only_dip_deg = 3.0f;
  };
  enum class Status : uint8_t { kOk, kSettingsAdjusted };

  Status init(const Settings& s);
  void update(const OrientationOutput& o);
  /// Every azimuth source turned by `delta_deg` at once (a declination
  /// change): the SLF's own azimuth history and the previous gyro azimuths
  /// turn with them, so the per-tick rates (backward differences) see no
  /// step. Without it the angle-rate source reads 12.5 deg in 0.1 s as
  /// 128 deg/s and the SL-KF integrates part of it.
  void shift_azimuth(float delta_deg);
  const SlfOutput& output() const { return out_; }
  /// The model inputs of the last update (training export, diagnostics).
  const SlfFeatures& features() const { return feat_; }
  const Settings& settings() const { return s_; }

 private:
  static constexpr uint32_t kMaxWindow = 64;
  void learn_reference(const OrientationOutput& o);
  void fuse_azimuth(const OrientationOutput& o);
  void fuse_inclination(const OrientationOutput& o);
  void fuse_rates(const OrientationOutput& o);

  Settings s_;
  SlfOutput out_;
  SlfFeatures feat_;
  // Field reference per unit from its rest window.
  std::array<float, kUnitCount> ref_field_sum_{}, ref_dip_sum_{};
  std::array<uint32_t, kUnitCount> ref_count_{};
  float shock_hold_g_ = 0.0f;
  float shock_decay_ = 1.0f;
  float shock_dose_gs_ = 0.0f;
  // Previous gyro integrals for the per-tick rates.
  std::array<float, kUnitCount> prev_gyro_az_{}, prev_gyro_inc_{};
  std::array<bool, kUnitCount> have_prev_gyro_{};
  // Ring of past SLF angles for the backward-difference rate.
  std::array<float, kMaxWindow + 1> az_hist_{}, inc_hist_{};
  uint32_t hist_count_ = 0, hist_head_ = 0;
};

}  // namespace fusion
