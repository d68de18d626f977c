// General rigid-body motion of the tool (tool_motion.hpp).
#include "probe_sim/tool_motion.hpp"

#include <algorithm>
#include <cmath>

namespace probe::sim {

namespace {

constexpr double kGlX[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                            0.9061798459386640};
constexpr double kGlW[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                            0.2369268850561891, 0.2369268850561891};

/// Window that rises over ramp after t0 and falls before t1 with the blend:
/// value, first and second derivative.
AxisState window(Blend blend, double t0, double t1, double ramp, double t) {
  if (ramp > 0.0 && t < t0 + ramp) {
    const AxisState b = blend_eval(blend, (t - t0) / ramp);
    return {b.pos, b.vel / ramp, b.acc / (ramp * ramp)};
  }
  if (ramp > 0.0 && t > t1 - ramp) {
    const AxisState b = blend_eval(blend, (t - (t1 - ramp)) / ramp);
    return {1.0 - b.pos, -b.vel / ramp, -b.acc / (ramp * ramp)};
  }
  return {1.0, 0.0, 0.0};
}

}  // namespace

AxisState rate_profile(const ToolSegment& s, double t) {
  if (t <= s.t0_s || t >= s.t1_s) return {};
  const AxisState e = window(Blend::kQuintic, s.t0_s, s.t1_s, s.ramp_s, t);
  const double w = 2.0 * kPi * s.stick_slip_hz;
  const double psi = w * (t - s.t0_s) + s.stick_slip_phase_rad;
  const double m = 1.0 + s.stick_slip * std::sin(psi);
  const double dm = s.stick_slip * w * std::cos(psi);
  // pos: the rate itself; vel: its derivative (acc unused).
  return {s.rate * e.pos * m, s.rate * (e.vel * m + e.pos * dm), 0.0};
}

AxisState oscillation_eval(const ToolOscillation& o, double t) {
  if (t <= o.t0_s || t >= o.t1_s) return {};
  // Septic: the jerk (W S)''' stays continuous at the window's ends.
  const AxisState W = window(Blend::kSeptic, o.t0_s, o.t1_s, o.ramp_s, t);
  const double w = 2.0 * kPi * o.freq_hz;
  const double psi = w * (t - o.t0_s) + o.phase_rad;
  const double S = o.amplitude * std::sin(psi);
  const double dS = o.amplitude * w * std::cos(psi);
  const double ddS = -w * w * S;
  return {W.pos * S, W.vel * S + W.pos * dS, W.acc * S + 2.0 * W.vel * dS + W.pos * ddS};
}

ToolAxis::ToolAxis(double initial, std::vector<ToolSegment> segments, std::vector<ToolOscillation> oscillations)
    : initial_(initial), segs_(std::move(segments)), osc_(std::move(oscillations)) {
  std::sort(segs_.begin(), segs_.end(), [](const ToolSegment& a, const ToolSegment& b) { return a.t0_s < b.t0_s; });
  grid_.resize(segs_.size());
  double v = initial_;
  for (size_t i = 0; i < segs_.size(); ++i) {
    const ToolSegment& s = segs_[i];
    start_.push_back(v);
    if (s.kind == ToolSegmentKind::kMove) {
      v = s.wrap ? v + wrap180(s.to - v) : s.to;
    } else {
      Grid& g = grid_[i];
      const double ramp = std::min(s.ramp_s, 0.5 * (s.t1_s - s.t0_s));
      g.piece_t = {s.t0_s, s.t0_s + ramp, s.t1_s - ramp, s.t1_s};
      // Cells of at most 10 ms and 1/20 of a stick-slip period.
      double h_max = 0.01;
      if (s.stick_slip != 0.0 && s.stick_slip_hz > 0.0) h_max = std::min(h_max, 0.05 / s.stick_slip_hz);
      double total = 0.0;
      for (size_t p = 0; p < 3; ++p) {
        const double len = g.piece_t[p + 1] - g.piece_t[p];
        const size_t n = len > 0.0 ? static_cast<size_t>(std::ceil(len / h_max)) : 0;
        g.cell_s[p] = n > 0 ? len / static_cast<double>(n) : 0.0;
        g.cum[p].assign(n + 1, 0.0);
        g.cum[p][0] = total;
        for (size_t k = 0; k < n; ++k) {
          const double a = g.piece_t[p] + static_cast<double>(k) * g.cell_s[p];
          const double b = k + 1 == n ? g.piece_t[p + 1] : a + g.cell_s[p];
          const double hh = 0.5 * (b - a), mm = 0.5 * (a + b);
          double sum = 0.0;
          for (int j = 0; j < 5; ++j) sum += kGlW[j] * rate_profile(s, mm + hh * kGlX[j]).pos;
          total += hh * sum;
          g.cum[p][k + 1] = total;
        }
      }
      v += total;
    }
    end_.push_back(v);
  }
}

double ToolAxis::rate_integral(size_t i, double t) const {
  const ToolSegment& s = segs_[i];
  const Grid& g = grid_[i];
  t = std::clamp(t, s.t0_s, s.t1_s);
  size_t p = 0;
  while (p < 2 && (t >= g.piece_t[p + 1] || g.cum[p].size() < 2)) ++p;
  const size_t n = g.cum[p].size() - 1;
  if (n == 0) return g.cum[p][0];
  size_t k = static_cast<size_t>((t - g.piece_t[p]) / g.cell_s[p]);
  if (k >= n) k = n - 1;
  const double a = g.piece_t[p] + static_cast<double>(k) * g.cell_s[p];
  const double hh = 0.5 * (t - a), mm = 0.5 * (t + a);
  double sum = 0.0;
  for (int j = 0; j < 5; ++j) sum += kGlW[j] * rate_profile(s, mm + hh * kGlX[j]).pos;
  return g.cum[p][k] + hh * sum;
}

AxisState ToolAxis::base_eval(double t) const {
  double hold = initial_;
  for (size_t i = 0; i < segs_.size(); ++i) {
    const ToolSegment& s = segs_[i];
    if (t < s.t0_s) return {hold, 0.0, 0.0};
    if (t < s.t1_s) {
      if (s.kind == ToolSegmentKind::kMove) {
        const double T = s.t1_s - s.t0_s;
        const double delta = end_[i] - start_[i];
        const AxisState b = blend_eval(s.blend, (t - s.t0_s) / T);
        return {start_[i] + delta * b.pos, delta * b.vel / T, delta * b.acc / (T * T)};
      }
      const AxisState r = rate_profile(s, t);
      return {start_[i] + rate_integral(i, t), r.pos, r.vel};
    }
    hold = end_[i];
  }
  return {hold, 0.0, 0.0};
}

AxisState ToolAxis::eval(double t) const {
  AxisState v = base_eval(t);
  for (const ToolOscillation& o : osc_) {
    const AxisState d = oscillation_eval(o, t);
    v.pos += d.pos;
    v.vel += d.vel;
    v.acc += d.acc;
  }
  return v;
}

Mat3 tool_axes(double I, double A, double T) {
  const double sI = std::sin(I), cI = std::cos(I), sA = std::sin(A), cA = std::cos(A);
  const double sT = std::sin(T), cT = std::cos(T);
  const Vec3 x{sI * cA, sI * sA, -cI};
  const Vec3 y0{sA, -cA, 0.0};
  const Vec3 z0{-cI * cA, -cI * sA, -sI};
  return Mat3{{x, cT * y0 + sT * z0, -sT * y0 + cT * z0}};
}

void tool_body_rate(const AxisState& I, const AxisState& A, const AxisState& T, Vec3& omega, Vec3& alpha) {
  const double sI = std::sin(I.pos), cI = std::cos(I.pos), sT = std::sin(T.pos), cT = std::cos(T.pos);
  // The rig's rate (DESIGN.md §4) in the unrolled axes, and its derivative.
  const Vec3 w0{-A.vel * cI, I.vel, -A.vel * sI};
  const Vec3 dw0{-A.acc * cI + A.vel * I.vel * sI, I.acc, -A.acc * sI - A.vel * I.vel * cI};
  // Turned by T about x_s, plus T' about x_s.
  omega = {w0.x + T.vel, cT * w0.y + sT * w0.z, -sT * w0.y + cT * w0.z};
  alpha = {dw0.x + T.acc, cT * dw0.y + sT * dw0.z + T.vel * omega.z, -sT * dw0.y + cT * dw0.z - T.vel * omega.y};
}

ToolAnglesDeg tool_angles_deg(const Mat3& R) {
  const Vec3& x = R.row[0];
  const Vec3& z = R.row[2];
  ToolAnglesDeg a;
  a.inclination = std::atan2(std::hypot(x.x, x.y), -x.z) * kDegPerRad;  // exact near vertical, unlike acos
  const Vec3 up{0.0, 0.0, -1.0};
  const Vec3 h_raw = up - dot(up, x) * x;
  const double n = norm(h_raw);
  if (n < 1e-15) return a;  // x_s vertical: no heading, no high side
  const Vec3 h = (1.0 / n) * h_raw;
  a.azimuth = wrap360(std::atan2(x.y, x.x) * kDegPerRad);
  a.toolface = wrap360(std::atan2(dot(x, cross(h, z)), dot(h, z)) * kDegPerRad);
  return a;
}

ToolTrajectory::ToolTrajectory(ToolMotion motion) : m_(std::move(motion)) {
  R0_ = tool_axes(m_.inclination_deg.eval(0.0).pos * kRadPerDeg, m_.azimuth_deg.eval(0.0).pos * kRadPerDeg,
                  m_.toolface_deg.eval(0.0).pos * kRadPerDeg);
}

BodyState ToolTrajectory::eval(double t) const {
  auto rad = [](AxisState a) {
    return AxisState{a.pos * kRadPerDeg, a.vel * kRadPerDeg, a.acc * kRadPerDeg};
  };
  const AxisState I = rad(m_.inclination_deg.eval(t)), A = rad(m_.azimuth_deg.eval(t)),
                  T = rad(m_.toolface_deg.eval(t));
  BodyState s;
  s.t_s = t;
  s.general = true;
  s.R = tool_axes(I.pos, A.pos, T.pos);
  tool_body_rate(I, A, T, s.omega_s_radps, s.alpha_s_radps2);
  s.lever_s_m = m_.lever_s_m;
  s.rho_m = {m_.lever_s_m[0].x, m_.lever_s_m[1].x};
  s.ang.ty = I.pos;
  s.ang.dty = I.vel;
  s.ang.ddty = I.acc;
  s.ang.tz = A.pos;
  s.ang.dtz = A.vel;
  s.ang.ddtz = A.acc;
  s.ang.roll = T.pos;
  s.ang.droll = T.vel;
  const Vec3 ex{1.0, 0.0, 0.0};
  const Vec3& w = s.omega_s_radps;
  s.u = s.R.row[0];
  s.du = to_ned(s.R, cross(w, ex));
  s.ddu = to_ned(s.R, cross(s.alpha_s_radps2, ex) + cross(w, cross(w, ex)));
  for (size_t c = 0; c < 6; ++c) {
    const AxisState p = m_.position_m[c].eval(t);
    const Vec3 dir = c < 3 ? Vec3{c == 0 ? 1.0 : 0.0, c == 1 ? 1.0 : 0.0, c == 2 ? 1.0 : 0.0} : R0_.row[c - 3];
    s.ref_pos_m += p.pos * dir;
    s.ref_vel_mps += p.vel * dir;
    s.ref_acc_mps2 += p.acc * dir;
  }
  return s;
}

}  // namespace probe::sim
