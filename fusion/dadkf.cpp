#include "fusion/dadkf.hpp"

#include <bit>
#include <cmath>
#include <cstring>

namespace fusion {

namespace {

constexpr float kMinVar = 1.0e-12f;
constexpr float kMaxVar = 1.0e12f;

bool usable_dt(float dt) { return finite(dt) && dt > 0.0f && dt <= 1.0f; }

float clamp_var(float v) {
  if (!finite(v) || v < kMinVar) return kMinVar;
  return v > kMaxVar ? kMaxVar : v;
}

}  // namespace

namespace dad {

void axis_predict(AxisKf& kf, float aa, float ab, float dt, float var_a, float var_b, float rigid_var) {
  float* x = kf.x;
  auto& P = kf.P;
  const float h = 0.5f * dt * dt;
  x[kAxPa] += x[kAxVa] * dt + aa * h;
  x[kAxVa] += aa * dt;
  x[kAxPb] += x[kAxVb] * dt + ab * h;
  x[kAxVb] += ab * dt;
  x[kAxDp] = x[kAxPa] - x[kAxPb];  // same-tick difference states (header)
  x[kAxDv] = x[kAxVa] - x[kAxVb];
  // F P F^T on the A/B part (F^1 = [1 dt; 0 1] per IMU): position rows +=
  // dt x velocity rows, then the same on the columns.
  constexpr int kAB = kAxDp;
  for (int p : {kAxPa, kAxPb}) {
    for (int c = 0; c < kAB; ++c) P[p][c] += dt * P[p + 1][c];
  }
  for (int p : {kAxPa, kAxPb}) {
#pragma GCC unroll 4
    for (int r = 0; r < kAB; ++r) P[r][p] += dt * P[r][p + 1];
  }
  // The D rows [F^1, -F^1, 0] do not read the old D states.
  for (int k = 0; k < 2; ++k) {
    for (int c = 0; c < kAB; ++c) P[kAxDp + k][c] = P[kAxPa + k][c] - P[kAxPb + k][c];
  }
  for (int k = 0; k < 2; ++k) {
    for (int l = 0; l < 2; ++l) P[kAxDp + k][kAxDp + l] = P[kAxDp + k][kAxPa + l] - P[kAxDp + k][kAxPb + l];
  }
  // Q for one axis (dadkf_ref::process_noise in the tests), on the lower triangle.
  const float g[2] = {h, dt};  // G = [dt^2/2; dt] (eq 5.1.16)
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) {
      const float qa = var_a * g[r] * g[c], qb = var_b * g[r] * g[c];
      if (c <= r) {
        P[kAxPa + r][kAxPa + c] += qa;
        P[kAxPb + r][kAxPb + c] += qb;
        P[kAxDp + r][kAxDp + c] += qa + qb;
      }
      P[kAxDp + c][kAxPa + r] += qa;  // cov(w_A - w_B, w_A) = Q_A
      P[kAxDp + c][kAxPb + r] -= qb;  // cov(w_A - w_B, w_B) = -Q_B
    }
  }
  P[kAxDp][kAxDp] += rigid_var;
  P[kAxDv][kAxDv] += rigid_var / (dt * dt);
  // The mirror, unrolled (fixed trip counts; as a loop it was a quarter of
  // this function's instructions).
#pragma GCC unroll 6
  for (int c = 0; c < kAxisStates; ++c) {
#pragma GCC unroll 6
    for (int r = c + 1; r < kAxisStates; ++r) P[c][r] = P[r][c];
  }
}

bool axis_update(AxisKf& kf, const float z[3], const float r[3]) {
  // Scalar updates in turn (dadkf_ref::update_blocks in the tests): S = P(s,s) + r, k = P(:,s)/S.
  float* x = kf.x;
  auto& P = kf.P;
  bool ok = true;
  for (int i = 0; i < 3; ++i) {
    const int s = kAxisMeasState[i];
    const float S = P[s][s] + r[i];
    if (!(S > 0.0f) || !finite(S)) {
      ok = false;
      break;
    }
    const float inv_s = 1.0f / S;
    const float nu = z[i] - x[s];
    float c[kAxisStates];
    for (int a = 0; a < kAxisStates; ++a) c[a] = P[a][s];  // P is symmetric on entry to each step
    for (int a = 0; a < kAxisStates; ++a) x[a] += c[a] * inv_s * nu;
    // Fixed trip counts, unrolled: as loops they would be 15 % of a host
    // replay's instructions. (The M4 image builds this file -O2, where the
    // unrolled form costs no flash over the loops: fusion/CMakeLists.txt.)
    #pragma GCC unroll 6
    for (int b = 0; b < kAxisStates; ++b) {
      const float kb = c[b] * inv_s;
      #pragma GCC unroll 6
      for (int a = b; a < kAxisStates; ++a) {
        P[a][b] -= c[a] * kb;
        P[b][a] = P[a][b];
      }
    }
  }
  return ok;
}

void axis_rederive_dv(AxisKf& kf, float ev_var) {
  auto& P = kf.P;
  for (int c = 0; c < kAxisStates; ++c) {
    if (c == kAxDv) continue;
    const float v = P[kAxVa][c] - P[kAxVb][c];
    P[kAxDv][c] = v;
    P[c][kAxDv] = v;
  }
  P[kAxDv][kAxDv] = (P[kAxVa][kAxVa] - 2.0f * P[kAxVa][kAxVb] + P[kAxVb][kAxVb]) + ev_var;
  kf.x[kAxDv] = kf.x[kAxVa] - kf.x[kAxVb];
}

AxisKf axis_of(const DadKf::StateVec& x, const DadKf::StateMat& P, int j) {
  AxisKf a;
  for (int k = 0; k < dad::kAxisStates; ++k) {
    a.x[k] = x(dad::full_index(j, k));
    for (int l = 0; l < dad::kAxisStates; ++l) a.P[k][l] = P(dad::full_index(j, k), dad::full_index(j, l));
  }
  return a;
}

void put_axes(const AxisKf (&axes)[kAxes], DadKf::StateVec& x, DadKf::StateMat& P) {
  P.setZero();
  for (int j = 0; j < dad::kAxes; ++j) {
    for (int k = 0; k < dad::kAxisStates; ++k) {
      x(dad::full_index(j, k)) = axes[j].x[k];
      for (int l = 0; l < dad::kAxisStates; ++l) P(dad::full_index(j, k), dad::full_index(j, l)) = axes[j].P[k][l];
    }
  }
}

}  // namespace dad

DadKf::StateVec DadKf::x() const {
  StateVec x;
  StateMat P;
  dad::put_axes(axis_, x, P);
  return x;
}

DadKf::StateMat DadKf::P() const {
  StateVec x;
  StateMat P;
  dad::put_axes(axis_, x, P);
  return P;
}

void DadKf::reset_axes() {
  for (auto& a : axis_) a = dad::AxisKf{};
  for (auto& a : axis_) {
    for (int k = 0; k < dad::kAxisStates; ++k) a.P[k][k] = 1.0f;
  }
}

bool DadKf::axes_finite() const {
  // Branch-free over P: a float is Inf or NaN exactly when its exponent
  // field is all ones, and only then does adding one to that field carry
  // into bit 31; OR-ing the sums over all entries keeps any such carry (the
  // branch per entry would be 3 % of a host replay). Integer operations, so it
  // holds under -ffinite-math-only too. A state beyond 1e7 m (or NaN: the
  // comparison fails) is also refused.
  uint32_t carry = 0;
  for (const auto& a : axis_) {
    for (int k = 0; k < dad::kAxisStates; ++k) {
      if (!(std::fabs(a.x[k]) <= 1.0e7f)) return false;
    }
    uint32_t bits[dad::kAxisStates * dad::kAxisStates];
    std::memcpy(bits, a.P, sizeof bits);
    static_assert(sizeof bits == sizeof a.P, "P is one block of floats");
    for (uint32_t b : bits) carry |= (b & 0x7F800000u) + 0x00800000u;
  }
  return (carry & 0x80000000u) == 0;
}

[[gnu::cold]] DadKf::Status DadKf::init(const Settings& settings) {
  const Settings def;
  s_ = settings;
  bool adjusted = false;
  // The float settings and their ranges: one check for all of them, so a new
  // setting is one row here.
  struct FloatRange {
    float Settings::* field;
    float lo;
    float hi;
  };
  static constexpr FloatRange kFloatRanges[] = {
      {&Settings::dt_s, 1.0e-5f, 1.0f},
      {&Settings::accel_sigma_mps2, 1.0e-5f, 1.0e3f},
      {&Settings::angle_sigma_deg, 1.0e-4f, 90.0f},
      {&Settings::rigid_sigma_m, 1.0e-7f, 1.0f},
      {&Settings::q_gain, 0.0f, 1.0e6f},
      {&Settings::ref_noise_m, 0.0f, 1.0f},
      {&Settings::r_gain, 0.0f, 1.0e6f},
      {&Settings::shock_threshold_m, 0.0f, 1.0e3f},
      {&Settings::max_accel_g, 0.1f, 1.0e3f},
      {&Settings::min_arc_rad, 0.0f, 1.0f},
      {&Settings::md_min_info_rad2, 0.0f, 1.0e6f},
      {&Settings::md_gate_fraction, 0.0f, 100.0f},
      {&Settings::acc_gate_fraction, 0.0f, 100.0f},
      {&Settings::acc_rate_consistency, 0.0f, 100.0f},
      {&Settings::acc_dual_min_info, 0.0f, 1.0e9f},
      {&Settings::acc_shock_g, 0.0f, 100.0f},
      {&Settings::acc_shock_holdoff_s, 0.0f, 1.0e4f},
      {&Settings::md_memory_rad2, 0.0f, 1.0e6f},
      {&Settings::acc_memory, 0.0f, 1.0e6f},
      {&Settings::acc_min_info, 0.0f, 1.0e6f},
      {&Settings::acc_min_rate_dps, 0.0f, 1.0e4f},
      {&Settings::rho_max_m, 1.0e-3f, 1.0e5f},
  };
  for (const FloatRange& r : kFloatRanges) {
    float& v = s_.*r.field;
    if (!finite(v) || v < r.lo || v > r.hi) {
      v = def.*r.field;
      adjusted = true;
    }
  }
  if (!geometry_valid(s_.geometry)) {
    s_.geometry = def.geometry;
    adjusted = true;
  }
  quiet_s_ = 1.0e9f;
  if (s_.md_window_ticks < 1 || s_.md_window_ticks > 100000) {
    s_.md_window_ticks = def.md_window_ticks;
    adjusted = true;
  }
  if (s_.mode != Mode::kMeasuredDepth && s_.mode != Mode::kAccelerometers) {
    s_.mode = def.mode;
    adjusted = true;
  }
  if (s_.acc_radius != AccRadius::kDualAcc && s_.acc_radius != AccRadius::kSingleAccA &&
      s_.acc_radius != AccRadius::kSingleAccEach) {
    s_.acc_radius = def.acc_radius;
    adjusted = true;
  }
  out_ = DadKfOutput{};
  reset_axes();
  started_ = false;
  have_md_ref_ = false;
  md_ref_age_ = 0;
  resets_ = 0;
  RadiusEstimator::Settings ra;
  ra.prior_m = s_.geometry.rho_a_m;
  ra.rho_max_m = s_.rho_max_m;
  RadiusEstimator::Settings rb = ra;
  rb.prior_m = s_.geometry.rho_b_m;
  if (s_.mode == Mode::kMeasuredDepth) {
    ra.memory = s_.md_memory_rad2;
    ra.min_info = s_.md_min_info_rad2;
    ra.gate_fraction = s_.md_gate_fraction;
    ra.gate_after_info = 2.0f * s_.md_min_info_rad2;
  } else {
    ra.memory = rb.memory = s_.acc_memory;
    ra.min_info = rb.min_info = s_.acc_min_info;
    ra.gate_fraction = rb.gate_fraction = s_.acc_gate_fraction;
    ra.gate_after_info = rb.gate_after_info = 2.0f * s_.acc_min_info;
  }
  rho_a_est_.init(ra);
  rho_b_est_.init(rb);
  // DualAccRadius never forgets; RadiusEstimator does with memory > 0.
  const bool dual = s_.mode == Mode::kAccelerometers && s_.acc_radius == AccRadius::kDualAcc;
  constant_radius_ = dual || ra.memory == 0.0f;
  dual_.init(s_.geometry.rho_a_m, s_.geometry.d_m(), s_.acc_dual_min_info, s_.rho_max_m);
  return adjusted ? Status::kSettingsAdjusted : Status::kOk;
}

void DadKf::start(const DadKfInput& in) {
  const Vec3f u = arm_direction(in.inclination_deg, in.azimuth_deg);
  const Vec3f pa = s_.geometry.rho_a_m * u, pb = s_.geometry.rho_b_m * u;  // eq 5.1.13 x_c
  polar_a_.reset(pa);
  polar_b_.reset(pb);
  xc_a_ = pa;
  xc_b_ = pb;
  u0_ = u;
  const float pav[3] = {pa.x, pa.y, pa.z}, pbv[3] = {pb.x, pb.y, pb.z};
  // P0: A and B independent, the differences consistent with them; no
  // cross-axis terms (what makes the per-axis form exact).
  const float sig = deg_to_rad(s_.angle_sigma_deg);
  const float vpa = clamp_var(s_.geometry.rho_a_m * s_.geometry.rho_a_m * sig * sig + 1.0e-6f);
  const float vpb = clamp_var(s_.geometry.rho_b_m * s_.geometry.rho_b_m * sig * sig + 1.0e-6f);
  const float vv = 1.0e-4f;  // (1 cm/s)^2: at rest
  const float rig = s_.rigid_sigma_m * s_.rigid_sigma_m;
  for (int j = 0; j < dad::kAxes; ++j) {
    dad::AxisKf& ax = axis_[j];
    ax = dad::AxisKf{};
    ax.x[dad::kAxPa] = pav[j];
    ax.x[dad::kAxPb] = pbv[j];
    ax.x[dad::kAxDp] = pav[j] - pbv[j];
    const float v[2][2] = {{vpa, vpb}, {vv, vv}};
    for (int k = 0; k < 2; ++k) {  // k = 0 position, 1 velocity
      const int a = dad::kAxPa + k, b = dad::kAxPb + k, d = dad::kAxDp + k;
      ax.P[a][a] = v[k][0];
      ax.P[b][b] = v[k][1];
      ax.P[a][d] = ax.P[d][a] = v[k][0];
      ax.P[b][d] = ax.P[d][b] = -v[k][1];
      ax.P[d][d] = v[k][0] + v[k][1] + rig;
    }
  }
  prev_inc_deg_ = in.inclination_deg;
  prev_azi_deg_ = wrap360_deg(in.azimuth_deg);
  u_prev_ = u;
  have_md_ref_ = false;
  if (in.md_valid && std::isfinite(in.md_m) && std::fabs(in.md_m) < 1.0e6) {
    md_ref_m_ = in.md_m;
    u_md_ref_ = u;
    md_ref_age_ = 0;
    have_md_ref_ = true;
  }
  started_ = true;
  const bool dual = s_.mode == Mode::kAccelerometers && s_.acc_radius == AccRadius::kDualAcc;
  if (!(dual ? dual_.estimated() : rho_a_est_.estimated())) out_.flags |= kDadRadiusPrior;
}

void DadKf::update_radius(const DadKfInput& in, const Vec3f& fa, const Vec3f& fb, bool ok_a, bool ok_b,
                          const Vec3f& u) {
  if (s_.mode == Mode::kMeasuredDepth) {
    // Eq 5.1.7 over windows: dS = md difference, arc = chord angle swept.
    ++md_ref_age_;
    const bool md_ok = in.md_valid && std::isfinite(in.md_m) && std::fabs(in.md_m) < 1.0e6;
    if (!md_ok) {
      out_.flags |= kDadNoDepth;
      return;
    }
    if (!have_md_ref_) {
      md_ref_m_ = in.md_m;
      u_md_ref_ = u;
      md_ref_age_ = 0;
      have_md_ref_ = true;
      return;
    }
    if (md_ref_age_ < s_.md_window_ticks) return;
    const float ds = static_cast<float>(in.md_m - md_ref_m_);
    const float arc = chord_angle_rad(u_md_ref_, u);
    if (std::fabs(ds) < 1.0e3f && arc >= s_.min_arc_rad) {
      rho_a_est_.add(std::fabs(ds), arc);  // LS form of rho = dS / arc
    }
    md_ref_m_ = in.md_m;
    u_md_ref_ = u;
    md_ref_age_ = 0;
    return;
  }
  // Accelerometers (eq 5.1.8 / 5.1.9), only while the arm turns fast enough
  // for the centripetal term to be seen.
  // A hit rings at tens of g and for a while after; the rig's rotation adds
  // a few hundredths of a g. Ticks within acc_shock_holdoff_s of a tick with
  // | |f| - 1 g | > acc_shock_g on either unit are not used.
  const bool hit = (ok_a && std::fabs(norm(fa) - 1.0f) > s_.acc_shock_g) ||
                   (ok_b && std::fabs(norm(fb) - 1.0f) > s_.acc_shock_g);
  if (hit) quiet_s_ = 0.0f;
  const float dt = usable_dt(in.dt_s) ? in.dt_s : s_.dt_s;
  if (quiet_s_ < s_.acc_shock_holdoff_s) {
    quiet_s_ += dt;
    return;
  }
  const float w2 = perpendicular_rate2_radps2(in.inclination_deg, in.azimuth_rate_dps, in.inclination_rate_dps);
  const float w_min = deg_to_rad(s_.acc_min_rate_dps);
  if (!(w2 >= w_min * w_min) || !ok_a) return;
  const float ax_a = along_arm_accel_mps2(fa.x, in.inclination_deg);
  switch (s_.acc_radius) {
    case AccRadius::kDualAcc: {
      if (!ok_b) return;
      const float ax_b = along_arm_accel_mps2(fb.x, in.inclination_deg);
      // (rho + D)/rho = a_xB/a_xA  <=>  -a_xA = rho * (-(a_xB - a_xA)/D)
      const float w2_acc = -(ax_b - ax_a) / s_.geometry.d_m();
      const float noise = 2.0f * s_.accel_sigma_mps2 / s_.geometry.d_m();
      if (std::fabs(w2_acc - w2) > s_.acc_rate_consistency * w2 + noise) return;  // a hit, not a rotation
      // Eq 5.1.9 on the y_s components only: y_s is horizontal on the rig,
      // so f_y carries no gravity and a_yA / a_yB = rho / (rho + D) holds
      // with no attitude in it. The along-arm components are not used: each
      // needs gravity removed with the fused inclination (g0 cos ty), and
      // the error of that (SL-KF: 0.1-0.4 deg during the rotations, i.e.
      // 0.02-0.07 m/s^2 at the horizontal) is as large as the centripetal
      // signal itself (rho_A w^2 ~ 0.02 m/s^2 at 11 deg/s); it is common to
      // both units, pulls k = a_A/a_B towards 1 and the radius up (case1
      // with SL-KF angles: dadkf_acc y/z 0.13 m with them, 0.043 m
      // without). The gate above uses the along-arm DIFFERENCE, in which
      // gravity cancels.
      dual_.add(kG_mps2_f * fa.y, kG_mps2_f * fb.y);
      break;
    }
    case AccRadius::kSingleAccA:
      rho_a_est_.add(-ax_a, w2);  // eq 5.1.8: -a_x = rho w_perp^2
      break;
    case AccRadius::kSingleAccEach:
      rho_a_est_.add(-ax_a, w2);
      if (ok_b) rho_b_est_.add(-along_arm_accel_mps2(fb.x, in.inclination_deg), w2);
      break;
  }
}

void DadKf::update(const DadKfInput& in) {
  ++out_.tick;
  out_.flags = (out_.flags & kDadReset);
  const float dt = usable_dt(in.dt_s) ? in.dt_s : s_.dt_s;
  const Vec3f fa{in.accel_a_g[0], in.accel_a_g[1], in.accel_a_g[2]};
  const Vec3f fb{in.accel_b_g[0], in.accel_b_g[1], in.accel_b_g[2]};
  const bool fin_a = finite(fa), fin_b = finite(fb);
  if ((in.a_valid && !fin_a) || (in.b_valid && !fin_b) || !usable_dt(in.dt_s)) out_.flags |= kDadBadInput;
  const bool ok_a = in.a_valid && fin_a && max_abs(fa) <= s_.max_accel_g;
  const bool ok_b = in.b_valid && fin_b && max_abs(fb) <= s_.max_accel_g;
  if (!ok_a) out_.flags |= kDadAccelMissingA;
  if (!ok_b) out_.flags |= kDadAccelMissingB;
  bool angles_ok = in.angles_valid && finite(in.azimuth_deg) && finite(in.inclination_deg) &&
                   in.inclination_deg >= -1.0f && in.inclination_deg <= 181.0f;
  if (in.angles_valid && !angles_ok) out_.flags |= kDadBadInput;
  if (!started_) {
    if (!angles_ok) {
      out_.flags |= kDadNotStarted | kDadNoAngles;
      publish(false);
      return;
    }
    start(in);
    publish(true);
    return;
  }

  const float g0 = kG_mps2_f;
  const float miss_var = (s_.max_accel_g * g0) * (s_.max_accel_g * g0);
  const float base_var = s_.accel_sigma_mps2 * s_.accel_sigma_mps2;
  if (!angles_ok) {
    // No attitude: the accelerations cannot be rotated; coast on the velocity.
    out_.flags |= kDadNoAngles;
    for (auto& ax : axis_) dad::axis_predict(ax, 0.0f, 0.0f, dt, miss_var, miss_var, s_.rigid_sigma_m * s_.rigid_sigma_m);
    publish(false);
    return;
  }

  const float inc = in.inclination_deg, azi = wrap360_deg(in.azimuth_deg);
  const RigAxes axes = rig_axes(inc, azi);
  const Vec3f u = axes.x_s;
  const Vec3f acc_a = ok_a ? kinematic_accel_ned_mps2(fa, axes) : Vec3f{};
  const Vec3f acc_b = ok_b ? kinematic_accel_ned_mps2(fb, axes) : Vec3f{};

  // Radii and the polar positions (eq 5.1.7-5.1.15).
  update_radius(in, fa, fb, ok_a, ok_b, u);
  float rho_a = 0.0f, rho_b = 0.0f;
  radii(rho_a, rho_b);
  update_polar(rho_a, rho_b, u);
  const Vec3f za = polar_a_.value(), zb = polar_b_.value();

  // DAD reference (eq 5.1.22-5.1.24): A - B = -D u.
  const Vec3f dref = -s_.geometry.d_m() * u;
  const Vec3f e_proc = predicted_separation(acc_a, acc_b, dt) - dref;
  const Vec3f e_meas = (za - zb) - dref;
  const float ep[3] = {e_proc.x, e_proc.y, e_proc.z};
  if (max_abs(e_proc) > s_.shock_threshold_m) out_.flags |= kDadShock;

  Vec3f var_a = process_accel_var(ep, base_var, dt), var_b = var_a;
  if (!ok_a) var_a = Vec3f{miss_var, miss_var, miss_var};
  if (!ok_b) var_b = Vec3f{miss_var, miss_var, miss_var};
  float r[dad::kMeas];
  bool updated = filter_axes(acc_a, acc_b, var_a, var_b, za, zb, dref, e_meas, rho_a, rho_b, dt, r);
  if (!updated) out_.flags |= kDadSolveFailed;

  // Guard: never NaN/Inf; an absurd state restarts at the measurement.
  if (!axes_finite()) {
    restart_at(in, za, zb);
    updated = false;
  }
  const float em[3] = {e_meas.x, e_meas.y, e_meas.z};
  for (int j = 0; j < 3; ++j) {
    out_.e_proc_m[j] = ep[j];
    out_.e_meas_m[j] = em[j];
  }
  for (int i = 0; i < dad::kMeas; ++i) out_.r_diag[i] = r[i];
  out_.q_accel_var_a = max_abs(var_a);
  out_.q_accel_var_b = max_abs(var_b);
  out_.rho_a_m = rho_a;
  out_.rho_b_m = rho_b;
  prev_inc_deg_ = inc;
  prev_azi_deg_ = azi;
  u_prev_ = u;
  publish(updated);
}

void DadKf::radii(float& rho_a, float& rho_b) {
  const bool dual = s_.mode == Mode::kAccelerometers && s_.acc_radius == AccRadius::kDualAcc;
  const bool own_b = s_.mode == Mode::kAccelerometers && s_.acc_radius == AccRadius::kSingleAccEach;
  const bool have_a = dual ? dual_.estimated() : rho_a_est_.estimated();
  rho_a = dual ? dual_.rho_m() : rho_a_est_.rho_m();
  rho_b = own_b ? rho_b_est_.rho_m() : rho_a + s_.geometry.d_m();
  if (!have_a || (own_b && !rho_b_est_.estimated())) out_.flags |= kDadRadiusPrior;
  if (!have_a && !own_b) rho_b = s_.geometry.rho_b_m;
}

void DadKf::update_polar(float rho_a, float rho_b, const Vec3f& u) {
  // Eq 5.1.13-5.1.15 with one radius telescope to x_c + rho (u_t - u_0).
  // When the radius model is one constant for the run (no forgetting: the
  // rig), the whole sweep is scaled by the current, best estimate. Summing
  // rho_t (u_t - u_t-1) instead integrates the estimate's history: the
  // first rotation stays at the early radius, the way back at the later
  // one, and their difference (3 mm on case1) stays in the position of
  // both IMUs for the rest of the run. With forgetting the radius
  // is meant to vary along the track (a sequence of arcs, §5.1.1) and the
  // literal sum is kept. Cost: the same few flops as the sum.
  if (constant_radius_) {
    const Vec3f sweep = u - u0_;
    polar_a_.reset(xc_a_ + rho_a * sweep);
    polar_b_.reset(xc_b_ + rho_b * sweep);
  } else {
    polar_a_.add(polar_displacement(rho_a, u_prev_, u));
    polar_b_.add(polar_displacement(rho_b, u_prev_, u));
  }
}

Vec3f DadKf::predicted_separation(const Vec3f& acc_a, const Vec3f& acc_b, float dt) const {
  const float h = 0.5f * dt * dt;
  auto dp_next = [&](int j, float da) {
    const float* x = axis_[j].x;
    return x[dad::kAxDp] + (x[dad::kAxVa] - x[dad::kAxVb]) * dt + da * h;
  };
  return {dp_next(0, acc_a.x - acc_b.x), dp_next(1, acc_a.y - acc_b.y), dp_next(2, acc_a.z - acc_b.z)};
}

Vec3f DadKf::process_accel_var(const float e_proc[3], float base_var, float dt) const {
  // Q from the process disagreement: the acceleration error that would make
  // e_proc in one tick, 2 e / dt^2, shared by both IMUs.
  float qv[3];
  for (int j = 0; j < 3; ++j) {
    // Only the part of |e_proc| above the reference's own tick-to-tick noise.
    float excess = std::fabs(e_proc[j]) - s_.ref_noise_m;
    if (excess < 0.0f) excess = 0.0f;
    const float e_acc = 2.0f * excess / (dt * dt);
    qv[j] = clamp_var(base_var + s_.q_gain * e_acc * e_acc);
  }
  return {qv[0], qv[1], qv[2]};
}

bool DadKf::filter_axes(const Vec3f& acc_a, const Vec3f& acc_b, const Vec3f& var_a, const Vec3f& var_b,
                        const Vec3f& za, const Vec3f& zb, const Vec3f& dref, const Vec3f& e_meas, float rho_a,
                        float rho_b, float dt, float (&r)[dad::kMeas]) {
  // Predict and update, axis by axis (the per-axis form: header).
  const float sig = deg_to_rad(s_.angle_sigma_deg);
  const float em[3] = {e_meas.x, e_meas.y, e_meas.z};
  const float ua[3] = {acc_a.x, acc_a.y, acc_a.z}, ub[3] = {acc_b.x, acc_b.y, acc_b.z};
  const float qa[3] = {var_a.x, var_a.y, var_a.z}, qb[3] = {var_b.x, var_b.y, var_b.z};
  const float zav[3] = {za.x, za.y, za.z}, zbv[3] = {zb.x, zb.y, zb.z}, drv[3] = {dref.x, dref.y, dref.z};
  const float rigid_var = s_.rigid_sigma_m * s_.rigid_sigma_m;
  bool updated = true;
  for (int j = 0; j < dad::kAxes; ++j) {
    dad::axis_predict(axis_[j], ua[j], ub[j], dt, qa[j], qb[j], rigid_var);
    // R from the measurement disagreement.
    const float e2 = s_.r_gain * em[j] * em[j];
    r[dad::kZaN + j] = clamp_var(rho_a * rho_a * sig * sig + 1.0e-8f + e2);
    r[dad::kZbN + j] = clamp_var(rho_b * rho_b * sig * sig + 1.0e-8f + e2);
    r[dad::kZdN + j] = clamp_var(s_.geometry.d_m() * s_.geometry.d_m() * sig * sig + 1.0e-8f + e2);
    const float zj[3] = {zav[j], zbv[j], drv[j]};
    const float rj[3] = {r[dad::kZaN + j], r[dad::kZbN + j], r[dad::kZdN + j]};
    if (!dad::axis_update(axis_[j], zj, rj)) updated = false;
    dad::axis_rederive_dv(axis_[j], rigid_var / (dt * dt));
  }
  return updated;
}

[[gnu::cold]] void DadKf::restart_at(const DadKfInput& in, const Vec3f& za, const Vec3f& zb) {
  DadKfInput restart = in;
  restart.md_valid = false;
  const Vec3f keep_a = za, keep_b = zb;
  start(restart);
  polar_a_.reset(keep_a);
  polar_b_.reset(keep_b);
  xc_a_ = keep_a;
  xc_b_ = keep_b;
  const float ka[3] = {keep_a.x, keep_a.y, keep_a.z}, kb[3] = {keep_b.x, keep_b.y, keep_b.z};
  for (int j = 0; j < dad::kAxes; ++j) {
    axis_[j].x[dad::kAxPa] = ka[j];
    axis_[j].x[dad::kAxPb] = kb[j];
    axis_[j].x[dad::kAxDp] = ka[j] - kb[j];
  }
  ++resets_;
  out_.flags |= kDadReset;
}

void DadKf::publish(bool updated) {
  out_.valid = started_ && updated;
  if (!started_) out_.flags |= kDadNotStarted;
  for (int j = 0; j < dad::kAxes; ++j) {
    const dad::AxisKf& ax = axis_[j];
    out_.pos_a_ned_m[j] = ax.x[dad::kAxPa];
    out_.vel_a_ned_mps[j] = ax.x[dad::kAxVa];
    out_.pos_b_ned_m[j] = ax.x[dad::kAxPb];
    out_.vel_b_ned_mps[j] = ax.x[dad::kAxVb];
    out_.dpos_ned_m[j] = ax.x[dad::kAxDp];
    out_.dvel_ned_mps[j] = ax.x[dad::kAxDv];
    for (int k = 0; k < dad::kAxisStates; ++k) out_.p_diag[dad::full_index(j, k)] = ax.P[k][k];
  }
  const Vec3f za = polar_a_.value(), zb = polar_b_.value();
  out_.polar_a_ned_m[0] = za.x;
  out_.polar_a_ned_m[1] = za.y;
  out_.polar_a_ned_m[2] = za.z;
  out_.polar_b_ned_m[0] = zb.x;
  out_.polar_b_ned_m[1] = zb.y;
  out_.polar_b_ned_m[2] = zb.z;
  out_.resets = resets_;
}

}  // namespace fusion
