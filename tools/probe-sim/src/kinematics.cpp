#include "probe_sim/kinematics.hpp"

#include <cmath>

namespace probe::sim {

Mat3 sensor_axes(double ty, double tz) {
  const double sy = std::sin(ty), cy = std::cos(ty), sz = std::sin(tz), cz = std::cos(tz);
  const Vec3 x{sy * cz, sy * sz, -cy};
  const Vec3 z{-cy * cz, -cy * sz, -sy};
  const Vec3 y = cross(z, x);  // = (sin tz, -cos tz, 0)
  return Mat3{{x, y, z}};
}

void fill_attitude(const Angles& a, BodyState& s) {
  const double sy = std::sin(a.ty), cy = std::cos(a.ty), sz = std::sin(a.tz), cz = std::cos(a.tz);
  s.ang = a;
  s.R = sensor_axes(a.ty, a.tz);
  s.u = {sy * cz, sy * sz, -cy};
  // Partial derivatives of u.
  const Vec3 u_y{cy * cz, cy * sz, sy};       // du/dty (= y_s x u)
  const Vec3 u_z{-sy * sz, sy * cz, 0.0};     // du/dtz
  const Vec3 u_yy = -s.u;                     // d2u/dty2
  const Vec3 u_yz{-cy * sz, cy * cz, 0.0};    // d2u/dty dtz
  const Vec3 u_zz{-sy * cz, -sy * sz, 0.0};   // d2u/dtz2
  s.du = a.dty * u_y + a.dtz * u_z;
  s.ddu = (a.dty * a.dty) * u_yy + (2.0 * a.dty * a.dtz) * u_yz + (a.dtz * a.dtz) * u_zz +
          a.ddty * u_y + a.ddtz * u_z;
  if (a.roll != 0.0) {  // hand tumble: turn y_s, z_s about x_s (header)
    const double cr = std::cos(a.roll), sr = std::sin(a.roll);
    const Vec3 y = s.R.row[1], z = s.R.row[2];
    s.R.row[1] = cr * y + sr * z;
    s.R.row[2] = -sr * y + cr * z;
  }
}

Vec3 body_rate_radps(const Angles& a) {
  // w_ned = tz' * (0,0,1) + ty' * y_s; projected on x_s, y_s, z_s (DESIGN §4).
  const Vec3 w{-a.dtz * std::cos(a.ty), a.dty, -a.dtz * std::sin(a.ty)};
  if (a.roll == 0.0 && a.droll == 0.0) return w;
  // Hand tumble: the rolled axes see w turned by -phi about x_s, plus phi' on x_s.
  const double cr = std::cos(a.roll), sr = std::sin(a.roll);
  return {w.x + a.droll, cr * w.y + sr * w.z, -sr * w.y + cr * w.z};
}

RigTrajectory::RigTrajectory(MotionAxis incl_deg, MotionAxis azi_deg, MotionAxis stage_m,
                             Vec3 stage_dir_ned, double rho_a_m, double rho_b_m, MotionAxis roll_deg)
    : incl_deg_(std::move(incl_deg)),
      azi_deg_(std::move(azi_deg)),
      stage_m_(std::move(stage_m)),
      roll_deg_(std::move(roll_deg)),
      stage_dir_(normalized(stage_dir_ned)),
      rho_{rho_a_m, rho_b_m} {}

BodyState RigTrajectory::eval(double t_s) const {
  const AxisState i = incl_deg_.eval(t_s), z = azi_deg_.eval(t_s), st = stage_m_.eval(t_s);
  Angles a;
  a.ty = i.pos * kRadPerDeg;
  a.dty = i.vel * kRadPerDeg;
  a.ddty = i.acc * kRadPerDeg;
  a.tz = z.pos * kRadPerDeg;
  a.dtz = z.vel * kRadPerDeg;
  a.ddtz = z.acc * kRadPerDeg;
  const AxisState r = roll_deg_.eval(t_s);
  a.roll = r.pos * kRadPerDeg;
  a.droll = r.vel * kRadPerDeg;
  BodyState s;
  s.t_s = t_s;
  fill_attitude(a, s);
  s.ref_pos_m = st.pos * stage_dir_;
  s.ref_vel_mps = st.vel * stage_dir_;
  s.ref_acc_mps2 = st.acc * stage_dir_;
  s.rho_m = rho_;
  return s;
}

double CartPath::heading_rad(double s, double* d1, double* d2) const {
  const double k = kPi / length_m;
  const double turn = turn_deg * kRadPerDeg;
  if (d1) *d1 = 0.5 * turn * k * std::sin(k * s);
  if (d2) *d2 = 0.5 * turn * k * k * std::cos(k * s);
  return heading0_deg * kRadPerDeg + 0.5 * turn * (1.0 - std::cos(k * s));
}

double CartPath::grade_rad(double s, double* d1, double* d2) const {
  const double k = 2.0 * kPi / grade_wavelength_m;
  const double amp = grade_amp_deg * kRadPerDeg;
  if (d1) *d1 = amp * k * std::cos(k * s);
  if (d2) *d2 = -amp * k * k * std::sin(k * s);
  return grade0_deg * kRadPerDeg + amp * std::sin(k * s);
}

namespace {
// Unit tangent of the path at arc length s: the arm direction u.
Vec3 tangent(const CartPath& p, double s) {
  const double ty = 0.5 * kPi - p.grade_rad(s);
  const double tz = p.heading_rad(s);
  return {std::sin(ty) * std::cos(tz), std::sin(ty) * std::sin(tz), -std::cos(ty)};
}
// Integral of the tangent over [a, b]: 5-point Gauss-Legendre (the integrand is
// a smooth trigonometric function; on <= 5 cm the error is below 1e-15 m).
Vec3 integrate_tangent(const CartPath& p, double a, double b) {
  static constexpr double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                                  0.9061798459386640};
  static constexpr double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                                  0.2369268850561891, 0.2369268850561891};
  const double h = 0.5 * (b - a), m = 0.5 * (a + b);
  Vec3 sum;
  for (int i = 0; i < 5; ++i) sum += w[i] * tangent(p, m + h * x[i]);
  return h * sum;
}
}  // namespace

CartTrajectory::CartTrajectory(CartPath path, MotionAxis arc_m, double separation_m)
    : path_(path), arc_m_(std::move(arc_m)), sep_m_(separation_m) {
  double smax = std::max(arc_m_.final_value(), arc_m_.initial());
  for (const auto& seg : arc_m_.segments()) smax = std::max(smax, seg.to);
  const size_t n = static_cast<size_t>(std::ceil((smax + 1.0) / grid_m_)) + 2;
  grid_pos_.resize(n);
  grid_pos_[0] = {};
  for (size_t k = 1; k < n; ++k) {
    grid_pos_[k] = grid_pos_[k - 1] + integrate_tangent(path_, static_cast<double>(k - 1) * grid_m_,
                                                         static_cast<double>(k) * grid_m_);
  }
}

Vec3 CartTrajectory::path_pos_m(double s) const {
  if (s <= 0.0) return s == 0.0 ? Vec3{} : integrate_tangent(path_, 0.0, s);  // s < 0: backwards
  size_t k = static_cast<size_t>(s / grid_m_);
  if (k >= grid_pos_.size()) k = grid_pos_.size() - 1;
  return grid_pos_[k] + integrate_tangent(path_, static_cast<double>(k) * grid_m_, s);
}

Angles CartTrajectory::angles_at(double s, double ds, double dds) const {
  double h1, h2, g1, g2;
  const double h = path_.heading_rad(s, &h1, &h2);
  const double g = path_.grade_rad(s, &g1, &g2);
  Angles a;
  a.ty = 0.5 * kPi - g;  // uphill grade tilts the forward axis up
  a.dty = -g1 * ds;
  a.ddty = -(g2 * ds * ds + g1 * dds);
  a.tz = h;
  a.dtz = h1 * ds;
  a.ddtz = h2 * ds * ds + h1 * dds;
  return a;
}

BodyState CartTrajectory::eval(double t_s) const {
  const AxisState arc = arc_m_.eval(t_s);
  BodyState s;
  s.t_s = t_s;
  fill_attitude(angles_at(arc.pos, arc.vel, arc.acc), s);
  // IMU A rides on the path: p = p(s), v = u s', a = du/dt s' + u s''.
  s.ref_pos_m = path_pos_m(arc.pos);
  s.ref_vel_mps = arc.vel * s.u;
  s.ref_acc_mps2 = arc.vel * s.du + arc.acc * s.u;
  s.rho_m = {0.0, sep_m_};
  return s;
}

}  // namespace probe::sim
