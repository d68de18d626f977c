#include "probe_sim/profile.hpp"

#include <algorithm>

namespace probe::sim {

AxisState blend_eval(Blend b, double tau) {
  if (tau <= 0.0) return {0.0, 0.0, 0.0};
  if (tau >= 1.0) return {1.0, 0.0, 0.0};
  const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau;
  if (b == Blend::kQuintic) {
    const double t5 = t4 * tau;
    return {10.0 * t3 - 15.0 * t4 + 6.0 * t5, 30.0 * t2 - 60.0 * t3 + 30.0 * t4,
            60.0 * tau - 180.0 * t2 + 120.0 * t3};
  }
  const double t5 = t4 * tau, t6 = t5 * tau, t7 = t6 * tau;
  return {35.0 * t4 - 84.0 * t5 + 70.0 * t6 - 20.0 * t7,
          140.0 * t3 - 420.0 * t4 + 420.0 * t5 - 140.0 * t6,
          420.0 * t2 - 1680.0 * t3 + 2100.0 * t4 - 840.0 * t5};
}

MotionAxis::MotionAxis(double initial, std::vector<AxisSegment> segments)
    : initial_(initial), segs_(std::move(segments)) {
  std::sort(segs_.begin(), segs_.end(),
            [](const AxisSegment& a, const AxisSegment& b) { return a.t0_s < b.t0_s; });
  double v = initial_;
  for (const auto& s : segs_) {
    start_.push_back(v);
    v = s.to;
  }
}

AxisState MotionAxis::eval(double t_s) const {
  double hold = initial_;
  for (size_t i = 0; i < segs_.size(); ++i) {
    const AxisSegment& s = segs_[i];
    if (t_s < s.t0_s) return {hold, 0.0, 0.0};
    if (t_s < s.t1_s) {
      const double T = s.t1_s - s.t0_s;
      const double delta = s.to - start_[i];
      const AxisState b = blend_eval(s.blend, (t_s - s.t0_s) / T);
      return {start_[i] + delta * b.pos, delta * b.vel / T, delta * b.acc / (T * T)};
    }
    hold = s.to;
  }
  return {hold, 0.0, 0.0};
}

}  // namespace probe::sim
