// The soak harness. What a run checks:
//  - every reported tick: no NaN/Inf anywhere in the samples, orientation
//    sources and baseline KFs, SLF, SL-KF, DAD-KF output and survey result;
//    both units valid (the input always has both), no watchdog, no
//    degradation, ticks one period apart, samples_ok up by one per unit;
//  - SL-KF: once started, valid with var_angle, var_bias > 0 on every tick;
//  - the reported angles (firmware::reported_attitude) where valid within
//    kValidErrorBoundDeg of the truth and, but for kMaxOver5SigmaFraction
//    of them, within five stated sigmas (kit.hpp's AngleScore): the gyro
//    sources' drift over the passes must not reach the fused output;
//  - DAD-KF: no reset, valid every tick; every p_check_every ticks P finite,
//    exactly symmetric, and positive definite to float precision: smallest
//    eigenvalue and LDLT pivot > -18 FLT_EPSILON times the largest
//    eigenvalue. P is float: its entries carry rounding of FLT_EPSILON
//    times their size, so an eigenvalue 1e11 below the largest is zero to
//    it. (In the 24-hour run, during case1's hits the velocity-difference
//    variance spikes to ~550 (m/s)^2 for a few ticks while the best-known
//    direction stays at 3e-9, and rounding can take that one to -2.6e-9; a
//    real loss of definiteness is far below the bound.)
//  - every frame the link sends decodes, parses, carries finite values, is
//    in sequence (no gap, no step back); telemetry every 8 ticks with the
//    valid bits and none of single-IMU / non-finite-guarded / overrun / CRC;
//    status clean; only boot and unit-up events; a survey frame and two acks
//    for each survey request;
//  - at the end: driver counters (samples_ok = loop ticks, error counters 0),
//    no chip protocol violations, loop overruns / missed edges 0 on the
//    simulated clock, frames queued = frames the port decoded, nothing
//    dropped, link counters add up, one loop survey station per request;
//  - memory: RSS (all, and the anonymous part) after the warm-up and at the
//    end differ by less than SoakOptions::rss_bound_bytes.

#include "soak.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cfloat>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "firmware/surface_link.hpp"
#include "kit.hpp"

namespace soak {
namespace {

using firmware::kUnits;

/// A healthy run's frames: valid bits on every telemetry frame after the
/// first, no health flag of a fault, a clean status, and no event but the
/// boot and both units coming up.
class HealthyFrames final : public FrameRules {
 public:
  std::string telemetry(const comms::Telemetry& m, uint64_t nth) override {
    namespace h = comms::health;
    const uint32_t want = h::kImuAValid | h::kImuBValid | h::kAzimuthValid | h::kInclinationValid;
    const uint32_t never = h::kSingleImu | h::kNonFiniteGuarded | h::kOverrun | h::kCrcErrors |
                           h::kCalibrationMissing | h::kCalibrating;
    // The first telemetry frame comes from the first reported tick,
    // before the SL-KF has an angle: only later frames must be valid.
    if (nth > 1 && (m.flags & want) != want) return "telemetry flags lack valid bits: 0x" + hex(m.flags);
    if ((m.flags & never) != 0) return "telemetry flags 0x" + hex(m.flags);
    return {};
  }
  std::string status(const comms::Status& m) override {
    for (const comms::ImuCounters& c : m.imu) {
      if (c.state != comms::ImuState::kRunning || c.crc_errors || c.bus_errors || c.spi_failures ||
          c.diag_errors || c.drdy_timeouts || c.stuck_events || c.reinits || c.unit_failures) {
        return "status: an IMU not running or with error counts";
      }
    }
    if (m.overruns || m.missed_edges || m.rx_bad_frames || m.rx_seq_gaps || m.tx_frames_dropped ||
        m.commands_nacked) {
      return "status: loop or link error counts";
    }
    return {};
  }
  std::string event(const comms::Event& m) override {
    if (m.kind == comms::EventKind::kBoot || m.kind == comms::EventKind::kUnitUp) return {};
    return std::string("unexpected event ") + comms::to_string(m.kind) + " \"" +
           std::string(m.text, strnlen(m.text, sizeof m.text)) + "\"";
  }
};

}  // namespace

void run_soak(const SoakOptions& opt) {
  using clock = std::chrono::steady_clock;
  const auto setup0 = clock::now();

  SoakBoard board(case1_pass().rows, opt.ticks);
  const LoopingSampleSource& src = board.source();
  ASSERT_TRUE(src.uniform()) << "case1 rows not evenly spaced";
  ASSERT_NEAR(src.dt_s(), 1.0 / 204.8, 1e-9);
  ASSERT_GT(board.depth().span_m(), 0.0) << "md must grow over a pass";
  const int64_t n = src.rows_per_pass();

  firmware::LoopSettings settings = board.loop_settings();
  settings.depth = &board.depth();
  auto loop = std::make_unique<firmware::ProbeLoop>(board.clock(), board.ports(0), board.ports(1), settings);
  std::string err;
  ASSERT_TRUE(board.load_calibration(*loop, err)) << err;

  Problems problems;
  uint64_t k = 0;  // reported tick index
  AngleScore angles(src, case1_pass());
  HealthyFrames rules;
  CountingPort port(problems, k, rules);
  auto link = std::make_unique<firmware::SurfaceLink>(&port);
  firmware::AppliedLinkSettings applied{};

  // Survey stations: once a pass, 50 s in (the rig rests from 48 s to the
  // end of the pass), a measured-depth event for the loop's survey taker and
  // set-md + take-survey on the link. Only where the run still has time for
  // the station (the taker waits at most max_wait_ticks for a still window).
  const int64_t survey_at = std::min<int64_t>(std::llround(50.0 / src.dt_s()), n - 1);
  const uint64_t survey_room = settings.survey.max_wait_ticks + 16u;
  uint64_t surveys_requested = 0, surveys_made = 0, survey_flagged = 0, path_rejected = 0;
  uint64_t survey_pending_since = 0;
  bool survey_pending = false;

  const double period_ns = src.dt_s() * 1e9;
  int64_t last_t_ns = 0;
  uint32_t last_ok[kUnits] = {0, 0};
  bool slkf_started = false;
  uint64_t slkf_lapses = 0, dadkf_invalid = 0;
  float min_var_angle = INFINITY, min_var_bias = INFINITY;
  double max_asym = 0.0, min_eig = INFINITY, max_eig = 0.0, min_ldlt_pivot = INFINITY;
  // Smallest eigenvalue and LDLT pivot over the largest eigenvalue of the
  // same P (the float-precision test above: > -kPdTolerance).
  double min_rel_eig = INFINITY, min_rel_pivot = INFINITY;
  constexpr double kPdTolerance = static_cast<double>(fusion::dad::kStates) * static_cast<double>(FLT_EPSILON);
  uint64_t p_checks = 0, min_eig_tick = 0, max_eig_tick = 0;
  uint64_t max_eig_state = 0;  // the diagonal entry that is largest then
  uint32_t max_resets = 0;
  // Warm-up: three passes (every path taken at least once: the seam, the
  // first stations of the well path), or a quarter of a short run.
  const uint64_t warm_ticks = std::min<uint64_t>(3 * static_cast<uint64_t>(n), opt.ticks / 4);
  // RSS once a pass after the warm-up: where it last rose, if it did.
  RssWatch rss(warm_ticks, static_cast<uint64_t>(n));

  auto check_p = [&](const firmware::ProbeLoop& l) {
    const fusion::DadKf::StateMat& P = l.dadkf().P();
    ++p_checks;
    if (!P.allFinite() || !l.dadkf().x().allFinite()) {
      problems.add(k, "DAD-KF P or x not finite");
      return;
    }
    const double asym = static_cast<double>((P - P.transpose()).cwiseAbs().maxCoeff());
    max_asym = std::fmax(max_asym, asym);
    using Mat = Eigen::Matrix<double, fusion::dad::kStates, fusion::dad::kStates>;
    const Mat Pd = P.cast<double>();
    const Eigen::SelfAdjointEigenSolver<Mat> es(Pd, Eigen::EigenvaluesOnly);
    const double lo = es.eigenvalues()(0), hi = es.eigenvalues()(fusion::dad::kStates - 1);
    if (lo < min_eig) {
      min_eig = lo;
      min_eig_tick = k;
    }
    if (hi > max_eig) {
      max_eig = hi;
      max_eig_tick = k;
      Pd.diagonal().maxCoeff(&max_eig_state);
    }
    const Eigen::LDLT<Mat> ldlt(Pd);
    const double pivot = ldlt.vectorD().minCoeff();
    min_ldlt_pivot = std::fmin(min_ldlt_pivot, pivot);
    min_rel_eig = std::fmin(min_rel_eig, lo / hi);
    min_rel_pivot = std::fmin(min_rel_pivot, pivot / hi);
    if (!(hi > 0.0) || !(lo > -kPdTolerance * hi) || !(pivot > -kPdTolerance * hi) || ldlt.info() != Eigen::Success) {
      char b[128];
      std::snprintf(b, sizeof b, "DAD-KF P not positive definite: min eigenvalue %.3e, min LDLT pivot %.3e", lo, pivot);
      problems.add(k, b);
    }
  };

  fw_host::RunOptions ro = board.run_options(settings);
  ro.hooks.event = [&](const firmware::LoopEvent& e, const firmware::ProbeLoop&, int64_t t_ns, const char* text) {
    link->on_loop_event(e, t_ns, text);
  };
  ro.hooks.tick = [&](const firmware::Tick& tick, firmware::ProbeLoop& l) {
    const int64_t g = src.index_at(tick.t_ns);
    if (g >= 0 && g % n == survey_at && static_cast<uint64_t>(g) + survey_room < opt.ticks) {
      double md = 0.0;
      if (board.depth().md_of(g, md)) {
        // set-md (a measured-depth event: the link hands it to the loop,
        // which takes a station) and take-survey (the tick's estimate).
        port.send_survey_request(static_cast<float>(md));
        ++surveys_requested;
        if (survey_pending) problems.add(k, "previous survey request still pending");
        survey_pending = true;
        survey_pending_since = k;
      }
    }
    link->on_tick(tick, firmware::link_inputs(l));
    firmware::apply_link_settings(*link, l, applied);
  };

  auto on_tick = [&](const firmware::Tick& t) {
    if (const char* bad = non_finite_in(t)) problems.add(k, std::string("non-finite ") + bad);
    if (!t.valid[0] || !t.valid[1] || t.single_imu || t.drdy_timeout || !t.fused || t.primary < 0 ||
        t.result[0] != adis16448::ReadResult::kOk || t.result[1] != adis16448::ReadResult::kOk) {
      problems.add(k, "a unit not valid / degraded / watchdog");
    }
    if (t.calibration_flags != 0) problems.add(k, "calibration flags set");
    if (k > 0 && std::fabs(static_cast<double>(t.t_ns - last_t_ns) - period_ns) > 2.0) {
      problems.add(k, "tick interval " + std::to_string(t.t_ns - last_t_ns) + " ns");
    }
    last_t_ns = t.t_ns;
    for (int u = 0; u < kUnits; ++u) {
      const uint32_t ok = loop->unit(u).counters().samples_ok;
      if (k > 0 && ok != last_ok[u] + 1) problems.add(k, "samples_ok did not grow by one");
      last_ok[u] = ok;
    }
    // SL-KF: once started, valid with positive variances on every tick.
    const bool slkf_valid = t.slkf.azimuth.valid && t.slkf.inclination.valid;
    if (slkf_valid) slkf_started = true;
    if (slkf_started) {
      if (!slkf_valid) ++slkf_lapses;
      for (const fusion::SlkfAxisOutput* a : {&t.slkf.azimuth, &t.slkf.inclination}) {
        min_var_angle = std::fmin(min_var_angle, a->var_angle_deg2);
        min_var_bias = std::fmin(min_var_bias, a->var_bias_dps2);
        if (!(a->var_angle_deg2 > 0.0f) || !(a->var_bias_dps2 > 0.0f)) {
          problems.add(k, "SL-KF variance not positive: " + std::to_string(a->var_angle_deg2) + ", " +
                              std::to_string(a->var_bias_dps2));
        }
      }
    }
    const firmware::ReportedAttitude att = firmware::reported_attitude(t);
    if (att.valid) {
      angles.valid_angle(t.t_ns, att.azimuth_deg, att.inclination_deg, att.sigma_azimuth_deg,
                         att.sigma_inclination_deg);
    }
    // DAD-KF: output every tick, the full covariance every N ticks.
    if (!t.dadkf.valid && k > 0) ++dadkf_invalid;
    if (t.dadkf.resets > max_resets) {
      max_resets = t.dadkf.resets;
      problems.add(k, "DAD-KF reset (" + std::to_string(max_resets) + ")");
    }
    if (k % opt.p_check_every == 0 || k + 1 == opt.ticks) check_p(*loop);
    if (t.survey_made) {
      ++surveys_made;
      if (!survey_pending) problems.add(k, "survey made without a request");
      if (k - survey_pending_since > 2u * settings.survey.window_ticks) problems.add(k, "survey took long");
      survey_pending = false;
      if (t.survey.flags != 0) ++survey_flagged;
      if (t.survey.path_status != fusion::wellpath::Status::kOk) ++path_rejected;
    }
    rss.on_tick(k, opt.ticks);
    ++k;
  };

  const double setup_s = std::chrono::duration<double>(clock::now() - setup0).count();
  const auto wall0 = clock::now();
  const fw_host::RunReport r = fw_host::run_loop(*loop, board.clock(), ro, on_tick);
  const double wall_s = std::chrono::duration<double>(clock::now() - wall0).count();
  const double sim_s = static_cast<double>(r.ticks) * src.dt_s();

  // ---- The run -------------------------------------------------------------
  EXPECT_EQ(r.end, hal::Status::kEndOfStream) << hal::to_string(r.end);
  EXPECT_EQ(r.ticks, opt.ticks);
  EXPECT_EQ(r.units_up_at_start, 2);
  EXPECT_EQ(r.ticks_single_imu, 0u);
  EXPECT_EQ(problems.count(), 0u) << problems.text();
  EXPECT_EQ(slkf_lapses, 0u);
  EXPECT_GT(angles.scored(), r.ticks / 2);
  EXPECT_EQ(angles.over(), 0u) << "azimuth: " << angles.azimuth().text()
                               << "; inclination: " << angles.inclination().text();
  EXPECT_LE(angles.azimuth_over_5_sigma_fraction(), kMaxOver5SigmaFraction) << angles.azimuth().text();
  EXPECT_LE(angles.inclination_over_5_sigma_fraction(), kMaxOver5SigmaFraction) << angles.inclination().text();
  EXPECT_EQ(dadkf_invalid, 0u);
  EXPECT_EQ(max_asym, 0.0);
  EXPECT_GT(min_rel_eig, -kPdTolerance) << "smallest eigenvalue " << min_eig << " at tick " << min_eig_tick;
  EXPECT_GT(min_rel_pivot, -kPdTolerance);
  EXPECT_GT(min_var_angle, 0.0f);
  EXPECT_GT(min_var_bias, 0.0f);

  // ---- Drivers and chips ---------------------------------------------------
  for (int u = 0; u < kUnits; ++u) {
    SCOPED_TRACE(u == 0 ? "IMU A" : "IMU B");
    const adis16448::Counters& c = r.unit[u].counters;
    EXPECT_EQ(r.unit[u].state, adis16448::State::kRunning);
    // Boot ticks (before the first row) read samples too.
    EXPECT_EQ(c.samples_ok, r.timing.ticks);
    EXPECT_EQ(c.crc_errors, 0u);
    EXPECT_EQ(c.bus_errors, 0u);
    EXPECT_EQ(c.spi_failures, 0u);
    EXPECT_EQ(c.diag_errors, 0u);
    EXPECT_EQ(c.drdy_timeouts, 0u);
    EXPECT_EQ(c.stuck_events, 0u);
    EXPECT_EQ(c.config_mismatches, 0u);
    EXPECT_EQ(c.reinits, 0u);
    EXPECT_EQ(c.unit_failures, 0u);
    EXPECT_EQ(board.chip(u).violations().total(), 0u);
  }
  // ---- Loop timing on the simulated clock ------------------------------------
  EXPECT_EQ(r.timing.overruns, 0u);
  EXPECT_EQ(r.timing.missed_edges, 0u);
  EXPECT_GE(r.timing.ticks, opt.ticks);
  EXPECT_LT(r.timing.max_work_ns, firmware::kPeriodNs);

  // ---- Surveys ---------------------------------------------------------------
  EXPECT_GT(surveys_requested, 0u);
  EXPECT_EQ(surveys_made, surveys_requested);
  EXPECT_EQ(survey_flagged, 0u) << "stations taken outside a still window";
  EXPECT_EQ(path_rejected, 0u);
  EXPECT_EQ(loop->survey().path().accepted(), surveys_requested);

  // ---- Link: every frame queued reached the port, decoded and in sequence ---
  const firmware::LinkCounters& lc = link->counters();
  const comms::TxCounters& tx = link->tx_counters();
  const FrameCounts& fc = port.frames();
  EXPECT_EQ(tx.frames_dropped, 0u);
  EXPECT_EQ(tx.bytes_dropped, 0u);
  EXPECT_TRUE(link->tx_queue().empty());
  EXPECT_EQ(static_cast<uint64_t>(tx.frames_queued), fc.total());
  EXPECT_EQ(static_cast<uint64_t>(tx.bytes_sent), port.bytes_written());
  EXPECT_EQ(static_cast<uint64_t>(lc.telemetry_queued) + lc.status_queued + lc.surveys_queued + lc.events_queued +
                lc.replies_queued,
            static_cast<uint64_t>(tx.frames_queued));
  EXPECT_EQ(lc.telemetry_queued, fc.telemetry);
  EXPECT_EQ(lc.status_queued, fc.status);
  EXPECT_EQ(lc.surveys_queued, fc.survey);
  EXPECT_EQ(lc.events_queued, fc.event);
  EXPECT_EQ(lc.replies_queued, fc.ack + fc.nack);
  EXPECT_EQ(fc.telemetry, (opt.ticks + comms::kDefaultTelemetryDecimation - 1) / comms::kDefaultTelemetryDecimation);
  EXPECT_NEAR(static_cast<double>(fc.status), sim_s, 1.0);  // one a second
  EXPECT_EQ(fc.event, 3u);                                   // boot, IMU A up, IMU B up
  EXPECT_EQ(fc.survey, 2 * surveys_requested);  // take-survey's frame and the station's
  EXPECT_EQ(fc.stations, surveys_requested);
  EXPECT_EQ(fc.ack, 2 * surveys_requested);
  EXPECT_EQ(lc.commands_acked, port.commands_sent());
  EXPECT_EQ(lc.commands_nacked, 0u);
  EXPECT_EQ(lc.rx_read_errors, 0u);
  EXPECT_EQ(lc.tx_write_errors, 0u);
  EXPECT_EQ(link->rx_counters().frames_ok, port.commands_sent());
  EXPECT_EQ(link->rx_counters().bad_frames(), 0u);
  const comms::RxCounters& up = port.rx_counters();
  EXPECT_EQ(static_cast<uint64_t>(up.frames_ok), fc.total());
  EXPECT_EQ(up.bad_frames(), 0u);
  EXPECT_EQ(up.seq_gaps, 0u);
  EXPECT_EQ(up.frames_missed, 0u);
  EXPECT_EQ(up.seq_backwards, 0u);

  // ---- Memory ---------------------------------------------------------------
  expect_rss_flat(rss, opt.rss_bound_bytes);

  std::printf(
      "%s: ticks %" PRIu64 " (%.0f s simulated, %" PRId64 "-row pass looped %.1f times), wall %.2f s (setup %.2f s), "
      "x%.0f real time | DAD-KF P: %" PRIu64 " checks, max |P-P^T| %.3g, eigenvalues min %.3e (tick %" PRIu64 ") max %.3e (tick %" PRIu64
      ", largest diagonal P[%" PRIu64 "]), min LDLT pivot %.3e, smallest / largest eigenvalue %.2e, "
      "resets %u | SL-KF min var angle %.3e deg^2, bias %.3e (deg/s)^2 | valid angles %" PRIu64
      " scored, azimuth: %s; inclination: %s | surveys %" PRIu64 "/%" PRIu64
      ", md %.1f m | RSS %.1f MiB, growth after tick %" PRIu64 ": %+" PRId64 " KiB (anonymous %+" PRId64
      " KiB, last rise at tick %" PRId64 ", -1 none) | frames %" PRIu64
      " (telemetry %" PRIu64 ", status %" PRIu64
      ", survey %" PRIu64 ", event %" PRIu64 ", ack %" PRIu64 "), %" PRIu64 " bytes, dropped %u | overruns %u, "
      "max work %.3f ms (sim clock) | problems %" PRIu64 "\n",
      opt.label, r.ticks, sim_s, n, static_cast<double>(r.ticks) / static_cast<double>(n), wall_s, setup_s,
      sim_s / wall_s, p_checks, max_asym, min_eig, min_eig_tick, max_eig, max_eig_tick,
      max_eig_state, min_ldlt_pivot, min_rel_eig, max_resets,
      static_cast<double>(min_var_angle), static_cast<double>(min_var_bias), angles.scored(),
      angles.azimuth().text().c_str(), angles.inclination().text().c_str(), surveys_made, surveys_requested,
      loop->survey().path().last_station().md_m, static_cast<double>(rss.end().total) / 1048576.0, warm_ticks, rss.growth() / 1024,
      rss.anon_growth() / 1024, rss.last_growth_tick(), fc.total(), fc.telemetry, fc.status, fc.survey, fc.event, fc.ack, port.bytes_written(),
      tx.frames_dropped,
      r.timing.overruns, static_cast<double>(r.timing.max_work_ns) * 1e-6, problems.count());
}

}  // namespace soak

