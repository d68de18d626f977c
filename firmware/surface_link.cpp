#include "firmware/surface_link.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <span>


namespace firmware {
namespace {

using comms::ConfigKey;
using comms::MessageId;
using comms::NackReason;

uint64_t to_us(int64_t t_ns) { return t_ns > 0 ? static_cast<uint64_t>(t_ns / 1000) : 0u; }

uint32_t clamp_u32(int64_t v) {
  if (v < 0) return 0;
  return v > static_cast<int64_t>(UINT32_MAX) ? UINT32_MAX : static_cast<uint32_t>(v);
}

/// A value that will be sent: non-finite becomes 0 and is flagged, because
/// the serialiser refuses the whole frame for one NaN (DESIGN.md §3).
float guard(float v, uint32_t& flags) {
  if (std::isfinite(v)) return v;
  flags |= comms::health::kNonFiniteGuarded;
  return 0.0f;
}

float wrap_360(float a) {
  if (a < 0.0f) a += 360.0f;
  if (a >= 360.0f) a -= 360.0f;
  return a >= 0.0f && a < 360.0f ? a : 0.0f;
}

/// The unit whose per-unit values (toolface, rates, fields) are reported: the
/// one that paced the tick, else the first valid one; −1 none.
int reporting_unit(const Tick& tick) {
  if (tick.primary >= 0 && tick.primary < kUnits && tick.valid[tick.primary]) return tick.primary;
  for (int u = 0; u < kUnits; ++u)
    if (tick.valid[u]) return u;
  return -1;
}

/// Which driver counter each reported counter carries: the two structs share
/// names but not layout (the driver keeps counters the link does not send).
struct CounterSource {
  uint32_t comms::ImuCounters::* to;
  uint32_t adis16448::Counters::* from;
};
constexpr CounterSource kCountersFromDriver[] = {
    {&comms::ImuCounters::samples_ok, &adis16448::Counters::samples_ok},
    {&comms::ImuCounters::crc_errors, &adis16448::Counters::crc_errors},
    {&comms::ImuCounters::bus_errors, &adis16448::Counters::bus_errors},
    {&comms::ImuCounters::spi_failures, &adis16448::Counters::spi_failures},
    {&comms::ImuCounters::diag_errors, &adis16448::Counters::diag_errors},
    {&comms::ImuCounters::drdy_timeouts, &adis16448::Counters::drdy_timeouts},
    {&comms::ImuCounters::repeated_samples, &adis16448::Counters::repeated_samples},
    {&comms::ImuCounters::stuck_events, &adis16448::Counters::stuck_events},
    {&comms::ImuCounters::config_mismatches, &adis16448::Counters::config_mismatches},
    {&comms::ImuCounters::bringup_failures, &adis16448::Counters::bringup_failures},
    {&comms::ImuCounters::reinits, &adis16448::Counters::reinits},
    {&comms::ImuCounters::unit_failures, &adis16448::Counters::unit_failures},
    {&comms::ImuCounters::recoveries, &adis16448::Counters::recoveries},
};
static_assert(std::size(kCountersFromDriver) == std::size(comms::kImuCounterFields),
              "every reported counter has its driver counter");

comms::ImuCounters minus(const comms::ImuCounters& now, const comms::ImuCounters& base) {
  comms::ImuCounters d = now;
  // Unrolled, as the copy in link_inputs: the tick that sends a Status has
  // the same instruction budget as any other.
#pragma GCC unroll 16
  for (auto counter : comms::kImuCounterFields) d.*counter -= base.*counter;
  return d;
}

comms::QcVerdict qc(bool measured, float value, float ref, float tol) {
  if (!measured || !std::isfinite(value)) return comms::QcVerdict::kNotChecked;
  return std::fabs(value - ref) <= tol ? comms::QcVerdict::kPass : comms::QcVerdict::kFail;
}

/// Every config value, to tell whether a command changed anything.
struct ConfigSnapshot {
  float v[comms::kConfigKeyCount] = {};
  explicit ConfigSnapshot(const comms::ConfigStore& c) {
    for (uint8_t k = 1; k <= comms::kConfigKeyCount; ++k) c.read(k, v[k - 1]);
  }
  /// The first key whose value differs, 0 when none.
  uint8_t first_difference(const ConfigSnapshot& o) const {
    for (uint8_t k = 0; k < comms::kConfigKeyCount; ++k)
      if (v[k] != o.v[k]) return static_cast<uint8_t>(k + 1);
    return 0;
  }
};

}  // namespace

namespace {
// An angle is valid only while a unit feeds it: with neither unit's sample
// this tick the filters coast on nothing (the SL-KF ends tens of degrees off).
bool fed(const Tick& tick) { return tick.fused && (tick.valid[0] || tick.valid[1]); }

/// A variance's square root; 0 (none) for a variance that is not a finite
/// positive number.
float sqrt_or_zero(float var) { return var > 0.0f && var < 1e30f ? std::sqrt(var) : 0.0f; }
float finite_or_zero(float sigma) { return sigma > 0.0f && sigma < 1e15f ? sigma : 0.0f; }
}  // namespace

ReportedAttitude reported_attitude(const Tick& tick) {
  if (tick.mounting == fusion::Mounting::kTool) {
    const fusion::ToolAngles& a = tick.tool_attitude;
    return {a.azimuth_deg, a.inclination_deg, fed(tick) && a.azimuth_valid && a.inclination_valid,
            a.sigma_azimuth_deg, a.sigma_inclination_deg};
  }
  // The SL-KF (thesis §4.2) is the probe's answer; before it has started
  // (no valid SLF angle yet) IMU A's baseline KF stands in.
  const fusion::SlkfOutput& k = tick.slkf;
  if (fed(tick) && k.azimuth.valid && k.inclination.valid) {
    return {k.azimuth.angle_deg, k.inclination.angle_deg, true, finite_or_zero(k.azimuth.sigma_deg),
            finite_or_zero(k.inclination.sigma_deg)};
  }
  // Once started, the SL-KF has the answer: not valid while blind (both
  // units back from an outage, no SLF angle yet), where the baseline KF
  // coasted through the same outage on nothing.
  const bool started = ((k.azimuth.flags | k.inclination.flags) & fusion::kSlkfNotStarted) == 0;
  if (started) {
    return {k.azimuth.angle_deg, k.inclination.angle_deg, false, finite_or_zero(k.azimuth.sigma_deg),
            finite_or_zero(k.inclination.sigma_deg)};
  }
  const fusion::KfOutput& kf = tick.orientation.kf_a;
  return {kf.azimuth_deg, kf.inclination_deg, kf.valid && fed(tick), sqrt_or_zero(kf.var_azimuth_deg2),
          sqrt_or_zero(kf.var_inclination_deg2)};
}

ReportedToolface reported_toolface(const Tick& tick) {
  ReportedToolface r;
  if (tick.mounting == fusion::Mounting::kTool) {
    const fusion::ToolAngles& a = tick.tool_attitude;
    r = {a.toolface_deg, a.magnetic_toolface_deg, fed(tick) && a.toolface_valid,
         fed(tick) && a.magnetic_toolface_valid, a.sigma_toolface_deg};
    return r;
  }
  const int u = reporting_unit(tick);
  if (u < 0) return r;
  const fusion::UnitOutput& uo = tick.orientation.unit[static_cast<size_t>(u)];
  r = {uo.gravity_toolface_deg, uo.magnetic_toolface_deg, uo.present && uo.gravity_toolface_valid,
       uo.present && uo.magnetic_toolface_valid};
  return r;
}

LinkInputs link_inputs(const ProbeLoop& loop) {
  LinkInputs in;
  in.timing = loop.timing();
  in.calibration = &loop.calibration();
  for (int u = 0; u < kUnits; ++u) {
    const adis16448::Adis16448& d = loop.unit(u);
    const auto state = static_cast<uint8_t>(d.state());
    const auto max_state = static_cast<uint8_t>(comms::ImuState::kFailed);
    // adis16448::State and comms::ImuState list the states in the same order.
    in.imu[u].state = static_cast<comms::ImuState>(state <= max_state ? state : max_state);
    const adis16448::Counters& c = d.counters();
    // Unrolled: the copy runs every tick, and unrolled it costs what
    // thirteen assignments do.
#pragma GCC unroll 16
    for (const auto& [to, from] : kCountersFromDriver) in.imu[u].*to = c.*from;
  }
  return in;
}

comms::Telemetry telemetry_from_tick(const Tick& tick, uint32_t tick_index, uint32_t link_flags) {
  namespace h = comms::health;
  comms::Telemetry t;
  uint32_t flags = link_flags & h::kAll;
  t.t_us = to_us(tick.t_ns);
  t.tick = tick_index;
  if (tick.valid[0]) flags |= h::kImuAValid;
  if (tick.valid[1]) flags |= h::kImuBValid;
  if (tick.single_imu) flags |= h::kSingleImu;
  if (tick.calibration_flags != 0) flags |= h::kCalibrationMissing;

  const ReportedAttitude att = reported_attitude(tick);
  if (att.valid) flags |= h::kAzimuthValid | h::kInclinationValid;
  t.azimuth_deg = wrap_360(guard(att.azimuth_deg, flags));
  t.inclination_deg = guard(att.inclination_deg, flags);

  const ReportedToolface tf = reported_toolface(tick);
  if (tf.gravity_valid) t.gravity_toolface_deg = wrap_360(guard(tf.gravity_deg, flags));
  if (tf.magnetic_valid) t.magnetic_toolface_deg = wrap_360(guard(tf.magnetic_deg, flags));
  const int u = reporting_unit(tick);
  if (u >= 0) {
    for (int k = 0; k < 3; ++k) t.rate_dps[k] = guard(tick.sample[u].gyro_dps[static_cast<size_t>(k)], flags);
  }
  // Shock. On the rig: an accelerometer outside its gate this tick (fusion
  // flags it on the inclination source it spoils). On the tool, where a
  // hand's or the string's acceleration passes that gate: a hit, the
  // specific force's content above 30 Hz (fusion::kAhrsHit).
  const bool tool = tick.mounting == fusion::Mounting::kTool;
  for (const fusion::InclinationOutput& inc : tick.orientation.inclination) {
    if (!tool && (inc.flags & (fusion::kSrcAccelDisturbed | fusion::kSrcDynamic)) != 0) flags |= h::kShock;
    if ((inc.flags & fusion::kSrcBadInput) != 0) flags |= h::kNonFiniteGuarded;
  }
  for (int k = 0; k < kUnits; ++k) {
    if (tool && tick.valid[k] && (tick.unit_attitude_flags[k] & fusion::kAhrsHit) != 0) flags |= h::kShock;
  }
  // SLF weights (AzimuthSource order, all zero when the SLF has no azimuth)
  // and the SLF azimuth. Magnetic disturbance: a valid magnetometer whose
  // modelled error exceeds 3 deg (the SLF is deweighting it, Fig 4.1.10).
  const fusion::SlfOutput& slf = tick.slf;
  static_assert(comms::kAzimuthSources == static_cast<int>(fusion::kAzimuthSourceCount), "weight order");
  for (size_t i = 0; i < fusion::kAzimuthSourceCount; ++i) {
    t.weight[i] = guard(slf.azimuth_weight[i], flags);
  }
  t.slf_azimuth_deg = slf.azimuth_valid ? wrap_360(guard(slf.azimuth_deg, flags)) : 0.0f;
  for (fusion::AzimuthSource m : {fusion::AzimuthSource::mag_a, fusion::AzimuthSource::mag_b}) {
    const size_t i = static_cast<size_t>(m);
    if (tick.orientation.azimuth[i].valid && slf.azimuth_error_deg[i] > 3.0f) flags |= h::kMagDisturbed;
  }
  // Each 1 sigma with its angle: 0 where the angle is not valid, at most
  // 180 deg (a larger one says only "unknown", as 180 does).
  auto sigma = [&flags](bool valid, float v) { return valid ? std::fmin(guard(v, flags), 180.0f) : 0.0f; };
  t.sigma_azimuth_deg = sigma(att.valid, att.sigma_azimuth_deg);
  t.sigma_inclination_deg = sigma(att.valid, att.sigma_inclination_deg);
  t.sigma_toolface_deg = sigma(tf.gravity_valid, tf.sigma_gravity_deg);
  t.flags = flags;
  return t;
}

comms::Survey survey_from_tick(const Tick& tick, const SurveyInputs& in) {
  comms::Survey s;
  uint32_t guarded = 0;
  s.t_us = to_us(tick.t_ns);
  s.station = in.station;
  s.md_m = guard(in.md_m, guarded);
  const ReportedAttitude att = reported_attitude(tick);
  s.inclination_deg = guard(att.inclination_deg, guarded);
  s.azimuth_deg = wrap_360(guard(att.azimuth_deg, guarded));
  const int u = reporting_unit(tick);
  const bool measured = u >= 0 && tick.orientation.unit[static_cast<size_t>(u)].present;
  if (measured) {
    const fusion::UnitOutput& uo = tick.orientation.unit[static_cast<size_t>(u)];
    s.gtotal_g = guard(uo.gravity_g, guarded);
    s.btotal_mgauss = guard(uo.field_mgauss, guarded);
    s.dip_deg = guard(uo.dip_deg, guarded);
  }
  const bool ok = measured && guarded == 0;
  s.gtotal_qc = qc(ok, s.gtotal_g, in.gtotal_ref_g, in.gtotal_tol_g);
  s.btotal_qc = qc(ok, s.btotal_mgauss, in.btotal_ref_mgauss, in.btotal_tol_mgauss);
  s.dip_qc = qc(ok, s.dip_deg, in.dip_ref_deg, in.dip_tol_deg);
  s.flags = 0;
  if (in.requested) s.flags |= comms::survey_flags::kRequested;
  if (in.true_azimuth) s.flags |= comms::survey_flags::kTrueAzimuth;
  return s;
}

comms::Survey survey_from_station(const Tick& tick, const SurveyInputs& in) {
  comms::Survey s = survey_from_tick(tick, in);
  uint32_t guarded = 0;
  const fusion::SurveyResult& r = tick.survey;
  s.md_m = guard(static_cast<float>(r.station.md_m), guarded);
  s.inclination_deg = guard(r.station.inc_deg, guarded);
  s.azimuth_deg = wrap_360(guard(r.station.azi_deg, guarded));
  const bool placed = (r.flags & (fusion::kSurveyRejected | fusion::kSurveyNoAngles)) == 0;
  if (placed) {
    s.north_m = guard(static_cast<float>(r.position.north_m), guarded);
    s.east_m = guard(static_cast<float>(r.position.east_m), guarded);
    s.tvd_m = guard(static_cast<float>(r.position.tvd_m), guarded);
    if (guarded == 0) s.flags |= comms::survey_flags::kPositionValid;
    uint32_t dls_guarded = 0;
    s.dls_deg_30m = guard(r.dls_deg_30m, dls_guarded);
    if (r.dls_valid && dls_guarded == 0) s.flags |= comms::survey_flags::kDlsValid;
  }
  return s;
}

SurveyInputs SurfaceLink::survey_inputs(uint16_t station, bool requested) const {
  SurveyInputs si;
  si.station = station;
  si.gtotal_ref_g = config_.get(ConfigKey::kGTotalRefG);
  si.gtotal_tol_g = config_.get(ConfigKey::kGTotalTolG);
  si.btotal_ref_mgauss = config_.get(ConfigKey::kBTotalMgauss);
  si.btotal_tol_mgauss = config_.get(ConfigKey::kBTotalTolMgauss);
  si.dip_ref_deg = config_.get(ConfigKey::kDipDeg);
  si.dip_tol_deg = config_.get(ConfigKey::kDipTolDeg);
  si.true_azimuth = settings_.azimuth_is_true;
  si.requested = requested;
  return si;
}

SurfaceLink::SurfaceLink(hal::SerialPort* port, const LinkSettings& settings)
    : port_(port), settings_(settings) {}

template <class M>
bool SurfaceLink::queue(const M& m) {
  uint8_t frame[comms::kMaxWireFrame];
  const comms::EncodeResult r = comms::encode_message(sender_, m, frame, sizeof frame);
  return tx_.push(r, frame);
}

void SurfaceLink::queue_event(int64_t t_ns, comms::EventKind kind, uint8_t unit, uint16_t code,
                              const char* text) {
  comms::Event e;
  e.t_us = to_us(t_ns);
  e.kind = kind;
  e.unit = unit;
  e.code = code;
  comms::set_text(e.text, text != nullptr ? text : "");
  if (queue(e)) ++counters_.events_queued;
}

void SurfaceLink::begin(int64_t t_ns) {
  if (started_) return;
  started_ = true;
  // The first frame of every boot: the surface sees a restart even when the
  // sequence happens to continue.
  queue_event(t_ns, comms::EventKind::kBoot, comms::kNoUnit, comms::kFrameVersion, settings_.build_version);
}

void SurfaceLink::on_loop_event(const LoopEvent& e, int64_t t_ns, const char* text) {
  comms::EventKind kind = comms::EventKind::kUnitUp;
  switch (e.event) {
    case adis16448::Event::kUp: kind = comms::EventKind::kUnitUp; break;
    case adis16448::Event::kReinit: kind = comms::EventKind::kUnitReinit; break;
    case adis16448::Event::kFailed: kind = comms::EventKind::kUnitFailed; break;
    case adis16448::Event::kRecovered: kind = comms::EventKind::kUnitRecovered; break;
    case adis16448::Event::kNone: return;
  }
  begin(t_ns);
  const uint8_t unit = e.unit >= 0 && e.unit < kUnits ? static_cast<uint8_t>(e.unit) : comms::kNoUnit;
  queue_event(t_ns, kind, unit, 0, text);
  drain();
}

void SurfaceLink::service(int64_t t_ns) {
  begin(t_ns);
  read_commands(t_ns);
  drain();
}

void SurfaceLink::on_tick(const Tick& tick, const LinkInputs& in) {
  const int64_t t = tick.t_ns;
  last_inputs_ = in;
  begin(t);
  if (!had_inputs_) {
    if (tick.calibration_flags != 0)
      queue_event(t, comms::EventKind::kCalibrationMissing, comms::kNoUnit, tick.calibration_flags,
                  "identity calibration");
    next_status_ns_ = t;  // the first status right away: the surface learns the build
    overruns_seen_ = in.timing.overruns;
    crc_errors_seen_ = in.imu[0].crc_errors + in.imu[1].crc_errors;
  }
  had_inputs_ = true;
  if (reset_pending_) baseline_loop(in);
  // The `mounting` key reads what the loop runs (a request in this tick's
  // commands shows until the next tick, when the loop has it).
  config_.write(static_cast<uint8_t>(ConfigKey::kMounting),
                static_cast<float>(tick.mounting == fusion::Mounting::kTool ? comms::Mounting::kTool
                                                                             : comms::Mounting::kRig));

  read_commands(t);
  track_health(tick);

  if (survey_pending_) {
    survey_pending_ = false;
    SurveyInputs si = survey_inputs(station_, true);
    si.md_m = md_valid_ ? md_m_ : 0.0f;
    if (queue(survey_from_tick(tick, si))) ++counters_.surveys_queued;
  }
  // A station the loop completed for a measured-depth event (set-md).
  if (tick.survey_made) {
    ++station_;
    if (queue(survey_from_station(tick, survey_inputs(station_, false)))) ++counters_.surveys_queued;
  }

  // Telemetry: the first tick, then every `decimation` ticks while streaming.
  const auto decimation = static_cast<uint32_t>(config_.get(ConfigKey::kTelemetryDecimation));
  if (ticks_since_telemetry_ < UINT32_MAX) ++ticks_since_telemetry_;
  if (config_.get(ConfigKey::kStreaming) != 0.0f && ticks_since_telemetry_ >= decimation) {
    ticks_since_telemetry_ = 0;
    uint32_t flags = 0;
    if (calibrating_) flags |= comms::health::kCalibrating;
    if (settings_.azimuth_is_true) flags |= comms::health::kTrueAzimuth;
    if (in.timing.overruns != overruns_seen_) flags |= comms::health::kOverrun;
    const uint32_t crc = in.imu[0].crc_errors + in.imu[1].crc_errors;
    if (crc != crc_errors_seen_) flags |= comms::health::kCrcErrors;
    overruns_seen_ = in.timing.overruns;
    crc_errors_seen_ = crc;
    if (queue(telemetry_from_tick(tick, in.timing.ticks, flags))) ++counters_.telemetry_queued;
  }

  if (t >= next_status_ns_) {
    if (queue(make_status(t, in))) ++counters_.status_queued;
    // Period in ms first: a float of seconds times 1e9 would lose the ns.
    const auto period_ns =
        static_cast<int64_t>(config_.get(ConfigKey::kStatusPeriodS) * 1000.0f) * 1'000'000;
    next_status_ns_ += period_ns;
    if (next_status_ns_ <= t) next_status_ns_ = t + period_ns;  // fell behind (a gap): no burst
  }

  // Frames dropped since the last report: one event, at most once a period.
  const uint32_t dropped = tx_.counters().frames_dropped;
  const int64_t period_ns = static_cast<int64_t>(settings_.overflow_event_period_ms) * 1'000'000;
  if (dropped != dropped_reported_ && (!overflow_event_sent_ || t - last_overflow_event_ns_ >= period_ns)) {
    const uint32_t n = dropped - dropped_reported_;
    const uint32_t before = tx_.counters().frames_dropped;
    queue_event(t, comms::EventKind::kTxOverflow, comms::kNoUnit,
                static_cast<uint16_t>(n > 0xFFFF ? 0xFFFF : n), "tx queue full");
    if (tx_.counters().frames_dropped == before) {  // the event itself got through
      dropped_reported_ = dropped;
      overflow_event_sent_ = true;
      last_overflow_event_ns_ = t;
    }
  }
  drain();
}

void SurfaceLink::track_health(const Tick& tick) {
  for (int u = 0; u < kUnits; ++u)
    if (tick.valid[u] && std::isfinite(tick.sample[u].temp_c)) temp_c_[u] = tick.sample[u].temp_c;
  if (!have_single_imu_ || tick.single_imu != single_imu_) {
    // Report the first state only when degraded; later, every change.
    if (have_single_imu_ || tick.single_imu) {
      queue_event(tick.t_ns, tick.single_imu ? comms::EventKind::kSingleImu : comms::EventKind::kDualImu,
                  comms::kNoUnit, 0, tick.single_imu ? "one unit running" : "both units running");
    }
    have_single_imu_ = true;
    single_imu_ = tick.single_imu;
  }
  if (calibrating_ && tick.t_ns >= calibration_end_ns_) {
    calibrating_ = false;
    queue_event(tick.t_ns, comms::EventKind::kCalibrationDone, comms::kNoUnit,
                static_cast<uint16_t>(calibration_kind_), "capture complete");
  }
}

void SurfaceLink::read_commands(int64_t t_ns) {
  if (port_ == nullptr) return;
  uint8_t buf[64];
  size_t budget = settings_.rx_budget_bytes;
  while (budget > 0) {
    size_t got = 0;
    const size_t want = budget < sizeof buf ? budget : sizeof buf;
    const hal::Status s = port_->read(buf, want, got, 0);
    if (s != hal::Status::kOk && s != hal::Status::kTimeout) {
      ++counters_.rx_read_errors;
      break;
    }
    if (got == 0) break;
    if (got > want) got = want;
    budget -= got;
    rx_.feed(buf, got, [this, t_ns](const comms::FrameView& f) { handle(f, t_ns); });
  }
}

void SurfaceLink::handle(const comms::FrameView& f, int64_t t_ns) {
  // An up-link id arriving here is our own frame echoed (RS485 with receive
  // during transmit) or another probe on the bus: answering would loop.
  if (comms::is_up_message(f.message_id)) return;
  const comms::ParseResult r = comms::parse_command(f);
  comms::Ack ack;
  comms::Nack nack = r.nack;
  const bool ok = r.ok() && apply(r.command, t_ns, ack, nack);
  bool queued = false;
  if (ok) {
    ++counters_.commands_acked;
    queued = queue(ack);
  } else {
    ++counters_.commands_nacked;
    queued = queue(nack);
  }
  if (queued) ++counters_.replies_queued;
}

bool SurfaceLink::apply(const comms::Command& c, int64_t t_ns, comms::Ack& ack, comms::Nack& nack) {
  switch (c.id) {
    case MessageId::kSetMeasuredDepth:
      if (!md_valid_ || md_m_ != c.set_md.md_m) ++generation_;
      md_m_ = c.set_md.md_m;
      md_valid_ = true;
      ack = comms::make_ack(c, 0, md_m_);
      return true;
    case MessageId::kTakeSurvey:
      if (survey_pending_) {
        nack = comms::make_nack(c, NackReason::kBusy);
        return false;
      }
      survey_pending_ = true;
      ++station_;
      ack = comms::make_ack(c, 0, static_cast<float>(station_));
      return true;
    case MessageId::kStartCalibration: {
      if (calibrating_) {
        nack = comms::make_nack(c, NackReason::kBusy);
        return false;
      }
      calibrating_ = true;
      calibration_kind_ = c.start_calibration.kind;
      calibration_duration_s_ = c.start_calibration.duration_s;
      calibration_end_ns_ = t_ns + static_cast<int64_t>(calibration_duration_s_) * 1'000'000'000;
      queue_event(t_ns, comms::EventKind::kCalibrationStarted, comms::kNoUnit,
                  static_cast<uint16_t>(calibration_kind_), "capture started");
      ack = comms::make_ack(c, 0, static_cast<float>(calibration_duration_s_));
      return true;
    }
    case MessageId::kStopCalibration:
      if (!calibrating_) {
        nack = comms::make_nack(c, NackReason::kWrongState);
        return false;
      }
      calibrating_ = false;
      queue_event(t_ns, comms::EventKind::kCalibrationAborted, comms::kNoUnit,
                  static_cast<uint16_t>(calibration_kind_), "capture stopped");
      ack = comms::make_ack(c);
      return true;
    case MessageId::kResetCounters:
      reset_counters();
      queue_event(t_ns, comms::EventKind::kCountersReset, comms::kNoUnit, 0, "counters reset");
      ack = comms::make_ack(c);
      return true;
    case MessageId::kPing:
      ack = comms::make_ack(c);  // key 14, value: protocol version
      return true;
    case MessageId::kCalibrationData:
    case MessageId::kCalibrationCommit:
      return apply_calibration(c, ack, nack);
    case MessageId::kWriteConfig:
      // The line rate is the port's (probe.toml / --baud): changing it from
      // the link would cut the link that carries the command.
      if (c.write_config.key == static_cast<uint8_t>(ConfigKey::kBaud)) {
        nack = comms::make_nack(c, NackReason::kWrongState, c.write_config.key);
        return false;
      }
      break;
    default:
      break;
  }
  // The configuration commands (set-d, set-reference, decimation, streaming,
  // set-mounting, read/write-config): all-or-nothing in the store.
  const ConfigSnapshot before(config_);
  switch (config_.apply(c, ack, nack)) {
    case comms::ConfigStore::Applied::kAck: {
      const auto mounting_key = static_cast<uint8_t>(ConfigKey::kMounting);
      if (c.id == MessageId::kSetMounting ||
          (c.id == MessageId::kWriteConfig && c.write_config.key == mounting_key)) {
        // A request for the loop, also when the key holds it already.
        ++mounting_requests_;
        requested_mounting_ = config_.get(ConfigKey::kMounting) == static_cast<float>(comms::Mounting::kTool)
                                  ? fusion::Mounting::kTool
                                  : fusion::Mounting::kRig;
      }
      const uint8_t changed = ConfigSnapshot(config_).first_difference(before);
      if (changed != 0) {
        ++generation_;
        queue_event(t_ns, comms::EventKind::kConfigChanged, comms::kNoUnit, changed,
                    comms::to_string(static_cast<ConfigKey>(changed)));
      }
      return true;
    }
    case comms::ConfigStore::Applied::kNack: return false;
    case comms::ConfigStore::Applied::kNotConfig: break;
  }
  nack = comms::make_nack(c, NackReason::kUnknownCommand);
  return false;
}

void SurfaceLink::reset_counters() {
  rx_base_ = rx_.counters();
  tx_dropped_base_ = tx_.counters().frames_dropped;
  nacked_base_ = counters_.commands_nacked;
  if (had_inputs_) {
    baseline_loop(last_inputs_);
  } else {
    reset_pending_ = true;  // no tick yet: the loop's counters at the first one
  }
}

void SurfaceLink::baseline_loop(const LinkInputs& in) {
  reset_pending_ = false;
  overruns_base_ = in.timing.overruns;
  missed_edges_base_ = in.timing.missed_edges;
  for (int u = 0; u < kUnits; ++u) imu_base_[u] = in.imu[u];
}

comms::Status SurfaceLink::make_status(int64_t t_ns, const LinkInputs& in) const {
  comms::Status st;
  st.t_us = to_us(t_ns);
  for (int u = 0; u < kUnits; ++u) st.imu[u] = minus(in.imu[u], imu_base_[u]);
  st.ticks = in.timing.ticks;
  st.overruns = in.timing.overruns - overruns_base_;
  st.missed_edges = in.timing.missed_edges - missed_edges_base_;
  // The maxima are since boot: a maximum cannot be rebased.
  st.max_work_us = clamp_u32(in.timing.max_work_ns / 1000);
  st.max_jitter_us = clamp_u32(in.timing.max_edge_jitter_ns / 1000);
  const comms::RxCounters rx = rx_.counters().since(rx_base_);
  st.rx_frames_ok = rx.frames_ok;
  st.rx_bad_frames = rx.bad_frames();
  st.rx_seq_gaps = rx.seq_gaps;
  st.tx_frames_dropped = tx_.counters().frames_dropped - tx_dropped_base_;
  st.commands_nacked = counters_.commands_nacked - nacked_base_;
  for (int u = 0; u < kUnits; ++u) st.temp_c[u] = temp_c_[u];
  comms::set_text(st.build_version, settings_.build_version);
  if (in.calibration != nullptr) set_calibration_identity(st, *in.calibration);
  return st;
}

void SurfaceLink::drain() {
  while (!tx_.empty()) {
    const uint8_t* data = nullptr;
    const size_t n = tx_.peek(data);
    if (port_ == nullptr) {  // no line: the bytes go nowhere, nothing backs up
      tx_.consume(n);
      continue;
    }
    size_t written = 0;
    const hal::Status s = port_->write(data, n, written);
    if (written > n) written = n;
    tx_.consume(written);
    if (s != hal::Status::kOk) ++counters_.tx_write_errors;
    if (s != hal::Status::kOk || written < n) break;
  }
}

LinkSettingsInEffect SurfaceLink::settings() const {
  LinkSettingsInEffect s;
  s.md_m = md_m_;
  s.md_valid = md_valid_;
  s.d_m = config_.get(ConfigKey::kDM);
  s.rho_a_m = config_.get(ConfigKey::kRhoAM);
  s.rho_b_m = config_.get(ConfigKey::kRhoBM);
  s.offsets_m[0] = config_.get(ConfigKey::kOffsetAYM);
  s.offsets_m[1] = config_.get(ConfigKey::kOffsetAZM);
  s.offsets_m[2] = config_.get(ConfigKey::kOffsetBYM);
  s.offsets_m[3] = config_.get(ConfigKey::kOffsetBZM);
  s.btotal_mgauss = config_.get(ConfigKey::kBTotalMgauss);
  s.dip_deg = config_.get(ConfigKey::kDipDeg);
  s.declination_deg = config_.get(ConfigKey::kDeclinationDeg);
  s.telemetry_decimation = static_cast<uint16_t>(config_.get(ConfigKey::kTelemetryDecimation));
  s.streaming = config_.get(ConfigKey::kStreaming) != 0.0f;
  return s;
}

HandOver hand_over_runtime(ProbeLoop& loop, AppliedLinkSettings& applied, float d_m, float declination_deg,
                           float rho_a_m, float rho_b_m, const float* offsets_m) {
  const bool new_a = rho_a_m != applied.rho_a_m, new_b = rho_b_m != applied.rho_b_m, new_d = d_m != applied.d_m;
  const bool new_dec = declination_deg != applied.declination_deg, primed = applied.primed;
  bool new_offset[4] = {false, false, false, false}, any_offset = false;
  for (int i = 0; i < 4 && offsets_m != nullptr; ++i) {
    new_offset[i] = offsets_m[i] != applied.offsets_m[i];
    any_offset = any_offset || new_offset[i];
    applied.offsets_m[i] = offsets_m[i];
  }
  applied.primed = true;
  applied.d_m = d_m;
  applied.rho_a_m = rho_a_m;
  applied.rho_b_m = rho_b_m;
  applied.declination_deg = declination_deg;
  if (!primed || !(new_a || new_b || new_d || new_dec || any_offset)) return HandOver::kUnchanged;
  const fusion::OrientationCore::Settings& now = loop.orientation_settings();
  fusion::Geometry g = now.geometry;
  if (new_a) g.rho_a_m = rho_a_m;
  if (new_b) g.rho_b_m = rho_b_m;
  if (new_d) g = fusion::with_d(g, d_m);
  float* const offset[4] = {&g.offset_a_y_m, &g.offset_a_z_m, &g.offset_b_y_m, &g.offset_b_z_m};
  for (int i = 0; i < 4; ++i) {
    if (new_offset[i]) *offset[i] = offsets_m[i];
  }
  // The link validated each value before acking; the loop checks the whole.
  return loop.set_runtime(g, new_dec ? declination_deg : now.declination_deg) ? HandOver::kApplied
                                                                              : HandOver::kRefused;
}

bool apply_link_settings(const SurfaceLink& link, ProbeLoop& loop, AppliedLinkSettings& applied) {
  bool taken = false;
  if (link.mounting_requests() != applied.mounting_requests) {
    applied.mounting_requests = link.mounting_requests();
    const fusion::Mounting before = loop.mounting();
    taken = loop.set_mounting(link.requested_mounting()) && loop.mounting() != before;
  }
  if (applied.primed && link.generation() == applied.generation) return taken;
  applied.generation = link.generation();
  const LinkSettingsInEffect s = link.settings();
  if (s.md_valid && (!applied.md_valid || s.md_m != applied.md_m)) {
    // A new depth from the surface: a measured-depth event.
    applied.md_valid = true;
    applied.md_m = s.md_m;
    taken = loop.set_measured_depth(static_cast<double>(s.md_m), true) || taken;
  }
  return hand_over_runtime(loop, applied, s.d_m, s.declination_deg, s.rho_a_m, s.rho_b_m, s.offsets_m) ==
             HandOver::kApplied ||
         taken;
}

}  // namespace firmware
