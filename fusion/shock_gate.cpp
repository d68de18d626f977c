#include "fusion/shock_gate.hpp"

#include <algorithm>
#include <cmath>

#include "fusion/angles.hpp"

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

bool ShockGate::init(const Settings& settings) {
  const Settings def{};
  Settings s = settings;
  bool ok = true;
  auto fix = [&ok](float& v, float d, bool good) {
    if (!good) {
      v = d;
      ok = false;
    }
  };
  fix(s.trip_g, def.trip_g, finite(s.trip_g) && s.trip_g > 0.0f && s.trip_g <= 50.0f);
  fix(s.saturation_g, def.saturation_g, finite(s.saturation_g) && s.saturation_g > 1.0f && s.saturation_g <= 100.0f);
  fix(s.hold_s, def.hold_s, finite(s.hold_s) && s.hold_s >= 0.0f && s.hold_s <= 10.0f);
  fix(s.max_gate_s, def.max_gate_s, finite(s.max_gate_s) && s.max_gate_s > 0.0f && s.max_gate_s <= 60.0f);
  fix(s.dt_s, def.dt_s, finite(s.dt_s) && s.dt_s > 0.0f && s.dt_s <= 1.0f);
  fix(s.extrapolate_max_s, def.extrapolate_max_s,
      finite(s.extrapolate_max_s) && s.extrapolate_max_s >= 0.0f && s.extrapolate_max_s <= 10.0f);
  if (s.pre_ticks < 2 || s.pre_ticks > kMaxPre) {
    s.pre_ticks = def.pre_ticks;
    ok = false;
  }
  s_ = s;
  out_ = ShockGateOutput{};
  ring_count_ = {};
  ring_head_ = 0;
  held_ok_ = {};
  open_ = expired_ = false;
  since_trip_ = open_ticks_ = 0;
  return ok;
}

void ShockGate::update(ImuInput& a, ImuInput& b) {
  out_.flags = 0;
  out_.excess_g = 0.0f;
  if (!s_.enabled) return;
  ImuInput* in[kUnits] = {&a, &b};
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
  const auto ticks_of = [this](float t_s) { return static_cast<uint32_t>(t_s / s_.dt_s + 0.5f); };
  if (tripped) {
    out_.flags |= kShockGateTripped;
    since_trip_ = 0;
    if (!open_) {
      // The bridging line: least squares over each unit's last pre_ticks
      // rates, x = tick index relative to the window's middle (so mean and
      // slope are independent), evaluated one tick past the window's end.
      open_ = true;
      expired_ = false;
      open_ticks_ = 0;
      ++out_.trips;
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
  } else if (open_) {
    ++since_trip_;
    if (since_trip_ >= ticks_of(s_.hold_s)) open_ = expired_ = false;
  }
  if (open_) {
    ++open_ticks_;
    if (open_ticks_ > ticks_of(s_.max_gate_s)) expired_ = true;
  }
  if (open_ && expired_) out_.flags |= kShockGateExpired;

  if (open_ && !expired_) {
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
}

}  // namespace fusion
