#include "fusion/orientation.hpp"
#include "mathf/trig.hpp"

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

OrientationCore::UnitOutputs OrientationCore::outputs_of(std::size_t u) {
  return {out_.unit[u], out_.azimuth[u == kUnitA ? idx(AzimuthSource::mag_a) : idx(AzimuthSource::mag_b)],
          out_.azimuth[u == kUnitA ? idx(AzimuthSource::gyro_a) : idx(AzimuthSource::gyro_b)],
          out_.inclination[u], u == kUnitA ? out_.kf_a : out_.kf_b};
}

void OrientationCore::update_unit(std::size_t u, const ImuInput& in, bool ok, uint32_t in_flags, AttitudeFix& fix,
                                  const Vec3f* dyn_g) {
  UnitState& st = unit_[u];
  const UnitOutputs o = outputs_of(u);
  o.unit.present = ok;

  fix = AttitudeFix{};
  if (!ok) {
    hold_absent_unit(st, o, in_flags);
  } else {
    const Vec3f f = vec(in.accel_g), m_raw = vec(in.mag_mgauss), w = vec(in.gyro_dps);
    const Vec3f turn = vec(in.turn_deg);
    if (turn.x != 0.0f || turn.y != 0.0f || turn.z != 0.0f) apply_turn(st, turn);
    // Back from a gap: the carried gravity did not turn while no rate came.
    // A gap the gyro source bridges (gyro_bridge_gap_ticks) turns it with
    // this sample's rate for each tick missed; after a longer one it starts
    // again from this sample's accelerometer, as the gyro source re-anchors
    // (a stale down tilts every magnetometer azimuth: 46 deg after 5 s of
    // the rig's 20 deg/s turn, Core.AGapRestartsTheCarriedGravity).
    // The accelerometer, too, must show it has settled (accel_settle_s)
    // before it re-anchors anything: the unit may come back inside a hit.
    if (st.absent_run > s_.gyro_bridge_gap_ticks) {
      st.have_down = false;
      st.accel_quiet = 0;
    }
    const Vec3f m = carry_field(st, m_raw, w);
    // With a trusted acceleration correction the accelerometer's gravity is
    // f - a_dyn (thesis §3.3.2): the gate and the pull below see gravity
    // alone, so the rig's own motion neither tilts nor untrusts it.
    const AttitudeFix raw = attitude_fix(dyn_g != nullptr ? f - *dyn_g : f, m, s_.declination_deg, s_.limits);
    const bool accel_ok = gate_gravity(st, raw);
    const bool tracked = track_gravity(st, raw, w, accel_ok);
    st.absent_run = 0;
    // The magnetometer azimuths tilt-compensate with the carried gravity (the
    // accelerometer smoothed by the gyro, gravity_tc_s) whenever there is one:
    // 5 mg of accelerometer noise is a 0.3 deg tilt, i.e. ~1 deg of azimuth at
    // a 73 deg dip, more than the magnetometer's own 0.85 deg.
    const bool carried = st.have_down && (tracked || s_.gravity_tc_s > s_.dt_s);
    fix = carried ? attitude_fix(-st.down, m, s_.declination_deg, s_.limits) : raw;
    const float gravity_g = dyn_g != nullptr ? norm(f) : raw.gravity_g;  // |f| itself (the SLF's shock indicator)
    const bool mag_ok = report_attitude(st, o, raw, fix, accel_ok, tracked, gravity_g);
    step_gyro_source(u, o, f, m, m_raw, w, accel_ok, mag_ok);

    // Baseline KF: the gyro source's calibrated rate once it has started.
    const Vec3f rate = st.gyro.started() ? st.gyro.corrected_rate_dps() : w;
    // Measurements: this unit's magnetometer azimuth source and gravity inclination.
    st.kf.update(rate, true, o.mag.azimuth_deg, mag_ok, o.inc.inclination_deg, o.inc.valid);
  }
  report_kf(st, o.kf, ok, in_flags);
}

void OrientationCore::hold_absent_unit(UnitState& st, const UnitOutputs& o, uint32_t in_flags) {
  UnitOutput& uo = o.unit;
  hold(o.mag, in_flags);
  o.inc.flags = in_flags | kSrcHeld;
  o.inc.valid = false;
  uo.tool_azimuth_valid = false;
  uo.tool_azimuth_flags = in_flags | kSrcHeld;
  uo.gravity_toolface_valid = uo.magnetic_toolface_valid = false;
  uo.field_moving = false;
  if (st.gyro.started()) {
    st.gyro.mark_gap();
    st.gap = true;
    st.reanchor = true;
    st.still_ticks = 0;
    if (st.gap_run < UINT32_MAX) ++st.gap_run;
    hold(o.gyro, in_flags | kSrcGap);
  } else {
    hold(o.gyro, in_flags | kSrcInitialising);
  }
  st.angle_rate.reset();
  if (st.absent_run < UINT32_MAX) ++st.absent_run;
  st.kf.update(Vec3f{}, false, 0.0f, false, 0.0f, false);
  st.have_field = false;  // a gap: the carried field restarts at the next sample
  st.rest.reset();        // and a rest must be seen whole
}

bool OrientationCore::gate_gravity(UnitState& st, const AttitudeFix& raw) const {
  // Gravity gate: a disturbed accelerometer gives no tilt, and after a trip
  // it must pass the gate for accel_settle_s before it is trusted again.
  const bool gate_ok = raw.inclination_valid() && std::fabs(raw.gravity_g - 1.0f) <= s_.accel_gate_g;
  if (!gate_ok) {
    st.accel_quiet = 0;
  } else if (st.accel_quiet < 0xFFFFFFFFu) {
    ++st.accel_quiet;
  }
  return gate_ok && static_cast<float>(st.accel_quiet) * s_.dt_s >= s_.accel_settle_s;
}

bool OrientationCore::track_gravity(UnitState& st, const AttitudeFix& raw, const Vec3f& w, bool accel_ok) const {
  // Gravity tracker: the last good down vector is carried by this unit's
  // gyro while the accelerometer is not trusted (d' = d x w for a vector
  // fixed in NED, in sensor axes). True while it is the carried one alone.
  bool tracked = false;
  if (st.have_down) {  // propagate every tick (gyro bias removed once known), and each bridged one
    const Vec3f wr = kRadPerDeg_f * (st.gyro.started() ? w - st.gyro.bias_dps() : w);
    Vec3f d = st.down + (s_.dt_s * static_cast<float>(1u + st.absent_run)) * cross(st.down, wr);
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
  return tracked;
}

bool OrientationCore::report_attitude(UnitState& st, const UnitOutputs& o, const AttitudeFix& raw,
                                      const AttitudeFix& fix, bool accel_ok, bool tracked, float gravity_g) {
  UnitOutput& uo = o.unit;
  AzimuthOutput& mag = o.mag;
  InclinationOutput& inc = o.inc;
  uint32_t base = att_to_src(fix.flags) & ~kSrcDynamic;
  if (tracked) base |= kSrcDynamic;  // informational: tilt from the gyro-held gravity
  const uint32_t disturbed = (!accel_ok && !tracked && raw.inclination_valid()) ? kSrcAccelDisturbed : 0u;
  uo.field_mgauss = fix.field_mgauss;
  uo.gravity_g = gravity_g;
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
  return mag_ok;
}

void OrientationCore::step_gyro_source(std::size_t u, const UnitOutputs& o, const Vec3f& f, const Vec3f& m,
                                       const Vec3f& m_raw, const Vec3f& w, bool accel_ok, bool mag_ok) {
  UnitState& st = unit_[u];
  UnitOutput& uo = o.unit;
  AzimuthOutput& gyro = o.gyro;
  uo.field_moving = false;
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
        const AttitudeFix f0 = attitude_fix(k * st.sum_f, k * st.sum_m, 0.0f, s_.limits);
        st.ref_field_mgauss = f0.field_mgauss;
        st.ref_dip_deg = f0.dip_deg;
        st.have_field_ref = f0.heading_frame_valid();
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
      gyro.azimuth_deg = o.mag.azimuth_deg;  // a finite placeholder
      gyro.flags = gflags;
      gyro.valid = false;
    }
  } else {
    // Back from a gap: the attitude from this sample (GyroIntegrator::reanchor)
    // once the accelerometer is trusted again (the gravity gate passed for
    // accel_settle_s: case1's unit A came back inside a hammer hit, and one
    // ringing sample within 0.05 g of 1 g anchored its gyro source 95 deg
    // off) and the field is the Earth's, with the other unit's magnetometer
    // as a witness where it is one (partner_agrees); until then the source is not
    // valid, and a sample that gives none leaves it for the next.
    // A short gap is bridged instead (Settings::gyro_bridge_gap_ticks): this
    // sample's rate for each tick missed.
    if (st.reanchor && st.gap_run <= s_.gyro_bridge_gap_ticks) {
      for (uint32_t k = 0; k < st.gap_run; ++k) st.gyro.step(w);
      st.reanchor = false;
    }
    const bool waiting = st.reanchor;
    const bool still = waiting && field_still(st, m, w);
    uo.field_moving = waiting && !still;
    if (still && accel_ok && earth_field(st, f, m) && (!mag_ok || partner_agrees(u, o.mag.azimuth_deg)) &&
        st.gyro.reanchor(f, m)) {
      st.reanchor = false;
    }
    if (!st.reanchor) st.gap_run = st.still_ticks = 0;
    st.gyro.step(w);
    // In-run bias at rests (raw field: the carried one follows the gyro).
    Vec3f rest_rate;
    if (s_.gyro_rest_bias && st.rest.update(w, f, m_raw, rest_rate)) {
      if (st.gyro.update_bias(rest_rate, s_.rest_bias_max_change_dps, s_.rest_bias_undo)) {
        if (st.have_down) st.gyro.level(st.down);
        ++st.rest_updates;
        st.rested = true;
      } else {
        ++st.rest_refused;
      }
    }
  }
  uo.gyro_rest_updates = st.rest_updates;
  uo.gyro_rest_refused = st.rest_refused;
  uo.gyro_rest_headings = st.rest_headings;
  if (st.gyro.started()) {
    const RigAngles a = st.gyro.angles();
    set(gyro, a.azimuth_deg, st.gap ? kSrcGap : 0u);
    if (st.reanchor) {  // waiting to re-anchor: the integral is the one from before the gap
      gyro.flags |= kSrcHeld;
      gyro.valid = false;
    }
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
}

void OrientationCore::report_kf(const UnitState& st, KfOutput& kf, bool ok, uint32_t in_flags) {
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
  AzimuthOutput* const outs[3] = {&out_.azimuth[idx(AzimuthSource::acc_tangential)],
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
    hold_dual_sources(ok_a, ok_b, outs);
    return;
  }

  bool trusted = false;
  const DualAccSample ds = dual_acc_of_tick(a, b, trusted);
  const float incl = split_inclination(ds, fa, fb);
  // On a rolling tool the dual-acc W (the tool axis's turn rate) stays in
  // out_.dual_acc; the azimuths built on the rig's split are not made.
  if (!s_.no_roll_constraint) {
    for (auto* o : outs) hold(*o, kSrcRigOnly);
    return;
  }

  if (!acc_started_) {
    for (auto* o : outs) {
      o->azimuth_deg = out_.azimuth[idx(AzimuthSource::mag_a)].azimuth_deg;
      o->flags = kSrcInitialising;
      o->valid = false;
    }
    return;
  }

  push_ratio_angles(ds, a, b);
  step_acc_sources(ds, incl, trusted, outs);
}

bool OrientationCore::dual_acc_corrected() const { return s_.acc_correction && s_.acc_correction_dual_acc; }

void OrientationCore::hold_dual_sources(bool ok_a, bool ok_b, AzimuthOutput* const outs[3]) {
  DualAccOutput& d = out_.dual_acc;
  const uint32_t why = kSrcNeedsBothUnits | (ok_a ? 0u : kSrcUnitMissing) | (ok_b ? 0u : kSrcUnitMissing);
  d.valid = false;
  d.flags = why;
  d.perp_rate_dps = d.centripetal_radps2 = d.tangential_y_radps2 = d.tangential_z_radps2 = 0.0f;
  tangential_.mark_gap();
  for (auto& acc : acc_) acc.mark_gap();
  for (auto& us : unit_) us.angle_rate.reset();
  if (acc_started_) acc_gap_ = true;
  for (std::size_t i = 0; i < 3; ++i) hold(*outs[i], why | (acc_started_ ? kSrcGap : kSrcInitialising));
}

DualAccSample OrientationCore::dual_acc_of_tick(const ImuInput& a, const ImuInput& b, bool& trusted) {
  DualAccOutput& d = out_.dual_acc;
  DualAccSample ds = dual_acc_sample(vec(a.accel_g), vec(b.accel_g), s_.geometry);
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
  trusted = use_corr && corr_trusted;
  return ds;
}

float OrientationCore::split_inclination(const DualAccSample& ds, const AttitudeFix& fa, const AttitudeFix& fb) const {
  // sin(theta_y) for the split: the centre's gravity inclination, else IMU A's.
  float incl = ds.centre_inclination_valid ? ds.centre_inclination_deg
                                           : (fa.inclination_valid() ? fa.rig_inclination_deg : fb.rig_inclination_deg);
  // With the correction on: the units' carried-gravity inclinations instead
  // (gyro-propagated, pulled to f - a_dyn). f_c is free of rotational
  // acceleration only while both accelerometers are clean: a hammer hit
  // rings differently at the two units, and f_c amplifies that
  // (1 + rho_A/D = 1.67 times IMU A's): 60-100 deg inclination jumps on case1.
  if (dual_acc_corrected()) {
    const InclinationOutput& ia = out_.inclination[kUnitA];
    const InclinationOutput& ib = out_.inclination[kUnitB];
    const bool va = finite(ia.inclination_deg) && !(ia.flags & (kSrcUnitMissing | kSrcBadInput | kSrcNoGravity));
    const bool vb = finite(ib.inclination_deg) && !(ib.flags & (kSrcUnitMissing | kSrcBadInput | kSrcNoGravity));
    if (va && vb) incl = 0.5f * (ia.inclination_deg + ib.inclination_deg);
    else if (va) incl = ia.inclination_deg;
    else if (vb) incl = ib.inclination_deg;
  }
  if (!finite(incl)) incl = 0.0f;
  return incl;
}

void OrientationCore::push_ratio_angles(const DualAccSample& ds, const ImuInput& a, const ImuInput& b) {
  // Ratio sources 2/3: each unit's magnetometer azimuth, tilt-compensated with
  // the centre-of-rotation gravity f_c (no centripetal term, unlike either
  // IMU's own), and the inclination of f_c (dual_acc.hpp).
  const bool dacc = dual_acc_corrected();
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
}

void OrientationCore::step_acc_sources(const DualAccSample& ds, float incl, bool trusted_here,
                                       AzimuthOutput* const outs[3]) {
  if (dual_acc_corrected() && !trusted_here) {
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
  anchor_rest_headings();
  update_dual(ok_a, ok_b, a, b, fa, fb);
}

void OrientationCore::anchor_rest_headings() {
  if (!unit_[kUnitA].rested && !unit_[kUnitB].rested) return;
  const AzimuthOutput& ma = out_[AzimuthSource::mag_a];
  const AzimuthOutput& mb = out_[AzimuthSource::mag_b];
  const bool agree = s_.rest_heading_mag_agree_deg > 0.0f && ma.valid && mb.valid &&
                     std::fabs(circular_diff_deg(ma.azimuth_deg, mb.azimuth_deg)) <= s_.rest_heading_mag_agree_deg;
  for (std::size_t u = 0; u < kUnitCount; ++u) {
    UnitState& st = unit_[u];
    if (!st.rested) continue;
    st.rested = false;
    const UnitOutputs o = outputs_of(u);
    // Not near vertical (the gyro source's own validity): there a heading
    // is not defined.
    if (!agree || !o.gyro.valid) continue;
    // Within the band the magnetometer cannot tell the gyro anything (it is
    // itself good to about that); beyond it, back to the band's edge.
    const float off = circular_diff_deg(o.mag.azimuth_deg, o.gyro.azimuth_deg);
    const float band = s_.rest_heading_band_deg;
    const float delta = off > band ? off - band : (off < -band ? off + band : 0.0f);
    if (delta == 0.0f || !st.gyro.turn_heading(delta)) continue;
    o.gyro.azimuth_deg = wrap360_deg(o.gyro.azimuth_deg + delta);
    o.unit.gyro_tool_azimuth_deg = wrap360_deg(o.unit.gyro_tool_azimuth_deg + delta);
    o.unit.gyro_rest_headings = ++st.rest_headings;
  }
}

}  // namespace fusion
