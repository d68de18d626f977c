#pragma once
// Stochastic error processes of one sensor channel (one axis of a gyro,
// accelerometer or magnetometer), in the channel's output unit (dps, g, mgauss).
//
// Model (README.md "Noise model"), all sampled at the output rate dt:
//  * random walk (ARW / VRW): white rate noise of density N [unit/sqrt(s)],
//    per-sample standard deviation N / sqrt(dt). Allan deviation N / sqrt(tau).
//  * the rest of the datasheet's "output noise" RMS (Table 3.3.1: 0.27 deg/s,
//    5.1 mg, 2.4 mgauss at 204.8 Hz): white_rms^2 = (N^2/dt) + sigma_hf^2. The
//    ARW of 0.66 deg/sqrt(h) alone is only 0.157 deg/s per sample at 204.8 Hz,
//    so the datasheet RMS cannot be plain white noise with that ARW. We make the
//    remainder sigma_hf "angle white noise" (IEEE Std 952 quantization-type,
//    Allan slope -1): x_k = sigma_hf (w_k - w_{k-1}) / sqrt(2). Its integral
//    telescopes, so it raises the per-sample RMS to the datasheet value but
//    leaves the integrated angle (and the Allan deviation for tau >~ 0.2 s) at
//    the datasheet ARW. Both numbers of Table 3.3.1 then hold at once. With no
//    density given (random_walk = 0, the magnetometer) white_rms is plain white.
//  * bias instability: flicker (1/f) noise as a bank of first-order Gauss-Markov
//    processes of equal variance with log-spaced time constants; the bank is
//    scaled so its Allan deviation at the geometric middle of the band equals
//    the configured value (the ADI datasheets read "in-run bias stability" off
//    the flat floor of the Allan curve).
//  * rate random walk: b_{k+1} = b_k + K sqrt(dt) w_k, Allan deviation K sqrt(tau/3).
#include <array>
#include <string>

#include "probe_sim/rng.hpp"

namespace probe::sim {

struct ChannelNoiseSpec {
  double white_rms = 0.0;           ///< total per-sample RMS of the white part, unit
  double random_walk = 0.0;         ///< ARW/VRW density N, unit/sqrt(s)
  double bias_instability = 0.0;    ///< flicker floor of the Allan deviation, unit
  double flicker_tau_min_s = 2.0;   ///< shortest Gauss-Markov time constant of the bank
  double flicker_tau_max_s = 2000.0;///< longest
  double rate_random_walk = 0.0;    ///< K, unit/sqrt(s) (bias grows as K sqrt(t))
};

/// Allan deviation of a first-order Gauss-Markov process with stationary
/// standard deviation sigma and time constant T, at averaging time tau.
double gauss_markov_allan_dev(double sigma, double T_s, double tau_s);

class ChannelNoise {
 public:
  static constexpr int kFlickerTerms = 8;

  ChannelNoise() = default;
  /// `stream_prefix` names the streams (e.g. "a.gyro.x"); components use
  /// separate streams ("…/arw", "…/hf", "…/flicker", "…/rrw").
  ChannelNoise(const ChannelNoiseSpec& spec, double dt_s, uint64_t seed, const std::string& stream_prefix);

  /// Next sample of the summed noise.
  double next();

  /// Per-sample standard deviation of the angle-white-noise part (for tests).
  double hf_sigma() const { return hf_sigma_; }
  /// Analytic Allan deviation of the flicker bank at tau (for tests).
  double flicker_allan_dev(double tau_s) const;

 private:
  double dt_s_ = 0.0;
  double arw_sigma_ = 0.0;   // per-sample sigma of the white rate noise
  double hf_sigma_ = 0.0;    // sigma_hf of the differenced part
  double hf_prev_ = 0.0;
  bool flicker_on_ = false;
  std::array<double, kFlickerTerms> gm_state_{};
  std::array<double, kFlickerTerms> gm_phi_{};
  std::array<double, kFlickerTerms> gm_drive_{};
  std::array<double, kFlickerTerms> gm_tau_{};
  double gm_sigma_ = 0.0;
  double rrw_step_ = 0.0;
  double rrw_state_ = 0.0;
  RandomStream arw_rng_, hf_rng_, flicker_rng_, rrw_rng_;
};

}  // namespace probe::sim
