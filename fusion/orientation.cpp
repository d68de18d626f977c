#include "fusion/orientation.hpp"
#include "fusion/trig.hpp"

#include <cmath>

namespace fusion {

const char* name(AzimuthSource s) {
  switch (s) {
    case AzimuthSource::mag_a: return "mag_a";
    case AzimuthSource::mag_b: return "mag_b";
    case AzimuthSource::gyro_a: return "gyro_a";
    case AzimuthSource::gyro_b: return "gyro_b";
    case AzimuthSource::acc_tangential: return "acc_tangential";
    case AzimuthSource::acc_ratio_a: return "acc_ratio_a";
    case AzimuthSource::acc_ratio_b: return "acc_ratio_b";
  }
  return "?";
}

const char* name(InclinationSource s) {
  switch (s) {
    case InclinationSource::acc_a: return "acc_a";
    case InclinationSource::acc_b: return "acc_b";
  }
  return "?";
}

namespace {

constexpr std::size_t idx(AzimuthSource s) { return static_cast<std::size_t>(s); }

Vec3f vec(const float v[3]) { return {v[0], v[1], v[2]}; }

bool positive_finite(float v, float max) { return finite(v) && v > 0.0f && v <= max; }

// Hold the last value and add the reasons (the value stays what it was).
void hold(AzimuthOutput& o, uint32_t reasons) {
  o.flags = reasons | kSrcHeld;
  o.valid = false;
}

void set(AzimuthOutput& o, float azimuth_deg, uint32_t info_flags) {
  o.azimuth_deg = wrap360_deg(azimuth_deg);
  o.flags = info_flags;
  o.valid = flags_valid(info_flags);
}

uint32_t att_to_src(uint32_t att) {
  uint32_t f = 0;
  if (att & kAttNonFinite) f |= kSrcBadInput;
  if (att & kAttNoGravity) f |= kSrcNoGravity;
  if (att & (kAttNoField | kAttNoHorizontalField)) f |= kSrcNoField;
  if (att & kAttDynamic) f |= kSrcDynamic;
  return f;
}

}  // namespace

[[gnu::cold]] OrientationCore::Status OrientationCore::init(const Settings& settings) {
  const Settings def{};
  Settings s = settings;
  bool adjusted = false;
  auto fix = [&adjusted](float& v, float d, bool ok) {
    if (!ok) {
      v = d;
      adjusted = true;
    }
  };
  fix(s.d_m, def.d_m, positive_finite(s.d_m, 100.0f) && s.d_m >= 0.01f);
  fix(s.rho_a_m, def.rho_a_m, finite(s.rho_a_m) && std::fabs(s.rho_a_m) <= 100.0f);
  fix(s.rho_b_m, s.rho_a_m + s.d_m, finite(s.rho_b_m) && std::fabs(s.rho_b_m) <= 100.0f);
  fix(s.declination_deg, def.declination_deg, finite(s.declination_deg) && std::fabs(s.declination_deg) <= 180.0f);
  fix(s.dt_s, def.dt_s, positive_finite(s.dt_s, 1.0f));
  fix(s.latitude_deg, def.latitude_deg, finite(s.latitude_deg) && std::fabs(s.latitude_deg) <= 90.0f);
  fix(s.kf_min_q_deg2, def.kf_min_q_deg2, positive_finite(s.kf_min_q_deg2, 1.0e6f));
  fix(s.kf_min_r_deg2, def.kf_min_r_deg2, positive_finite(s.kf_min_r_deg2, 1.0e6f));
  fix(s.acc_rate_threshold_dps, def.acc_rate_threshold_dps,
      finite(s.acc_rate_threshold_dps) && s.acc_rate_threshold_dps >= 0.0f);
  fix(s.acc_ratio_min_rate_dps, def.acc_ratio_min_rate_dps, positive_finite(s.acc_ratio_min_rate_dps, 1.0e4f));
  fix(s.acc_min_inclination_deg, def.acc_min_inclination_deg, positive_finite(s.acc_min_inclination_deg, 45.0f));
  fix(s.acc_ratio_direction_tc_s, def.acc_ratio_direction_tc_s,
      finite(s.acc_ratio_direction_tc_s) && s.acc_ratio_direction_tc_s >= 0.0f && s.acc_ratio_direction_tc_s <= 10.0f);
  fix(s.max_rate_dps, def.max_rate_dps, positive_finite(s.max_rate_dps, 1.0e6f));
  fix(s.max_accel_g, def.max_accel_g, positive_finite(s.max_accel_g, 1.0e6f));
  fix(s.max_field_mgauss, def.max_field_mgauss, positive_finite(s.max_field_mgauss, 1.0e8f));
  fix(s.accel_gate_g, def.accel_gate_g, positive_finite(s.accel_gate_g, 100.0f));
  fix(s.gravity_hold_max_s, def.gravity_hold_max_s, finite(s.gravity_hold_max_s) && s.gravity_hold_max_s >= 0.0f &&
                                                        s.gravity_hold_max_s <= 60.0f);
  fix(s.kf_q_scale, def.kf_q_scale, positive_finite(s.kf_q_scale, 1.0e12f));
  fix(s.gravity_tc_s, def.gravity_tc_s, finite(s.gravity_tc_s) && s.gravity_tc_s >= 0.0f && s.gravity_tc_s <= 60.0f);
  fix(s.field_tc_s, def.field_tc_s, finite(s.field_tc_s) && s.field_tc_s >= 0.0f && s.field_tc_s <= 60.0f);
  fix(s.field_jump_mgauss, def.field_jump_mgauss, positive_finite(s.field_jump_mgauss, 1.0e6f));
  fix(s.accel_settle_s, def.accel_settle_s, finite(s.accel_settle_s) && s.accel_settle_s >= 0.0f && s.accel_settle_s <= 60.0f);
  fix(s.rest_bias_max_change_dps, def.rest_bias_max_change_dps, positive_finite(s.rest_bias_max_change_dps, 100.0f));
  fix(s.rest_bias_shock_g, def.rest_bias_shock_g, positive_finite(s.rest_bias_shock_g, 1000.0f));
  fix(s.rest_bias.block_s, def.rest_bias.block_s, positive_finite(s.rest_bias.block_s, 600.0f) && s.rest_bias.block_s >= 0.05f);
  fix(s.rest_bias.max_turn_deg, def.rest_bias.max_turn_deg, positive_finite(s.rest_bias.max_turn_deg, 10.0f));
  fix(s.rest_bias.max_dynamic_g, def.rest_bias.max_dynamic_g, positive_finite(s.rest_bias.max_dynamic_g, 10.0f));
  fix(s.rest_bias.max_rate_step_dps, def.rest_bias.max_rate_step_dps,
      positive_finite(s.rest_bias.max_rate_step_dps, 100.0f));
  if (s.init_samples < 1) {
    s.init_samples = def.init_samples;
    adjusted = true;
  }
  if (s.kf_init_samples < 2) {
    s.kf_init_samples = def.kf_init_samples;
    adjusted = true;
  }
  if (s.ratio_window_samples < 1 || s.ratio_window_samples > AngleRate::kMaxWindow) {
    s.ratio_window_samples = def.ratio_window_samples;
    adjusted = true;
  }
  s_ = s;
  out_ = OrientationOutput{};
  unit_ = {};
  acc_started_ = false;
  acc_gap_ = false;

  GyroIntegrator::Settings gs;
  gs.dt_s = s_.dt_s;
  gs.earth_rate_compensation = s_.earth_rate_compensation;
  gs.latitude_deg = s_.latitude_deg;
  gs.declination_deg = s_.declination_deg;
  gs.bias_from_rest = s_.gyro_bias_from_rest;
  gs.limits = s_.limits;
  BaselineKf::Settings ks;
  ks.init_samples = s_.kf_init_samples;
  ks.dt_s = s_.dt_s;
  ks.min_q_deg2 = s_.kf_min_q_deg2;
  ks.min_r_deg2 = s_.kf_min_r_deg2;
  ks.q_scale = s_.kf_q_scale;
  RestBias::Settings rs = s_.rest_bias;
  rs.dt_s = s_.dt_s;
  for (auto& u : unit_) {
    u.gyro.init(gs);
    u.rest.init(rs);
    u.kf.init(ks);
    u.angle_rate.init(s_.dt_s, s_.ratio_window_samples);
  }
  const float min_sin = sin_rad(deg_to_rad(s_.acc_min_inclination_deg));
  tangential_.init(s_.dt_s, min_sin);
  AccAzimuth::Settings as;
  as.dt_s = s_.dt_s;
  as.threshold_dps = s_.acc_rate_threshold_dps;
  as.ratio_min_rate_dps = s_.acc_ratio_min_rate_dps;
  as.min_sin = min_sin;
  acc_[0].init(as);  // the integrated tangential direction is smooth already: no low-pass (no lag)
  if (s_.acc_correction && s_.acc_correction_dual_acc) {
    as.direction_tc_s = s_.acc_ratio_direction_tc_s;
    as.consistency_rel = 0.5f;  // |perp_r - W| > 0.5 W + 3 deg/s: disturbed magnetometer
  }
  acc_[1].init(as);
  acc_[2].init(as);
  AccCorrection::Settings cs = s_.acc_correction_settings;
  cs.d_m = s_.d_m;
  cs.rho_a_m = s_.rho_a_m;
  cs.dt_s = s_.dt_s;
  if (!corr_.init(cs)) adjusted = true;
  s_.acc_correction_settings = corr_.settings();
  return adjusted ? Status::kSettingsAdjusted : Status::kOk;
}

bool OrientationCore::usable(const ImuInput& in, uint32_t& flags) const {
  flags = 0;
  if (!in.valid) {
    flags = kSrcUnitMissing;
    return false;
  }
  for (int i = 0; i < 3; ++i) {
    if (!finite(in.gyro_dps[i]) || std::fabs(in.gyro_dps[i]) > s_.max_rate_dps || !finite(in.accel_g[i]) ||
        std::fabs(in.accel_g[i]) > s_.max_accel_g || !finite(in.mag_mgauss[i]) ||
        std::fabs(in.mag_mgauss[i]) > s_.max_field_mgauss) {
      flags = kSrcBadInput;
      return false;
    }
  }
  return true;
}

[[gnu::cold]] void OrientationCore::apply_turn(UnitState& st, const Vec3f& turn_deg) {
  if (!finite(turn_deg)) return;
  // The body turned further than its rates said: the gyro attitude gains the
  // turn, and vectors fixed in space seen from the body (the carried gravity
  // and field) turn the other way, v - turn x v (as one tick's d' = d x w).
  st.gyro.turn(turn_deg);
  const Vec3f t = kRadPerDeg_f * turn_deg;
  if (st.have_down) {
    Vec3f d = st.down - cross(t, st.down);
    if (unit_vector(d, d)) st.down = d;
  }
  if (st.have_field) {
    const Vec3f b = st.field - cross(t, st.field);
    if (finite(b)) st.field = b;
  }
}

Vec3f OrientationCore::carry_field(UnitState& st, const Vec3f& m, const Vec3f& w) const {
  if (!(s_.field_tc_s > s_.dt_s)) return m;
  // A reading far below any real field (the ADIS16448's LSB is 0.14 mgauss,
  // the Earth's field 250-650 mgauss) is not a field to carry: it goes to
  // the attitude fix as it is (which refuses it), and carrying restarts.
  constexpr float kMinField_mgauss = 1.0f;
  if (!(norm(m) >= kMinField_mgauss)) {
    st.have_field = false;
    return m;
  }
  if (!st.have_field) {
    st.field = m;
    st.have_field = true;
    st.field_n = 1;
    return m;
  }
  // Turned by the gyro (bias removed once known), then pulled towards the
  // magnetometer: a first-order complementary filter per axis. Its gain
  // starts as 1/n, the running mean of the n readings so far (turned along),
  // and becomes dt/tau once n reaches tau/dt: the first reading's whole
  // noise (0.85 deg of azimuth per tick) then leaves within tau instead of
  // decaying as exp(-t/tau) from the first tick. The sources stay valid
  // from the first tick (the SLF's modelled errors say how far to trust
  // them: 3.3 and 16 deg on the first tick of case1 seeds 9002 and 9005).
  const Vec3f wr = kRadPerDeg_f * (st.gyro.started() ? w - st.gyro.bias_dps() : w);
  const Vec3f turned = st.field + s_.dt_s * cross(st.field, wr);
  if (!(norm(m - turned) <= s_.field_jump_mgauss)) {  // a real change (Settings::field_jump_mgauss)
    st.field = m;
    st.field_n = 1;
    return m;
  }
  if (st.field_n < 0xFFFFFFFFu) ++st.field_n;
  const float k_tc = s_.dt_s / s_.field_tc_s;
  const float k_n = 1.0f / static_cast<float>(st.field_n);
  const Vec3f b = turned + (k_n > k_tc ? k_n : k_tc) * (m - turned);
  const float nb = norm(b);
  st.field = finite(b) && nb >= kMinField_mgauss && nb <= 2.0f * s_.max_field_mgauss ? b : m;
  return st.field;
}

void OrientationCore::update_unit(std::size_t u, const ImuInput& in, bool ok, uint32_t in_flags, AttitudeFix& fix,
                                  const Vec3f* dyn_g) {
  UnitState& st = unit_[u];
  UnitOutput& uo = out_.unit[u];
  AzimuthOutput& mag = out_.azimuth[u == kUnitA ? idx(AzimuthSource::mag_a) : idx(AzimuthSource::mag_b)];
  AzimuthOutput& gyro = out_.azimuth[u == kUnitA ? idx(AzimuthSource::gyro_a) : idx(AzimuthSource::gyro_b)];
  InclinationOutput& inc = out_.inclination[u];
  KfOutput& kf = u == kUnitA ? out_.kf_a : out_.kf_b;
  uo.present = ok;

  fix = AttitudeFix{};
  if (!ok) {
    hold(mag, in_flags);
    inc.flags = in_flags | kSrcHeld;
    inc.valid = false;
    uo.tool_azimuth_valid = false;
    uo.tool_azimuth_flags = in_flags | kSrcHeld;
    uo.gravity_toolface_valid = uo.magnetic_toolface_valid = false;
    if (st.gyro.started()) {
      st.gyro.mark_gap();
      st.gap = true;
      hold(gyro, in_flags | kSrcGap);
    } else {
      hold(gyro, in_flags | kSrcInitialising);
    }
    st.angle_rate.reset();
    st.kf.update(Vec3f{}, false, 0.0f, false, 0.0f, false);
    st.have_field = false;  // a gap: the carried field restarts at the next sample
    st.rest.reset();        // and a rest must be seen whole
  } else {
    const Vec3f f = vec(in.accel_g), m_raw = vec(in.mag_mgauss), w = vec(in.gyro_dps);
    const Vec3f turn = vec(in.turn_deg);
    if (turn.x != 0.0f || turn.y != 0.0f || turn.z != 0.0f) apply_turn(st, turn);
    const Vec3f m = carry_field(st, m_raw, w);
    // With a trusted acceleration correction the accelerometer's gravity is
    // f - a_dyn (thesis §3.3.2): the gate and the pull below see gravity
    // alone, so the rig's own motion neither tilts nor untrusts it.
    const AttitudeFix raw = attitude_fix(dyn_g != nullptr ? f - *dyn_g : f, m, s_.declination_deg, s_.limits);
    // Gravity gate and tracker: a disturbed accelerometer gives no tilt; the
    // last good down vector is carried by this unit's gyro instead
    // (d' = d x w for a vector fixed in NED, in sensor axes).
    const bool gate_ok = raw.inclination_valid() && std::fabs(raw.gravity_g - 1.0f) <= s_.accel_gate_g;
    if (!gate_ok) {
      st.accel_quiet = 0;
    } else if (st.accel_quiet < 0xFFFFFFFFu) {
      ++st.accel_quiet;
    }
    const bool accel_ok = gate_ok && static_cast<float>(st.accel_quiet) * s_.dt_s >= s_.accel_settle_s;
    bool tracked = false;
    if (st.have_down) {  // propagate every tick (gyro bias removed once known)
      const Vec3f wr = kRadPerDeg_f * (st.gyro.started() ? w - st.gyro.bias_dps() : w);
      Vec3f d = st.down + s_.dt_s * cross(st.down, wr);
      // Rig (and field cart): y_s stays horizontal, the arm cannot roll, so
      // gravity has no y_s component. Projecting it out removes what a
      // shock's spurious gyro rotation about z_s or x_s would tilt
      // (at the 73 deg dip of Calgary a tilt error e about north is an
      // azimuth error of ~3.3 e).
      if (s_.no_roll_constraint) d.y = 0.0f;
      if (unit_vector(d, d)) {
        st.down = d;
      } else {
        st.have_down = false;
      }
    }
    if (accel_ok) {
      // Complementary pull towards the accelerometer (time constant
      // accel_settle_s), so one tilted sample that slips through the gate
      // moves the carried gravity by only dt/tau of its error.
      if (!st.have_down) {
        st.down = raw.down;
      } else {
        const float k = s_.gravity_tc_s > s_.dt_s ? s_.dt_s / s_.gravity_tc_s : 1.0f;
        Vec3f d = st.down + k * (raw.down - st.down);
        if (!unit_vector(d, d)) d = raw.down;
        st.down = d;
      }
      st.have_down = true;
      st.down_age = 0;
    } else if (st.have_down && static_cast<float>(st.down_age) * s_.dt_s < s_.gravity_hold_max_s) {
      ++st.down_age;
      tracked = true;
    } else {
      st.have_down = false;
    }
    // The magnetometer azimuths tilt-compensate with the carried gravity (the
    // accelerometer smoothed by the gyro, gravity_tc_s) whenever there is one:
    // 5 mg of accelerometer noise is a 0.3 deg tilt, i.e. ~1 deg of azimuth at
    // a 73 deg dip, more than the magnetometer's own 0.85 deg.
    const bool carried = st.have_down && (tracked || s_.gravity_tc_s > s_.dt_s);
    fix = carried ? attitude_fix(-st.down, m, s_.declination_deg, s_.limits) : raw;
    uint32_t base = att_to_src(fix.flags) & ~kSrcDynamic;
    if (tracked) base |= kSrcDynamic;  // informational: tilt from the gyro-held gravity
    const uint32_t disturbed = (!accel_ok && !tracked && raw.inclination_valid()) ? kSrcAccelDisturbed : 0u;
    uo.field_mgauss = fix.field_mgauss;
    uo.gravity_g = dyn_g != nullptr ? norm(f) : raw.gravity_g;  // |f| itself (the SLF's shock indicator)
    uo.dip_deg = fix.dip_deg;

    // Magnetometer rig azimuth (heading of y_s).
    const bool mag_ok = fix.rig_azimuth_valid() && disturbed == 0u;
    if (mag_ok) {
      set(mag, fix.rig_azimuth_deg, base & kSrcInformational);
      st.mag_ever_valid = true;
    } else {
      hold(mag, base | disturbed | ((fix.flags & kAttRigAxisVertical) ? kSrcAxisVertical : 0u));
    }
    // Tool-axis azimuth (ill-conditioned near vertical: held).
    if (fix.tool_azimuth_valid() && disturbed == 0u) {
      uo.tool_azimuth_deg = fix.tool_azimuth_deg;
      uo.tool_azimuth_valid = true;
      uo.tool_azimuth_flags = base & kSrcInformational;
    } else {
      uo.tool_azimuth_valid = false;
      uo.tool_azimuth_flags = base | disturbed | ((fix.flags & kAttToolVertical) ? kSrcAxisVertical : 0u) | kSrcHeld;
    }
    // Gravity inclination (both conventions): the accelerometer, or while it
    // is disturbed its last good gravity carried by the gyro (kSrcDynamic).
    if (accel_ok || tracked) {
      const AttitudeFix& g = accel_ok ? raw : fix;  // the accelerometer itself when it is trusted
      inc.inclination_deg = g.rig_inclination_deg;
      inc.mwd_inclination_deg = g.mwd_inclination_deg;
      inc.flags = tracked ? kSrcDynamic : 0u;
      inc.valid = true;
    } else {
      inc.flags = (att_to_src(raw.flags) & ~kSrcDynamic) | (raw.inclination_valid() ? kSrcAccelDisturbed : 0u) | kSrcHeld;
      inc.valid = false;
    }
    // Toolfaces (hold when undefined).
    uo.gravity_toolface_valid = accel_ok && raw.gravity_toolface_valid();
    if (uo.gravity_toolface_valid) uo.gravity_toolface_deg = raw.gravity_toolface_deg;
    uo.magnetic_toolface_valid = fix.magnetic_toolface_valid();
    if (uo.magnetic_toolface_valid) uo.magnetic_toolface_deg = fix.magnetic_toolface_deg;

    // Gyro: rest window, then integration.
    if (!st.gyro.started()) {
      st.sum_f = st.sum_f + f;
      st.sum_m = st.sum_m + m;
      st.sum_w = st.sum_w + w;
      ++st.init_count;
      uint32_t gflags = kSrcInitialising;
      if (st.init_count >= s_.init_samples) {
        const float k = 1.0f / static_cast<float>(st.init_count);
        if (st.gyro.start(k * st.sum_f, k * st.sum_m, k * st.sum_w)) {
          const RigAngles a0 = st.gyro.angles();
          st.init_azimuth_deg = wrap360_deg(a0.azimuth_deg - s_.declination_deg);  // magnetic
          st.init_inclination_deg = a0.inclination_deg;
          gflags = 0;
        } else {
          gflags = kSrcNotStarted;
        }
        st.sum_f = st.sum_m = st.sum_w = Vec3f{};
        st.init_count = 0;
      }
      if (gflags != 0) {
        gyro.azimuth_deg = mag.azimuth_deg;  // a finite placeholder
        gyro.flags = gflags;
        gyro.valid = false;
      }
    } else {
      st.gyro.step(w);
      // In-run bias at rests (raw field: the carried one follows the gyro).
      Vec3f rest_rate;
      if (s_.gyro_rest_bias && st.rest.update(w, f, m_raw, rest_rate)) {
        if (st.gyro.update_bias(rest_rate, s_.rest_bias_max_change_dps, s_.rest_bias_undo)) {
          ++st.rest_updates;
        } else {
          ++st.rest_refused;
        }
      }
    }
    uo.gyro_rest_updates = st.rest_updates;
    uo.gyro_rest_refused = st.rest_refused;
    if (st.gyro.started()) {
      const RigAngles a = st.gyro.angles();
      set(gyro, a.azimuth_deg, st.gap ? kSrcGap : 0u);
      if (a.flags & kAttRigAxisVertical) {
        gyro.flags |= kSrcAxisVertical;  // value still the integrated one; flagged
        gyro.valid = false;
      }
      uo.gyro_inclination_deg = a.inclination_deg;
      uo.gyro_tool_azimuth_deg = a.tool_azimuth_deg;
      const Vec3f b = st.gyro.bias_dps();
      uo.gyro_bias_dps[0] = b.x;
      uo.gyro_bias_dps[1] = b.y;
      uo.gyro_bias_dps[2] = b.z;
    }

    // Baseline KF: the gyro source's calibrated rate once it has started.
    const Vec3f rate = st.gyro.started() ? st.gyro.corrected_rate_dps() : w;
    // Measurements: this unit's magnetometer azimuth source and gravity inclination.
    st.kf.update(rate, true, mag.azimuth_deg, mag_ok, inc.inclination_deg, inc.valid);
  }

  // KF output (also when the unit is absent: prediction/holding state).
  kf.azimuth_deg = st.kf.azimuth_deg();
  kf.inclination_deg = st.kf.inclination_deg();
  uint32_t kff = 0;
  const uint32_t kfl = st.kf.flags();
  if (kfl & kKfLearning) kff |= kSrcInitialising;
  if (kfl & kKfFloored) kff |= kSrcKfFloored;
  if (!ok) kff |= in_flags;
  kf.flags = kff;
  kf.valid = flags_valid(kff);
  kf.var_azimuth_deg2 = st.kf.P()(BaselineKf::kAzimuth, BaselineKf::kAzimuth);
  kf.var_inclination_deg2 = st.kf.P()(BaselineKf::kInclination, BaselineKf::kInclination);
  kf.q_azimuth_deg2 = st.kf.Q()(BaselineKf::kAzimuth, BaselineKf::kAzimuth);
  kf.q_inclination_deg2 = st.kf.Q()(BaselineKf::kInclination, BaselineKf::kInclination);
  kf.r_azimuth_deg2 = st.kf.R()(0, 0);
  kf.r_inclination_deg2 = st.kf.R()(1, 1);
}

void OrientationCore::update_dual(bool ok_a, bool ok_b, const ImuInput& a, const ImuInput& b,
                                  const AttitudeFix& fa, const AttitudeFix& fb) {
  DualAccOutput& d = out_.dual_acc;
  AzimuthOutput* outs[3] = {&out_.azimuth[idx(AzimuthSource::acc_tangential)],
                            &out_.azimuth[idx(AzimuthSource::acc_ratio_a)],
                            &out_.azimuth[idx(AzimuthSource::acc_ratio_b)]};
  const bool both = ok_a && ok_b;

  // Start when both gyro sources have their rest attitude.
  if (!acc_started_ && unit_[kUnitA].gyro.started() && unit_[kUnitB].gyro.started()) {
    const UnitState& ua = unit_[kUnitA];
    const UnitState& ub = unit_[kUnitB];
    acc_[0].start(ua.init_azimuth_deg, ua.init_inclination_deg);
    acc_[1].start(ua.init_azimuth_deg, ua.init_inclination_deg);
    acc_[2].start(ub.init_azimuth_deg, ub.init_inclination_deg);
    tangential_.reset();
    acc_started_ = true;
  }

  if (!both) {
    const uint32_t why = kSrcNeedsBothUnits | (ok_a ? 0u : kSrcUnitMissing) | (ok_b ? 0u : kSrcUnitMissing);
    d.valid = false;
    d.flags = why;
    d.perp_rate_dps = d.centripetal_radps2 = d.tangential_y_radps2 = d.tangential_z_radps2 = 0.0f;
    tangential_.mark_gap();
    for (auto& acc : acc_) acc.mark_gap();
    for (auto& us : unit_) us.angle_rate.reset();
    if (acc_started_) acc_gap_ = true;
    for (auto* o : outs) hold(*o, why | (acc_started_ ? kSrcGap : kSrcInitialising));
    return;
  }

  const DualAccGeometry geo{s_.d_m, s_.rho_a_m};
  DualAccSample ds = dual_acc_sample(vec(a.accel_g), vec(b.accel_g), geo);
  // Acceleration correction (acc_correction.hpp): trusted, its W and
  // tangential terms replace the raw ones; untrusted below the threshold
  // (where the raw W is accelerometer noise and bias) they are integrated
  // too, but the sources stay invalid (kSrcBelowRateThreshold). At or above
  // the threshold and untrusted, the raw values as before.
  const AccCorrectionOutput& co = out_.acc_correction;
  const bool corr_trusted = s_.acc_correction && s_.acc_correction_dual_acc && co.trusted;
  // Untrusted means the accelerometers disagree with the kinematics (shock
  // ringing, settling): a raw W above the threshold is then the shock (case1:
  // 200-240 deg/s for 20 deg/s of rotation), so the corrected (kinematic)
  // values are taken at any W; the sources stay invalid on those ticks.
  const bool use_corr = s_.acc_correction && s_.acc_correction_dual_acc && co.features_valid && ds.valid;
  if (use_corr) {
    ds.centripetal_radps2 = -co.k_radps2.x;
    ds.perp_rate_dps = co.perp_rate_dps;
    ds.tangential_y_radps2 = co.k_radps2.y;
    ds.tangential_z_radps2 = co.k_radps2.z;
  }
  d.corrected = use_corr;
  d.perp_rate_dps = ds.perp_rate_dps;
  d.centripetal_radps2 = ds.centripetal_radps2;
  d.tangential_y_radps2 = ds.tangential_y_radps2;
  d.tangential_z_radps2 = ds.tangential_z_radps2;
  if (ds.centre_inclination_valid) d.centre_inclination_deg = ds.centre_inclination_deg;
  d.flags = (ds.perp_rate_dps < s_.acc_rate_threshold_dps && !(use_corr && corr_trusted)) ? kSrcBelowRateThreshold : 0u;
  if (!ds.valid) d.flags |= kSrcBadInput;
  d.valid = flags_valid(d.flags);

  // sin(theta_y) for the split: the centre's gravity inclination, else IMU A's.
  float incl = ds.centre_inclination_valid ? ds.centre_inclination_deg
                                           : (fa.inclination_valid() ? fa.rig_inclination_deg : fb.rig_inclination_deg);
  // With the correction on: the units' carried-gravity inclinations instead
  // (gyro-propagated, pulled to f - a_dyn). f_c is free of rotational
  // acceleration only while both accelerometers are clean: a hammer hit
  // rings differently at the two units, and f_c amplifies that
  // (1 + rho_A/D = 1.67 times IMU A's): 60-100 deg inclination jumps on case1.
  const bool dacc = s_.acc_correction && s_.acc_correction_dual_acc;
  if (dacc) {
    const InclinationOutput& ia = out_.inclination[kUnitA];
    const InclinationOutput& ib = out_.inclination[kUnitB];
    const bool va = finite(ia.inclination_deg) && !(ia.flags & (kSrcUnitMissing | kSrcBadInput | kSrcNoGravity));
    const bool vb = finite(ib.inclination_deg) && !(ib.flags & (kSrcUnitMissing | kSrcBadInput | kSrcNoGravity));
    if (va && vb) incl = 0.5f * (ia.inclination_deg + ib.inclination_deg);
    else if (va) incl = ia.inclination_deg;
    else if (vb) incl = ib.inclination_deg;
  }
  if (!finite(incl)) incl = 0.0f;

  if (!acc_started_) {
    for (auto* o : outs) {
      o->azimuth_deg = out_.azimuth[idx(AzimuthSource::mag_a)].azimuth_deg;
      o->flags = kSrcInitialising;
      o->valid = false;
    }
    return;
  }

  // Ratio sources 2/3: each unit's magnetometer azimuth, tilt-compensated with
  // the centre-of-rotation gravity f_c (no centripetal term, unlike either
  // IMU's own), and the inclination of f_c (dual_acc.hpp).
  const bool centre_ok = ds.centre_inclination_valid &&
                         std::fabs(norm(ds.centre_accel_g) - 1.0f) <= s_.accel_gate_g;
  for (std::size_t u = 0; u < kUnitCount; ++u) {
    if (dacc) {
      // The unit's own magnetometer azimuth and inclination outputs: tilt by
      // the carried gravity (smooth, still right through a shock), not by the
      // tick's f_c, whose accelerometer noise (x1.67) made the 20-tick rates
      // +-30 deg/s of noise on a 20 deg/s rig motion: the split direction
      // was random. The declination is a constant offset: no rate.
      const AzimuthOutput& m = out_.azimuth[u == kUnitA ? idx(AzimuthSource::mag_a) : idx(AzimuthSource::mag_b)];
      const InclinationOutput& in = out_.inclination[u];
      if (m.valid && in.valid) {
        unit_[u].angle_rate.push(m.azimuth_deg, in.inclination_deg);
      } else {
        unit_[u].angle_rate.reset();
      }
      continue;
    }
    const AttitudeFix fc = attitude_fix(ds.centre_accel_g, vec(u == kUnitA ? a.mag_mgauss : b.mag_mgauss), 0.0f, s_.limits);
    if (centre_ok && fc.rig_azimuth_valid()) {
      unit_[u].angle_rate.push(fc.rig_azimuth_deg, fc.rig_inclination_deg);
    } else {
      unit_[u].angle_rate.reset();
    }
  }
  const bool trusted_here = use_corr && corr_trusted;
  if (dacc && !trusted_here) {
    // Untrusted (shock, settling) the tangential terms are ringing, not
    // rotation: integrating them left case1's state at 130 deg/s for good.
    // Hold the state; the direction resumes from it when trusted again.
    tangential_.hold(incl);
  } else {
    tangential_.step(ds.tangential_y_radps2, ds.tangential_z_radps2, incl);
    if (trusted_here) tangential_.constrain_magnitude(ds.perp_rate_dps);
  }
  const RatioRates ratios[3] = {tangential_.rates(), unit_[kUnitA].angle_rate.rates(),
                                unit_[kUnitB].angle_rate.rates()};
  for (std::size_t i = 0; i < 3; ++i) {
    const uint32_t af = acc_[i].step(ds.perp_rate_dps, ratios[i], incl);
    uint32_t f = acc_gap_ ? kSrcGap : 0u;
    if ((af & kAccBelowThreshold) && !trusted_here) f |= kSrcBelowRateThreshold;
    // A trusted W below the ratio sources' minimum rate is a confident "not
    // turning": the rate is ~0 whatever its direction, so the missing
    // direction does not invalidate (the integrator adds ~0 either way).
    const bool still = trusted_here && ds.perp_rate_dps < s_.acc_ratio_min_rate_dps;
    if ((af & (kAccNoDirection | kAccRatioInvalid)) && !still) f |= kSrcNoRatioDirection;
    if (af & kAccNearVertical) f |= kSrcNearVertical;
    if (af & kAccAzimuthUnobservable) f |= kSrcAzimuthUnobservable | kSrcHeld;
    if (af & kAccNoAzimuthRate) f |= kSrcNoAzimuthRate;
    if (!ds.valid) f |= kSrcBadInput;
    set(*outs[i], wrap360_deg(acc_[i].azimuth_deg() + s_.declination_deg), f);
  }

}

// The correction runs before the units (their gravity gates use its a_dyn),
// on this tick's samples and the previous tick's carried gravity (Err2/Err3).
void OrientationCore::update_correction(bool ok_a, bool ok_b, const ImuInput& a, const ImuInput& b) {
  if (!s_.acc_correction) {
    out_.acc_correction = AccCorrectionOutput{};
    return;
  }
  AccCorrectionInput ci;
  ci.valid_a = ok_a;
  ci.valid_b = ok_b;
  ci.accel_a_g = vec(a.accel_g);
  ci.accel_b_g = vec(b.accel_g);
  const UnitState& ua = unit_[kUnitA];
  const UnitState& ub = unit_[kUnitB];
  ci.rate_a_dps = ua.gyro.started() ? vec(a.gyro_dps) - ua.gyro.bias_dps() : vec(a.gyro_dps);
  ci.rate_b_dps = ub.gyro.started() ? vec(b.gyro_dps) - ub.gyro.bias_dps() : vec(b.gyro_dps);
  ci.up_valid = ua.have_down && ub.have_down;
  ci.up_a = -ua.down;
  ci.up_b = -ub.down;
  corr_.update(ci);
  out_.acc_correction = corr_.output();
}

bool OrientationCore::set_runtime(float d_m, float declination_deg) {
  if (!finite(d_m) || d_m < 0.01f || d_m > 100.0f) return false;
  if (!finite(declination_deg) || std::fabs(declination_deg) > 180.0f) return false;
  s_.d_m = d_m;
  s_.rho_b_m = s_.rho_a_m + d_m;
  s_.declination_deg = declination_deg;
  s_.acc_correction_settings.d_m = d_m;
  corr_.set_geometry(d_m, s_.rho_a_m);
  for (UnitState& u : unit_) u.gyro.set_declination(declination_deg);
  return true;
}

void OrientationCore::update(const ImuInput& a, const ImuInput& b) {
  ++out_.tick;
  uint32_t fa_in = 0, fb_in = 0;
  const bool ok_a = usable(a, fa_in);
  const bool ok_b = usable(b, fb_in);
  // A hit on either unit is a hit on the rigid body: both gyros mark it
  // (their biases shift together; GyroIntegrator::mark_shock).
  if (s_.gyro_rest_bias) {
    const auto hit = [this](bool ok, const ImuInput& in) {
      return ok && std::fabs(norm(vec(in.accel_g)) - 1.0f) > s_.rest_bias_shock_g;
    };
    if (hit(ok_a, a) || hit(ok_b, b)) {
      for (UnitState& u : unit_) u.gyro.mark_shock();
    }
  }
  AttitudeFix fa, fb;
  update_correction(ok_a, ok_b, a, b);
  const AccCorrectionOutput& co = out_.acc_correction;
  const bool corr_ok = s_.acc_correction && co.trusted;
  update_unit(kUnitA, a, ok_a, fa_in, fa, corr_ok ? &co.dyn_a_g : nullptr);
  update_unit(kUnitB, b, ok_b, fb_in, fb, corr_ok ? &co.dyn_b_g : nullptr);
  update_dual(ok_a, ok_b, a, b, fa, fb);
}

}  // namespace fusion
