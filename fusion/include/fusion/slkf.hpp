#pragma once
// The SL-KF (thesis §4.2.1, Fig 4.2.1-4.2.4): a Kalman filter per angle
// (azimuth, inclination) whose process is driven by the SLF-fused rate
// (Fig 4.2.3) and whose measurement is the SLF-fused angle (Fig 4.2.2), with
// Q and R set every tick by ANFIS uncertainty models fed the disagreement
// between the process and measurement states (Fig 4.2.4). Settings -> init ->
// update -> output(); probe path, float, no heap.
//
// More: fusion/README.md "Header notes", slkf.hpp.
#include <array>
#include <cstdint>

#include "fusion/slf.hpp"

namespace fusion {

enum SlkfState : uint8_t { kAngle, kBias, kSlkfStateCount };
static_assert(kSlkfStateCount == 2, "state vector [angle, rate bias]");

enum SlkfQFeature : uint8_t { kQRateDisagreement, kQFusedRateError, kQShock, kSlkfQFeatureCount };
enum SlkfRFeature : uint8_t { kRInnovation, kRFusedAngleError, kRShock, kSlkfRFeatureCount };
using SlkfQFeatures = std::array<float, kSlkfQFeatureCount>;
using SlkfRFeatures = std::array<float, kSlkfRFeatureCount>;

/// The uncertainty models (modelled |rate error| in deg/s, |angle error| in deg).
struct SlkfModels {
  float (*q_azimuth)(const SlkfQFeatures&, uint8_t& flags) = nullptr;
  float (*r_azimuth)(const SlkfRFeatures&, uint8_t& flags) = nullptr;
  float (*q_inclination)(const SlkfQFeatures&, uint8_t& flags) = nullptr;
  float (*r_inclination)(const SlkfRFeatures&, uint8_t& flags) = nullptr;
};
const SlkfModels& trained_slkf_models();

inline constexpr uint32_t kSlkfNotStarted = 1u << 0;  ///< no valid SLF angle yet
inline constexpr uint32_t kSlkfCoasting = 1u << 1;    ///< info: no measurement this tick (predict only)
inline constexpr uint32_t kSlkfNoRate = 1u << 2;      ///< info: no fused rate this tick (update only)
inline constexpr uint32_t kSlkfUntrained = 1u << 3;   ///< info: no Q/R models, the no-model variances used
inline constexpr uint32_t kSlkfModelClamped = 1u << 4;///< info
inline constexpr uint32_t kSlkfReset = 1u << 5;       ///< info: a non-finite state was reset to the measurement
/// The axis had neither an SLF angle nor a fused rate for more than
/// Settings::restart_blind_ticks (both units out, say): its state is not
/// known, the axis is not valid, and the next SLF angle starts it afresh.
inline constexpr uint32_t kSlkfBlind = 1u << 6;

struct SlkfAxisOutput {
  float angle_deg = 0.0f;
  float bias_dps = 0.0f;
  bool valid = false;
  uint32_t flags = kSlkfNotStarted;
  float q_angle_deg2 = 0.0f;     ///< this tick's process variance of the angle
  float r_deg2 = 0.0f;           ///< this tick's measurement variance
  float var_angle_deg2 = 0.0f;   ///< P[kAngle][kAngle]
  /// The output's 1 sigma: sqrt(P_aa + (pi/2)(e^2 + e0^2) + d^2) of the
  /// last SLF angle (held while coasting): e its modelled error, e0
  /// Settings::sigma_floor_deg, d the output's distance from it after the
  /// update. P_aa takes each tick's SLF angle as a fresh measurement, but
  /// the sources' errors are correlated over seconds (calibration
  /// residuals, a magnet, a drifting gyro) and filtering does not average
  /// them away; and the output's error is at most d plus the angle's own.
  float sigma_deg = 0.0f;
  float var_bias_dps2 = 0.0f;
  float innovation_deg = 0.0f;
  SlkfQFeatures q_features{};
  SlkfRFeatures r_features{};
};

struct SlkfOutput {
  SlkfAxisOutput azimuth, inclination;
};

class SlKf {
 public:
  struct Settings {
    const SlkfModels* models = &trained_slkf_models();  ///< null: the no-model variances
    float dt_s = kTickDt_s_f;
    float bias_walk_dps_per_sqrt_s = 0.01f;  ///< rate-bias random walk (ADIS16448 in-run stability scale)
    float initial_bias_sigma_dps = 0.5f;
    /// Floor of the angle process variance: keeps the filter time constant at
    /// quiet-tick R (0.3 deg^2) near 2 s, so an error in the modelled Q cannot make
    /// it ignore a good measurement for long (verify2 drifted without it).
    float min_q_angle_deg2 = 2.0e-6f;
    float min_r_deg2 = 1.0e-4f;
    float no_model_rate_error_dps = 1.0f;    ///< e_rate without a model (or without a fused rate: 10x)
    float no_model_angle_error_deg = 1.0f;   ///< e_angle without a model
    /// Release time of the modelled errors (s; 0: none). A model's error may
    /// rise at once but falls at most by exp(-dt/release) per tick. Why: R's
    /// model reads |innovation|, which the filter's own state sets; a model
    /// answer that jumps tick to tick (R was seen to go 26 -> 0.008 deg^2 in
    /// one tick) closes a loop that made the estimate depend on the inputs'
    /// rounding (2e-5 deg of SLF noise moved the SL-KF azimuth by 0.19 deg,
    /// and the M4 and host builds parted by that much). Held errors keep a
    /// shock's large R for a moment after the shock, as a careful operator would.
    float r_release_s = 0.25f;  // chosen on the training scenarios (best of 0-4 s; verify never looked at)
    float q_release_s = 0.0f;
    /// Ticks with neither an SLF angle nor a fused rate after which the
    /// axis's state is no longer known (kSlkfBlind): nothing turned it while
    /// the tool may have, and the variance that coasting adds is a random
    /// walk's, not a turn's (5.5 s without either on the rig's 20 deg/s
    /// turn: 15 deg off with a stated 2 deg). The next SLF angle restarts
    /// it. 16 ticks (78 ms), as the gyro sources' bridge (orientation.hpp
    /// gyro_bridge_gap_ticks): a longer gap re-anchors them too.
    uint32_t restart_blind_ticks = 16;
    /// e0 of the stated 1 sigma (SlkfAxisOutput::sigma_deg), deg. The SLF's
    /// models regress an expected |error| and clip it at zero: a gyro source
    /// carried at rest is rated ~0 while it carries its anchor's error
    /// (0.1-0.2 deg against 0.01 rated on the looped case1 pass), so alone
    /// the modelled error would let the output claim 0.015 deg. 0.05 deg is
    /// the e0 the SLF's weights already put under every source's error
    /// (Slf::Settings::error_floor_deg): the sigma claims no more than the
    /// weights assume. 0: none.
    float sigma_floor_deg = 0.05f;
  };
  enum class Status : uint8_t { kOk, kSettingsAdjusted };
  Status init(const Settings& s);
  void update(const SlfOutput& slf);
  /// Turn the azimuth state by `delta_deg` (a declination change: every
  /// source turned with it, so the filter does too instead of seeing a step).
  void shift_azimuth(float delta_deg);
  const SlkfOutput& output() const { return out_; }

 private:
  struct Axis {
    float x[kSlkfStateCount] = {0.0f, 0.0f};
    float p_aa = 0.0f, p_ab = 0.0f, p_bb = 0.0f;  // symmetric P: [aa ab; ab bb]
    float e_rate_held = 0.0f, e_angle_held = 0.0f;  // released modelled errors (Settings::*_release_s)
    float floor_var = 0.0f;  // deg^2 over P_aa in SlkfAxisOutput::sigma_deg, of the last SLF angle
    uint32_t blind_ticks = 0;  // ticks without an SLF angle or a fused rate since the last angle
    bool started = false;
  };
  void step(Axis& a, SlkfAxisOutput& out, bool circular, bool have_z, float z, float z_err, bool have_rate,
            float rate, float rate_err, float angle_rate, bool angle_rate_valid, float shock,
            float (*qm)(const SlkfQFeatures&, uint8_t&), float (*rm)(const SlkfRFeatures&, uint8_t&));
  // The steps of step(), in order. Inline: each is called once, in slkf.cpp
  // (where it is defined), and folds back into step().
  struct Noise {
    float angle, bias;  ///< this tick's Q diagonal
  };
  /// The first measurement starts the axis: angle z, P from its modelled error.
  inline void start_axis(Axis& a, float z, float z_err) const;
  /// The process (Fig 4.2.1) with Q from its uncertainty model (Fig 4.2.4).
  inline Noise predict(Axis& a, SlkfQFeatures& qf, bool circular, bool have_rate, float rate, float rate_err,
                       float angle_rate, bool angle_rate_valid, float shock,
                       float (*qm)(const SlkfQFeatures&, uint8_t&), uint32_t& flags) const;
  /// The measurement (Fig 4.2.2) with R from its uncertainty model; returns R (0 without z).
  inline float correct(Axis& a, SlkfRFeatures& rf, const SlkfQFeatures& qf, bool circular, bool have_z, float z,
                       float z_err, float (*rm)(const SlkfRFeatures&, uint8_t&), uint32_t& flags,
                       float& innov) const;
  /// P kept positive definite, a non-finite state reset, the inclination bounded.
  inline void guard_axis(Axis& a, bool circular, bool have_z, float z, float q_bias, uint32_t& flags) const;
  Settings s_;
  float r_decay_ = 0.0f, q_decay_ = 0.0f;  // per-tick factors of the release times
  SlkfOutput out_;
  Axis az_, inc_;
};

}  // namespace fusion
