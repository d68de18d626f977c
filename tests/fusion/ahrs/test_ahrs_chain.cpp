// The tool attitude through the whole chain (simulated chips fed from the
// samples, the driver, calibration, the loop on the tool mounting), scored
// with the DESIGN.md §6 tool-file mask (valid, t >= 3 s, inclination in
// [10, 170] deg), against the golden figures in tests/golden/ahrs/chain.json.
// A figure that leaves its golden value by more than the file's margin
// fails; PROBE_UPDATE_GOLDEN=1 (scripts/update-golden.sh) rewrites the file.
//
// Data: the four BROAD trials (real IMU, optical truth; tests/data/broad,
// seen while the filter was written), and probe-sim's tool scenarios on
// seeds 7001-7005, which no tuning has seen (held out).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "firmware/surface_link.hpp"
#include "fw_host/run.hpp"
#include "probe/csv.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace {

struct Figures {
  double azimuth = 0, toolface = 0, inclination = 0;
  double unit_azimuth[2] = {0, 0};  ///< each unit's own full attitude
  size_t scored = 0;
  /// Hits the units reported (the start of each kAhrsHit window, either
  /// unit), and telemetry frames flagged kShock.
  std::vector<double> hit_times_s;
  size_t shock_frames = 0;
  size_t rate_shared_ticks[2] = {0, 0};  ///< ticks a unit integrated the other's rate (kAhrsRateShared)
  std::vector<double> rate_shared_s;  ///< the times of those ticks, either unit
  std::vector<double> toolface_withheld_s;  ///< scored ticks whose toolface was not valid
};

double cdiff(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d <= -180) d += 360;
  if (d > 180) d -= 360;
  return d;
}

// `calibration`: the simulated probe's blob for probe-sim's units (their
// hard and soft iron), null (identity) for the BROAD files, as probe-eval does.
Figures score(const std::vector<probe::SampleRow>& rows, const std::vector<probe::TruthRow>& truth,
              const std::vector<uint8_t>* calibration, bool share_rate = true,
              const fusion::Geometry& geometry = {}) {
  firmware::LoopSettings loop;
  loop.mounting = fusion::Mounting::kTool;
  loop.orientation.geometry = geometry;
  loop.ahrs_share_rate = share_rate;
  fw_host::RunReport report;
  std::string err;
  double sa = 0, st = 0, si = 0, su[2] = {0, 0};
  size_t n = 0, nt = 0;
  const double t0 = rows.front().t_s;
  size_t ti = 0;
  Figures f;
  bool in_hit = false;
  const bool ok = fw_host::run_sim(
      rows, "", "", [&](const firmware::Tick& tick) {
        const double t = static_cast<double>(tick.t_ns) * 1e-9;
        const bool hit = ((tick.valid[0] ? tick.unit_attitude_flags[0] : 0u) |
                          (tick.valid[1] ? tick.unit_attitude_flags[1] : 0u)) & fusion::kAhrsHit;
        if (hit && !in_hit) f.hit_times_s.push_back(t);
        in_hit = hit;
        for (int u = 0; u < 2; ++u) {
          if (tick.valid[u] && (tick.unit_attitude_flags[u] & fusion::kAhrsRateShared)) {
            ++f.rate_shared_ticks[u];
            f.rate_shared_s.push_back(t);
          }
        }
        if (firmware::telemetry_from_tick(tick, 0, 0).flags & comms::health::kShock) ++f.shock_frames;
        while (ti + 1 < truth.size() && truth[ti].t_s < t - 1e-4) ++ti;
        const probe::TruthRow& tr = truth[ti];
        if (std::fabs(tr.t_s - t) > 1e-4 || !tr.valid || t - t0 < 3.0) return;
        if (tr.inclination_deg < 10.0 || tr.inclination_deg > 170.0) return;
        const fusion::ToolAngles& a = tick.tool_attitude;
        ASSERT_TRUE(a.azimuth_valid && a.inclination_valid) << t;
        // The toolface is withheld only while a clipped gyro coasts through
        // a hit (fusion::kAhrsCoasting); it is scored where it is given.
        if (!a.toolface_valid) {
          f.toolface_withheld_s.push_back(t);
        } else {
          const double et = cdiff(a.toolface_deg, tr.toolface_deg);
          st += et * et;
          ++nt;
        }
        const double ea = cdiff(a.azimuth_deg, tr.azimuth_deg);
        const double ei = static_cast<double>(a.inclination_deg) - tr.inclination_deg;
        sa += ea * ea;
        for (int u = 0; u < 2; ++u) {
          const double eu = cdiff(tick.unit_attitude[u].azimuth_deg, tr.azimuth_deg);
          su[u] += eu * eu;
        }
        si += ei * ei;
        ++n;
      },
      report, err, loop, calibration);
  EXPECT_TRUE(ok) << err;
  f.scored = n;
  if (n > 0) {
    const double nd = static_cast<double>(n);
    f.azimuth = std::sqrt(sa / nd);
    f.toolface = nt > 0 ? std::sqrt(st / static_cast<double>(nt)) : 0.0;
    f.inclination = std::sqrt(si / nd);
    for (int u = 0; u < 2; ++u) f.unit_azimuth[u] = std::sqrt(su[u] / nd);
  }
  return f;
}

Figures broad(const std::string& name) {
  std::vector<probe::SampleRow> rows;
  std::vector<probe::TruthRow> truth;
  probe::CsvError err;
  const std::string dir = std::string(PROBE_REPO_DIR) + "/tests/data/broad/";
  EXPECT_TRUE(probe::read_sample_csv(dir + name + ".samples.csv.gz", rows, err)) << err.message;
  EXPECT_TRUE(probe::read_truth_csv(dir + name + ".truth.csv.gz", truth, err)) << err.message;
  if (rows.empty() || truth.empty()) return {};
  return score(rows, truth, nullptr);
}

// The hits a scenario scheduled (its shocks' times).
std::vector<double> scheduled_hits(const std::string& name) {
  std::vector<double> t;
  for (const auto& h : probe::sim::load_scenario_file(probe::sim::find_scenario(name)).shocks) t.push_back(h.t_s);
  return t;
}

// Every reported hit lies within 0.3 s after a scheduled one, and every
// scheduled one is reported; the telemetry flags shock on the hit ticks.
void expect_hits_at(const Figures& f, const std::vector<double>& scheduled, const std::string& run) {
  for (double t : f.hit_times_s) {
    bool near = false;
    for (double h : scheduled) near = near || (t >= h - 0.01 && t <= h + 0.3);
    EXPECT_TRUE(near) << run << ": a hit reported at " << t << " s, none scheduled then";
  }
  for (double h : scheduled) {
    bool seen = false;
    for (double t : f.hit_times_s) seen = seen || (t >= h - 0.01 && t <= h + 0.3);
    EXPECT_TRUE(seen) << run << ": the hit at " << h << " s was not reported";
  }
  EXPECT_EQ(f.shock_frames > 0, !scheduled.empty()) << run;
}

// A scenario run through the chain, with the simulated probe's calibration
// (it fits the units' iron; ideal sensors have none) and `geometry` as the
// loop's.
Figures run_scenario(const probe::sim::Scenario& sc, uint64_t seed, bool share_rate,
                     const probe::sim::SimOptions& options, const fusion::Geometry& geometry) {
  probe::sim::Simulator sim(sc, seed, options);
  std::vector<probe::SampleRow> rows(sim.tick_count());
  std::vector<probe::TruthRow> truth(sim.tick_count());
  for (size_t k = 0; k < rows.size(); ++k) sim.step(rows[k], truth[k]);
  std::vector<uint8_t> blob;
  std::string err;
  EXPECT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  return score(rows, truth, options.sensor_errors ? &blob : nullptr, share_rate, geometry);
}

Figures scenario(const std::string& name, uint64_t seed, bool share_rate = true,
                 const probe::sim::SimOptions& options = {}) {
  return run_scenario(probe::sim::load_scenario_file(probe::sim::find_scenario(name)), seed, share_rate, options, {});
}

// The golden file: {"margin_frac": m, "margin_deg": d, "runs": {name: {...}}}.
class Golden {
 public:
  Golden() {
    std::ifstream in(path());
    if (in) in >> j_;
    update_ = std::getenv("PROBE_UPDATE_GOLDEN") != nullptr;
  }
  ~Golden() {
    if (!update_) return;
    if (!j_.contains("margin_frac")) j_["margin_frac"] = 0.05;
    if (!j_.contains("margin_deg")) j_["margin_deg"] = 0.02;
    std::ofstream(path()) << j_.dump(2) << "\n";
  }
  void check(const std::string& run, const Figures& f) {
    ASSERT_GT(f.scored, 1000u) << run;
    if (std::getenv("PROBE_PRINT") != nullptr) {
      std::printf("%-24s azimuth %.3f (A %.3f, B %.3f) toolface %.3f inclination %.3f\n", run.c_str(), f.azimuth,
                  f.unit_azimuth[0], f.unit_azimuth[1], f.toolface, f.inclination);
    }
    if (update_) {
      j_["runs"][run] = {{"azimuth_rms_deg", round4(f.azimuth)},
                         {"toolface_rms_deg", round4(f.toolface)},
                         {"inclination_rms_deg", round4(f.inclination)},
                         {"scored_ticks", f.scored}};
      return;
    }
    ASSERT_TRUE(j_.contains("runs") && j_["runs"].contains(run)) << run << " has no golden figures: " << path();
    const auto& g = j_["runs"][run];
    const double frac = j_.value("margin_frac", 0.05), abs = j_.value("margin_deg", 0.02);
    for (const auto& [key, got] : {std::pair<const char*, double>{"azimuth_rms_deg", f.azimuth},
                                   {"toolface_rms_deg", f.toolface},
                                   {"inclination_rms_deg", f.inclination}}) {
      const double want = g.at(key).get<double>();
      EXPECT_NEAR(got, want, frac * want + abs) << run << " " << key;
    }
    EXPECT_EQ(f.scored, g.at("scored_ticks").get<size_t>()) << run;
  }
  static Golden& instance() {
    static Golden g;
    return g;
  }

 private:
  static std::string path() { return std::string(PROBE_REPO_DIR) + "/tests/golden/ahrs/chain.json"; }
  static double round4(double v) { return std::round(v * 1e4) / 1e4; }
  nlohmann::json j_;
  bool update_ = false;
};

// Hand-held motion is not a hit: slow rotations, the fast-translation trial
// (9.6 g), moving past a magnet. The tapping trial's taps are.
TEST(ToolChainBroad, Broad02SlowRotation) {
  const Figures f = broad("broad02");
  Golden::instance().check("broad02", f);
  EXPECT_TRUE(f.hit_times_s.empty());
}
TEST(ToolChainBroad, Broad16FastTranslation) {
  const Figures f = broad("broad16");
  Golden::instance().check("broad16", f);
  EXPECT_TRUE(f.hit_times_s.empty()) << f.hit_times_s.size() << " hits, the first at " << f.hit_times_s.front();
  EXPECT_EQ(f.shock_frames, 0u);
}
TEST(ToolChainBroad, Broad24Tapping) {
  const Figures f = broad("broad24");
  Golden::instance().check("broad24", f);
  EXPECT_GE(f.hit_times_s.size(), 15u);
}
TEST(ToolChainBroad, Broad29Magnet) {
  const Figures f = broad("broad29");
  Golden::instance().check("broad29", f);
  EXPECT_TRUE(f.hit_times_s.empty());
}

TEST(ToolChainHeldOut, DrillingSeeds7001To7005) {
  for (uint64_t seed = 7001; seed <= 7005; ++seed) {
    const Figures f = scenario("drilling", seed);
    Golden::instance().check("drilling_" + std::to_string(seed), f);
    // The bit hits, and nothing in 60-160 rpm of stick-slip rotation with
    // lateral vibration, are hits.
    expect_hits_at(f, scheduled_hits("drilling"), "drilling_" + std::to_string(seed));
    // A drilling run's toolface goal: 1 deg RMS.
    EXPECT_LT(f.toolface, 1.0) << seed;
  }
}

// The pure physics of drilling (probe-sim --noiseless: ideal sensors, no
// hits): what is left is the filter's own error, on held-out seeds
// 7001-7005 and on 8001, whose stick-slip start creeps under the rest test's
// rate for half a second: taken for a wrong bias, that creep left its
// toolface 1.7 deg and its azimuth 1.3 deg RMS off. Measured 0.01-0.03 deg.
TEST(ToolChainHeldOut, DrillingPhysicsAloneIsNearlyExact) {
  for (uint64_t seed : {7001u, 7002u, 7003u, 7004u, 7005u, 8001u}) {
    const Figures f = scenario("drilling", seed, true, probe::sim::SimOptions::noiseless());
    if (std::getenv("PROBE_PRINT") != nullptr)
      std::printf("drilling noiseless %llu: azimuth %.3f toolface %.3f inclination %.3f\n",
                  static_cast<unsigned long long>(seed), f.azimuth, f.toolface, f.inclination);
    EXPECT_GT(f.scored, 1000u) << seed;
    EXPECT_LT(f.azimuth, 0.1) << seed;
    EXPECT_LT(f.toolface, 0.1) << seed;
    EXPECT_LT(f.inclination, 0.05) << seed;
  }
}

// The scenario with IMU A `offset_m` off the tool axis along y_s and IMU B
// along z_s; `modelled`: the loop's geometry says so (geometry.offset_*).
Figures scenario_off_axis(const std::string& name, uint64_t seed, double offset_m, bool modelled) {
  auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario(name));
  sc.tool.lever_a_m.y = offset_m;
  sc.tool.lever_b_m.z = offset_m;
  fusion::Geometry g;
  if (modelled) {
    g.offset_a_y_m = static_cast<float>(offset_m);
    g.offset_b_z_m = static_cast<float>(offset_m);
  }
  return run_scenario(sc, seed, true, {}, g);
}

// A tool whose IMUs sit 3 cm off its axis (A along y_s, B along z_s), with
// the geometry saying so (geometry.offset_*): the lever arm's acceleration
// (0.93 g centripetal at 1000 deg/s) is taken off before the tilt, the hit
// and rest tests and the TRIAD. Held-out seeds: on drilling, freehand and
// sweeps the figures stay within 10 % + 0.02 deg of the same seed on the
// axis (unmodelled, drilling 7001's inclination is 0.158 against 0.134 deg);
// the saturation run's 1320 deg/s spin, where a clipped gyro's rate leaves
// 0.7 g of centripetal unexplained so the attitude coasts instead of taking
// TRIADs, is 18.3 deg azimuth and 30 deg toolface RMS unmodelled, 2.9 and
// 0.39 deg modelled (0.65, 0.59 on the axis).
TEST(ToolChainHeldOut, ImusOffTheToolAxis) {
  constexpr double kOffsetM = 0.03;
  auto near_axis = [](const Figures& m, const Figures& axis, const std::string& run) {
    EXPECT_NEAR(m.azimuth, axis.azimuth, 0.1 * axis.azimuth + 0.02) << run;
    EXPECT_NEAR(m.toolface, axis.toolface, 0.1 * axis.toolface + 0.02) << run;
    EXPECT_NEAR(m.inclination, axis.inclination, 0.1 * axis.inclination + 0.02) << run;
  };
  for (const char* name : {"drilling", "freehand", "sweep"}) {
    for (uint64_t seed : {7001u, 7002u, 7003u}) {
      const std::string run = std::string(name) + "_" + std::to_string(seed);
      const Figures axis = scenario(name, seed);
      const Figures m = scenario_off_axis(name, seed, kOffsetM, true);
      if (std::getenv("PROBE_PRINT") != nullptr)
        std::printf("%-16s 3 cm off the axis: azimuth %.3f toolface %.3f inclination %.3f (on it %.3f %.3f %.3f)\n",
                    run.c_str(), m.azimuth, m.toolface, m.inclination, axis.azimuth, axis.toolface, axis.inclination);
      near_axis(m, axis, run);
    }
  }
  const Figures u = scenario_off_axis("drilling", 7001, kOffsetM, false);
  const Figures m = scenario_off_axis("drilling", 7001, kOffsetM, true);
  EXPECT_LT(m.inclination, 0.9 * u.inclination);
  const Figures su = scenario_off_axis("saturation", 7001, kOffsetM, false);
  const Figures sm = scenario_off_axis("saturation", 7001, kOffsetM, true);
  if (std::getenv("PROBE_PRINT") != nullptr)
    std::printf("3 cm off the axis, unmodelled / modelled: drilling_7001 inclination %.3f / %.3f; saturation_7001 "
                "azimuth %.3f / %.3f toolface %.3f / %.3f inclination %.3f / %.3f\n",
                u.inclination, m.inclination, su.azimuth, sm.azimuth, su.toolface, sm.toolface, su.inclination,
                sm.inclination);
  EXPECT_LT(sm.azimuth, 0.25 * su.azimuth);
  EXPECT_LT(sm.toolface, 1.0);
  EXPECT_LT(sm.inclination, 0.5);
}

// The bit is 0.6 m below B and 1.2 m below A: its hits ring B about eight
// times as hard, and B's gyro takes the larger false turn. Integrating A's
// rate through B's hits (loop.share_rate) keeps B's attitude with A's: on
// held-out seed 7006 B's azimuth RMS falls by more than 20 % (measured
// 0.439 -> 0.293 deg), the tool's by more than 15 % (0.326 -> 0.258), and
// only B borrows, only within 0.3 s after a scheduled hit.
TEST(ToolChainHeldOut, TheHarderHitUnitIntegratesTheOthersRate) {
  const Figures off = scenario("drilling", 7006, false);
  const Figures on = scenario("drilling", 7006, true);
  EXPECT_EQ(off.rate_shared_ticks[0] + off.rate_shared_ticks[1], 0u);
  EXPECT_EQ(on.rate_shared_ticks[0], 0u);
  EXPECT_GT(on.rate_shared_ticks[1], 25u);
  const std::vector<double> hits = scheduled_hits("drilling");
  for (double t : on.rate_shared_s) {
    EXPECT_TRUE(std::any_of(hits.begin(), hits.end(), [t](double h) { return t >= h && t <= h + 0.3; }))
        << "B took A's rate at " << t << " s, no hit then";
  }
  EXPECT_LT(on.unit_azimuth[1], 0.8 * off.unit_azimuth[1]);
  EXPECT_LT(on.azimuth, 0.85 * off.azimuth);
  EXPECT_NEAR(on.unit_azimuth[0], off.unit_azimuth[0], 1e-9);  // A never borrows: its own run is unchanged
  std::printf("share off: tool %.3f A %.3f B %.3f; on: tool %.3f A %.3f B %.3f (B borrowed %zu ticks)\n", off.azimuth,
              off.unit_azimuth[0], off.unit_azimuth[1], on.azimuth, on.unit_azimuth[0], on.unit_azimuth[1],
              on.rate_shared_ticks[1]);
}

TEST(ToolChainHeldOut, SweepSeeds7001To7005) {
  for (uint64_t seed = 7001; seed <= 7005; ++seed) {
    const Figures f = scenario("sweep", seed);
    Golden::instance().check("sweep_" + std::to_string(seed), f);
    expect_hits_at(f, {}, "sweep_" + std::to_string(seed));  // 300-700 deg/s sweeps: no hit
  }
}

// One magnetometer disturbed (a magnet passing B, a collar's axial field on
// B during a temperature ramp): the tool is no worse than the better unit
// by more than 10 %, as its fusion has to know which unit to believe.
TEST(ToolChainHeldOut, OneDisturbedMagnetometerDoesNotPullTheTool) {
  for (const char* name : {"rotation_magnet", "axial_interference"}) {
    const Figures f = scenario(name, 7001);
    Golden::instance().check(std::string(name) + "_7001", f);
    EXPECT_LE(f.azimuth, 1.1 * std::min(f.unit_azimuth[0], f.unit_azimuth[1])) << name;
  }
}

TEST(ToolChainHeldOut, FreehandAndSaturation) {
  const Figures free = scenario("freehand", 7001);
  Golden::instance().check("freehand_7001", free);
  expect_hits_at(free, scheduled_hits("freehand"), "freehand_7001");
  EXPECT_TRUE(free.toolface_withheld_s.empty());
  // Spun past the gyro's range with a hit at 16 s: the attitude coasts on
  // the clipped rates through the hit and its ring (no TRIAD on that
  // specific force), the toolface withheld for at most 0.5 s there, the
  // tool axis kept (azimuth 3.16 deg RMS, max 50 deg, with a TRIAD on
  // every clipped tick).
  const Figures sat = scenario("saturation", 7001);
  Golden::instance().check("saturation_7001", sat);
  ASSERT_FALSE(sat.toolface_withheld_s.empty());
  EXPECT_GE(sat.toolface_withheld_s.front(), 16.0);
  EXPECT_LE(sat.toolface_withheld_s.back(), 16.5);
  EXPECT_LE(sat.toolface_withheld_s.size(), 103u);  // 0.5 s
  // Held out (seeds no tuning saw; measured 0.63, 0.68, 0.84 deg azimuth,
  // 0.62-0.66 toolface; a TRIAD on every clipped tick gave 2.8 and 3.5 deg
  // azimuth on 7011 and 7012).
  for (uint64_t seed : {7011u, 7012u, 7013u}) {
    const Figures h = scenario("saturation", seed);
    EXPECT_LT(h.azimuth, 1.1) << seed;
    EXPECT_LT(h.toolface, 0.9) << seed;
    EXPECT_LT(h.inclination, 0.6) << seed;
  }
}

}  // namespace
