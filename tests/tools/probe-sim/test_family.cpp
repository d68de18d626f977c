// The scenario families (probe_sim/family.hpp): each family's draws are
// deterministic, stay in the ranges tools/probe-sim/README.md gives, are
// scenarios the simulator accepts, and keep their promises (rest first,
// |omega| inside the gyro's range, the disturbance kinds all drawn, the
// magnets where the IMUs pass them). 120 seeds per family, training and
// held-out seeds; nothing is simulated past a few ticks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include "probe_sim/family.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace probe::sim {
namespace {

constexpr int kSeedsPerHalf = 60;  // seeds 1..60 and kHeldOutSeedBase + 1..60

std::vector<uint64_t> seeds() {
  std::vector<uint64_t> s;
  for (int k = 1; k <= kSeedsPerHalf; ++k) {
    s.push_back(static_cast<uint64_t>(k));
    s.push_back(kHeldOutSeedBase + static_cast<uint64_t>(k));
  }
  return s;
}

double tool_rate_peak_dps(const Scenario& sc, double t0, double t1, double step_s) {
  Simulator sim(sc, 1, SimOptions::noiseless());
  double peak = 0.0;
  for (double t = t0; t <= t1; t += step_s) peak = std::max(peak, norm(sim.trajectory().eval(t).omega_s_radps));
  return peak * kDegPerRad;
}

TEST(Family, ListHasTrainingAndHeldOutFamilies) {
  const auto& fams = scenario_families();
  std::set<std::string> names;
  int training = 0, held_out = 0, rig = 0;
  for (const FamilyInfo& f : fams) {
    EXPECT_TRUE(names.insert(f.name).second) << f.name << " twice";
    EXPECT_EQ(find_family(f.name), &f);
    (f.split == FamilySplit::kTraining ? training : held_out)++;
    rig += f.kind == ScenarioKind::kRig;
  }
  EXPECT_GE(training, 3);
  EXPECT_GE(held_out, 3);
  EXPECT_GE(rig, 2);
  // Training families come first (the README's order).
  for (size_t k = 1; k < fams.size(); ++k) {
    EXPECT_FALSE(fams[k - 1].split == FamilySplit::kHeldOut && fams[k].split == FamilySplit::kTraining);
  }
  EXPECT_EQ(find_family("tool_nosuch"), nullptr);
}

TEST(Family, AnUnknownNameIsOneErrorListingTheFamilies) {
  try {
    draw_family("tool_nosuch", 1);
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("unknown family 'tool_nosuch'"), std::string::npos) << what;
    EXPECT_NE(what.find("tool_thermal"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

// One seed gives one scenario, written the same every time; another seed
// another one; and the draw reads back from its own file unchanged (the
// params file reproduces it).
TEST(Family, DrawsAreDeterministicAndRoundTrip) {
  for (const FamilyInfo& f : scenario_families()) {
    std::set<std::string> texts;
    for (uint64_t seed : seeds()) {
      const Scenario a = draw_family(f.name, seed), b = draw_family(f.name, seed);
      const std::string ta = scenario_to_toml(a, seed);
      ASSERT_EQ(ta, scenario_to_toml(b, seed)) << f.name << " seed " << seed;
      EXPECT_EQ(scenario_to_toml(parse_scenario(ta, a.source), seed), ta) << f.name << " seed " << seed;
      EXPECT_EQ(a.name, f.name);
      EXPECT_EQ(a.source, std::string("family ") + f.name + " seed " + std::to_string(seed));
      EXPECT_NE(a.description.find("seed " + std::to_string(seed)), std::string::npos);
      texts.insert(ta.substr(ta.find("kind = ")));  // after the description (it names the seed)
    }
    EXPECT_EQ(texts.size(), seeds().size()) << f.name << ": two seeds drew the same scenario";
  }
}

// A pinned draw: these numbers follow from the recipe and the project's rng
// alone (mt19937_64, our uniform mapping), so they are the same on every
// machine; a change here is a change of the family's definition.
TEST(Family, APinnedDrawIsTheSameOnEveryMachine) {
  const Scenario sc = draw_family("tool_rotary", 1);
  const Scenario again = draw_family("tool_rotary", 1);
  EXPECT_EQ(sc.tool.initial_azimuth_deg.value(), again.tool.initial_azimuth_deg.value());
  // The first draw of the stream is the inclination mixture's selector; the
  // initial azimuth is uniform in [0, 360): a value, not a range.
  EXPECT_FALSE(sc.tool.initial_azimuth_deg.ranged());
  EXPECT_GE(sc.tool.initial_azimuth_deg.value(), 0.0);
  EXPECT_LT(sc.tool.initial_azimuth_deg.value(), 360.0);
  RandomStream r(1, "family.tool_rotary");
  const double p = 1.0 - r.uniform();
  double incl = 0.0;
  if (p < 0.15) {
    const bool low = 1.0 - r.uniform() < 0.5;
    incl = low ? 10.5 + 4.5 * (1.0 - r.uniform()) : 165.0 + 4.5 * (1.0 - r.uniform());
  } else if (p < 0.35) {
    incl = 80.0 + 20.0 * (1.0 - r.uniform());
  } else {
    incl = 15.0 + 150.0 * (1.0 - r.uniform());
  }
  EXPECT_EQ(sc.tool.initial_inclination_deg.value(), incl);
  EXPECT_EQ(sc.tool.initial_azimuth_deg.value(), 360.0 * (1.0 - r.uniform()));
  // And the numbers themselves (17 significant digits: exact doubles).
  EXPECT_EQ(sc.tool.initial_inclination_deg.value(), 12.876663034905132);
  EXPECT_EQ(sc.tool.initial_azimuth_deg.value(), 140.89077536032681);
  EXPECT_EQ(sc.duration_s, 93.329471793023444);
}

struct Span {
  double lo = 1e300, hi = -1e300;
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
};

// Every draw: valid (the simulator takes it and its first ticks are finite),
// at rest and undisturbed for the first 5 s, inside the family's ranges.
TEST(Family, EveryDrawIsValidAndInRange) {
  const UnitSpec def[2] = {default_unit_spec(0), default_unit_spec(1)};
  for (const FamilyInfo& f : scenario_families()) {
    const std::string fam = f.name;
    for (uint64_t seed : seeds()) {
      SCOPED_TRACE(fam + " seed " + std::to_string(seed));
      const Scenario sc = draw_family(fam, seed);
      ASSERT_EQ(sc.kind, f.kind);
      EXPECT_EQ(sc.mounting, f.kind == ScenarioKind::kTool ? ScenarioMounting::kTool : ScenarioMounting::kRig);
      EXPECT_GT(sc.duration_s, 19.0);
      EXPECT_LT(sc.duration_s, 260.0);
      Simulator sim(sc, seed);
      SampleRow row;
      TruthRow tr;
      for (int k = 0; k < 8; ++k) {
        sim.step(row, tr);
        ASSERT_TRUE(row.a && row.b);
        for (int i = 0; i < 3; ++i) {
          ASSERT_TRUE(std::isfinite(row.a->gyro_dps[i]) && std::isfinite(row.b->mag_mgauss[i]));
        }
      }
      // At rest for the first 5 s (the firmware initialises on that window).
      for (double t = 0.0; t <= 5.0; t += 0.25) {
        const BodyState s = sim.trajectory().eval(t);
        if (s.general) {
          EXPECT_LT(norm(s.omega_s_radps), 1e-12) << t;
        } else {
          EXPECT_LT(std::fabs(s.ang.dty) + std::fabs(s.ang.dtz), 1e-12) << t;
        }
        EXPECT_LT(norm(s.ref_acc_mps2), 1e-9) << t;
      }
      for (const ShockHit& h : sc.shocks) {
        EXPECT_GE(h.t_s, 5.0);
        EXPECT_LE(h.t_s, sc.duration_s);
        EXPECT_GE(h.force_n, 50.0);
        EXPECT_LE(h.force_n, 600.0);
        EXPECT_GE(std::min(h.distance_m[0], h.distance_m[1]), 0.05);
        EXPECT_NEAR(h.direction.x, 0.0, 1e-15);  // across the axis / arm
      }
      for (const MagnetSpec& m : sc.magnets) {
        ASSERT_TRUE(m.windowed);
        EXPECT_GE(m.t_on_s, 5.0);
        EXPECT_LE(m.t_off_s, sc.duration_s + 1e-9);
        EXPECT_GT(m.moment_am2, 0.2 - 1e-12);
        EXPECT_LE(m.moment_am2, kThesisMagnetMomentAm2);
        if (m.frame == MagnetFrame::kSensor) {
          EXPECT_GE(norm(m.position_m), 0.06 - 1e-12);
          EXPECT_LE(norm(m.position_m), 0.6);
        }
      }
      for (const FieldOffsetSpec& o : sc.field_offsets) {
        EXPECT_GE(o.start_s, 5.0);
        EXPECT_GE(std::fabs(o.offset_mgauss.x), 10.0);
        EXPECT_LE(std::fabs(o.offset_mgauss.x), 60.0);
        EXPECT_LE(std::hypot(o.offset_mgauss.y, o.offset_mgauss.z), 5.0 * std::sqrt(2.0));
        EXPECT_LT(o.end_s, 0.0);  // stays to the end
      }
      // Residual unit constants: within twice the imu model's sigmas of the
      // units the calibration blob was made for.
      for (int u = 0; u < 2; ++u) {
        const UnitSpec& us = sc.units[static_cast<size_t>(u)];
        EXPECT_EQ(us.unit_seed, def[u].unit_seed);
        for (int i = 0; i < 3; ++i) {
          EXPECT_LE(std::fabs(us.gyro.bias[i] - def[u].gyro.bias[i]), 0.04 + 1e-12);
          EXPECT_LE(std::fabs(us.accel.bias[i] - def[u].accel.bias[i]), 1e-3 + 1e-12);
          EXPECT_LE(std::fabs(us.gyro.scale_factor[i]), 0.004 + 1e-12);
          EXPECT_LE(std::fabs(us.accel.scale_factor[i]), 0.004 + 1e-12);
          EXPECT_LE(std::fabs(us.mag.hard_iron[i] - def[u].mag.hard_iron[i]), 2.0 + 1e-9);
          EXPECT_LE(std::fabs(us.mag.soft_iron.row[static_cast<size_t>(i)][i] -
                              def[u].mag.soft_iron.row[static_cast<size_t>(i)][i]),
                    0.003 + 1e-12);
        }
        for (double m : us.gyro.misalignment_deg) EXPECT_LE(std::fabs(m), 0.1 + 1e-12);
        // Temperature: the tool_thermal ramps; elsewhere the defaults.
        const TempSpec& T = us.temp;
        if (fam == "tool_thermal") {
          EXPECT_EQ(T.reference_c, T.ambient_c);
          EXPECT_GE(T.ambient_c, 15.0);
          EXPECT_GE(T.ramp_c, 20.0);
          EXPECT_LE(T.ramp_c, 70.0);
          EXPECT_LE(T.ambient_c + T.ramp_c, 85.0 + 1e-9);
          EXPECT_GE(T.ramp_start_s, 5.0);
          EXPECT_LE(T.ramp_end_s, sc.duration_s);
          EXPECT_GE(std::fabs(us.gyro.tempco), 0.0005);
          EXPECT_LE(std::fabs(us.gyro.tempco), 0.003);
          EXPECT_LE(std::fabs(us.accel.tempco), 0.03e-3);
          EXPECT_LE(std::fabs(us.mag.tempco), 0.06);
        } else {
          EXPECT_EQ(T.ramp_c, 0.0);
          EXPECT_EQ(us.gyro.tempco, def[u].gyro.tempco);
        }
      }
      if (sc.kind == ScenarioKind::kTool) {
        const ToolSpec& t = sc.tool;
        EXPECT_GE(t.initial_inclination_deg.value(), 10.5);  // probe-eval scores 10-170 deg
        EXPECT_LE(t.initial_inclination_deg.value(), 169.5);
        EXPECT_NEAR(t.lever_b_m.x - t.lever_a_m.x, 0.6, 1e-12);  // the fusion's D
        bool over_range = false;
        for (const ToolMotionSpec& m : t.motion) {
          EXPECT_GE(m.start_s, 5.0);
          if (m.kind == ToolMotionKind::kRate && m.channel == ToolChannel::kToolface) {
            const double rate = std::fabs(m.rate.value()), a = m.stick_slip.value();
            EXPECT_LE(rate, fam == "tool_rotary" ? 1200.0 : 900.0);  // 200 rpm, 150 rpm
            EXPECT_GE(a, 0.0);
            EXPECT_LE(a, 0.95);
            EXPECT_TRUE(a == 0.0 || (1.0 + a) * rate <= 950.0 + 1e-9) << rate << " " << a;
            over_range = over_range || rate > 950.0;
          }
          if (m.kind == ToolMotionKind::kRate && m.channel == ToolChannel::kX0) {
            EXPECT_LE(std::fabs(m.rate.value()), fam == "tool_wireline" ? 1.0 : 0.012);
            if (fam == "tool_wireline") {
              EXPECT_GE(std::fabs(m.rate.value()), 0.1);
            }
          }
        }
        // |omega| inside the gyro's +-1000 deg/s unless a rotary mean is past 950.
        if (!over_range) {
          EXPECT_LT(tool_rate_peak_dps(sc, 0.0, sc.duration_s, 0.02), 1000.0);
        }
      } else {
        EXPECT_GE(sc.rig.rho_a_m, 0.3);
        EXPECT_LE(sc.rig.rho_a_m, 0.5);
        EXPECT_GE(sc.rig.rho_b_m - sc.rig.rho_a_m, 0.5);
        EXPECT_LE(sc.rig.rho_b_m - sc.rig.rho_a_m, 0.7);
        for (const AxisSegment& g : sc.rig.inclination_deg.segments) {
          EXPECT_GE(g.t0_s, 5.0);
          EXPECT_GE(g.to, 0.0);
          EXPECT_LE(g.to, 150.0);
        }
        for (const AxisSegment& g : sc.rig.azimuth_deg.segments) EXPECT_GE(g.t0_s, 5.0);
      }
    }
  }
}

// Over the seeds, each family covers what it promises.
TEST(Family, TheDrawsCoverTheRanges) {
  for (const FamilyInfo& f : scenario_families()) {
    const std::string fam = f.name;
    SCOPED_TRACE(fam);
    Span incl, rpm, stick, x0_rate, hits;
    std::map<std::string, int> kinds;
    for (uint64_t seed : seeds()) {
      const Scenario sc = draw_family(fam, seed);
      hits.add(static_cast<double>(sc.shocks.size()));
      if (sc.kind == ScenarioKind::kTool) incl.add(sc.tool.initial_inclination_deg.value());
      for (const ToolMotionSpec& m : sc.tool.motion) {
        if (m.kind == ToolMotionKind::kRate && m.channel == ToolChannel::kToolface) {
          rpm.add(std::fabs(m.rate.value()) / 6.0);
          stick.add(m.stick_slip.value());
        }
        if (m.kind == ToolMotionKind::kRate && m.channel == ToolChannel::kX0) x0_rate.add(m.rate.value());
      }
      for (const MagnetSpec& m : sc.magnets) {
        kinds[m.frame == MagnetFrame::kEarth ? "earth" : (m.anchor_unit == 0 ? "held_a" : "held_b")]++;
      }
      if (!sc.field_offsets.empty()) kinds["axial"]++;
    }
    EXPECT_LE(hits.lo, fam == "rig_passing" ? 1.0 : 0.0);
    EXPECT_GE(hits.hi, 3.0);
    if (f.kind == ScenarioKind::kTool) {
      EXPECT_LT(incl.lo, 15.0);   // near vertical
      EXPECT_GT(incl.hi, 165.0);  // near vertical, x_s down
    }
    if (fam == "tool_rotary") {
      EXPECT_LT(rpm.lo, 20.0);
      EXPECT_GT(rpm.hi, 180.0);
      EXPECT_GT(stick.hi, 0.8);
    }
    if (fam == "tool_thermal") {
      EXPECT_GE(rpm.lo, 20.0);
      EXPECT_LE(rpm.hi, 150.0);
    }
    if (fam == "tool_wireline") {
      EXPECT_LT(x0_rate.lo, -0.1);  // runs up the hole too
      EXPECT_GT(x0_rate.hi, 0.8);
      EXPECT_GT(kinds["earth"], 60);
    }
    if (fam == "tool_magnetic") {
      for (const char* k : {"held_a", "held_b", "earth", "axial"}) EXPECT_GT(kinds[k], 10) << k;
    }
    if (fam == "rig_random") {
      EXPECT_GT(kinds["held_a"] + kinds["held_b"], 60);
      EXPECT_EQ(kinds["earth"], 0);
    }
    if (fam == "rig_passing") {
      EXPECT_GE(kinds["earth"], static_cast<int>(seeds().size()));
      EXPECT_EQ(kinds["held_a"] + kinds["held_b"], 0);
    }
  }
}

/// Closest approach of IMU A or B to an earth-fixed magnet while it is in place.
double closest_approach_m(const Scenario& sc, const MagnetSpec& m) {
  Simulator sim(sc, 1, SimOptions::noiseless());
  double best = 1e300;
  for (double t = m.t_on_s + m.ramp_s; t <= m.t_off_s - m.ramp_s; t += 0.01) {
    const BodyState s = sim.trajectory().eval(t);
    for (int u = 0; u < 2; ++u) best = std::min(best, norm(s.unit_pos_m(u) - m.position_m));
  }
  return best;
}

// The room-fixed magnets are where an IMU passes them: beside the rig's path
// (0.12-0.35 m at the move's midpoint), outside the rotating tool's circle
// (0.1-0.3 m), along the wireline's hole (0.1-0.3 m off the axis).
TEST(Family, FixedMagnetsAreWhereTheImusPass) {
  for (const char* fam : {"rig_passing", "tool_magnetic", "tool_wireline"}) {
    int checked = 0;
    for (int k = 1; k <= 20; ++k) {
      const uint64_t seed = kHeldOutSeedBase + static_cast<uint64_t>(k);
      const Scenario sc = draw_family(fam, seed);
      for (const MagnetSpec& m : sc.magnets) {
        if (m.frame != MagnetFrame::kEarth) continue;
        const double d = closest_approach_m(sc, m);
        // The wireline's tool tilts as the hole bends (up to 20 deg over the
        // runs), so an IMU 0.3 m off the reference point may pass closer.
        EXPECT_GE(d, std::string(fam) == "tool_wireline" ? 0.0 : 0.06) << fam << " seed " << seed;
        EXPECT_LE(d, std::string(fam) == "tool_wireline" ? 0.45 : 0.36) << fam << " seed " << seed;
        ++checked;
      }
    }
    EXPECT_GT(checked, 3) << fam;
  }
}

}  // namespace
}  // namespace probe::sim
