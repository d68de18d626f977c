#include "fusion/shock_gate.hpp"

#include <algorithm>
#include <cmath>

#include "fusion/angles.hpp"
#include "fusion/settings_fix.hpp"

namespace fusion {

namespace {

bool finite3(const float v[3]) { return finite(v[0]) && finite(v[1]) && finite(v[2]); }

// A rate that can be history: finite and far inside float range (the
// ADIS16448 reads +-1000 deg/s), so a mean of kMaxPre of them cannot overflow.
constexpr float kMaxHistoryRate_dps = 1.0e4f;
bool plausible_rate(const float v[3]) {
  return finite3(v) && std::fabs(v[0]) <= kMaxHistoryRate_dps && std::fabs(v[1]) <= kMaxHistoryRate_dps &&
         std::fabs(v[2]) <= kMaxHistoryRate_dps;
}

}  // namespace

[[gnu::cold]] bool ShockGate::init(const Settings& settings) {
  const Settings def{};
  Settings s = settings;
  SettingsFix fix;
  fix(s.trip_g, def.trip_g, finite(s.trip_g) && s.trip_g > 0.0f && s.trip_g <= 50.0f);
  fix(s.saturation_g, def.saturation_g, finite(s.saturation_g) && s.saturation_g > 1.0f && s.saturation_g <= 100.0f);
  fix(s.hold_s, def.hold_s, finite(s.hold_s) && s.hold_s >= 0.0f && s.hold_s <= 10.0f);
  fix(s.max_gate_s, def.max_gate_s, finite(s.max_gate_s) && s.max_gate_s > 0.0f && s.max_gate_s <= 60.0f);
  fix(s.dt_s, def.dt_s, finite(s.dt_s) && s.dt_s > 0.0f && s.dt_s <= 1.0f);
  fix(s.extrapolate_max_s, def.extrapolate_max_s,
      finite(s.extrapolate_max_s) && s.extrapolate_max_s >= 0.0f && s.extrapolate_max_s <= 10.0f);
  bool ok = !fix.adjusted;
  if (s.pre_ticks < 2 || s.pre_ticks > kMaxPre) {
    s.pre_ticks = def.pre_ticks;
    ok = false;
  }
  s_ = s;
  out_ = ShockGateOutput{};
  ring_count_ = {};
  ring_head_ = 0;
  held_ok_ = {};
  bridge_ok_ = {};
  bridge_phase_ = Bridge::kIdle;
  bridge_k_ = bridge_post_ = bridge_k_post_ = 0;
  bridge_c0_ = 0.0f;
  open_ = expired_ = false;
  since_trip_ = open_ticks_ = 0;
  return ok;
}

void ShockGate::update(ImuInput& a, ImuInput& b) {
  out_.flags = 0;
  out_.excess_g = 0.0f;
  if (!s_.enabled) return;
  ImuInput* in[kUnits] = {&a, &b};
  const bool tripped = measure_excess(in);
  if (tripped) {
    out_.flags |= kShockGateTripped;
    since_trip_ = 0;
    if (!open_) open_gate(in);
  } else if (open_) {
    ++since_trip_;
    if (since_trip_ >= ticks_of(s_.hold_s)) {
      open_ = expired_ = false;
      if (bridge_phase_ == Bridge::kHeld) {  // this quiet tick starts the post window
        bridge_phase_ = Bridge::kPost;
        bridge_post_ = 0;
        bridge_k_post_ = bridge_k_;
      }
    }
  }
  if (open_) {
    ++open_ticks_;
    if (open_ticks_ > ticks_of(s_.max_gate_s)) expired_ = true;
  }
  if (open_ && expired_) out_.flags |= kShockGateExpired;

  if (open_ && !expired_) {
    hold_rates(in);
    bridge_step(in);
    return;  // shock ticks never enter the pre-shock history
  }
  // Quiet (or expired) tick: it becomes history for the next gate.
  for (std::size_t u = 0; u < kUnits; ++u) {
    const ImuInput& x = *in[u];
    if (!x.valid || !plausible_rate(x.gyro_dps)) {
      ring_count_[u] = 0;
      continue;
    }
    for (int k = 0; k < 3; ++k) ring_[u][ring_head_][static_cast<std::size_t>(k)] = x.gyro_dps[k];
    if (ring_count_[u] < kMaxPre) ++ring_count_[u];
  }
  ring_head_ = (ring_head_ + 1u) % kMaxPre;
  bridge_step(in);
}

uint32_t ShockGate::ticks_of(float t_s) const { return static_cast<uint32_t>(t_s / s_.dt_s + 0.5f); }

bool ShockGate::measure_excess(ImuInput* const in[kUnits]) {
  bool tripped = false;
  for (std::size_t u = 0; u < kUnits; ++u) {
    const ImuInput& x = *in[u];
    if (!x.valid || !finite3(x.accel_g)) continue;  // the sources reject it themselves
    const float f = std::sqrt(x.accel_g[0] * x.accel_g[0] + x.accel_g[1] * x.accel_g[1] + x.accel_g[2] * x.accel_g[2]);
    const float excess = std::fabs(f - 1.0f);
    if (finite(excess) && excess > out_.excess_g) out_.excess_g = excess;
    bool saturated = false;
    for (float v : x.accel_g) saturated = saturated || std::fabs(v) >= s_.saturation_g;
    if (!(excess <= s_.trip_g) || saturated) tripped = true;
  }
  return tripped;
}

void ShockGate::open_gate(ImuInput* const in[kUnits]) {
  open_ = true;
  expired_ = false;
  open_ticks_ = 0;
  ++out_.trips;
  // A hit while the last gate's bridge waits for its post window: the
  // m quiet rates since that gate closed are the freshest rate there is
  // (the older history is from before the last hit), so they end that
  // bridge (r1 over m ticks) and are held through this gate, as their
  // mean centred (m + 1) / 2 ticks before it.
  const uint32_t fresh = bridge_phase_ == Bridge::kPost ? bridge_post_ : 0u;
  if (fresh > 0u) bridge_finish(in, fresh);
  bridge_c0_ = 0.0f;
  if (fresh > 0u) {
    for (std::size_t u = 0; u < kUnits; ++u) {
      held_ok_[u] = ring_count_[u] >= fresh;
      if (held_ok_[u]) mean_of_last(u, fresh, held_[u].data());
      slope_[u].fill(0.0f);
    }
    bridge_c0_ = 0.5f * static_cast<float>(fresh + 1u);
  } else {
    fit_held_lines();
  }
  bridge_phase_ = Bridge::kIdle;
  if (s_.correct_bridge && !(s_.extrapolate_max_s > 0.0f)) {
    bridge_phase_ = Bridge::kHeld;
    bridge_k_ = 0;
    bridge_ok_ = held_ok_;
    for (auto& m : bridge_) m.fill(0.0f);
  }
}

void ShockGate::fit_held_lines() {
  // The bridging line: least squares over each unit's last pre_ticks
  // rates, x = tick index relative to the window's middle (so mean and
  // slope are independent), evaluated one tick past the window's end.
  const uint32_t n = s_.pre_ticks;
  const float mid = 0.5f * static_cast<float>(n - 1u);
  float sxx = 0.0f;
  for (uint32_t i = 0; i < n; ++i) sxx += (static_cast<float>(i) - mid) * (static_cast<float>(i) - mid);
  for (std::size_t u = 0; u < kUnits; ++u) {
    held_ok_[u] = ring_count_[u] >= n;
    if (!held_ok_[u]) continue;
    for (std::size_t k = 0; k < 3; ++k) {
      float sum = 0.0f, sxy = 0.0f;
      for (uint32_t i = 0; i < n; ++i) {  // i = 0: the oldest of the window
        const float r = ring_[u][(ring_head_ + kMaxPre - n + i) % kMaxPre][k];
        sum += r;
        sxy += (static_cast<float>(i) - mid) * r;
      }
      slope_[u][k] = sxy / sxx;
      held_[u][k] = sum / static_cast<float>(n) + slope_[u][k] * (static_cast<float>(n) - mid);
    }
  }
}

void ShockGate::hold_rates(ImuInput* const in[kUnits]) {
  bool bridged = false;
  for (std::size_t u = 0; u < kUnits; ++u) {
    ImuInput& x = *in[u];
    if (!x.valid) continue;
    if (!held_ok_[u]) {
      out_.flags |= kShockGateNoHistory;
      continue;
    }
    const float steps = static_cast<float>(std::min(open_ticks_ - 1u, ticks_of(s_.extrapolate_max_s)));
    for (std::size_t k = 0; k < 3; ++k) x.gyro_dps[k] = held_[u][k] + slope_[u][k] * steps;
    bridged = true;
  }
  if (bridged) {
    out_.flags |= kShockGateBridging;
    ++out_.bridged_ticks;
  }
}

void ShockGate::mean_of_last(std::size_t u, uint32_t m, float mean[3]) const {
  for (std::size_t k = 0; k < 3; ++k) {
    float sum = 0.0f;
    for (uint32_t i = 0; i < m; ++i) sum += ring_[u][(ring_head_ + kMaxPre - m + i) % kMaxPre][k];
    mean[k] = sum / static_cast<float>(m);
  }
}

[[gnu::cold]] void ShockGate::bridge_finish(ImuInput* const in[kUnits], uint32_t m) {
  // r1: the mean of the m quiet rates since the gate closed, centred at k1;
  // the turn the held ticks missed is A (r1 - r0) / (k1 + c0).
  const float k1 = static_cast<float>(bridge_k_post_) + 0.5f * static_cast<float>(m - 1u) + bridge_c0_;
  out_.last_correction_deg = 0.0f;
  for (std::size_t u = 0; u < kUnits; ++u) {
    if (!bridge_ok_[u]) continue;
    ImuInput& x = *in[u];
    float dr[3] = {0.0f, 0.0f, 0.0f}, turn[3], t2 = 0.0f;
    const bool ok = x.valid && ring_count_[u] >= m && k1 > 0.0f;
    if (ok) {
      mean_of_last(u, m, dr);
      for (std::size_t k = 0; k < 3; ++k) dr[k] -= held_[u][k];
    }
    const std::array<float, 9>& a = bridge_[u];
    for (std::size_t r = 0; r < 3; ++r) {
      turn[r] = (a[3 * r] * dr[0] + a[3 * r + 1] * dr[1] + a[3 * r + 2] * dr[2]) / k1;
      t2 += turn[r] * turn[r];
    }
    const float mag = std::sqrt(t2);
    if (!ok || !(mag <= s_.max_correction_deg)) {
      ++out_.corrections_dropped;
      out_.flags |= kShockGateCorrectionDropped;
      continue;
    }
    for (std::size_t r = 0; r < 3; ++r) x.turn_deg[r] = turn[r];
    ++out_.corrections;
    out_.last_correction_deg = std::max(out_.last_correction_deg, mag);
    out_.flags |= kShockGateCorrected;
  }
  bridge_phase_ = Bridge::kIdle;
}

void ShockGate::bridge_step(ImuInput* const in[kUnits]) {
  if (bridge_phase_ == Bridge::kIdle) return;
  if (bridge_phase_ == Bridge::kPost && ++bridge_post_ == s_.pre_ticks) {
    bridge_finish(in, s_.pre_ticks);  // consumers add it before this tick's rate
    return;
  }
  // Carry A into this tick's body axes (a vector fixed in space, seen from
  // axes turned by theta: v - theta x v, column by column), then add this
  // held tick's weight (k + c0) dt: the rate it missed is (r1 - r0) (k + c0) / (k1 + c0).
  const bool held = open_ && !expired_;
  const float w = (static_cast<float>(bridge_k_) + bridge_c0_) * s_.dt_s;
  for (std::size_t u = 0; u < kUnits; ++u) {
    if (!bridge_ok_[u]) continue;
    const ImuInput& x = *in[u];
    if (!x.valid || !plausible_rate(x.gyro_dps)) {
      bridge_ok_[u] = false;
      ++out_.corrections_dropped;
      out_.flags |= kShockGateCorrectionDropped;
      continue;
    }
    const float th[3] = {kRadPerDeg_f * s_.dt_s * x.gyro_dps[0], kRadPerDeg_f * s_.dt_s * x.gyro_dps[1],
                         kRadPerDeg_f * s_.dt_s * x.gyro_dps[2]};
    std::array<float, 9>& a = bridge_[u];
    for (std::size_t c = 0; c < 3; ++c) {
      const float v0 = a[c], v1 = a[3 + c], v2 = a[6 + c];
      a[c] = v0 - (th[1] * v2 - th[2] * v1);
      a[3 + c] = v1 - (th[2] * v0 - th[0] * v2);
      a[6 + c] = v2 - (th[0] * v1 - th[1] * v0);
    }
    if (held) {
      a[0] += w;
      a[4] += w;
      a[8] += w;
    }
  }
  ++bridge_k_;
}

}  // namespace fusion
