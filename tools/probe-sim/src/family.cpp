#include "probe_sim/family.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "probe_sim/rng.hpp"
#include "probe_sim/vec3.hpp"

namespace probe::sim {

namespace {

// The ranges below are the families' (README.md "Scenario families"); the
// tests in tests/tools/probe-sim/test_family.cpp check them on the draws.

/// One family's draws: a single stream "family.<name>" of the seed, taken in
/// the recipe's order (the recipe is the family's definition: changing it
/// changes its draws, which the golden figures then show).
class Draws {
 public:
  Draws(uint64_t seed, const std::string& family) : r_(seed, "family." + family) {}
  /// Uniform in [lo, hi).
  double u(double lo, double hi) { return lo + (hi - lo) * (1.0 - r_.uniform()); }
  /// Uniform integer in [lo, hi].
  int i(int lo, int hi) {
    const int v = lo + static_cast<int>((1.0 - r_.uniform()) * static_cast<double>(hi - lo + 1));
    return std::min(v, hi);
  }
  bool chance(double p) { return 1.0 - r_.uniform() < p; }
  double sign() { return chance(0.5) ? 1.0 : -1.0; }
  /// A uniformly distributed unit vector (rejection in the unit ball: no
  /// trigonometry, so the draw is exact IEEE arithmetic).
  Vec3 direction() {
    for (int k = 0; k < 64; ++k) {
      const Vec3 v{u(-1, 1), u(-1, 1), u(-1, 1)};
      const double n2 = dot(v, v);
      if (n2 > 1e-6 && n2 <= 1.0) return (1.0 / std::sqrt(n2)) * v;
    }
    return {1.0, 0.0, 0.0};
  }
  /// A unit vector across the tool axis (in the sensor y-z plane).
  Vec3 across() {
    for (int k = 0; k < 64; ++k) {
      const double y = u(-1, 1), z = u(-1, 1);
      const double n2 = y * y + z * z;
      if (n2 > 1e-6 && n2 <= 1.0) return {0.0, y / std::sqrt(n2), z / std::sqrt(n2)};
    }
    return {0.0, 1.0, 0.0};
  }
  /// A unit vector perpendicular to the unit vector `axis`.
  Vec3 perpendicular(const Vec3& axis) {
    for (int k = 0; k < 64; ++k) {
      const Vec3 v = direction();
      const Vec3 p = v - dot(v, axis) * axis;
      const double n = norm(p);
      if (n > 0.1) return (1.0 / n) * p;
    }
    return normalized(cross(axis, std::fabs(axis.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0}));
  }

 private:
  RandomStream r_;
};

const std::vector<FamilyInfo> kFamilies = {
    {"tool_rotary", ScenarioKind::kTool, FamilySplit::kTraining,
     "rotary drilling 0-200 rpm with stick-slip, slides to a toolface set point, survey stations, bit hits"},
    {"tool_freehand", ScenarioKind::kTool, FamilySplit::kTraining,
     "the tool held and moved by hand: swings, rolls, carries, shakes, azimuth sweeps, hand knocks"},
    {"tool_magnetic", ScenarioKind::kTool, FamilySplit::kTraining,
     "turns between stations with magnets at A, B, both or between, a steady axial field, or a rotation past a "
     "fixed magnet"},
    {"rig_random", ScenarioKind::kRig, FamilySplit::kTraining,
     "the lab rig raised and turned at drawn angles and rates, magnets held at the arm, hammer hits"},
    {"tool_thermal", ScenarioKind::kTool, FamilySplit::kHeldOut,
     "rotary drilling and slides while the tool warms by 20-70 degC with residual temperature coefficients, "
     "sometimes an axial field"},
    {"tool_wireline", ScenarioKind::kTool, FamilySplit::kHeldOut,
     "logging runs along the hole at 0.1-1 m/s with cable torque and bumps, past magnetised joints fixed in the "
     "hole"},
    {"rig_passing", ScenarioKind::kRig, FamilySplit::kHeldOut,
     "the lab rig raised and turned past magnets fixed in the room beside an IMU's path, hits during the moves"},
};

// ---------------------------------------------------------------- pieces

ToolMotionSpec tool_move(ToolChannel c, double t0, double t1, double to, bool wrap = false) {
  ToolMotionSpec m;
  m.channel = c;
  m.kind = ToolMotionKind::kMove;
  m.start_s = t0;
  m.end_s = t1;
  m.to = Draw::fixed(to);
  m.wrap = wrap;
  return m;
}

ToolMotionSpec tool_rate(ToolChannel c, double t0, double t1, double rate, double ramp_s) {
  ToolMotionSpec m;
  m.channel = c;
  m.kind = ToolMotionKind::kRate;
  m.start_s = t0;
  m.end_s = t1;
  m.rate = Draw::fixed(rate);
  m.ramp_s = ramp_s;
  return m;
}

ToolMotionSpec tool_osc(ToolChannel c, double t0, double t1, double freq_hz, double size, AmplitudeKind kind,
                        double phase_deg, double ramp_s) {
  ToolMotionSpec m;
  m.channel = c;
  m.kind = ToolMotionKind::kOscillate;
  m.start_s = t0;
  m.end_s = t1;
  m.freq_hz = Draw::fixed(freq_hz);
  m.amplitude = Draw::fixed(size);
  m.amplitude_kind = kind;
  m.phase_deg = Draw::fixed(phase_deg);
  m.ramp_s = std::min(ramp_s, 0.5 * (t1 - t0));
  return m;
}

/// Duration of a quintic move of `delta` whose peak rate (1.875 delta / T)
/// stays at or below `peak_rate`, and at least `min_s`.
double move_duration(double delta, double peak_rate, double min_s) {
  return std::max(min_s, 1.875 * std::fabs(delta) / peak_rate);
}

/// Initial inclination of a tool (x_s from Up, 0-180): near vertical either
/// way up (10.5-15 or 165-169.5 deg: probe-eval scores 10-170 deg, so a run
/// that stays there still counts) in 15 % of the draws, near horizontal
/// (80-100) in 20 %, otherwise 15-165.
double draw_tool_inclination(Draws& d) {
  const double p = d.u(0.0, 1.0);
  if (p < 0.15) return d.chance(0.5) ? d.u(10.5, 15.0) : d.u(165.0, 169.5);
  if (p < 0.35) return d.u(80.0, 100.0);
  return d.u(15.0, 165.0);
}

/// Residual unit constants: what the units differ by from the ones the
/// simulated probe's calibration blob (sim_probe_calib.bin) was made for,
/// within twice the imu model's per-unit sigmas (gyro bias 0.02 deg/s, accel
/// bias 0.5 mg, scale factor 0.2 %, misalignment 0.05 deg; hard iron 2 mgauss
/// and soft iron 0.3 %, the size of a calibration's residual).
void draw_unit_residuals(Scenario& sc, Draws& d) {
  for (UnitSpec& us : sc.units) {
    for (int i = 0; i < 3; ++i) {
      us.gyro.bias[i] += d.u(-0.04, 0.04);
      us.gyro.scale_factor[i] += d.u(-0.004, 0.004);
      us.accel.bias[i] += d.u(-1e-3, 1e-3);
      us.accel.scale_factor[i] += d.u(-0.004, 0.004);
      us.mag.hard_iron[i] += d.u(-2.0, 2.0);
      us.mag.soft_iron.row[static_cast<size_t>(i)][i] += d.u(-0.003, 0.003);
    }
    for (double& m : us.gyro.misalignment_deg) m += d.u(-0.1, 0.1);
    for (double& m : us.accel.misalignment_deg) m += d.u(-0.1, 0.1);
  }
}

/// A time window of the run (s).
struct Window {
  double t0, t1;
};

/// `n` hits in the windows (uniformly over their total length), peak force in
/// [f_lo, f_hi] N, the impact point at x in [x_lo, x_hi] m along the tool
/// axis (sensor x, the reference point at 0), hit across the axis.
void add_tool_hits(Scenario& sc, Draws& d, int n, double f_lo, double f_hi, double x_lo, double x_hi,
                   const std::vector<Window>& windows) {
  double total = 0.0;
  for (const Window& w : windows) total += w.t1 - w.t0;
  if (total <= 0.0) return;
  for (int k = 0; k < n; ++k) {
    double at = d.u(0.0, total);
    double t = windows.back().t1;
    for (const Window& w : windows) {
      if (at < w.t1 - w.t0) {
        t = w.t0 + at;
        break;
      }
      at -= w.t1 - w.t0;
    }
    ShockHit h;
    h.t_s = t;
    h.force_n = d.u(f_lo, f_hi);
    const double x = d.u(x_lo, x_hi);
    h.distance_m[0] = std::max(0.05, std::fabs(x - sc.tool.lever_a_m.x));
    h.distance_m[1] = std::max(0.05, std::fabs(x - sc.tool.lever_b_m.x));
    h.direction = d.across();
    sc.shocks.push_back(h);
  }
  std::sort(sc.shocks.begin(), sc.shocks.end(), [](const ShockHit& a, const ShockHit& b) { return a.t_s < b.t_s; });
}

/// A magnet held at a unit (sensor frame) in [t_on, t_off]: distance in
/// [0.08, 0.40] m in any direction, moment 0.2-2.548 A m^2 (one of the
/// thesis's six stacked magnets to all six), any moment direction.
MagnetSpec held_magnet(Draws& d, int unit, double t_on, double t_off) {
  MagnetSpec m;
  m.frame = MagnetFrame::kSensor;
  m.anchor_unit = unit;
  m.position_m = d.u(0.08, 0.40) * d.direction();
  m.moment_dir = d.direction();
  m.moment_am2 = d.u(0.2, kThesisMagnetMomentAm2);
  m.windowed = true;
  m.t_on_s = t_on;
  m.t_off_s = t_off;
  m.ramp_s = std::min(d.u(0.3, 1.5), 0.5 * (t_off - t_on));
  return m;
}

/// A window of length [len_lo, len_hi] s starting in [lo, hi), cut at `end`.
Window draw_window(Draws& d, double lo, double hi, double len_lo, double len_hi, double end) {
  const double t0 = d.u(lo, std::max(lo, hi));
  return {t0, std::min(end, t0 + d.u(len_lo, len_hi))};
}

// ---------------------------------------------------------------- tools

/// The tool's timeline while a family lays it out: the base values reached
/// (to keep inclination in range and to place magnets) and the windows of
/// motion (where hits go).
struct ToolPlan {
  Scenario sc;
  double t_s = 0.0;
  double incl_deg = 90.0, azi_deg = 0.0, tf_deg = 0.0;
  double x0_m = 0.0, x0_min_m = 0.0, x0_max_m = 0.0;
  std::vector<Window> moving;
  double first_rest_s = 0.0;

  void add(const ToolMotionSpec& m) { sc.tool.motion.push_back(m); }
  void rest(Draws& d, double lo, double hi) { t_s += d.u(lo, hi); }
};

ToolPlan tool_start(Draws& d, double first_lo, double first_hi) {
  ToolPlan p;
  p.sc.kind = ScenarioKind::kTool;
  p.sc.mounting = ScenarioMounting::kTool;
  p.incl_deg = draw_tool_inclination(d);
  p.azi_deg = d.u(0.0, 360.0);
  p.tf_deg = d.u(0.0, 360.0);
  p.sc.tool.initial_inclination_deg = Draw::fixed(p.incl_deg);
  p.sc.tool.initial_azimuth_deg = Draw::fixed(p.azi_deg);
  p.sc.tool.initial_toolface_deg = Draw::fixed(p.tf_deg);
  p.first_rest_s = d.u(first_lo, first_hi);
  p.t_s = p.first_rest_s;
  return p;
}

/// A rotary phase of 15-30 s: the toolface turns at rpm in [rpm_lo, rpm_hi]
/// with stick-slip a in [0, a_max] (a_max keeps the peak (1 + a) * rate at
/// or below 950 deg/s while the mean allows it, up to 0.95) at 0.1-1 Hz;
/// penetration along x0 at 0.003-0.012 m/s (11-43 m/h); lateral vibration
/// on y0 and z0 of 0.5-3 m/s^2 at 5-50 Hz.
void rotary_phase(ToolPlan& p, Draws& d, double rpm_lo, double rpm_hi) {
  const double T = d.u(15.0, 30.0), t0 = p.t_s, t1 = t0 + T;
  const double rate = 6.0 * d.u(rpm_lo, rpm_hi);
  const double a_max = std::clamp(950.0 / rate - 1.0, 0.0, 0.95);
  const double ramp = d.u(1.0, 3.0);
  ToolMotionSpec r = tool_rate(ToolChannel::kToolface, t0, t1, rate, ramp);
  r.stick_slip = Draw::fixed(d.u(0.0, a_max));
  r.stick_slip_hz = Draw::fixed(d.u(0.1, 1.0));
  r.stick_slip_phase_deg = Draw::fixed(d.u(0.0, 360.0));
  p.add(r);
  const double v = d.u(0.003, 0.012);
  p.add(tool_rate(ToolChannel::kX0, t0, t1, v, 1.0));
  p.x0_m += v * (T - 1.0);
  for (ToolChannel c : {ToolChannel::kY0, ToolChannel::kZ0}) {
    p.add(tool_osc(c, t0 + 1.5, t1 - 1.0, d.u(5.0, 50.0), d.u(0.5, 3.0), AmplitudeKind::kAccel, d.u(0.0, 360.0),
                   1.0));
  }
  p.moving.push_back({t0 + ramp, t1 - ramp});
  p.t_s = t1;
}

/// A slide of 10-25 s: the toolface turned the short way to a set point in
/// [0, 360) over 2-5 s and held, the inclination built by -3..3 deg,
/// penetration 0.002-0.008 m/s.
void slide_phase(ToolPlan& p, Draws& d) {
  const double T = d.u(10.0, 25.0), t0 = p.t_s, t1 = t0 + T;
  p.add(tool_move(ToolChannel::kToolface, t0, t0 + d.u(2.0, 5.0), d.u(0.0, 360.0), true));
  p.incl_deg = std::clamp(p.incl_deg + d.u(-3.0, 3.0), 10.5, 169.5);
  p.add(tool_move(ToolChannel::kInclination, t0, t1, p.incl_deg));
  const double v = d.u(0.002, 0.008);
  p.add(tool_rate(ToolChannel::kX0, t0, t1, v, 1.0));
  p.x0_m += v * (T - 1.0);
  p.moving.push_back({t0, t1});
  p.t_s = t1;
}

/// Drilling: phases rotary (60 %) or slide, each followed by a survey
/// station of 6-12 s.
void drilling_family(Draws& d, int phases_lo, int phases_hi, double rpm_lo, double rpm_hi, ToolPlan& p) {
  p.sc.tool.md_axial = true;
  const int n = d.i(phases_lo, phases_hi);
  for (int k = 0; k < n; ++k) {
    if (d.chance(0.6)) {
      rotary_phase(p, d, rpm_lo, rpm_hi);
    } else {
      slide_phase(p, d);
    }
    p.rest(d, 6.0, 12.0);
  }
  p.sc.duration_s = p.t_s;
  // Bit hits: 0-5 of 200-600 N, 0.3-1.2 m below IMU B (the bit side).
  const double xb = p.sc.tool.lever_b_m.x;
  add_tool_hits(p.sc, d, d.i(0, 5), 200.0, 600.0, xb + 0.3, xb + 1.2, p.moving);
}

Scenario tool_rotary(Draws& d) {
  ToolPlan p = tool_start(d, 8.0, 15.0);
  drilling_family(d, 2, 4, 0.0, 200.0, p);
  draw_unit_residuals(p.sc, d);
  return p.sc;
}

/// Each unit's residual temperature coefficients (a calibration at the
/// start temperature leaves them): gyro 0.0005-0.003 deg/s/degC, accel
/// 0.005-0.03 mg/degC, mag 0.01-0.06 mgauss/degC, either sign.
void draw_thermal(Scenario& sc, Draws& d) {
  TempSpec T;
  T.ambient_c = d.u(15.0, 45.0);
  T.self_heating_c = 0.0;
  T.reference_c = T.ambient_c;
  T.ramp_c = d.u(20.0, std::min(70.0, 85.0 - T.ambient_c));  // the ADIS16448 runs to 85 degC
  T.ramp_start_s = d.u(5.0, 15.0);
  T.ramp_end_s = sc.duration_s - d.u(0.0, 10.0);
  for (UnitSpec& us : sc.units) {
    us.temp = T;
    us.gyro.tempco = d.sign() * d.u(0.0005, 0.003);
    us.accel.tempco = d.sign() * d.u(0.005e-3, 0.03e-3);
    us.mag.tempco = d.sign() * d.u(0.01, 0.06);
  }
}

/// A steady field on one magnetometer along its x_s (drill-string
/// magnetisation after the calibration): 10..max mgauss of either sign, with
/// up to +-5 mgauss across, appearing after the first rest over 1-3 s and
/// staying to the end.
FieldOffsetSpec axial_offset(Draws& d, int unit, double max_mgauss, double start_lo, double start_hi) {
  FieldOffsetSpec o;
  o.unit = unit;
  o.offset_mgauss = {d.sign() * d.u(10.0, max_mgauss), d.u(-5.0, 5.0), d.u(-5.0, 5.0)};
  o.start_s = d.u(start_lo, start_hi);
  o.ramp_s = d.u(1.0, 3.0);
  return o;
}

Scenario tool_thermal(Draws& d) {
  ToolPlan p = tool_start(d, 8.0, 15.0);
  drilling_family(d, 3, 5, 20.0, 150.0, p);
  draw_unit_residuals(p.sc, d);
  draw_thermal(p.sc, d);
  if (d.chance(0.5)) {
    p.sc.field_offsets.push_back(
        axial_offset(d, d.i(0, 1), 40.0, p.first_rest_s + 5.0, std::min(p.first_rest_s + 30.0, p.t_s - 20.0)));
  }
  return p.sc;
}

/// Hand-held bouts of 10-20 s, rests of 4-8 s between. The peaks are bounded
/// per channel so that |azimuth rate| + |toolface rate| <= 850 deg/s and
/// |inclination rate| <= 400 deg/s: |omega| stays under 1000 deg/s.
Scenario tool_freehand(Draws& d) {
  ToolPlan p = tool_start(d, 6.0, 10.0);
  const int bouts = d.i(2, 4);
  for (int b = 0; b < bouts; ++b) {
    const double T = d.u(10.0, 20.0), t0 = p.t_s, t1 = t0 + T;
    const bool sweep = d.chance(0.3);
    auto sub = [&](double lo, double hi) {  // a sub-window of the bout, lo-hi s long
      const double len = std::min(d.u(lo, hi), T - 1.0);
      const double s = d.u(t0 + 0.5, t1 - 0.5 - len);
      return Window{s, s + len};
    };
    // Base moves: a new inclination (peak <= 150 deg/s), an azimuth turn
    // (<= 150 deg/s, not in a sweep bout) and a roll of up to 1.5 turns
    // (<= 200 deg/s).
    {
      const double to = std::clamp(p.incl_deg + d.u(-90.0, 90.0), 10.5, 169.5);
      const double len = std::min(move_duration(to - p.incl_deg, 150.0, 1.5), T - 1.0);
      const double s = d.u(t0 + 0.5, t1 - 0.5 - len);
      p.add(tool_move(ToolChannel::kInclination, s, s + len, to));
      p.incl_deg = to;
    }
    if (!sweep) {
      const double delta = d.u(-180.0, 180.0);
      const double len = std::min(move_duration(delta, 150.0, 1.5), T - 1.0);
      const double s = d.u(t0 + 0.5, t1 - 0.5 - len);
      p.azi_deg += delta;
      p.add(tool_move(ToolChannel::kAzimuth, s, s + len, p.azi_deg));
    }
    {
      const double delta = d.u(-540.0, 540.0);
      const double len = std::min(move_duration(delta, 200.0, 1.5), T - 1.0);
      const double s = d.u(t0 + 0.5, t1 - 0.5 - len);
      p.tf_deg += delta;
      p.add(tool_move(ToolChannel::kToolface, s, s + len, p.tf_deg));
    }
    // Swings: inclination and azimuth <= 250 deg/s peak, toolface <= 150.
    const struct {
      ToolChannel c;
      double peak_dps;
    } swings[3] = {{ToolChannel::kInclination, 250.0}, {ToolChannel::kAzimuth, 250.0}, {ToolChannel::kToolface, 150.0}};
    for (const auto& s : swings) {
      const bool take = d.chance(0.7);
      const double f = d.u(0.3, 1.6), amp = d.u(3.0, 40.0), ph = d.u(0.0, 360.0), ramp = d.u(0.5, 2.0);
      if (!take || (sweep && s.c == ToolChannel::kAzimuth)) continue;
      p.add(tool_osc(s.c, t0, t1, f, std::min(amp, s.peak_dps / (2.0 * kPi * f)), AmplitudeKind::kAmplitude, ph,
                     ramp));
    }
    // Carries: the hand's position, 0.02-0.25 m at 0.5-1.6 Hz per NED axis.
    for (ToolChannel c : {ToolChannel::kNorth, ToolChannel::kEast, ToolChannel::kDown}) {
      const bool take = d.chance(0.6);
      const double f = d.u(0.5, 1.6), amp = d.u(0.02, 0.25), ph = d.u(0.0, 360.0);
      if (take) p.add(tool_osc(c, t0, t1, f, amp, AmplitudeKind::kAmplitude, ph, 1.0));
    }
    // A shake (40 %): 3-6 s at 2-3 Hz, 5-20 m/s^2 across, toolface 2-5 deg
    // (<= 94 deg/s).
    if (d.chance(0.4)) {
      const Window w = sub(3.0, 6.0);
      for (ToolChannel c : {ToolChannel::kY0, ToolChannel::kZ0}) {
        p.add(tool_osc(c, w.t0, w.t1, d.u(2.0, 3.0), d.u(5.0, 20.0), AmplitudeKind::kAccel, d.u(0.0, 360.0), 0.5));
      }
      p.add(tool_osc(ToolChannel::kToolface, w.t0, w.t1, d.u(2.0, 3.0), d.u(2.0, 5.0), AmplitudeKind::kAmplitude,
                     d.u(0.0, 360.0), 0.5));
    }
    // An azimuth sweep (30 %): 4-8 s at 1-1.5 Hz, peak rate 200-400 deg/s.
    if (sweep) {
      const Window w = sub(4.0, 8.0);
      p.add(tool_osc(ToolChannel::kAzimuth, w.t0, w.t1, d.u(1.0, 1.5), d.u(200.0, 400.0), AmplitudeKind::kRate,
                     d.u(0.0, 360.0), 1.0));
    }
    p.moving.push_back({t0, t1});
    p.t_s = t1;
    p.rest(d, 4.0, 8.0);
  }
  p.sc.duration_s = p.t_s;
  // Knocks by hand: 0-3 of 50-300 N anywhere along the tool.
  add_tool_hits(p.sc, d, d.i(0, 3), 50.0, 300.0, -0.6, 0.6, p.moving);
  draw_unit_residuals(p.sc, d);
  return p.sc;
}

/// Turns between stations (4-10 s each, rests of 4-8 s), and one of the
/// disturbance kinds (a second with 30 %): a magnet held at A, at B, one at
/// each, one between them; a steady axial field on one unit; a sustained
/// rotation about the vertical past a magnet fixed in the room.
Scenario tool_magnetic(Draws& d) {
  ToolPlan p = tool_start(d, 8.0, 12.0);
  // IMU A 0-0.3 m behind the reference point (the centre of rotation), B
  // 0.6 m beyond A (the fusion's D); no translation, so a room-fixed magnet
  // placed against the circles stays where it was placed.
  const double a = d.u(0.0, 0.3);
  p.sc.tool.lever_a_m = {-a, 0.0, 0.0};
  p.sc.tool.lever_b_m = {0.6 - a, 0.0, 0.0};
  enum Kind { kMagnetA, kMagnetB, kMagnetBoth, kMagnetBetween, kAxial, kRotating, kKinds };
  const int first = d.i(0, kKinds - 1);
  const int second = d.chance(0.3) ? d.i(0, kKinds - 1) : -1;
  auto has = [&](int k) { return first == k || second == k; };
  const int turns = d.i(3, 5);
  const int rotation_at = has(kRotating) ? d.i(0, turns) : -1;
  Window rotation{0.0, 0.0};
  Vec3 fixed_magnet_ned;
  for (int k = 0; k <= turns; ++k) {
    if (k == rotation_at) {
      // 20-90 deg/s about the vertical, 2-6 turns (at most 40 s).
      const double rate = d.sign() * d.u(20.0, 90.0), ramp = d.u(1.0, 2.0);
      const double n = std::min(d.u(2.0, 6.0), (40.0 - ramp) * std::fabs(rate) / 360.0);
      const double T = n * 360.0 / std::fabs(rate) + ramp;
      rotation = {p.t_s, p.t_s + T};
      p.add(tool_rate(ToolChannel::kAzimuth, rotation.t0, rotation.t1, rate, ramp));
      p.azi_deg += rate * (T - ramp);
      // The magnet 0.1-0.3 m outside the circle of IMU B (radius b sin I
      // about the vertical through the reference point, b cos I below it),
      // at any heading, 0.2-1 A m^2.
      const double b = p.sc.tool.lever_b_m.x, I = p.incl_deg * kRadPerDeg;
      const double R = b * std::sin(I) + d.u(0.1, 0.3), h = d.u(0.0, 360.0) * kRadPerDeg;
      fixed_magnet_ned = {R * std::cos(h), R * std::sin(h), -b * std::cos(I) + d.u(-0.05, 0.05)};
      p.moving.push_back(rotation);
      p.t_s = rotation.t1;
      p.rest(d, 4.0, 8.0);
      continue;
    }
    if (k == turns) break;
    const double T = d.u(4.0, 10.0), t0 = p.t_s, t1 = t0 + T;
    const int which = d.i(1, 7);  // bit mask: inclination, azimuth, toolface
    if (which & 1) {
      p.incl_deg = std::clamp(p.incl_deg + d.u(-30.0, 30.0), 10.5, 169.5);
      p.add(tool_move(ToolChannel::kInclination, t0, t1, p.incl_deg));
    }
    if (which & 2) {
      p.azi_deg += d.u(-120.0, 120.0);
      p.add(tool_move(ToolChannel::kAzimuth, t0, t1, p.azi_deg));
    }
    if (which & 4) {
      p.tf_deg += d.u(-360.0, 360.0);
      p.add(tool_move(ToolChannel::kToolface, t0, t1, p.tf_deg));
    }
    p.moving.push_back({t0, t1});
    p.t_s = t1;
    p.rest(d, 4.0, 8.0);
  }
  const double dur = p.t_s;
  p.sc.duration_s = dur;
  const double from = p.first_rest_s;
  auto window = [&]() { return draw_window(d, from, dur - 8.0, 3.0, 15.0, dur - 1.0); };
  if (has(kMagnetA) || has(kMagnetBoth)) {
    const Window w = window();
    p.sc.magnets.push_back(held_magnet(d, 0, w.t0, w.t1));
  }
  if (has(kMagnetB) || has(kMagnetBoth)) {
    const Window w = window();
    p.sc.magnets.push_back(held_magnet(d, 1, w.t0, w.t1));
  }
  if (has(kMagnetBetween)) {
    // Held at A's side, between the units: about halfway along, 0.06-0.25 m
    // off the axis: both see it at about the same distance.
    const Window w = window();
    MagnetSpec m = held_magnet(d, 0, w.t0, w.t1);
    m.position_m = Vec3{0.3 + d.u(-0.1, 0.1), 0.0, 0.0} + d.u(0.06, 0.25) * d.across();
    p.sc.magnets.push_back(m);
  }
  if (has(kAxial)) p.sc.field_offsets.push_back(axial_offset(d, d.i(0, 1), 60.0, from, std::min(from + 20.0, dur - 10.0)));
  if (has(kRotating)) {
    MagnetSpec m;
    m.frame = MagnetFrame::kEarth;
    m.position_m = fixed_magnet_ned;
    m.moment_dir = d.direction();
    m.moment_am2 = d.u(0.2, 1.0);
    m.windowed = true;
    m.t_on_s = rotation.t0 + 1.0;
    m.t_off_s = rotation.t1 - 1.0;
    m.ramp_s = 1.0;
    p.sc.magnets.push_back(m);
  }
  add_tool_hits(p.sc, d, d.i(0, 3), 100.0, 500.0, -1.0, 1.0, p.moving);
  draw_unit_residuals(p.sc, d);
  return p.sc;
}

/// Logging runs of 10-25 s along the hole (x0) at 0.1-1 m/s, down (70 %) or
/// up, the cable's torque turning the toolface at up to 30 deg/s, the hole
/// bending by up to 5 deg of inclination and 10 of azimuth, bumps across at
/// 2-15 Hz; stops of 5-10 s. Magnetised joints fixed in the hole, 0.1-0.3 m
/// off its axis where the runs pass them (not within 1 m of the start).
Scenario tool_wireline(Draws& d) {
  ToolPlan p = tool_start(d, 8.0, 12.0);
  p.sc.tool.md_axial = true;
  const int runs = d.i(2, 4);
  for (int k = 0; k < runs; ++k) {
    const double T = d.u(10.0, 25.0), t0 = p.t_s, t1 = t0 + T;
    const double v = (d.chance(0.7) ? 1.0 : -1.0) * d.u(0.1, 1.0), ramp = d.u(1.0, 3.0);
    p.add(tool_rate(ToolChannel::kX0, t0, t1, v, ramp));
    p.x0_m += v * (T - ramp);
    p.x0_min_m = std::min(p.x0_min_m, p.x0_m);
    p.x0_max_m = std::max(p.x0_max_m, p.x0_m);
    p.add(tool_rate(ToolChannel::kToolface, t0, t1, d.u(-30.0, 30.0), ramp));
    p.incl_deg = std::clamp(p.incl_deg + d.u(-5.0, 5.0), 10.5, 169.5);
    p.add(tool_move(ToolChannel::kInclination, t0, t1, p.incl_deg));
    p.azi_deg += d.u(-10.0, 10.0);
    p.add(tool_move(ToolChannel::kAzimuth, t0, t1, p.azi_deg));
    for (ToolChannel c : {ToolChannel::kY0, ToolChannel::kZ0}) {
      p.add(tool_osc(c, t0 + 1.0, t1 - 1.0, d.u(2.0, 15.0), d.u(0.5, 4.0), AmplitudeKind::kAccel, d.u(0.0, 360.0),
                     0.5));
    }
    p.moving.push_back({t0, t1});
    p.t_s = t1;
    p.rest(d, 5.0, 10.0);
  }
  p.sc.duration_s = p.t_s;
  const double I = p.sc.tool.initial_inclination_deg.value() * kRadPerDeg;
  const double A = p.sc.tool.initial_azimuth_deg.value() * kRadPerDeg;
  const Vec3 axis{std::sin(I) * std::cos(A), std::sin(I) * std::sin(A), -std::cos(I)};  // x_s at t = 0
  const int joints = d.i(1, 4);
  for (int k = 0; k < joints; ++k) {
    const double s = d.u(p.x0_min_m - 0.3, p.x0_max_m + 0.3);
    const double r = d.u(0.1, 0.3);
    const Vec3 off = d.perpendicular(axis);
    const Vec3 dir = d.direction();
    const double moment = d.u(0.2, 2.0);
    if (std::fabs(s) < 1.0) continue;  // the start's rest stays undisturbed
    MagnetSpec m;
    m.frame = MagnetFrame::kEarth;
    m.position_m = s * axis + r * off;
    m.moment_dir = dir;
    m.moment_am2 = moment;
    m.windowed = true;
    m.t_on_s = 5.0;
    m.t_off_s = p.sc.duration_s;
    m.ramp_s = 0.5;
    p.sc.magnets.push_back(m);
  }
  add_tool_hits(p.sc, d, d.i(0, 3), 100.0, 400.0, -1.0, 1.0, p.moving);
  draw_unit_residuals(p.sc, d);
  return p.sc;
}

// ---------------------------------------------------------------- rig

struct RigMove {
  double t0, t1;
  double ty0, ty1, tz0, tz1;  // deg
};

/// The rig's timeline: arms A 0.3-0.5 m and B 0.5-0.7 m beyond it; a first
/// rest of 8-12 s, then 2-5 moves (a raise 35 %, a turn 35 %, both at once)
/// at mean rates of 5-25 deg/s, raises to 0-120 deg and turns by 20-180 deg,
/// quintic or septic, each followed by a rest of 3-10 s.
Scenario rig_start(Draws& d, std::vector<RigMove>& moves, double& first_rest_s) {
  Scenario sc;
  sc.kind = ScenarioKind::kRig;
  sc.mounting = ScenarioMounting::kRig;
  sc.rig.rho_a_m = d.u(0.3, 0.5);
  sc.rig.rho_b_m = sc.rig.rho_a_m + d.u(0.5, 0.7);
  double ty = d.u(0.0, 90.0), tz = d.u(0.0, 360.0);
  sc.rig.inclination_deg.initial = ty;
  sc.rig.azimuth_deg.initial = tz;
  first_rest_s = d.u(8.0, 12.0);
  double t = first_rest_s;
  const int n = d.i(2, 5);
  for (int k = 0; k < n; ++k) {
    const double p = d.u(0.0, 1.0);
    const bool raise = p < 0.35 || p >= 0.7, turn = p >= 0.35;
    double to_y = ty, to_z = tz;
    if (raise) {
      to_y = d.u(0.0, 120.0);
      if (std::fabs(to_y - ty) < 10.0) to_y = ty + (ty < 60.0 ? 30.0 : -30.0);
    }
    if (turn) to_z = tz + d.sign() * d.u(20.0, 180.0);
    const double rate = d.u(5.0, 25.0);
    const double T = std::max(2.0, std::max(std::fabs(to_y - ty), std::fabs(to_z - tz)) / rate);
    const Blend blend = d.chance(0.5) ? Blend::kSeptic : Blend::kQuintic;
    if (raise) sc.rig.inclination_deg.segments.push_back({t, t + T, to_y, blend});
    if (turn) sc.rig.azimuth_deg.segments.push_back({t, t + T, to_z, blend});
    moves.push_back({t, t + T, ty, to_y, tz, to_z});
    ty = to_y;
    tz = to_z;
    t += T + d.u(3.0, 10.0);
  }
  sc.duration_s = t + d.u(2.0, 5.0);
  return sc;
}

/// `n` hits of [f_lo, f_hi] N at times in the windows, the impact point
/// along the arm 0 to 0.2 m beyond B, hit across the arm.
void add_rig_hits(Scenario& sc, Draws& d, int n, double f_lo, double f_hi, const std::vector<Window>& windows) {
  for (int k = 0; k < n && !windows.empty(); ++k) {
    const Window& w = windows[static_cast<size_t>(d.i(0, static_cast<int>(windows.size()) - 1))];
    ShockHit h;
    h.t_s = d.u(w.t0, w.t1);
    h.force_n = d.u(f_lo, f_hi);
    const double x = d.u(0.0, sc.rig.rho_b_m + 0.2);
    h.distance_m[0] = std::max(0.05, std::fabs(x - sc.rig.rho_a_m));
    h.distance_m[1] = std::max(0.05, std::fabs(x - sc.rig.rho_b_m));
    h.direction = d.across();
    sc.shocks.push_back(h);
  }
  std::sort(sc.shocks.begin(), sc.shocks.end(), [](const ShockHit& a, const ShockHit& b) { return a.t_s < b.t_s; });
}

/// 0-2 magnets held at A, at B or between them (as case1 and case2), 2-6 s
/// windows anywhere after the first rest; 0-4 hits of 200-500 N anywhere
/// after it.
Scenario rig_random(Draws& d) {
  std::vector<RigMove> moves;
  double first = 0.0;
  Scenario sc = rig_start(d, moves, first);
  const double dur = sc.duration_s;
  const int magnets = d.i(0, 2);
  for (int k = 0; k < magnets; ++k) {
    const Window w = draw_window(d, first, dur - 3.0, 2.0, 6.0, dur - 0.5);
    const int where = d.i(0, 2);
    MagnetSpec m = held_magnet(d, where == 1 ? 1 : 0, w.t0, w.t1);
    if (where == 2) {
      const double D = sc.rig.rho_b_m - sc.rig.rho_a_m;
      m.position_m = Vec3{0.5 * D + d.u(-0.1, 0.1), 0.0, 0.0} + d.u(0.08, 0.25) * d.across();
    }
    sc.magnets.push_back(m);
  }
  add_rig_hits(sc, d, d.i(0, 4), 200.0, 500.0, {{first, dur - 0.5}});
  draw_unit_residuals(sc, d);
  return sc;
}

/// 1-2 magnets fixed in the room 0.12-0.35 m from the position IMU B (70 %)
/// or A takes halfway through a move, 0.2-1 A m^2, in place from 0.5-1.5 s
/// before the move to as long after it; 1-3 hits of 200-500 N during moves.
Scenario rig_passing(Draws& d) {
  std::vector<RigMove> moves;
  double first = 0.0;
  Scenario sc = rig_start(d, moves, first);
  const double dur = sc.duration_s;
  const int magnets = d.i(1, 2);
  for (int k = 0; k < magnets; ++k) {
    const RigMove& mv = moves[static_cast<size_t>(d.i(0, static_cast<int>(moves.size()) - 1))];
    const double rho = d.chance(0.7) ? sc.rig.rho_b_m : sc.rig.rho_a_m;
    // Halfway through the blend both angles are at their midpoints.
    const double ty = 0.5 * (mv.ty0 + mv.ty1) * kRadPerDeg, tz = 0.5 * (mv.tz0 + mv.tz1) * kRadPerDeg;
    const Vec3 u{std::sin(ty) * std::cos(tz), std::sin(ty) * std::sin(tz), -std::cos(ty)};
    // Beside the path, not on it: in the plane across the direction of
    // motion (the arm's normal n and u itself, outward or inward), so the
    // IMU passes the magnet at its closest there.
    const Vec3 tangent = (mv.ty1 - mv.ty0) * Vec3{std::cos(ty) * std::cos(tz), std::cos(ty) * std::sin(tz), std::sin(ty)} +
                         (mv.tz1 - mv.tz0) * Vec3{-std::sin(ty) * std::sin(tz), std::sin(ty) * std::cos(tz), 0.0};
    const Vec3 n = cross(u, tangent);
    const Vec3 side = d.across();  // (0, a, b): a along n, b along u
    const Vec3 off = norm(n) > 1e-6 * norm(tangent) && norm(n) > 1e-9
                         ? normalized(side.y * normalized(n) + side.z * u)
                         : d.perpendicular(u);
    MagnetSpec m;
    m.frame = MagnetFrame::kEarth;
    m.position_m = rho * u + d.u(0.12, 0.35) * off;
    m.moment_dir = d.direction();
    m.moment_am2 = d.u(0.2, 1.0);
    m.windowed = true;
    m.t_on_s = std::max(5.0, mv.t0 - d.u(0.5, 1.5));
    m.t_off_s = std::min(dur, mv.t1 + d.u(0.5, 1.5));
    m.ramp_s = 0.5;
    sc.magnets.push_back(m);
  }
  std::vector<Window> during;
  for (const RigMove& mv : moves) during.push_back({mv.t0, mv.t1});
  add_rig_hits(sc, d, d.i(1, 3), 200.0, 500.0, during);
  draw_unit_residuals(sc, d);
  return sc;
}

}  // namespace

const std::vector<FamilyInfo>& scenario_families() { return kFamilies; }

const FamilyInfo* find_family(const std::string& name) {
  for (const FamilyInfo& f : kFamilies) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

Scenario draw_family(const std::string& name, uint64_t seed) {
  const FamilyInfo* info = find_family(name);
  if (info == nullptr) {
    std::string known;
    for (const FamilyInfo& f : kFamilies) known += (known.empty() ? "" : ", ") + std::string(f.name);
    throw ScenarioError("unknown family '" + name + "' (families: " + known + ")");
  }
  Draws d(seed, name);
  Scenario sc;
  const std::string n = info->name;
  if (n == "tool_rotary") sc = tool_rotary(d);
  else if (n == "tool_freehand") sc = tool_freehand(d);
  else if (n == "tool_magnetic") sc = tool_magnetic(d);
  else if (n == "rig_random") sc = rig_random(d);
  else if (n == "tool_thermal") sc = tool_thermal(d);
  else if (n == "tool_wireline") sc = tool_wireline(d);
  else sc = rig_passing(d);
  sc.name = n;
  sc.description = std::string(info->description) + " (seed " + std::to_string(seed) + ")";
  // Through the scenario file form: the draw passes every check a file
  // does, and equals what its params file reads back as.
  const std::string origin = "family " + n + " seed " + std::to_string(seed);
  Scenario out = parse_scenario(scenario_to_toml(sc, seed), origin);
  out.source = origin;
  return out;
}

}  // namespace probe::sim
