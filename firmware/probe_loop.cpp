#include "firmware/probe_loop.hpp"

namespace firmware {

ProbeLoop::ProbeLoop(hal::Clock& clock, const ImuPorts& a, const ImuPorts& b,
                     const LoopSettings& settings)
    : clock_(clock),
      ports_{a, b},
      settings_(settings),
      driver_a_(*a.spi, clock, a.reset, settings.driver),
      driver_b_(*b.spi, clock, b.reset, settings.driver),
      drivers_{&driver_a_, &driver_b_} {
  start_mounting(settings.orientation, true);
  fusion::DadKf::Settings dad = settings.dadkf;
  dad.geometry = core_.settings().geometry;
  dad.dt_s = core_.settings().dt_s;
  if (dadkf_.init(dad) != fusion::DadKf::Status::kOk) settings_adjusted_ |= kAdjustedDadkf;
  if (survey_.init(settings.survey) != fusion::SurveyTaker::Status::kOk) settings_adjusted_ |= kAdjustedSurvey;
  fusion::Ahrs::Settings ahrs = settings.ahrs;
  ahrs.dt_s = core_.settings().dt_s;
  ahrs.declination_deg = core_.settings().declination_deg;
  ahrs.latitude_deg = core_.settings().latitude_deg;
  ahrs.earth_rate = core_.settings().earth_rate_compensation;
  for (int u = 0; u < kUnits; ++u) {
    ahrs.lever_arm_m = fusion::axis_offset_m(core_.settings().geometry, u);
    if (ahrs_[u].init(ahrs) != fusion::Ahrs::Status::kOk) settings_adjusted_ |= kAdjustedAhrs;
  }
  fusion::MagConsistency::Settings mc;
  mc.dt_s = ahrs.dt_s;
  mc.mag_norm_frac = ahrs.mag_norm_frac;
  mc.mag_dip_deg = ahrs.mag_dip_deg;
  mag_check_.init(mc);
  for (int u = 0; u < kUnits; ++u) {
    if (fusion::calib::check_axis_map(settings_.unit_axes[u]) != nullptr) {
      settings_.unit_axes[u] = fusion::calib::AxisMap{};
      settings_adjusted_ |= kAdjustedAxes;
    }
  }
  fold_unit_axes();
}

void ProbeLoop::fold_unit_axes() {
  for (int u = 0; u < kUnits; ++u) {
    applied_[u] = fusion::calib::in_tool_axes(calibration_.set.unit[static_cast<size_t>(u)], settings_.unit_axes[u]);
  }
}

void ProbeLoop::start_mounting(const fusion::OrientationCore::Settings& orientation_in, bool restart_slf) {
  fusion::OrientationCore::Settings orientation = orientation_in;
  // A tool rolls: the rig's no-roll constraint holds only on the rig.
  orientation.no_roll_constraint = tool_mounting() ? false : settings_.orientation.no_roll_constraint;
  if (core_.init(orientation) != fusion::OrientationCore::Status::kOk) settings_adjusted_ |= kAdjustedOrientation;
  fusion::ShockGate::Settings gate = settings_.shock_gate;
  gate.dt_s = core_.settings().dt_s;
  // The shock gate's hit test (| |f| - 1 g | beyond a threshold) is the rig's:
  // on a tool a hand's or the string's acceleration trips it and it holds
  // stale rates. The full-attitude filters take the raw rates.
  if (tool_mounting()) gate.enabled = false;
  if (!shock_.init(gate)) settings_adjusted_ |= kAdjustedShockGate;
  if (!restart_slf) return;
  fusion::Slf::Settings slf = settings_.slf;
  slf.dt_s = core_.settings().dt_s;
  if (slf_.init(slf) != fusion::Slf::Status::kOk) settings_adjusted_ |= kAdjustedSlf;
  fusion::SlKf::Settings slkf = settings_.slkf;
  slkf.dt_s = core_.settings().dt_s;
  if (slkf_.init(slkf) != fusion::SlKf::Status::kOk) settings_adjusted_ |= kAdjustedSlkf;
  reported_slf_ = slf_.output();
  reported_slkf_ = slkf_.output();
}

fusion::calib::BlobStatus ProbeLoop::load_calibration(hal::NvStorage* storage) {
  // The longest blob version, or the whole storage when it is shorter (a
  // storage sized for version 1): parse() reads the blob's own length.
  uint8_t bytes[fusion::calib::kMaxBlobSize];
  size_t n = 0;
  if (storage != nullptr) {
    const size_t want = storage->size() < sizeof bytes ? storage->size() : sizeof bytes;
    if (storage->read(0, bytes, want) == hal::Status::kOk) n = want;
  }
  calibration_ = fusion::calib::load(std::span<const uint8_t>(bytes, n));
  fold_unit_axes();
  return calibration_.status;
}

int ProbeLoop::rate_donee(const fusion::ImuInput (&in)[kUnits]) const {
  // The hit levels are the last tick's (a hit's first tick is its own:
  // its false turn builds up over the hit, not in its first 5 ms).
  float level[kUnits], peak[kUnits];
  for (int u = 0; u < kUnits; ++u) {
    level[u] = ahrs_[u].hit_level_g();
    peak[u] = mathf::max_abs(fusion::Vec3f{in[u].gyro_dps[0], in[u].gyro_dps[1], in[u].gyro_dps[2]});
  }
  const fusion::Ahrs::Settings& s = ahrs_[0].settings();
  const float clip = 0.98f * s.gyro_range_dps;
  for (int u = 0; u < kUnits; ++u) {
    const int o = 1 - u;
    if (peak[o] >= clip) continue;  // the other's rate is no better
    if (peak[u] >= clip) return u;
    if (level[u] > s.hit_g && level[u] > 2.0f * level[o]) return u;
  }
  return -1;
}

int ProbeLoop::fusion_steps(int64_t t_ns) {
  // The fusion's clock runs in half nanoseconds, where one period (1/204.8 s)
  // is a whole number, so the rounding of each tick's count carries over to
  // the next instead of adding up: a unit read every 2.05 periods (its
  // watchdog and the read) gets 2, 2, ..., 3 steps, and over a second exactly
  // the periods that passed.
  constexpr int64_t kPeriodHalfNs = 9'765'625;
  const int64_t t = 2 * t_ns;
  if (have_fusion_clock_) {
    const int64_t lag = t - fusion_clock_hns_ + kPeriodHalfNs / 2;
    // One period, the edge-paced tick: no 64-bit division (a library call on the M4).
    if (lag >= kPeriodHalfNs && lag < 2 * kPeriodHalfNs) {
      fusion_clock_hns_ += kPeriodHalfNs;
      return 1;
    }
    const int64_t n = lag / kPeriodHalfNs;
    if (n >= 1 && n <= kMaxFusionSteps) {
      fusion_clock_hns_ += n * kPeriodHalfNs;
      return static_cast<int>(n);
    }
  }
  // The first fused tick, less than half a period after the last (a
  // change of the pacing unit), or a stall longer than kMaxFusionSteps
  // periods: one step, and the fusion's clock starts again at this sample.
  fusion_clock_hns_ = t;
  have_fusion_clock_ = true;
  return 1;
}

void ProbeLoop::fuse(Tick& out) {
  // Stage costs on the work clock (none: every stamp 0, so every cost 0).
  hal::Clock* wc = settings_.work_clock;
  auto stamp = [wc]() -> int64_t { return wc != nullptr ? wc->now_ns() : 0; };
  const int64_t t0 = stamp();
  fusion::ImuInput in[kUnits];
  for (int u = 0; u < kUnits; ++u) {
    if (!out.valid[u]) continue;
    const adis16448::Sample& s = out.sample[u];
    fusion::calib::ImuVectors raw, cal;
    for (int k = 0; k < 3; ++k) {
      raw.gyro_dps[static_cast<size_t>(k)] = s.gyro_dps[k];
      raw.accel_g[static_cast<size_t>(k)] = s.accel_g[k];
      raw.mag_mgauss[static_cast<size_t>(k)] = s.mag_mgauss[k];
    }
    const uint8_t bad = fusion::calib::apply(applied_[u], raw, cal);
    for (int k = 0; k < 3; ++k) {
      in[u].gyro_dps[k] = cal.gyro_dps[static_cast<size_t>(k)];
      in[u].accel_g[k] = cal.accel_g[static_cast<size_t>(k)];
      in[u].mag_mgauss[k] = cal.mag_mgauss[static_cast<size_t>(k)];
    }
    in[u].temp_c = s.temp_c;
    in[u].valid = bad == 0;
  }
  // Every filter integrates a step as one period. A tick that stands for
  // more (the watchdog paces the loop every ~2 periods when the pacing
  // unit's data-ready line is lost, or an edge was missed) runs them once
  // per period: the sample read stands for the ones the chip made unread
  // (each a mean over its own period; the best guess of the missed one is
  // its neighbour), so the gyro integrals turn through the time that
  // passed, not half of it.
  const int steps = fusion_steps(out.t_ns);
  out.fusion_steps = static_cast<uint8_t>(steps);
  // The shock gate writes its bridged rates into the inputs: a further step
  // starts again from the calibrated sample.
  if (steps > 1) {
    for (int u = 0; u < kUnits; ++u) held_in_[u] = in[u];
  }
  // The calibration's cost runs to the end of the first step's attitudes.
  int64_t s0 = t0, calibration_ns = 0, orientation_ns = 0, slf_ns = 0, slkf_ns = 0;
  for (int step = 0; step < steps; ++step) {
    if (step > 0) {
      for (int u = 0; u < kUnits; ++u) in[u] = held_in_[u];
    }
    fuse_attitude(in);
    const int64_t s1 = stamp();
    core_.update(in[0], in[1]);
    const int64_t s2 = stamp();
    if (!tool_mounting()) slf_.update(core_.output());
    const int64_t s3 = stamp();
    if (tool_mounting()) {
      report_tool_attitude();
    } else {
      slkf_.update(slf_.output());
      reported_slf_ = slf_.output();
      reported_slkf_ = slkf_.output();
    }
    const int64_t s4 = stamp();
    calibration_ns += s1 - s0;
    orientation_ns += s2 - s1;
    slf_ns += s3 - s2;
    slkf_ns += s4 - s3;
    s0 = s4;
  }
  out.shock_gate = shock_.output();
  out.fused = true;
  out.costs.calibration_ns = calibration_ns;
  out.costs.orientation_ns = orientation_ns;
  out.costs.slf_ns = slf_ns;
  out.costs.slkf_ns = slkf_ns;
  position(out, in);
}

void ProbeLoop::fuse_attitude(fusion::ImuInput (&in)[kUnits]) {
  // The full attitudes take the calibrated rates before the shock gate; a
  // magnetometer that disagrees with the other unit's, and is the further
  // from its Earth field, gives its filter no field this tick.
  int no_mag = -1;
  if (in[0].valid && in[1].valid) {
    no_mag = mag_check_.update(fusion::Vec3f{in[0].mag_mgauss[0], in[0].mag_mgauss[1], in[0].mag_mgauss[2]},
                               fusion::Vec3f{in[1].mag_mgauss[0], in[1].mag_mgauss[1], in[1].mag_mgauss[2]},
                               ahrs_[0].output(), ahrs_[1].output());
  } else {
    mag_check_.reset();
  }
  // One rigid body has one rate. A hit rings the units unequally (the bit
  // is nearer one), and one gyro may clip where the other does not: a unit
  // in a hit twice as hard as the other's, or whose gyro clips while the
  // other's does not, integrates the other's rate this tick (less the
  // other's bias estimate, plus its own), so its gyro's false turn
  // (rectification, g-sensitivity, clipping) stays out.
  const int borrow = settings_.ahrs_share_rate && in[0].valid && in[1].valid ? rate_donee(in) : -1;
  for (int u = 0; u < kUnits; ++u) {
    if (!in[u].valid) {
      ahrs_[u].update(fusion::AhrsInput{});  // a tick without a sample: the filter counts the gap
      continue;
    }
    fusion::AhrsInput ai;
    ai.gyro_dps = fusion::Vec3f{in[u].gyro_dps[0], in[u].gyro_dps[1], in[u].gyro_dps[2]};
    if (u == borrow) {
      const int o = 1 - u;
      ai.gyro_dps = fusion::Vec3f{in[o].gyro_dps[0], in[o].gyro_dps[1], in[o].gyro_dps[2]} -
                    ahrs_[o].output().bias_dps + ahrs_[u].output().bias_dps;
      ai.rate_shared = true;
    }
    ai.accel_g = fusion::Vec3f{in[u].accel_g[0], in[u].accel_g[1], in[u].accel_g[2]};
    ai.mag_mgauss = fusion::Vec3f{in[u].mag_mgauss[0], in[u].mag_mgauss[1], in[u].mag_mgauss[2]};
    ai.valid = true;
    ai.mag_valid = u != no_mag;
    ahrs_[u].update(ai);
  }
  tool_ = fusion::fuse_units(in[0].valid ? &ahrs_[0].output() : nullptr, in[1].valid ? &ahrs_[1].output() : nullptr,
                             core_.settings().declination_deg, ahrs_[0].settings().vertical_limit_deg);
  shock_.update(in[0], in[1]);
}

void ProbeLoop::report_tool_attitude() {
  // The tool's attitude where the loop reports its fused angles (telemetry,
  // DAD-KF, surveys read the SL-KF's): the variances are the filters' own.
  const fusion::ToolAngles& a = tool_.angles;
  fusion::SlfOutput s{};
  s.azimuth_deg = a.azimuth_deg;
  s.azimuth_valid = a.azimuth_valid;
  s.inclination_deg = a.inclination_deg;
  s.inclination_valid = a.inclination_valid;
  s.azimuth_modelled_error_deg = a.sigma_azimuth_deg;
  s.inclination_modelled_error_deg = a.sigma_inclination_deg;
  s.flags = (a.azimuth_valid ? 0u : fusion::kSlfNoAzimuthSource) | (a.inclination_valid ? 0u : fusion::kSlfNoInclinationSource) |
            fusion::kSlfNoRate;
  reported_slf_ = s;
  fusion::SlkfOutput k{};
  k.azimuth.angle_deg = a.azimuth_deg;
  k.azimuth.valid = a.azimuth_valid;
  k.azimuth.flags = a.azimuth_valid ? 0u : fusion::kSlkfNotStarted;
  k.azimuth.var_angle_deg2 = a.sigma_azimuth_deg * a.sigma_azimuth_deg;
  k.azimuth.sigma_deg = a.sigma_azimuth_deg;
  k.inclination.angle_deg = a.inclination_deg;
  k.inclination.valid = a.inclination_valid;
  k.inclination.flags = a.inclination_valid ? 0u : fusion::kSlkfNotStarted;
  k.inclination.var_angle_deg2 = a.sigma_inclination_deg * a.sigma_inclination_deg;
  k.inclination.sigma_deg = a.sigma_inclination_deg;
  reported_slkf_ = k;
}

void ProbeLoop::position(Tick& out, const fusion::ImuInput in[kUnits]) {
  hal::Clock* wc = settings_.work_clock;
  auto stamp = [wc]() -> int64_t { return wc != nullptr ? wc->now_ns() : 0; };
  const int64_t t0 = stamp();

  // The angles every position stage uses: the reported attitude (the SL-KF,
  // IMU A's baseline KF until it has started; surface_link's
  // reported_attitude() makes the same choice), so positions and the
  // telemetry never disagree about the direction of the arm.
  const fusion::SlkfOutput& k = reported_slkf_;
  const fusion::KfOutput& kf = core_.output().kf_a;
  const bool slkf_ok = k.azimuth.valid && k.inclination.valid;
  const float azi = slkf_ok ? k.azimuth.angle_deg : kf.azimuth_deg;
  const float inc = slkf_ok ? k.inclination.angle_deg : kf.inclination_deg;
  const bool angles_ok = slkf_ok || kf.valid;
  // The unit whose gyro gives the rig rates and the still test: the primary,
  // or the other one when the primary gave nothing this tick.
  int u = out.primary >= 0 ? out.primary : 0;
  if (!in[u].valid) u = 1 - u;

  if (settings_.run_dadkf) {
    fusion::DadKfInput d;
    d.azimuth_deg = azi;
    d.inclination_deg = inc;
    d.angles_valid = angles_ok;
    if (in[u].valid) {
      fusion::BaselineKf::rig_rates_dps(fusion::Vec3f{in[u].gyro_dps[0], in[u].gyro_dps[1], in[u].gyro_dps[2]},
                                        inc, d.azimuth_rate_dps, d.inclination_rate_dps);
    }
    for (int j = 0; j < 3; ++j) {
      d.accel_a_g[j] = in[0].accel_g[j];
      d.accel_b_g[j] = in[1].accel_g[j];
      d.gyro_a_dps[j] = in[0].gyro_dps[j];
      d.gyro_b_dps[j] = in[1].gyro_dps[j];
    }
    d.a_valid = in[0].valid;
    d.b_valid = in[1].valid;
    double md = 0.0;
    if (settings_.depth != nullptr && settings_.depth->md_at(out.t_ns, md)) {
      d.md_m = md;
      d.md_valid = true;
    } else if (pending_md_) {
      d.md_m = pending_md_m_;
      d.md_valid = true;
    }
    pending_md_ = false;
    d.dt_s = core_.settings().dt_s;
    if (have_position_tick_) {
      const int64_t dt = out.t_ns - last_position_ns_;
      if (dt > 0 && dt < 1'000'000'000) d.dt_s = static_cast<float>(static_cast<double>(dt) * 1e-9);
    }
    dadkf_.update(d);
  }
  last_position_ns_ = out.t_ns;
  have_position_tick_ = true;
  out.dadkf = dadkf_.output();
  const int64_t t1 = stamp();

  fusion::SurveyInput si;
  si.inc_deg = inc;
  si.azi_deg = azi;
  si.angles_valid = angles_ok;
  si.imu_valid = in[u].valid;
  for (int j = 0; j < 3; ++j) {
    si.gyro_dps[j] = in[u].gyro_dps[j];
    si.accel_g[j] = in[u].accel_g[j];
  }
  out.survey_made = survey_.update(si);
  if (out.survey_made) out.survey = survey_.result();
  const int64_t t2 = stamp();
  out.costs.dadkf_ns = t1 - t0;
  out.costs.survey_ns = t2 - t1;
}

bool ProbeLoop::set_measured_depth(double md_m, bool take_survey) {
  if (!(md_m >= 0.0) || md_m > 1.0e6) return false;  // also rejects NaN
  pending_md_m_ = md_m;
  pending_md_ = true;
  if (take_survey) survey_.request(md_m);
  return true;
}

bool ProbeLoop::set_runtime(const fusion::Geometry& geometry, float declination_deg) {
  const float before = core_.settings().declination_deg;
  const fusion::Geometry was = core_.settings().geometry;
  if (!core_.set_runtime(geometry, declination_deg)) return false;
  if (geometry.rho_a_m != was.rho_a_m || geometry.rho_b_m != was.rho_b_m) {
    // The DAD-KF's positions and radius sums were made with the old arm
    // (eq 5.1.13 x_c, eq 5.1.9 D): it starts again on the new one.
    fusion::DadKf::Settings dad = dadkf_.settings();
    dad.geometry = geometry;
    dadkf_.init(dad);
  }
  slf_.shift_azimuth(declination_deg - before);
  slkf_.shift_azimuth(declination_deg - before);
  for (int u = 0; u < kUnits; ++u) {
    ahrs_[u].set_declination(declination_deg);
    ahrs_[u].set_lever_arm(fusion::axis_offset_m(geometry, u));  // geometry_valid: within its limits
  }
  return true;
}

bool ProbeLoop::set_mounting(fusion::Mounting m) {
  if (m != fusion::Mounting::kRig && m != fusion::Mounting::kTool) return false;
  if (m == settings_.mounting) return true;
  settings_.mounting = m;
  // The constructor's mounting rules on the settings in effect (D and the
  // declination as set_runtime left them); back on the rig the SLF and
  // SL-KF, which did not run on the tool, start afresh.
  start_mounting(core_.settings(), !tool_mounting());
  return true;
}

int ProbeLoop::bring_up() {
  for (auto* d : drivers_) d->start(settings_.powered_for_us);
  const int64_t deadline = clock_.now_ns() + static_cast<int64_t>(settings_.bringup_timeout_us) * 1000;
  while (clock_.now_ns() < deadline) {
    bool settled = true;
    for (auto* d : drivers_) {
      d->service();
      settled = settled && (d->running() || d->state() == adis16448::State::kFailed);
    }
    if (settled) break;
    clock_.delay_us(1000);  // bring-up waits are tens of ms: 1 ms polling is plenty
  }
  int up = 0;
  for (auto* d : drivers_) up += d->running() ? 1 : 0;
  return up;
}

int ProbeLoop::choose_primary() {
  // A unit whose data-ready timed out is not trusted to pace the loop until
  // its driver has been through bring-up again: fail over to the other unit
  // at once rather than losing a tick per watchdog period.
  for (int i = 0; i < kUnits; ++i) {
    const bool running = drivers_[i]->running();
    if (running && !was_running_[i]) drdy_suspect_[i] = false;
    was_running_[i] = running;
  }
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < kUnits; ++i) {
      if (!drivers_[i]->running() || ports_[i].data_ready == nullptr) continue;
      if (pass == 0 && drdy_suspect_[i]) continue;
      return i;
    }
  }
  return -1;
}

LoopEvent ProbeLoop::take_event() {
  for (int n = 0; n < kUnits; ++n) {
    const int i = (next_event_unit_ + n) % kUnits;
    const adis16448::Event e = drivers_[i]->take_event();
    if (e != adis16448::Event::kNone) {
      next_event_unit_ = (i + 1) % kUnits;
      return {i, e};
    }
  }
  return {};
}

hal::Status ProbeLoop::step(Tick& out) {
  out = Tick{};
  const int primary = choose_primary();
  out.primary = static_cast<int8_t>(primary);

  int64_t edge_ns = 0;
  hal::Status wait_status = hal::Status::kTimeout;
  if (primary >= 0) {
    wait_status = ports_[primary].data_ready->wait_edge(settings_.drdy_timeout_us, edge_ns);
    if (wait_status == hal::Status::kEndOfStream || wait_status == hal::Status::kDiverged) return wait_status;
  } else {
    // No unit running: pace on any data-ready line that still ticks (a unit
    // being retried), else on the clock, so recovery attempts go on and the
    // end of a simulated source is still seen. A chip its bring-up has reset
    // samples at its default rate (the ADIS16448's SMPL_PRD 0x0001: 819.2
    // Hz) until it is configured: an edge less than 0.9 periods after the
    // last tick is passed over, so the loop ticks at its own rate, not four
    // times it (every tick a fusion step, telemetry and link work).
    bool any_line = false;
    for (int i = 0; i < kUnits && !any_line; ++i) {
      if (ports_[i].data_ready == nullptr) continue;
      any_line = true;
      for (int edges = 0; edges < kMaxPacingEdges; ++edges) {
        wait_status = ports_[i].data_ready->wait_edge(settings_.drdy_timeout_us, edge_ns);
        if (wait_status == hal::Status::kEndOfStream || wait_status == hal::Status::kDiverged) return wait_status;
        if (wait_status != hal::Status::kOk || !have_tick_ || (edge_ns - last_tick_ns_) * 10 >= kPeriodNs * 9) break;
      }
    }
    if (!any_line) clock_.delay_us(settings_.drdy_timeout_us);
  }
  if (wait_status != hal::Status::kOk) {
    edge_ns = clock_.now_ns();
    out.drdy_timeout = primary >= 0;
    if (primary >= 0) {
      drivers_[primary]->note_drdy_timeout();
      drdy_suspect_[primary] = true;
    }
  } else if (primary >= 0) {
    if (have_edge_) {
      const int64_t interval = edge_ns - last_edge_ns_;
      const int64_t jitter = interval > kPeriodNs ? interval - kPeriodNs : kPeriodNs - interval;
      if (jitter > timing_.max_edge_jitter_ns) timing_.max_edge_jitter_ns = jitter;
      if (interval * 2 >= kPeriodNs * 3) ++timing_.missed_edges;
    }
    last_edge_ns_ = edge_ns;
    have_edge_ = true;
  }
  out.t_ns = edge_ns;
  last_tick_ns_ = edge_ns;
  have_tick_ = true;

  const int64_t work_start = work_now();
  int running = 0;
  for (int i = 0; i < kUnits; ++i) {
    adis16448::Adis16448& d = *drivers_[i];
    d.service();
    if (!d.running()) continue;
    out.result[i] = d.read(out.sample[i], edge_ns);
    out.valid[i] = out.result[i] == adis16448::ReadResult::kOk ||
                   out.result[i] == adis16448::ReadResult::kDiagError;
    running += d.running() ? 1 : 0;
  }
  out.single_imu = running == 1;
  const int64_t read_end = work_now();
  out.calibration_flags = calibration_.flags;
  if (edge_ns >= settings_.fusion_start_ns) fuse(out);
  out.orientation = core_.output();
  out.slf = reported_slf_;
  out.slkf = reported_slkf_;
  out.mounting = settings_.mounting;
  for (int u = 0; u < kUnits; ++u) {
    out.unit_attitude[u] = ahrs_[u].output().angles;
    out.unit_attitude_flags[u] = ahrs_[u].output().flags;
  }
  out.tool_attitude = tool_.angles;

  const int64_t work = work_now() - work_start;
  if (settings_.work_clock != nullptr) {
    out.costs.read_ns = read_end - work_start;
    out.costs.total_ns = work;
  }
  timing_.last_work_ns = work;
  if (work > timing_.max_work_ns) timing_.max_work_ns = work;
  if (work > kPeriodNs) ++timing_.overruns;
  ++timing_.ticks;
  return hal::Status::kOk;
}

}  // namespace firmware
