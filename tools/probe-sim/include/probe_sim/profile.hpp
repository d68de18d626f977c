#pragma once
// Smooth point-to-point motion profiles of one axis (an encoder angle or the
// linear stage), analytic in value, first and second derivative.
//
// Each segment moves the axis from the value it has at t0 to `to` at t1 with a
// polynomial blend s(tau), tau = (t - t0)/(t1 - t0):
//  * quintic (default): s = 10 tau^3 - 15 tau^4 + 6 tau^5, zero velocity and
//    acceleration at both ends, jerk bounded by 60 |delta| / T^3;
//  * septic: s = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7, also zero jerk at
//    both ends (jerk continuous).
// Between segments the axis holds still. Segments are sorted and disjoint.
#include <vector>

namespace probe::sim {

enum class Blend { kQuintic, kSeptic };

struct AxisSegment {
  double t0_s = 0.0;
  double t1_s = 0.0;
  double to = 0.0;  ///< target value (deg for angles, m for the stage)
  Blend blend = Blend::kQuintic;
};

struct AxisState {
  double pos = 0.0;  ///< value
  double vel = 0.0;  ///< first time derivative, per second
  double acc = 0.0;  ///< second time derivative, per second^2
};

/// Blend s(tau) and its first two derivatives with respect to tau.
AxisState blend_eval(Blend b, double tau);

class MotionAxis {
 public:
  MotionAxis() = default;
  MotionAxis(double initial, std::vector<AxisSegment> segments);
  AxisState eval(double t_s) const;
  double initial() const { return initial_; }
  const std::vector<AxisSegment>& segments() const { return segs_; }
  /// Value at the end of all segments.
  double final_value() const { return segs_.empty() ? initial_ : segs_.back().to; }

 private:
  double initial_ = 0.0;
  std::vector<AxisSegment> segs_;
  std::vector<double> start_;  // value at each segment's t0
};

}  // namespace probe::sim
