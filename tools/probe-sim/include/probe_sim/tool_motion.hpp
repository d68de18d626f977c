#pragma once
// General rigid-body motion of the tool (DESIGN.md §4 "Tool attitude"): a
// probe that rolls about its axis (a rotating drill string), is turned and
// moved freely in 3-D, with both IMUs on one rigid body.
//
// Attitude. Three angles, each a ToolAxis of time: the inclination I (x_s
// from Up, as in files: 0 = x_s up, 90 deg horizontal), the azimuth A
// (heading of x_s) and the toolface T (turn about x_s). The sensor axes are
// the rig's axes of DESIGN.md §4 for theta_y = I, theta_z = A, turned about
// x_s by T (the hand-tumble roll of kinematics.hpp):
//   x_s = (sI cA, sI sA, -cI),  y0 = (sA, -cA, 0),  z0 = (-cI cA, -cI sA, -sI)
//   y_s = cT y0 + sT z0,        z_s = -sT y0 + cT z0.
// For 0 < I < 180 deg, z0 is the high side h (the part of Up perpendicular to
// x_s, normalised) and x_s x h = -y0, so z_s = cT h + sT (x_s x h): T is the
// gravity toolface atan2(x_s . (h x z_s), h . z_s) of DESIGN.md §4 exactly.
// The rig is the special case T = 0. Near vertical the angles are a valid
// (if degenerate) parametrisation; truth angles are always computed from the
// attitude matrix, never read back from I, A, T.
//
// Body rate (sensor axes, exact): with w0 = (-A' cI, I', -A' sI), the rig's rate,
//   w_s = (w0x + T', cT w0y + sT w0z, -sT w0y + cT w0z),
// and its derivative alpha_s = dw_s/dt by the chain rule (tool_motion.cpp).
//
// Position. The reference point (the centre of rotation) moves by NED
// channels and by channels along the sensor axes of t = 0 (x0, y0, z0: along
// and across the hole of a drilling run whatever the drawn attitude). IMU i
// sits at a constant lever arm r_i (sensor axes) from it:
//   p_i = p + C r_i,  v_i = v + C (w x r_i),  a_i = a + C (alpha x r_i + w x (w x r_i))
// with C = R^T the sensor -> NED rotation (BodyState::unit_acc_mps2).
//
// ToolAxis. One channel's value is a sequence of base segments (hold between
// them) plus additive oscillations:
//  * move: from the value at t0 to `to` with the quintic or septic blend of
//    profile.hpp; `wrap` moves an angle the short way to the value equal to
//    `to` modulo 360 (a toolface set point after a rotation);
//  * rate: the channel turns (or travels) at `rate` per second; the rate rises
//    from 0 over ramp_s with the quintic blend, holds and falls back to 0 by
//    t1; `stick_slip` a multiplies it by (1 + a sin(2 pi f (t - t0) + phase)),
//    so a = 0.9 swings the rate between 0.1x and 1.9x the mean. The rate and
//    its derivative are analytic; the angle is their integral, by 5-point
//    Gauss-Legendre on a grid of <= 10 ms cells anchored at the ramp ends
//    (the integrand is smooth inside each piece: error < 1e-12 of a turn);
//  * oscillation: W(t) amp sin(2 pi f (t - t0) + phase) with W a window that
//    rises over ramp_s (septic: the jerk stays continuous), holds and falls to
//    0 by t1: zero outside [t0, t1], analytic value, rate and acceleration
//    (vibration, sweeps, shaking).
#include <array>
#include <vector>

#include "probe_sim/kinematics.hpp"
#include "probe_sim/profile.hpp"
#include "probe_sim/vec3.hpp"

namespace probe::sim {

enum class ToolSegmentKind { kMove, kRate };

struct ToolSegment {
  ToolSegmentKind kind = ToolSegmentKind::kMove;
  double t0_s = 0.0, t1_s = 0.0;
  // move
  double to = 0.0;
  bool wrap = false;
  Blend blend = Blend::kQuintic;
  // rate
  double rate = 0.0;       ///< per second (deg/s, m/s)
  double ramp_s = 0.0;     ///< > 0, at most half the segment
  double stick_slip = 0.0; ///< fraction of the rate, [0, 1]
  double stick_slip_hz = 0.0;
  double stick_slip_phase_rad = 0.0;
};

struct ToolOscillation {
  double t0_s = 0.0, t1_s = 0.0;
  double ramp_s = 0.0;     ///< window rise and fall, at most half the window
  double freq_hz = 1.0;
  double amplitude = 0.0;  ///< channel units (deg, m)
  double phase_rad = 0.0;
};

/// Rate multiplier of a rate segment at time t: Omega e(t) (1 + a sin(...)),
/// and its derivative (per second^2). Exposed for the tests.
AxisState rate_profile(const ToolSegment& s, double t_s);
/// Value, rate and acceleration of one oscillation at t.
AxisState oscillation_eval(const ToolOscillation& o, double t_s);

class ToolAxis {
 public:
  ToolAxis() = default;
  /// Segments must be disjoint (sorted here); oscillations may overlap anything.
  ToolAxis(double initial, std::vector<ToolSegment> segments, std::vector<ToolOscillation> oscillations);
  AxisState eval(double t_s) const;
  double initial() const { return initial_; }
  /// Value of the base motion (no oscillation) at the end of segment i.
  double end_value(size_t i) const { return end_[i]; }
  const std::vector<ToolSegment>& segments() const { return segs_; }

 private:
  struct Grid {  // a rate segment's integral at cell boundaries, per piece
    std::array<double, 4> piece_t{};   // t0, t0 + ramp, t1 - ramp, t1
    std::array<double, 3> cell_s{};    // cell length per piece
    std::array<std::vector<double>, 3> cum;  // integral from t0 to each cell start
  };
  AxisState base_eval(double t_s) const;
  double rate_integral(size_t i, double t_s) const;
  double initial_ = 0.0;
  std::vector<ToolSegment> segs_;
  std::vector<double> start_, end_;
  std::vector<Grid> grid_;
  std::vector<ToolOscillation> osc_;
};

/// Sensor axes (rows, NED) for inclination, azimuth and toolface in radians.
Mat3 tool_axes(double incl_rad, double azi_rad, double toolface_rad);

/// Body rate and angular acceleration in sensor axes (rad/s, rad/s^2, no
/// Earth rate) for the three angles' values and derivatives in radians.
void tool_body_rate(const AxisState& incl, const AxisState& azi, const AxisState& toolface, Vec3& omega,
                    Vec3& alpha);

/// Truth angles of an attitude (rows x_s, y_s, z_s in NED), DESIGN.md §4/§5
/// tool file: inclination = angle of x_s from Up in [0, 180]; azimuth =
/// atan2(x_E, x_N) in [0, 360); gravity toolface = atan2(x_s . (h x z_s),
/// h . z_s) in [0, 360), h the high side. With x_s exactly vertical (no high
/// side, no heading) azimuth and toolface are 0.
struct ToolAnglesDeg {
  double inclination = 0.0, azimuth = 0.0, toolface = 0.0;
};
ToolAnglesDeg tool_angles_deg(const Mat3& R);

/// Channels of the reference point's translation.
enum ToolPosAxis { kNorth = 0, kEast = 1, kDown = 2, kX0 = 3, kY0 = 4, kZ0 = 5 };

struct ToolMotion {
  ToolAxis inclination_deg, azimuth_deg, toolface_deg;
  /// north, east, down, then along x_s, y_s, z_s of t = 0; metres.
  std::array<ToolAxis, 6> position_m;
  std::array<Vec3, 2> lever_s_m{Vec3{-0.3, 0.0, 0.0}, Vec3{0.3, 0.0, 0.0}};  ///< IMU A, IMU B
};

class ToolTrajectory final : public Trajectory {
 public:
  explicit ToolTrajectory(ToolMotion motion);
  BodyState eval(double t_s) const override;
  /// Sensor axes at t = 0 (the frame of the x0, y0, z0 channels).
  const Mat3& initial_axes() const { return R0_; }

 private:
  ToolMotion m_;
  Mat3 R0_;
};

}  // namespace probe::sim
