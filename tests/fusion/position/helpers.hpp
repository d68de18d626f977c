#pragma once
// Shared helpers of the position tests: probe-sim runs turned into
// fusion::DadKfInput ticks with the TRUTH angles (so the position maths is
// tested apart from the attitude sources), and error statistics.
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "fusion/dadkf.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace position_test {

struct SimRun {
  std::vector<probe::SampleRow> samples;
  std::vector<probe::TruthRow> truth;
};

inline SimRun simulate(const std::string& scenario, uint64_t seed, probe::sim::SimOptions opt,
                       double stretch_m_per_km = 0.0) {
  auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario(scenario));
  sc.md_stretch_m_per_km = stretch_m_per_km;
  probe::sim::Simulator sim(sc, seed, opt);
  SimRun r;
  r.samples.resize(sim.tick_count());
  r.truth.resize(sim.tick_count());
  for (size_t k = 0; k < r.samples.size(); ++k) sim.step(r.samples[k], r.truth[k]);
  return r;
}

/// Tick k of a run as DAD-KF input: truth angles, rates by central
/// difference of the truth angles, the samples' specific force and md.
inline fusion::DadKfInput input_at(const SimRun& r, size_t k) {
  fusion::DadKfInput in;
  const probe::TruthRow& t = r.truth[k];
  in.azimuth_deg = static_cast<float>(t.azimuth_deg);
  in.inclination_deg = static_cast<float>(t.inclination_deg);
  const size_t k0 = k > 0 ? k - 1 : k, k1 = k + 1 < r.truth.size() ? k + 1 : k;
  const double span = r.truth[k1].t_s - r.truth[k0].t_s;
  if (span > 0.0) {
    double dz = r.truth[k1].azimuth_deg - r.truth[k0].azimuth_deg;
    while (dz > 180.0) dz -= 360.0;
    while (dz <= -180.0) dz += 360.0;
    in.azimuth_rate_dps = static_cast<float>(dz / span);
    in.inclination_rate_dps = static_cast<float>((r.truth[k1].inclination_deg - r.truth[k0].inclination_deg) / span);
  }
  in.angles_valid = true;
  const auto& s = r.samples[k];
  if (s.a) {
    for (size_t j = 0; j < 3; ++j) {
      in.accel_a_g[j] = static_cast<float>(s.a->accel_g[j]);
      in.gyro_a_dps[j] = static_cast<float>(s.a->gyro_dps[j]);
    }
    in.a_valid = true;
  }
  if (s.b) {
    for (size_t j = 0; j < 3; ++j) {
      in.accel_b_g[j] = static_cast<float>(s.b->accel_g[j]);
      in.gyro_b_dps[j] = static_cast<float>(s.b->gyro_dps[j]);
    }
    in.b_valid = true;
  }
  in.md_valid = s.md_m.has_value();
  in.md_m = s.md_m.value_or(0.0);
  in.dt_s = 1.0f / 204.8f;
  return in;
}

/// Per-axis RMS of an estimate against truth positions.
struct Rms3 {
  std::array<double, 3> ss{};
  double max_abs = 0.0;
  size_t n = 0;
  void add(const float est[3], const std::array<double, 3>& truth) {
    for (size_t j = 0; j < 3; ++j) {
      const double e = static_cast<double>(est[j]) - truth[j];
      ss[j] += e * e;
      max_abs = std::fmax(max_abs, std::fabs(e));
    }
    ++n;
  }
  double rms(size_t j) const { return n ? std::sqrt(ss[j] / static_cast<double>(n)) : 0.0; }
  double worst_rms() const { return std::fmax(rms(0), std::fmax(rms(1), rms(2))); }
};

}  // namespace position_test

namespace position_test {

/// A synthetic rig run for long tests (no simulator: 17.7 million ticks must
/// be cheap): theta_y and theta_z sweep sinusoidally (theta_z through 0/360),
/// IMU A at 0.4 m and B at 1.0 m, specific force from the analytic motion
/// plus white noise, md = arc length of A, fused angles = truth + noise;
/// every `hit_every_s` a hit saturates both accelerometers for 4 ticks, and
/// md drops out for a few seconds every `md_gap_every_s`.
class SyntheticRig {
 public:
  explicit SyntheticRig(uint32_t seed) : rng_(seed) {}
  fusion::DadKfInput next() {
    const double t = static_cast<double>(k_) * kDt;
    ++k_;
    fusion::DadKfInput in;
    double ty, tz, dty, dtz;
    angles(t, ty, tz, dty, dtz);
    const std::array<double, 3> u = dir(ty, tz);
    // second derivative of u by central differences (h = 1 ms)
    double ty0, tz0, ty1, tz1, d;
    angles(t - kH, ty0, tz0, d, d);
    angles(t + kH, ty1, tz1, d, d);
    const auto u0 = dir(ty0, tz0), u1 = dir(ty1, tz1);
    std::array<double, 3> ddu{}, du{};
    for (size_t j = 0; j < 3; ++j) {
      ddu[j] = (u1[j] - 2.0 * u[j] + u0[j]) / (kH * kH);
      du[j] = (u1[j] - u0[j]) / (2.0 * kH);
    }
    md_m_ += kRhoA * std::sqrt(du[0] * du[0] + du[1] * du[1] + du[2] * du[2]) * kDt;
    // sensor axes
    const double sy = std::sin(ty), cy = std::cos(ty), sz = std::sin(tz), cz = std::cos(tz);
    const std::array<double, 3> xs = {sy * cz, sy * sz, -cy}, ys = {sz, -cz, 0.0}, zs = {-cy * cz, -cy * sz, -sy};
    const double rho[2] = {kRhoA, kRhoB};
    float* out[2] = {in.accel_a_g, in.accel_b_g};
    const bool hit = hit_every_s > 0.0 && std::fmod(t, hit_every_s) < 4.0 * kDt && t > 1.0;
    for (int i = 0; i < 2; ++i) {
      std::array<double, 3> f{};
      for (size_t j = 0; j < 3; ++j) f[j] = (rho[i] * ddu[j] - (j == 2 ? 9.80665 : 0.0)) / 9.80665;
      const double fs[3] = {f[0] * xs[0] + f[1] * xs[1] + f[2] * xs[2], f[0] * ys[0] + f[1] * ys[1] + f[2] * ys[2],
                            f[0] * zs[0] + f[1] * zs[1] + f[2] * zs[2]};
      for (int j = 0; j < 3; ++j) {
        out[i][j] = static_cast<float>(fs[j] + accel_noise_g * n_(rng_) + (hit ? 18.0 : 0.0));
      }
    }
    in.a_valid = in.b_valid = true;
    in.azimuth_deg = static_cast<float>(std::fmod(tz * kDegPerRad + 360.0, 360.0) + angle_noise_deg * n_(rng_));
    in.inclination_deg = static_cast<float>(ty * kDegPerRad + angle_noise_deg * n_(rng_));
    in.azimuth_rate_dps = static_cast<float>(dtz * kDegPerRad);
    in.inclination_rate_dps = static_cast<float>(dty * kDegPerRad);
    in.angles_valid = true;
    in.md_valid = !(md_gap_every_s > 0.0 && std::fmod(t, md_gap_every_s) < 3.0);
    in.md_m = md_m_;
    in.dt_s = static_cast<float>(kDt);
    pos_a_ = {kRhoA * u[0], kRhoA * u[1], kRhoA * u[2]};
    pos_b_ = {kRhoB * u[0], kRhoB * u[1], kRhoB * u[2]};
    return in;
  }
  const std::array<double, 3>& pos_a() const { return pos_a_; }
  const std::array<double, 3>& pos_b() const { return pos_b_; }

  double accel_noise_g = 0.005;
  double angle_noise_deg = 0.005;  // tick-to-tick noise of a fused (filtered) angle
  double hit_every_s = 600.0;
  double md_gap_every_s = 300.0;
  static constexpr double kDt = 1.0 / 204.8;

 private:
  static constexpr double kH = 1.0e-3, kRhoA = 0.4, kRhoB = 1.0, kDegPerRad = 57.29577951308232;
  static constexpr double kTwoPi = 6.283185307179586;
  static void angles(double t, double& ty, double& tz, double& dty, double& dtz) {
    const double wy = kTwoPi / 37.0, wz = kTwoPi / 53.0;
    ty = (50.0 + 40.0 * std::sin(wy * t)) / kDegPerRad;
    tz = (180.0 + 200.0 * std::sin(wz * t)) / kDegPerRad;
    dty = 40.0 * wy * std::cos(wy * t) / kDegPerRad;
    dtz = 200.0 * wz * std::cos(wz * t) / kDegPerRad;
  }
  static std::array<double, 3> dir(double ty, double tz) {
    return {std::sin(ty) * std::cos(tz), std::sin(ty) * std::sin(tz), -std::cos(ty)};
  }
  std::mt19937 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  uint64_t k_ = 0;
  double md_m_ = 0.0;
  std::array<double, 3> pos_a_{}, pos_b_{};
};

}  // namespace position_test
