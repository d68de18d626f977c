// The fault soak. What a run checks, while the schedule plays every chip
// fault on either unit or both and clears it:
//  - the probe never stops ticking: every reported tick within
//    kMaxTickGapNs of the last (a dead primary leaves the loop on its
//    data-ready watchdog, ~9.8 ms), and the run reaches the end of the
//    simulated time;
//  - every reported tick: nothing non-finite (kit.hpp's non_finite_in); an
//    angle the loop reports valid (firmware::reported_attitude, what
//    telemetry and surveys send) within kValidErrorBoundDeg of the truth
//    (with FaultSoakOptions::check_valid_angles; always scored and printed)
//    and, but for kMaxOver5SigmaFraction of them, within five stated sigmas
//    (azimuth a circular difference; the scoring mask of DESIGN.md §6,
//    probe_eval::scored_tick); with neither unit's sample valid, no valid
//    angle;
//  - every frame the link sends decodes and parses (kit.hpp's CountingPort);
//    telemetry with neither IMU-valid bit carries no angle-valid bit, and an
//    angle it flags valid is within the bound of the truth at its time;
//    events only of units and of the IMU count;
//  - faults are reported: over the run, the driver counters and the status
//    frames show CRC errors, stuck units, failures, re-inits, recoveries,
//    data-ready timeouts, DIAG errors, PROD_ID mismatches and self-test
//    failures, and the link's events show units failing and recovering;
//  - once the schedule is over, both units run again;
//  - nothing dropped on the link, no chip protocol violations;
//  - memory: RSS after the warm-up and at the end differ by less than the
//    bound (kit.hpp's RssWatch, as the healthy soak).
#include "fault_soak.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "fault_schedule.hpp"
#include "firmware/surface_link.hpp"
#include "kit.hpp"
#include "probe_eval/eval.hpp"

namespace soak {
namespace {

using firmware::kUnits;

/// Longest time between two reported ticks: the data-ready watchdog
/// (LoopSettings::drdy_timeout_us) plus a period of slack.
constexpr int64_t kMaxTickGapNs = 9'766'000 + firmware::kPeriodNs;
/// Warm-up before the first fault: the SL-KF has converged.
constexpr double kFirstFaultS = 60.0;
/// The schedule's last fault clears this long before the end: time for a
/// failed unit's longest retry wait (failed_retry_max_us, 80 s) and more.
constexpr double kCleanTailS = 300.0;

/// The frames of a run with faults: valid bits only with a valid unit, valid
/// angles near the truth, events of units and of the IMU count only; the
/// status frames' counters kept (the largest of each, per unit).
class FaultFrames final : public FrameRules {
 public:
  /// `check`: a valid angle off the truth is a problem (else only scored).
  FaultFrames(AngleScore& score, bool check) : score_(score), check_(check) {}

  std::string telemetry(const comms::Telemetry& m, uint64_t) override {
    namespace h = comms::health;
    const bool unit_valid = (m.flags & (h::kImuAValid | h::kImuBValid)) != 0;
    const bool angle_valid = (m.flags & (h::kAzimuthValid | h::kInclinationValid)) != 0;
    if (!unit_valid) ++no_unit_frames_;
    if (angle_valid && !unit_valid) return "telemetry flags an angle valid with no valid unit: 0x" + hex(m.flags);
    if ((m.flags & h::kAzimuthValid) == 0 || (m.flags & h::kInclinationValid) == 0) return {};
    ++valid_frames_;
    const double e = score_.valid_angle(static_cast<int64_t>(m.t_us) * 1000, m.azimuth_deg, m.inclination_deg,
                                        m.sigma_azimuth_deg, m.sigma_inclination_deg);
    worst_deg_ = std::max(worst_deg_, e);
    if (e > kValidErrorBoundDeg && check_) {
      char b[160];
      std::snprintf(b, sizeof b, "telemetry at t=%.3f s flags azimuth %.2f inclination %.2f valid, %.2f deg off the truth",
                    static_cast<double>(m.t_us) * 1e-6, static_cast<double>(m.azimuth_deg),
                    static_cast<double>(m.inclination_deg), e);
      return b;
    }
    return {};
  }
  std::string status(const comms::Status& m) override {
    for (int u = 0; u < kUnits; ++u) {
      for (uint32_t comms::ImuCounters::* c : comms::kImuCounterFields) {
        max_status_[u].*c = std::max(max_status_[u].*c, m.imu[u].*c);
      }
    }
    if (m.tx_frames_dropped || m.rx_bad_frames || m.commands_nacked) return "status: link error counts";
    return {};
  }
  std::string event(const comms::Event& m) override {
    const auto k = static_cast<size_t>(m.kind);
    if (k < events_.size()) ++events_[k];
    switch (m.kind) {
      case comms::EventKind::kBoot:
      case comms::EventKind::kUnitUp:
      case comms::EventKind::kUnitFailed:
      case comms::EventKind::kUnitRecovered:
      case comms::EventKind::kUnitReinit:
      case comms::EventKind::kSingleImu:
      case comms::EventKind::kDualImu:
      case comms::EventKind::kMagDisturbance: return {};
      default:
        return std::string("unexpected event ") + comms::to_string(m.kind) + " \"" +
               std::string(m.text, strnlen(m.text, sizeof m.text)) + "\"";
    }
  }

  uint64_t events(comms::EventKind k) const { return events_[static_cast<size_t>(k)]; }
  /// Status counters summed over both units, the largest each reached.
  uint64_t status_total(uint32_t comms::ImuCounters::* c) const {
    return static_cast<uint64_t>(max_status_[0].*c) + max_status_[1].*c;
  }
  uint64_t valid_frames() const { return valid_frames_; }
  uint64_t no_unit_frames() const { return no_unit_frames_; }
  double worst_deg() const { return worst_deg_; }

 private:
  AngleScore& score_;
  bool check_;
  std::array<uint64_t, 16> events_{};
  comms::ImuCounters max_status_[kUnits]{};
  uint64_t valid_frames_ = 0, no_unit_frames_ = 0;
  double worst_deg_ = 0.0;
};

uint64_t both(const fw_host::RunReport& r, uint32_t adis16448::Counters::* c) {
  return static_cast<uint64_t>(r.unit[0].counters.*c) + r.unit[1].counters.*c;
}

}  // namespace

void run_fault_soak(const FaultSoakOptions& opt) {
  using clock = std::chrono::steady_clock;
  const auto setup0 = clock::now();
  const Pass& pass = case1_pass();
  const uint64_t rows = opt.seconds * 2048u / 10u;
  SoakBoard board(pass.rows, rows);
  const LoopingSampleSource& src = board.source();
  ASSERT_TRUE(src.uniform()) << "case1 rows not evenly spaced";
  const int64_t n = src.rows_per_pass();
  const double end_s = src.t0_s() + static_cast<double>(rows) * src.dt_s();

  FaultScheduleSettings fs;
  fs.seed = opt.seed;
  fs.first_s = src.t0_s() + kFirstFaultS;
  fs.last_s = end_s - kCleanTailS;
  const FaultSchedule schedule(fs);
  std::printf("%s: schedule (seed %u) %s\n", opt.label, opt.seed, schedule.summary().c_str());
  const auto per_kind = schedule.count_per_kind();
  for (int k = 0; k < kFaultKinds; ++k) {
    EXPECT_GT(per_kind[static_cast<size_t>(k)], 0u) << to_string(static_cast<FaultKind>(k)) << " never scheduled";
  }
  FaultInjector inject(schedule, &board.faults(0), &board.faults(1));

  const firmware::LoopSettings settings = board.loop_settings();
  auto loop = std::make_unique<firmware::ProbeLoop>(board.clock(), board.ports(0), board.ports(1), settings);
  std::string err;
  ASSERT_TRUE(board.load_calibration(*loop, err)) << err;

  Problems problems;
  uint64_t k = 0;  // reported tick index
  AngleScore tick_score(src, pass), frame_score(src, pass);
  FaultFrames rules(frame_score, opt.check_valid_angles);
  CountingPort port(problems, k, rules);
  auto link = std::make_unique<firmware::SurfaceLink>(&port);
  firmware::AppliedLinkSettings applied{};

  fw_host::RunOptions ro = board.run_options(settings);
  ro.max_report_events = 64;  // the rest are counted: the report stays flat
  ro.hooks.event = [&](const firmware::LoopEvent& e, const firmware::ProbeLoop&, int64_t t_ns, const char* text) {
    link->on_loop_event(e, t_ns, text);
  };
  ro.hooks.tick = [&](const firmware::Tick& tick, firmware::ProbeLoop& l) {
    link->on_tick(tick, firmware::link_inputs(l));
    firmware::apply_link_settings(*link, l, applied);
  };

  RssWatch rss(3 * static_cast<uint64_t>(n), static_cast<uint64_t>(n));
  int64_t last_t_ns = 0, max_gap_ns = 0, min_gap_ns = INT64_MAX;
  // Ticks closer than 0.9 periods to the last, by whether no unit was running
  // (the loop then paces on a retried unit's line, whatever rate its chip
  // runs at) or one was (a change of the pacing unit: the two chips' phases
  // differ).
  uint64_t short_ticks_no_unit = 0, short_ticks_unit = 0;
  uint64_t watchdog_ticks = 0, no_unit_ticks = 0, single_ticks = 0, valid_ticks = 0;
  uint64_t result_count[8] = {};
  double worst_deg = 0.0;
  std::string worst_where = "none";

  auto on_tick = [&](const firmware::Tick& t) {
    const double t_s = static_cast<double>(t.t_ns) * 1e-9;
    if (const char* bad = non_finite_in(t)) problems.add(k, std::string("non-finite ") + bad);
    if (k > 0) {
      const int64_t gap = t.t_ns - last_t_ns;
      max_gap_ns = std::max(max_gap_ns, gap);
      min_gap_ns = std::min(min_gap_ns, gap);
      if (gap * 10 < firmware::kPeriodNs * 9) ++(t.primary < 0 ? short_ticks_no_unit : short_ticks_unit);
      if (gap <= 0 || gap > kMaxTickGapNs) problems.add(k, "tick interval " + std::to_string(gap) + " ns");
    }
    last_t_ns = t.t_ns;
    watchdog_ticks += t.drdy_timeout;
    single_ticks += t.single_imu;
    for (int u = 0; u < kUnits; ++u) {
      const auto r = static_cast<size_t>(t.result[u]);
      if (r < std::size(result_count)) ++result_count[r];
    }
    const firmware::ReportedAttitude att = firmware::reported_attitude(t);
    if (!t.valid[0] && !t.valid[1]) {
      ++no_unit_ticks;
      if (att.valid) problems.add(k, "an angle reported valid with no valid unit");
    }
    if (att.valid) {
      ++valid_ticks;
      const double e = tick_score.valid_angle(t.t_ns, att.azimuth_deg, att.inclination_deg, att.sigma_azimuth_deg,
                                              att.sigma_inclination_deg);
      if (e > worst_deg) {
        worst_deg = e;
        char b[256];
        std::snprintf(b, sizeof b, "t=%.3f s (A: %s; B: %s)", t_s, inject.active(0).c_str(), inject.active(1).c_str());
        worst_where = b;
      }
      if (e > kValidErrorBoundDeg && opt.check_valid_angles) {
        char b[400];
        std::snprintf(b, sizeof b,
                      "t=%.3f s: azimuth %.2f inclination %.2f reported valid, %.2f deg off the truth; valid A %d B %d; "
                      "faults on A: %s; on B: %s",
                      t_s, static_cast<double>(att.azimuth_deg), static_cast<double>(att.inclination_deg), e,
                      t.valid[0], t.valid[1], inject.active(0).c_str(), inject.active(1).c_str());
        problems.add(k, b);
      }
    }
    rss.on_tick(k, UINT64_MAX);
    ++k;
    // The faults for the next tick.
    inject.advance(t_s);
  };

  const double setup_s = std::chrono::duration<double>(clock::now() - setup0).count();
  const auto wall0 = clock::now();
  const fw_host::RunReport r = fw_host::run_loop(*loop, board.clock(), ro, on_tick);
  rss.finish();
  const double wall_s = std::chrono::duration<double>(clock::now() - wall0).count();
  const double last_s = static_cast<double>(last_t_ns) * 1e-9;

  // ---- The run: it ticked to the end ----------------------------------------
  EXPECT_EQ(r.end, hal::Status::kEndOfStream) << hal::to_string(r.end);
  EXPECT_EQ(r.units_up_at_start, 2);
  EXPECT_GT(last_s, end_s - 0.01) << "the run stopped early";
  EXPECT_EQ(inject.started(), schedule.faults().size());
  EXPECT_LE(max_gap_ns, kMaxTickGapNs);
  EXPECT_EQ(problems.count(), 0u) << problems.text();
  if (opt.check_valid_angles) {
    EXPECT_EQ(tick_score.over(), 0u);
    EXPECT_EQ(frame_score.over(), 0u);
  }
  for (const AngleScore* sc : {&tick_score, &frame_score}) {
    SCOPED_TRACE(sc == &tick_score ? "ticks" : "telemetry frames");
    EXPECT_LE(sc->azimuth_over_5_sigma_fraction(), kMaxOver5SigmaFraction) << sc->azimuth().text();
    EXPECT_LE(sc->inclination_over_5_sigma_fraction(), kMaxOver5SigmaFraction) << sc->inclination().text();
  }
  EXPECT_GT(tick_score.scored(), r.ticks / 2) << "most ticks have a valid angle";
  EXPECT_GT(no_unit_ticks, 0u) << "the schedule never took both units out";

  // ---- Faults were reported --------------------------------------------------
  EXPECT_GT(both(r, &adis16448::Counters::crc_errors), 0u);
  EXPECT_GT(both(r, &adis16448::Counters::stuck_events), 0u);
  EXPECT_GT(both(r, &adis16448::Counters::drdy_timeouts), 0u);
  EXPECT_GT(both(r, &adis16448::Counters::diag_errors) + both(r, &adis16448::Counters::spi_failures), 0u);
  EXPECT_GT(both(r, &adis16448::Counters::prod_id_mismatches), 0u);
  EXPECT_GT(both(r, &adis16448::Counters::self_test_failures), 0u);
  EXPECT_GT(both(r, &adis16448::Counters::reinits), 0u);
  EXPECT_GT(both(r, &adis16448::Counters::unit_failures), 0u);
  EXPECT_GT(both(r, &adis16448::Counters::recoveries), 0u);
  EXPECT_GT(rules.status_total(&comms::ImuCounters::crc_errors), 0u);
  EXPECT_GT(rules.status_total(&comms::ImuCounters::stuck_events), 0u);
  EXPECT_GT(rules.status_total(&comms::ImuCounters::unit_failures), 0u);
  EXPECT_GT(rules.status_total(&comms::ImuCounters::recoveries), 0u);
  EXPECT_GT(rules.events(comms::EventKind::kUnitFailed), 0u);
  EXPECT_GT(rules.events(comms::EventKind::kUnitRecovered), 0u);
  EXPECT_GT(rules.events(comms::EventKind::kUnitReinit), 0u);
  EXPECT_EQ(rules.events(comms::EventKind::kUnitFailed), both(r, &adis16448::Counters::unit_failures));
  EXPECT_GT(rules.no_unit_frames(), 0u);
  // ---- Revival: the schedule is over, both units run -------------------------
  for (int u = 0; u < kUnits; ++u) {
    SCOPED_TRACE(u == 0 ? "IMU A" : "IMU B");
    EXPECT_EQ(r.unit[u].state, adis16448::State::kRunning) << r.unit[u].last_error;
    EXPECT_EQ(board.chip(u).violations().total(), 0u);
  }
  // ---- Link -------------------------------------------------------------------
  const comms::TxCounters& tx = link->tx_counters();
  EXPECT_EQ(tx.frames_dropped, 0u);
  EXPECT_EQ(static_cast<uint64_t>(tx.frames_queued), port.frames().total());
  EXPECT_EQ(port.rx_counters().bad_frames(), 0u);
  EXPECT_EQ(port.rx_counters().seq_gaps, 0u);
  // ---- Memory -------------------------------------------------------------------
  expect_rss_flat(rss, opt.rss_bound_bytes);

  const double sim_s = last_s - src.t0_s();
  std::printf(
      "%s: ticks %" PRIu64 " (%.0f s simulated, %.1f%% of 204.8 Hz; watchdog %" PRIu64 ", single-IMU %" PRIu64
      ", no valid unit %" PRIu64 "; max gap %.2f ms, min %.2f ms; under 0.9 periods apart: %" PRIu64
      " with no unit running, %" PRIu64 " with one), wall %.2f s (setup %.2f s), x%.0f real time | valid angles: %" PRIu64
      " ticks, worst error %.2f deg at %s, over %.0f deg %" PRIu64 " (azimuth: %s; inclination: %s)"
      "; telemetry: %" PRIu64 " valid frames, worst %.2f deg, over %" PRIu64 ", over 5 sigma %" PRIu64 "/%" PRIu64
      " (azimuth/inclination), %" PRIu64 " frames with no valid unit | reads ok %" PRIu64 " diag %" PRIu64 " crc %" PRIu64 " bus %" PRIu64
      " spi %" PRIu64 " not running %" PRIu64 " frozen %" PRIu64
      " | counters A+B: crc %" PRIu64 ", bus %" PRIu64 ", diag %" PRIu64 ", spi %" PRIu64 ", drdy timeouts %" PRIu64
      ", stuck %" PRIu64 ", config mismatches %" PRIu64 ", PROD_ID %" PRIu64 ", self-test %" PRIu64 ", re-inits %" PRIu64
      ", failures %" PRIu64 ", recoveries %" PRIu64 " | events: failed %" PRIu64 ", recovered %" PRIu64 ", re-init %" PRIu64
      ", up %" PRIu64 ", single %" PRIu64 ", dual %" PRIu64 " | RSS %.1f MiB, growth after tick %" PRIu64 ": %+" PRId64
      " KiB (anonymous %+" PRId64 " KiB, last rise at tick %" PRId64 ", -1 none) | frames %" PRIu64
      ", dropped %u | problems %" PRIu64 "\n",
      opt.label, r.ticks, sim_s, 100.0 * static_cast<double>(r.ticks) / (sim_s * 204.8), watchdog_ticks, single_ticks,
      no_unit_ticks, static_cast<double>(max_gap_ns) * 1e-6, static_cast<double>(min_gap_ns) * 1e-6,
      short_ticks_no_unit, short_ticks_unit, wall_s, setup_s, sim_s / wall_s, valid_ticks, worst_deg,
      worst_where.c_str(), kValidErrorBoundDeg, tick_score.over(), tick_score.azimuth().text().c_str(),
      tick_score.inclination().text().c_str(), rules.valid_frames(), rules.worst_deg(), frame_score.over(),
      frame_score.azimuth().over_5_sigma, frame_score.inclination().over_5_sigma, rules.no_unit_frames(),
      result_count[static_cast<size_t>(adis16448::ReadResult::kOk)],
      result_count[static_cast<size_t>(adis16448::ReadResult::kDiagError)],
      result_count[static_cast<size_t>(adis16448::ReadResult::kCrcError)],
      result_count[static_cast<size_t>(adis16448::ReadResult::kBusError)],
      result_count[static_cast<size_t>(adis16448::ReadResult::kSpiFailure)],
      result_count[static_cast<size_t>(adis16448::ReadResult::kNotRunning)],
      result_count[static_cast<size_t>(adis16448::ReadResult::kFrozen)], both(r, &adis16448::Counters::crc_errors),
      both(r, &adis16448::Counters::bus_errors), both(r, &adis16448::Counters::diag_errors),
      both(r, &adis16448::Counters::spi_failures), both(r, &adis16448::Counters::drdy_timeouts),
      both(r, &adis16448::Counters::stuck_events), both(r, &adis16448::Counters::config_mismatches),
      both(r, &adis16448::Counters::prod_id_mismatches), both(r, &adis16448::Counters::self_test_failures),
      both(r, &adis16448::Counters::reinits), both(r, &adis16448::Counters::unit_failures),
      both(r, &adis16448::Counters::recoveries), rules.events(comms::EventKind::kUnitFailed),
      rules.events(comms::EventKind::kUnitRecovered), rules.events(comms::EventKind::kUnitReinit),
      rules.events(comms::EventKind::kUnitUp), rules.events(comms::EventKind::kSingleImu),
      rules.events(comms::EventKind::kDualImu), static_cast<double>(rss.end().total) / 1048576.0, rss.warm_ticks(),
      rss.growth() / 1024, rss.anon_growth() / 1024, rss.last_growth_tick(), port.frames().total(), tx.frames_dropped,
      problems.count());
}

}  // namespace soak
