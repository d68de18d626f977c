#include "probe_sim/noise.hpp"

#include <cmath>
#include <stdexcept>

namespace probe::sim {

double gauss_markov_allan_dev(double sigma, double T_s, double tau_s) {
  // Allan variance of x with autocovariance sigma^2 exp(-|t|/T):
  // 2 sigma^2 T / tau * [1 - T/(2 tau) (3 - 4 e^{-tau/T} + e^{-2 tau/T})].
  const double x = tau_s / T_s;
  double bracket;
  if (x < 1e-3) {
    bracket = x * x / 3.0 - x * x * x / 4.0;  // series, avoids cancellation
  } else {
    bracket = 1.0 - (3.0 - 4.0 * std::exp(-x) + std::exp(-2.0 * x)) / (2.0 * x);
  }
  return std::sqrt(std::max(0.0, 2.0 * sigma * sigma * T_s / tau_s * bracket));
}

ChannelNoise::ChannelNoise(const ChannelNoiseSpec& spec, double dt_s, uint64_t seed,
                           const std::string& prefix)
    : dt_s_(dt_s),
      arw_rng_(seed, prefix + "/arw"),
      hf_rng_(seed, prefix + "/hf"),
      flicker_rng_(seed, prefix + "/flicker"),
      rrw_rng_(seed, prefix + "/rrw") {
  arw_sigma_ = spec.random_walk / std::sqrt(dt_s);
  if (spec.random_walk == 0.0) {
    // No density given (the magnetometer): the output noise is plain white.
    arw_sigma_ = spec.white_rms;
  } else if (spec.white_rms > 0.0) {
    const double rest = spec.white_rms * spec.white_rms - arw_sigma_ * arw_sigma_;
    // A white_rms below the ARW's own per-sample value is rejected by the
    // scenario loader; here it just leaves the ARW alone.
    hf_sigma_ = rest > 0.0 ? std::sqrt(rest) : 0.0;
  }
  hf_prev_ = hf_rng_.normal();
  if (spec.bias_instability > 0.0) {
    flicker_on_ = true;
    const double ratio = std::pow(spec.flicker_tau_max_s / spec.flicker_tau_min_s,
                                  1.0 / static_cast<double>(kFlickerTerms - 1));
    double tau = spec.flicker_tau_min_s;
    for (int j = 0; j < kFlickerTerms; ++j) {
      gm_tau_[static_cast<size_t>(j)] = tau;
      tau *= ratio;
    }
    // Scale: Allan deviation of the unit-variance bank at the band's middle.
    gm_sigma_ = 1.0;
    const double tau_mid = std::sqrt(spec.flicker_tau_min_s * spec.flicker_tau_max_s);
    gm_sigma_ = spec.bias_instability / flicker_allan_dev(tau_mid);
    for (size_t j = 0; j < gm_tau_.size(); ++j) {
      const double phi = std::exp(-dt_s / gm_tau_[j]);
      gm_phi_[j] = phi;
      gm_drive_[j] = gm_sigma_ * std::sqrt(1.0 - phi * phi);
      gm_state_[j] = gm_sigma_ * flicker_rng_.normal();  // start stationary
    }
  }
  rrw_step_ = spec.rate_random_walk * std::sqrt(dt_s);
}

double ChannelNoise::flicker_allan_dev(double tau_s) const {
  double var = 0.0;
  for (double T : gm_tau_) {
    const double s = gauss_markov_allan_dev(gm_sigma_, T, tau_s);
    var += s * s;
  }
  return std::sqrt(var);
}

double ChannelNoise::next() {
  double v = 0.0;
  if (arw_sigma_ > 0.0) v += arw_sigma_ * arw_rng_.normal();
  if (hf_sigma_ > 0.0) {
    const double w = hf_rng_.normal();
    v += hf_sigma_ * (w - hf_prev_) * (1.0 / std::sqrt(2.0));
    hf_prev_ = w;
  }
  if (flicker_on_) {
    double b = 0.0;
    for (size_t j = 0; j < gm_state_.size(); ++j) {
      gm_state_[j] = gm_phi_[j] * gm_state_[j] + gm_drive_[j] * flicker_rng_.normal();
      b += gm_state_[j];
    }
    v += b;
  }
  if (rrw_step_ > 0.0) {
    v += rrw_state_;
    rrw_state_ += rrw_step_ * rrw_rng_.normal();
  }
  return v;
}

}  // namespace probe::sim
