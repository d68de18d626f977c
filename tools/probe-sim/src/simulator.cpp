#include "probe_sim/simulator.hpp"

#include <cmath>

namespace probe::sim {

namespace {

MotionAxis axis_of(const AxisSpec& a) { return MotionAxis(a.initial, a.segments); }

/// Field: the cart's arc length against time (first rest, then move + rest).
MotionAxis cart_arc(const FieldSpec& f) {
  std::vector<AxisSegment> segs;
  for (int k = 1; k < f.stations; ++k) {
    AxisSegment s;
    s.t0_s = f.first_rest_s + static_cast<double>(k - 1) * (f.move_s + f.rest_s);
    s.t1_s = s.t0_s + f.move_s;
    s.to = static_cast<double>(k) * f.spacing_m;
    segs.push_back(s);
  }
  return MotionAxis(0.0, segs);
}

/// |v_A| integrated over [t0, t1]: 5-point Gauss-Legendre.
double arc_length(const Trajectory& tr, double t0, double t1) {
  static constexpr double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                                  0.9061798459386640};
  static constexpr double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                                  0.2369268850561891, 0.2369268850561891};
  const double h = 0.5 * (t1 - t0), m = 0.5 * (t0 + t1);
  double sum = 0.0;
  for (int i = 0; i < 5; ++i) sum += w[i] * norm(tr.eval(m + h * x[i]).unit_vel_mps(0));
  return h * sum;
}

}  // namespace

Simulator::Simulator(const Scenario& scenario, uint64_t seed, SimOptions options)
    : sc_(scenario), seed_(seed), opt_(options), gnss_rng_(seed, "field.gnss") {
  for (int u = 0; u < 2; ++u) {
    sc_.units[static_cast<size_t>(u)] = resolve_unit_spec(sc_.units[static_cast<size_t>(u)], seed, u);
  }
  if (sc_.kind == ScenarioKind::kTool) {
    sc_.tool = resolve_tool_spec(sc_.tool, seed);
    traj_ = std::make_unique<ToolTrajectory>(tool_motion_of(sc_.tool));
  } else if (sc_.kind == ScenarioKind::kRig) {
    traj_ = std::make_unique<RigTrajectory>(axis_of(sc_.rig.inclination_deg), axis_of(sc_.rig.azimuth_deg),
                                            axis_of(sc_.rig.stage_m), sc_.rig.stage_dir_ned, sc_.rig.rho_a_m,
                                            sc_.rig.rho_b_m, axis_of(sc_.rig.roll_deg));
  } else {
    traj_ = std::make_unique<CartTrajectory>(sc_.field.path, cart_arc(sc_.field), sc_.field.separation_m);
    RandomStream roll(seed, "field.roll_measure");
    for (int k = 0; k < sc_.field.stations; ++k) {
      roll_error_m_.push_back(k == 0 ? 0.0 : sc_.field.roll_measure_sigma_m * roll.normal());
    }
  }
  for (MagnetSpec& m : sc_.magnets) {
    if (m.station >= 0) {
      if (sc_.kind != ScenarioKind::kField) throw ScenarioError(sc_.source + ": magnet station only for field runs");
      const auto [a, b] = station_rest_s(m.station);
      m.t_on_s = a;
      m.t_off_s = b;
      m.windowed = true;
    }
  }
  magnets_ = std::make_unique<MagnetField>(opt_.magnets ? sc_.magnets : std::vector<MagnetSpec>{});
  field_offsets_ = std::make_unique<FieldOffsets>(opt_.magnets ? sc_.field_offsets : std::vector<FieldOffsetSpec>{});
  shocks_ = std::make_unique<ShockModel>(sc_.shock_model, opt_.shocks ? sc_.shocks : std::vector<ShockHit>{});
  for (int u = 0; u < 2; ++u) {
    imus_.emplace_back(sc_.units[static_cast<size_t>(u)], seed, u, 1.0 / kSampleRate_hz, opt_.sensor_errors);
  }
  // Earth field (DESIGN.md §4): horizontal towards magnetic north, vertical down.
  const double bv_nT = std::sqrt(sc_.field_total_nT * sc_.field_total_nT -
                                 sc_.field_horizontal_nT * sc_.field_horizontal_nT);
  b_ned_ = {sc_.field_horizontal_nT / 100.0, 0.0, bv_nT / 100.0};
  if (sc_.earth_rate) {
    const double lat = sc_.latitude_deg * kRadPerDeg;
    w_earth_ned_dps_ = (kEarthRate_radps * kDegPerRad) * Vec3{std::cos(lat), 0.0, -std::sin(lat)};
  }
  ticks_ = static_cast<size_t>(std::floor(sc_.duration_s * kSampleRate_hz + 1e-9)) + 1;
  if (sc_.kind == ScenarioKind::kField) {
    const double h = sc_.field.gnss_horizontal_sigma_m, v = sc_.field.gnss_vertical_sigma_m;
    gnss_err_m_ = {h * gnss_rng_.normal(), h * gnss_rng_.normal(), v * gnss_rng_.normal()};
  }
}

std::pair<double, double> Simulator::station_rest_s(int k) const {
  const FieldSpec& f = sc_.field;
  if (k <= 0) return {0.0, f.first_rest_s};
  const double end = f.first_rest_s + static_cast<double>(k) * (f.move_s + f.rest_s);
  return {end - f.rest_s, end};
}

PhysicalInput Simulator::ideal_input(const BodyState& s, int unit) const {
  PhysicalInput in;
  in.rate_dps = kDegPerRad * (s.general ? s.omega_s_radps : body_rate_radps(s.ang)) + s.R * w_earth_ned_dps_;
  // Specific force f = a - g (NED, g = +9.80665 m/s^2 on D), in g, sensor axes.
  const Vec3 f_ned = s.unit_acc_mps2(unit) - Vec3{0.0, 0.0, kG_mps2};
  in.accel_g = (1.0 / kG_mps2) * (s.R * f_ned);
  in.field_mgauss = s.R * b_ned_;
  return in;
}

void Simulator::step(SampleRow& row, TruthRow& truth) {
  const size_t k = next_++;
  const double t = tick_time_s(k);
  const BodyState s = traj_->eval(t);
  row = SampleRow{};
  row.t_s = t;
  // A rate sample is the mean rate over the tick that ends at it (the
  // device's decimation averages its 819.2 Hz samples; taken here at the
  // midpoints of the four sub-intervals, so the mean is exact to O(dt^3));
  // the accelerometer and magnetometer samples are the instant's. This is
  // the timing real recordings show and fusion::Ahrs assumes by default
  // (Ahrs::Settings::gyro_lag_ticks 0.5, sample_lag_ticks 0).
  BodyState mid[4];
  for (int j = 0; j < 4; ++j) mid[j] = traj_->eval(t - (static_cast<double>(j) + 0.5) / kInternalRate_hz);
  for (int u = 0; u < 2; ++u) {
    PhysicalInput in = ideal_input(s, u);
    Vec3 rate{};
    for (const BodyState& m : mid) rate += 0.25 * ideal_input(m, u).rate_dps;
    in.rate_dps = rate;
    if (!magnets_->empty()) in.field_mgauss += magnets_->at_unit(s, u);
    if (!field_offsets_->empty()) in.field_mgauss += field_offsets_->at_unit(t, u);
    if (!shocks_->empty()) {
      // The device averages its last four 819.2 Hz samples into each output.
      for (int j = 0; j < 4; ++j) {
        const ShockEffect e = shocks_->at(t - static_cast<double>(j) / kInternalRate_hz, u);
        in.shock_gyro_dps += 0.25 * e.gyro_dps;
        in.shock_accel_g += 0.25 * e.accel_g;
        in.shock_mag_mgauss += 0.25 * e.mag_mgauss;
      }
    }
    UnitSample us = imus_[static_cast<size_t>(u)].apply(t, in);
    if (sc_.units[static_cast<size_t>(u)].present) (u == 0 ? row.a : row.b) = us;
  }
  const double stretch = 1.0 + sc_.md_stretch_m_per_km / 1000.0;
  truth = TruthRow{};
  truth.t_s = t;
  truth.azimuth_deg = wrap360(s.ang.tz * kDegPerRad);
  truth.inclination_deg = s.ang.ty * kDegPerRad;
  Vec3 pa = s.unit_pos_m(0), pb = s.unit_pos_m(1);
  if (sc_.kind == ScenarioKind::kTool) {
    // Tool file (DESIGN.md §5): tool-axis azimuth, inclination of x_s from Up,
    // gravity toolface, every tick a reference; positions from the start point.
    const ToolAnglesDeg ang = tool_angles_deg(s.R);
    truth.tool_form = true;
    truth.azimuth_deg = ang.azimuth;
    truth.inclination_deg = ang.inclination;
    truth.toolface_deg = ang.toolface;
    truth.valid = true;
    truth.have_position = {true, true};
    if (sc_.tool.md_axial) {
      const Vec3 x0 = static_cast<const ToolTrajectory&>(*traj_).initial_axes().row[0];
      row.md_m = (sc_.tool.initial_md_m + dot(s.ref_pos_m, x0)) * stretch;
    }
  } else if (sc_.kind == ScenarioKind::kRig) {
    if (k > 0) md_true_m_ += arc_length(*traj_, prev_t_s_, t);
    row.md_m = md_true_m_ * stretch;
  } else {
    const FieldSpec& f = sc_.field;
    for (int st = 0; st < f.stations; ++st) {
      const auto [a, b] = station_rest_s(st);
      if (t >= a - 1e-9 && t <= b + 1e-9) {
        const double err = opt_.truth_noise ? roll_error_m_[static_cast<size_t>(st)] : 0.0;
        row.md_m = (static_cast<double>(st) * f.spacing_m + err) * stretch;
        break;
      }
    }
    if (opt_.truth_noise) {
      // One receiver on the cart; its error is a first-order Gauss-Markov
      // process per axis (N and E at the horizontal sigma, D at the vertical).
      if (k > 0) {
        const double dt = 1.0 / kSampleRate_hz;
        const double phi = f.gnss_correlation_s > 0.0 ? std::exp(-dt / f.gnss_correlation_s) : 0.0;
        const double q = std::sqrt(1.0 - phi * phi);
        const double h = f.gnss_horizontal_sigma_m, v = f.gnss_vertical_sigma_m;
        gnss_err_m_ = {phi * gnss_err_m_.x + q * h * gnss_rng_.normal(),
                       phi * gnss_err_m_.y + q * h * gnss_rng_.normal(),
                       phi * gnss_err_m_.z + q * v * gnss_rng_.normal()};
      }
      pa += gnss_err_m_;
      pb += gnss_err_m_;
    }
  }
  // Dynamic acceleration of each unit in its sensor axes, g (truth extension
  // columns, DESIGN.md §5): the acceleration-correction teaching signal.
  truth.have_dyn = true;
  truth.a_dyn_g = ((1.0 / kG_mps2) * (s.R * s.unit_acc_mps2(0))).to_array();
  truth.b_dyn_g = ((1.0 / kG_mps2) * (s.R * s.unit_acc_mps2(1))).to_array();
  truth.a_ned_m = pa.to_array();
  truth.b_ned_m = pb.to_array();
  prev_t_s_ = t;
}

}  // namespace probe::sim
