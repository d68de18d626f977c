#pragma once
// The thesis's baseline Kalman filter, one per IMU (§4.1.3, Fig 4.1.11/4.1.12):
// the yardstick the SLF and SL-KF must beat. Reproduced as described, failure
// modes included - do not improve it.
//
// More: fusion/README.md "Header notes", baseline_kf.hpp.
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Cholesky>

#include "fusion/angles.hpp"
#include "mathf/vec3f.hpp"

namespace fusion {

using mathf::Vec3f;

// KfFlag bits (uint32_t constants, so they mix with plain masks without casts).
inline constexpr uint32_t kKfLearning = 1u << 0;   ///< collecting the first init_samples for Q and R
inline constexpr uint32_t kKfFloored = 1u << 1;    ///< a Q or R variance was floored (informational)
inline constexpr uint32_t kKfNoMeasurement = 1u << 2;  ///< this tick had no valid measurement (prediction only)
inline constexpr uint32_t kKfNoRate = 1u << 3;     ///< this tick had no valid rate (no prediction)
inline constexpr uint32_t kKfReset = 1u << 4;      ///< a non-finite result forced a reset to the measurement (sticky)

class BaselineKf {
 public:
  static constexpr int kAzimuth = 0;
  static constexpr int kInclination = 1;
  static constexpr int kStates = 2;
  static constexpr int kMeas = 2;  ///< [azimuth, inclination]
  using StateVec = Eigen::Matrix<float, kStates, 1>;
  using StateMat = Eigen::Matrix<float, kStates, kStates>;
  using MeasVec = Eigen::Matrix<float, kMeas, 1>;
  using MeasMat = Eigen::Matrix<float, kMeas, kMeas>;
  using GainMat = Eigen::Matrix<float, kStates, kMeas>;
  using HMat = Eigen::Matrix<float, kMeas, kStates>;
  static_assert(kAzimuth < kStates && kInclination < kStates, "state indices");
  static_assert(sizeof(StateMat) == kStates * kStates * sizeof(float), "fixed-size, no heap");

  struct Settings {
    uint32_t init_samples = 1000;   ///< ticks of rest for Q and R (§4.1.3)
    float dt_s = kTickDt_s_f;
    float min_q_deg2 = 1.0e-10f;    ///< floor of Q (deg^2 per tick)
    float min_r_deg2 = 1.0e-4f;     ///< floor of R (deg^2): (0.01 deg)^2
    float q_scale = 1.0f;           ///< multiplies the learned Q (Fig 4.1.12 experiment only)
  };

  void init(const Settings& settings);
  /// One tick. rate_dps: calibrated body rate; the measurements are the
  /// tick's magnetometer rig azimuth and gravity inclination (deg).
  void update(const Vec3f& rate_dps, bool rate_valid, float azimuth_deg, bool azimuth_valid,
              float inclination_deg, bool inclination_valid);

  bool running() const { return running_; }
  float azimuth_deg() const;      ///< [0, 360)
  float inclination_deg() const;  ///< clamped to [0, 180] for output (the state is not)
  uint32_t flags() const { return flags_; }
  const StateMat& P() const { return P_; }
  const StateMat& Q() const { return Q_; }
  const MeasMat& R() const { return R_; }

  /// Rig rates from a body rate at inclination ty (deg): [theta_z', theta_y'] deg/s.
  static void rig_rates_dps(const Vec3f& rate_dps, float inclination_deg, float& azimuth_rate_dps,
                            float& inclination_rate_dps);

 private:
  void learn(const Vec3f& rate_dps, bool rate_valid, float azimuth_deg, bool azimuth_valid,
             float inclination_deg, bool inclination_valid);
  Settings s_;
  StateVec x_ = StateVec::Zero();
  StateMat P_ = StateMat::Identity();
  StateMat Q_ = StateMat::Zero();
  MeasMat R_ = MeasMat::Identity();
  bool running_ = false;
  uint32_t flags_ = kKfLearning;
  uint32_t learned_ = 0;
  CircularStats az_stats_;
  LinearStats inc_stats_, dz_stats_, dy_stats_;
};

}  // namespace fusion
