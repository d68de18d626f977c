// Faults through the whole loop (simulated chips fed from a probe-sim case1
// run on held-out seed 9301, the driver, calibration, SLF and SL-KF, the
// surface link's telemetry): both units dead, one frozen, a CRC storm, a
// DIAG error, a lost data-ready line. An angle is reported valid only while
// a unit feeds it, a frozen unit leaves the fusion within a second and comes
// back only when its samples move, a failed unit comes back on its retry.
#include <gtest/gtest.h>

#include <cinttypes>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "comms/messages.hpp"
#include "firmware/surface_link.hpp"
#include "fw_host/run.hpp"
#include "fw_host/sim_board.hpp"
#include "hal/sim/lines.hpp"
#include "probe/csv.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace {

constexpr uint64_t kSeed = 9301;  // no tuning has seen it

struct Case {
  std::vector<probe::SampleRow> rows;
  std::vector<probe::TruthRow> truth;
};

const Case& case1() {
  static const Case c = [] {
    Case r;
    probe::sim::Simulator sim(probe::sim::load_scenario_file(probe::sim::find_scenario("case1")), kSeed);
    r.rows.resize(sim.tick_count());
    r.truth.resize(sim.tick_count());
    for (size_t k = 0; k < r.rows.size(); ++k) sim.step(r.rows[k], r.truth[k]);
    return r;
  }();
  return c;
}

struct TickView {
  double t_s = 0;
  bool valid[2] = {false, false};
  firmware::ReportedAttitude att;
  uint32_t telemetry_flags = 0;
  double azimuth_error_deg = 0;  ///< reported azimuth minus truth
  double inclination_error_deg = 0;
  double gyro_inclination_error_deg[2] = {0, 0};  ///< each unit's gyro integral minus truth
  double gyro_azimuth_error_deg[2] = {0, 0};      ///< each unit's gyro azimuth source minus truth
  bool gyro_valid[2] = {false, false};            ///< each unit's gyro azimuth source valid
  bool drdy_timeout = false;
  int fusion_steps = 0;
  bool b_stuck = false;
};

struct FaultRun {
  std::vector<TickView> ticks;
  fw_host::RunReport report;
};

using Hook = std::function<void(fw_host::SimBoard&, double t_s)>;

double cdiff(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d <= -180) d += 360;
  if (d > 180) d -= 360;
  return d;
}

// The loop on the simulated board with the simulated probe's calibration,
// as probe-fw --samples runs it; `hook` injects faults before each tick.
FaultRun run(const std::vector<probe::SampleRow>& rows, const Hook& hook) {
  const Case& c = case1();
  fw_host::SimBoard board(rows);
  firmware::LoopSettings settings;
  settings.fusion_start_ns = static_cast<int64_t>(std::llround((rows.front().t_s - 0.5 / 204.8) * 1e9));
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1), settings);
  std::vector<uint8_t> blob;
  std::string err;
  EXPECT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  hal::sim::SimNvStorage<4096> storage;
  storage.write(0, blob.data(), blob.size());
  loop.load_calibration(&storage);
  fw_host::RunOptions opt;
  opt.loop = settings;
  opt.first_t_s = rows.front().t_s;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  FaultRun r;
  size_t ti = 0;
  uint32_t index = 0;
  r.report = fw_host::run_loop(loop, board.clock(), opt, [&](const firmware::Tick& tick) {
    TickView v;
    v.t_s = static_cast<double>(tick.t_ns) * 1e-9;
    v.valid[0] = tick.valid[0];
    v.valid[1] = tick.valid[1];
    v.att = firmware::reported_attitude(tick);
    v.telemetry_flags = firmware::telemetry_from_tick(tick, index++, 0).flags;
    while (ti + 1 < c.truth.size() && c.truth[ti].t_s < v.t_s - 1e-4) ++ti;
    v.azimuth_error_deg = cdiff(v.att.azimuth_deg, c.truth[ti].azimuth_deg);
    v.inclination_error_deg = static_cast<double>(v.att.inclination_deg) - c.truth[ti].inclination_deg;
    for (int u = 0; u < 2; ++u) {
      v.gyro_inclination_error_deg[u] =
          static_cast<double>(tick.orientation.unit[u].gyro_inclination_deg) - c.truth[ti].inclination_deg;
    }
    for (int u = 0; u < 2; ++u) {
      const fusion::AzimuthSource g = u == 0 ? fusion::AzimuthSource::gyro_a : fusion::AzimuthSource::gyro_b;
      v.gyro_azimuth_error_deg[u] = cdiff(tick.orientation[g].azimuth_deg, c.truth[ti].azimuth_deg);
      v.gyro_valid[u] = tick.orientation[g].valid;
    }
    v.drdy_timeout = tick.drdy_timeout;
    v.fusion_steps = tick.fusion_steps;
    v.b_stuck = tick.result[1] == adis16448::ReadResult::kFrozen;
    r.ticks.push_back(v);
    hook(board, v.t_s);
  });
  return r;
}

double azimuth_rms(const FaultRun& r, double from_s, double to_s) {
  double s = 0;
  size_t n = 0;
  for (const TickView& v : r.ticks) {
    if (v.t_s < from_s || v.t_s > to_s || !v.att.valid) continue;
    s += v.azimuth_error_deg * v.azimuth_error_deg;
    ++n;
  }
  return n ? std::sqrt(s / static_cast<double>(n)) : std::nan("");
}

TEST(Faults, BothUnitsDeadMidRunNoAngleIsReportedValid) {
  // Both chips stop answering at 20 s and come back at 30 s.
  const FaultRun r = run(case1().rows, [](fw_host::SimBoard& board, double t) {
    const bool dead = t >= 20.0 && t < 30.0;
    board.chip(0)->faults().dead = dead;
    board.chip(1)->faults().dead = dead;
  });
  namespace h = comms::health;
  size_t dead_ticks = 0, valid_after = 0, after = 0;
  for (const TickView& v : r.ticks) {
    if (!v.valid[0] && !v.valid[1]) {
      ++dead_ticks;
      EXPECT_FALSE(v.att.valid) << v.t_s;
      EXPECT_EQ(v.telemetry_flags & (h::kAzimuthValid | h::kInclinationValid | h::kImuAValid | h::kImuBValid), 0u)
          << v.t_s;
    }
    if (v.t_s > 45.0) {
      ++after;
      valid_after += v.att.valid;
    }
  }
  // The loop ticks on its watchdog through the dead window.
  EXPECT_GT(dead_ticks, 1500u);
  // Back: the angles are valid again (the failed units are retried after
  // 5 s, then 10 s).
  EXPECT_GT(valid_after, after * 9 / 10);
  const double before_rms = azimuth_rms(r, 5.0, 20.0), after_rms = azimuth_rms(r, 45.0, 59.0);
  std::printf("[faults] both dead 20-30 s: SL-KF azimuth %.3f deg RMS 5-20 s, %.3f deg 45-59 s\n", before_rms, after_rms);
  EXPECT_LT(after_rms, 1.0);  // back on track, not coasting on what it carried through
  bool failed = false, recovered = false;
  for (const std::string& e : r.report.events) {
    failed |= e.find("FAILED") != std::string::npos;
    recovered |= e.find("recovered") != std::string::npos || e.find("RECOVERED") != std::string::npos;
  }
  EXPECT_TRUE(failed);
  EXPECT_TRUE(recovered);
}

TEST(Faults, AFrozenUnitLeavesTheFusionWithinASecond) {
  // Unit B's rows are empty from 10 s: its simulated chip keeps its last
  // values (registers frozen, data-ready still toggling).
  std::vector<probe::SampleRow> frozen = case1().rows, single = case1().rows;
  for (probe::SampleRow& row : frozen) {
    if (row.t_s >= 10.0) row.b.reset();
  }
  for (probe::SampleRow& row : single) row.b.reset();
  const FaultRun rf = run(frozen, [](fw_host::SimBoard&, double) {});
  const FaultRun rs = run(single, [](fw_host::SimBoard&, double) {});
  double b_out_at = -1;
  size_t b_fused_after = 0;
  for (const TickView& v : rf.ticks) {
    if (v.t_s >= 10.0 && !v.valid[1] && b_out_at < 0) b_out_at = v.t_s;
    if (v.t_s >= 11.0) b_fused_after += v.valid[1];
  }
  ASSERT_GT(b_out_at, 0.0);
  EXPECT_LT(b_out_at - 10.0, 1.0);
  EXPECT_EQ(b_fused_after, 0u);
  EXPECT_GE(rf.report.unit[1].counters.stuck_events, 1u);
  // What the fusion makes of the rest: as good as with B absent throughout.
  const double frozen_rms = azimuth_rms(rf, 12.0, 59.0), single_rms = azimuth_rms(rs, 12.0, 59.0);
  std::printf("[faults] frozen B: SL-KF azimuth %.3f deg RMS from 12 s; B absent throughout %.3f\n", frozen_rms,
              single_rms);
  EXPECT_LT(frozen_rms, 1.5 * single_rms);
}

double share_valid(const FaultRun& r, double from_s, double to_s) {
  size_t n = 0, v = 0;
  for (const TickView& t : r.ticks) {
    if (t.t_s < from_s || t.t_s > to_s) continue;
    ++n;
    v += t.att.valid;
  }
  return n ? static_cast<double>(v) / static_cast<double>(n) : 0.0;
}

size_t unit_valid_ticks(const FaultRun& r, int unit, double from_s, double to_s) {
  size_t v = 0;
  for (const TickView& t : r.ticks) v += t.t_s >= from_s && t.t_s <= to_s && t.valid[unit];
  return v;
}

TEST(Faults, ACrcStormOnOneUnitIsCountedAndTheOtherCarriesTheAngles) {
  // Every burst of unit A has a wrong CRC from 20 to 22 s: dropped and
  // counted, A re-initialised by its leaky failure counter and failed after
  // its attempts, B carries the angles; A's retry after the storm brings it
  // back.
  const FaultRun r = run(case1().rows, [](fw_host::SimBoard& board, double t) {
    board.chip(0)->faults().bad_crc_next_bursts = t >= 20.0 && t < 22.0 ? 1000u : 0u;
  });
  EXPECT_GE(r.report.unit[0].counters.crc_errors, 11u);
  EXPECT_GE(r.report.unit[0].counters.reinits, 1u);
  EXPECT_EQ(r.report.unit[0].counters.unit_failures, 1u);
  EXPECT_GE(r.report.unit[0].counters.recoveries, 1u);
  EXPECT_EQ(r.report.unit[0].state, adis16448::State::kRunning);
  EXPECT_EQ(unit_valid_ticks(r, 0, 20.1, 20.5), 0u);
  EXPECT_GT(unit_valid_ticks(r, 0, 50.0, 59.0), 1500u);  // back
  EXPECT_GT(share_valid(r, 20.0, 59.0), 0.99);
  const double rms = azimuth_rms(r, 20.0, 59.0);
  std::printf("[faults] CRC storm on A at 20 s: SL-KF azimuth %.3f deg RMS 20-59 s\n", rms);
  EXPECT_LT(rms, 1.0);
}

TEST(Faults, ADiagErrorKeepsTheSampleAndCountsIt) {
  // DIAG_STAT reports an overrange on B for 5 s: the samples are kept (the
  // data passed their CRC) and every one counted.
  const FaultRun base = run(case1().rows, [](fw_host::SimBoard&, double) {});
  const FaultRun r = run(case1().rows, [](fw_host::SimBoard& board, double t) {
    board.chip(1)->faults().force_diag = t >= 20.0 && t < 25.0 ? adis16448::diag::kOverrange : 0;
  });
  EXPECT_GT(r.report.unit[1].counters.diag_errors, 1000u);
  EXPECT_EQ(unit_valid_ticks(r, 1, 20.1, 24.9), unit_valid_ticks(base, 1, 20.1, 24.9));
  EXPECT_NEAR(azimuth_rms(r, 20.0, 59.0), azimuth_rms(base, 20.0, 59.0), 0.01);
}

TEST(Faults, ALostDataReadyLineOnOneUnit) {
  // A's data-ready line stops from 20 to 30 s while its chip keeps sampling:
  // B's edges pace the loop (one watchdog miss when A's first edge fails)
  // and A's bursts, read on them, are fresh data and stay in the fusion.
  const FaultRun r = run(case1().rows, [](fw_host::SimBoard& board, double t) {
    board.chip(0)->faults().no_data_ready = t >= 20.0 && t < 30.0;
  });
  EXPECT_GE(r.ticks.size(), case1().rows.size() - 2);
  EXPECT_GE(r.report.unit[0].counters.drdy_timeouts, 1u);
  EXPECT_EQ(r.report.unit[0].counters.reinits, 0u);
  EXPECT_GT(unit_valid_ticks(r, 0, 21.0, 29.0), 1600u);
  EXPECT_GT(share_valid(r, 20.0, 59.0), 0.99);
  EXPECT_LT(azimuth_rms(r, 20.0, 59.0), 1.0);
}

double worst_valid_error(const FaultRun& r, double from_s, double to_s) {
  double w = 0;
  for (const TickView& v : r.ticks) {
    if (v.t_s < from_s || v.t_s > to_s || !v.att.valid) continue;
    w = std::fmax(w, std::fmax(std::fabs(v.azimuth_error_deg), std::fabs(v.inclination_error_deg)));
  }
  return w;
}

TEST(Faults, AWatchdogPacedUnitIntegratesTheTimeThatPassed) {
  // B is dead from 10 to 40 s and A's data-ready line lost from 11 to 30 s,
  // while the rig turns from vertical to 90/90: nothing paces the loop but
  // A's watchdog, ~2.05 periods, so each read of A stands for two or three
  // of its samples. Run as one step each, A's gyro integral turns at half
  // the rate and the SL-KF, which then has nothing else, lags the turn.
  const FaultRun r = run(case1().rows, [](fw_host::SimBoard& board, double t) {
    board.chip(1)->faults().dead = t >= 10.0 && t < 40.0;
    board.chip(0)->faults().no_data_ready = t >= 11.0 && t < 30.0;
  });
  uint64_t watchdog_ticks = 0, steps = 0;
  double worst_gyro_a = 0, first_s = -1, last_s = 0;
  for (const TickView& v : r.ticks) {
    if (v.t_s < 11.5 || v.t_s > 29.5) continue;
    watchdog_ticks += v.drdy_timeout;
    steps += static_cast<uint64_t>(v.fusion_steps);
    if (first_s < 0) first_s = v.t_s;
    last_s = v.t_s;
    EXPECT_TRUE(v.fusion_steps == 2 || v.fusion_steps == 3) << "t=" << v.t_s << " steps " << v.fusion_steps;
    if (v.valid[0]) worst_gyro_a = std::fmax(worst_gyro_a, std::fabs(v.gyro_azimuth_error_deg[0]));
  }
  const double periods = (last_s - first_s) * 204.8;
  const double worst = worst_valid_error(r, 11.0, 40.0);
  std::printf("[faults] A paced by its watchdog 11-30 s, B dead: %" PRIu64 " watchdog ticks, %" PRIu64
              " fusion steps for %.1f periods; A's gyro azimuth worst %.2f deg off, worst valid angle %.2f deg\n",
              watchdog_ticks, steps, periods, worst_gyro_a, worst);
  EXPECT_GT(watchdog_ticks, 1700u);
  // One step per period that passed (one step a tick: 1794 for 3686).
  EXPECT_NEAR(static_cast<double>(steps), periods, 3.0);
  EXPECT_LT(worst_gyro_a, 3.0);  // one step a tick: 51.7 deg
  EXPECT_LT(worst, 5.0);         // one step a tick: 51.7 deg
}

TEST(Faults, WithNoUnitRunningTheLoopTicksAtItsOwnRate) {
  // B is dead from 20 to 30 s; A drops out at 20 s and then answers with a
  // wrong PROD_ID at every re-init until 30 s. No unit runs, and the loop
  // paces on A's line, which a chip reset by its bring-up drives at its
  // default 819.2 Hz (SMPL_PRD 0x0001): ticks four times the loop's rate,
  // each a fusion step, telemetry and link work.
  const FaultRun r = run(case1().rows, [](fw_host::SimBoard& board, double t) {
    board.chip(1)->faults().dead = t >= 20.0 && t < 30.0;
    board.chip(0)->faults().dead = t >= 20.0 && t < 20.5;
    board.chip(0)->faults().prod_id = t >= 20.5 && t < 30.0 ? 0x1234 : adis16448::kProdId;
  });
  size_t ticks = 0, short_ticks = 0;
  double last_s = -1;
  for (const TickView& v : r.ticks) {
    if (v.t_s < 21.0 || v.t_s > 29.0) continue;
    EXPECT_FALSE(v.valid[0] || v.valid[1]) << "t=" << v.t_s;
    ++ticks;
    if (last_s >= 0 && v.t_s - last_s < 0.9 / 204.8) ++short_ticks;
    last_s = v.t_s;
  }
  std::printf("[faults] no unit running 21-29 s: %zu ticks (%.1f Hz), %zu under 0.9 periods apart; PROD_ID "
              "mismatches on A %u\n", ticks, static_cast<double>(ticks) / 8.0, short_ticks,
              r.report.unit[0].counters.prod_id_mismatches);
  EXPECT_GE(r.report.unit[0].counters.prod_id_mismatches, 1u);
  EXPECT_EQ(short_ticks, 0u);
  EXPECT_LE(static_cast<double>(ticks), 8.0 * 204.8 + 1.0);
}

TEST(Faults, AUnitBackFromAnOutageInMotionRejoinsAtItsTrueAttitude) {
  // B stops answering from 12 to 20 s, while the rig turns from vertical to
  // 90/90: its gyro integral holds its attitude through the gap, so without
  // re-anchoring it comes back ~90 deg off in inclination and its gyro
  // sources pull the SLF and the SL-KF off while flagged valid.
  const FaultRun r = run(case1().rows, [](fw_host::SimBoard& board, double t) {
    board.chip(1)->faults().dead = t >= 12.0 && t < 20.0;
  });
  ASSERT_GE(r.report.unit[1].counters.recoveries, 1u);
  // Its gyro source is not valid until the accelerometer has settled
  // (accel_settle_s) and re-anchored it; valid, it is on track.
  double b_back_at = -1, b_gyro_at = -1, worst_b_gyro = 0;
  for (const TickView& v : r.ticks) {
    if (v.t_s < 20.0 || !v.valid[1]) continue;
    if (b_back_at < 0) b_back_at = v.t_s;
    if (!v.gyro_valid[1]) continue;
    if (b_gyro_at < 0) b_gyro_at = v.t_s;
    worst_b_gyro = std::fmax(worst_b_gyro, std::fabs(v.gyro_inclination_error_deg[1]));
  }
  ASSERT_GT(b_back_at, 0.0) << "B never came back";
  ASSERT_GT(b_gyro_at, 0.0) << "B's gyro source never came back";
  const double worst = worst_valid_error(r, 0.0, 59.0);
  std::printf("[faults] B dead 12-20 s in motion, back at %.2f s, its gyro source at %.2f s: B's gyro inclination "
              "worst %.2f deg off after; worst valid angle %.2f deg\n", b_back_at, b_gyro_at, worst_b_gyro, worst);
  EXPECT_LT(b_gyro_at - b_back_at, 1.0);
  EXPECT_LT(worst_b_gyro, 2.0);  // held through the gap: 88 deg
  EXPECT_LT(worst, 5.0);         // held through the gap: 19 deg
}

TEST(Faults, TheGyroIntegralIsLevelledAtEveryRest) {
  // case1's hammer hits fake turns into the gyro integrals (a MEMS gyro
  // steps its angle at a hit); each rest the accelerometer gives the tilt
  // back, so a probe that runs for hours does not carry the hits' tilt in its
  // gyro sources. The pass ends at rest (48 s on): there the integral's
  // inclination is the truth's.
  const FaultRun r = run(case1().rows, [](fw_host::SimBoard&, double) {});
  double worst[2] = {0, 0};
  for (const TickView& v : r.ticks) {
    if (v.t_s < 56.0) continue;
    for (int u = 0; u < 2; ++u) worst[u] = std::fmax(worst[u], std::fabs(v.gyro_inclination_error_deg[u]));
  }
  std::printf("[faults] gyro inclination at the last rest: A %.3f deg, B %.3f deg off\n", worst[0], worst[1]);
  EXPECT_LT(worst[0], 0.1);  // measured without levelling: A 0.133, B 0.299 deg
  EXPECT_LT(worst[1], 0.1);
}

TEST(Faults, SettingsOutOfRangeAreReportedNotSilentlyReplaced) {
  // A filter's init() replaces an out-of-range setting by its default; the
  // loop keeps which did, and the run's report names them.
  const std::vector<probe::SampleRow> rows(case1().rows.begin(), case1().rows.begin() + 400);
  {
    fw_host::SimBoard board(rows);
    firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1));
    EXPECT_EQ(loop.settings_adjusted(), 0u);
  }
  firmware::LoopSettings bad;
  bad.ahrs.acc_tau_s = -1.0f;
  bad.slkf.min_r_deg2 = -1.0f;
  fw_host::SimBoard board(rows);
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1), bad);
  EXPECT_EQ(loop.settings_adjusted(), firmware::kAdjustedAhrs | firmware::kAdjustedSlkf);
  fw_host::RunOptions opt;
  opt.first_t_s = rows.front().t_s;
  opt.stop_after_t_s = rows.back().t_s + 1.0;
  const fw_host::RunReport report = fw_host::run_loop(loop, board.clock(), opt, [](const firmware::Tick&) {});
  EXPECT_EQ(report.settings_adjusted, loop.settings_adjusted());
  char text[4096] = {};
  std::FILE* f = fmemopen(text, sizeof text - 1, "w");
  ASSERT_NE(f, nullptr);
  fw_host::print_report(f, report);
  std::fclose(f);
  EXPECT_NE(std::string(text).find("settings: out-of-range values replaced by the defaults in slkf, ahrs"),
            std::string::npos)
      << text;
}

}  // namespace
