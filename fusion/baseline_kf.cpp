#include "fusion/baseline_kf.hpp"
#include "mathf/trig.hpp"

#include <cmath>

namespace fusion {

using mathf::sincos_rad;

[[gnu::cold]] void BaselineKf::init(const Settings& settings) {
  *this = BaselineKf{};
  s_ = settings;
  if (s_.init_samples < 2) s_.init_samples = 2;
  if (!finite(s_.dt_s) || !(s_.dt_s > 0.0f)) s_.dt_s = kTickDt_s_f;
  if (!finite(s_.min_q_deg2) || !(s_.min_q_deg2 > 0.0f)) s_.min_q_deg2 = 1.0e-10f;
  if (!finite(s_.min_r_deg2) || !(s_.min_r_deg2 > 0.0f)) s_.min_r_deg2 = 1.0e-4f;
  if (!finite(s_.q_scale) || !(s_.q_scale > 0.0f) || s_.q_scale > 1.0e12f) s_.q_scale = 1.0f;
}

void BaselineKf::rig_rates_dps(const Vec3f& w, float inclination_deg, float& dz, float& dy) {
  const float ty = deg_to_rad(finite(inclination_deg) ? inclination_deg : 0.0f);
  float s = 0.0f, c = 0.0f;
  sincos_rad(ty, s, c);
  dy = w.y;
  dz = -(w.x * c + w.z * s);
}

float BaselineKf::azimuth_deg() const {
  return running_ ? wrap360_deg(x_(kAzimuth)) : az_stats_.mean_deg();
}

float BaselineKf::inclination_deg() const {
  float v = running_ ? x_(kInclination) : inc_stats_.mean();
  if (!finite(v)) v = 0.0f;
  return v < 0.0f ? 0.0f : (v > 180.0f ? 180.0f : v);
}

void BaselineKf::learn(const Vec3f& rate, bool rate_valid, float az, bool az_valid, float inc, bool inc_valid) {
  // Only ticks with everything valid count, so Q and R see the same window.
  if (!(rate_valid && az_valid && inc_valid)) return;
  az_stats_.add(az);
  inc_stats_.add(inc);
  float dz = 0.0f, dy = 0.0f;
  rig_rates_dps(rate, inc, dz, dy);
  dz_stats_.add(dz * s_.dt_s);
  dy_stats_.add(dy * s_.dt_s);
  if (++learned_ < s_.init_samples) return;
  float q_z = dz_stats_.variance() * s_.q_scale, q_y = dy_stats_.variance() * s_.q_scale;
  float r_z = az_stats_.variance_deg2(), r_y = inc_stats_.variance();
  bool floored = false;
  auto floor_to = [&floored](float& v, float lo) {
    if (!finite(v) || v < lo) {
      v = lo;
      floored = true;
    }
  };
  floor_to(q_z, s_.min_q_deg2);
  floor_to(q_y, s_.min_q_deg2);
  floor_to(r_z, s_.min_r_deg2);
  floor_to(r_y, s_.min_r_deg2);
  Q_ = StateMat::Zero();
  Q_(kAzimuth, kAzimuth) = q_z;
  Q_(kInclination, kInclination) = q_y;
  R_ = MeasMat::Zero();
  R_(kAzimuth, kAzimuth) = r_z;
  R_(kInclination, kInclination) = r_y;
  x_(kAzimuth) = az_stats_.mean_deg();
  x_(kInclination) = inc_stats_.mean();
  P_ = R_;  // start as certain as one measurement
  running_ = true;
  flags_ = floored ? kKfFloored : 0u;
}

void BaselineKf::update(const Vec3f& rate_dps, bool rate_valid, float azimuth_deg, bool azimuth_valid,
                        float inclination_deg, bool inclination_valid) {
  rate_valid = rate_valid && finite(rate_dps);
  azimuth_valid = azimuth_valid && finite(azimuth_deg);
  inclination_valid = inclination_valid && finite(inclination_deg);
  if (!running_) {
    learn(rate_dps, rate_valid, azimuth_deg, azimuth_valid, inclination_deg, inclination_valid);
    return;
  }
  flags_ &= (kKfFloored | kKfReset);

  // Predict: gyro integration (F = I), P = P + Q.
  if (rate_valid) {
    float dz = 0.0f, dy = 0.0f;
    rig_rates_dps(rate_dps, x_(kInclination), dz, dy);
    x_(kAzimuth) = wrap360_deg(x_(kAzimuth) + dz * s_.dt_s);
    x_(kInclination) += dy * s_.dt_s;
    P_ += Q_;
  } else {
    flags_ |= kKfNoRate;
  }

  // Update with the valid measurements (an invalid one gets a zero H row).
  if (azimuth_valid || inclination_valid) {
    HMat H = HMat::Zero();
    MeasVec nu = MeasVec::Zero();
    if (azimuth_valid) {
      H(0, kAzimuth) = 1.0f;
      nu(0) = circular_diff_deg(azimuth_deg, x_(kAzimuth));
    }
    if (inclination_valid) {
      H(1, kInclination) = 1.0f;
      nu(1) = inclination_deg - x_(kInclination);
    }
    const MeasMat S = H * P_ * H.transpose() + R_;
    // K = P H^T S^-1, solved with LDLT (S symmetric positive definite): K^T = S^-1 (H P).
    // Column by column: a vector right-hand side keeps Eigen on its
    // triangular_solve_vector path (the matrix path's level-3 blocking code
    // references malloc, which must not be linked into the probe image).
    const Eigen::LDLT<MeasMat> ldlt(S);
    const Eigen::Matrix<float, kMeas, kStates> HP = H * P_;
    Eigen::Matrix<float, kMeas, kStates> Kt;
    for (int c = 0; c < kStates; ++c) {
      const MeasVec rhs = HP.col(c);
      Kt.col(c) = ldlt.solve(rhs);
    }
    const GainMat K = Kt.transpose();
    const StateVec dx = K * nu;
    x_ += dx;
    x_(kAzimuth) = wrap360_deg(x_(kAzimuth));
    // Joseph form, then symmetrise through a temporary (STYLE §7).
    const StateMat IKH = StateMat::Identity() - K * H;
    const StateMat Pj = IKH * P_ * IKH.transpose() + K * R_ * K.transpose();
    P_ = 0.5f * (Pj + Pj.transpose());
  } else {
    flags_ |= kKfNoMeasurement;
  }

  if (!finite(x_(kAzimuth)) || !finite(x_(kInclination)) || !P_.allFinite() ||
      std::fabs(x_(kInclination)) > 1.0e6f) {
    x_(kAzimuth) = azimuth_valid ? wrap360_deg(azimuth_deg) : 0.0f;
    x_(kInclination) = inclination_valid ? inclination_deg : 0.0f;
    P_ = R_;
    flags_ |= kKfReset;
  }
}

}  // namespace fusion
