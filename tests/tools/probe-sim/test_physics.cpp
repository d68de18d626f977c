// Rigid-body physics of the rig and the cart on noiseless data (DESIGN.md §4,
// thesis eq 3.3.19, 4.1.2).
#include <gtest/gtest.h>

#include <cmath>

#include "sim_test_util.hpp"

using namespace probe;
using namespace probe::sim;
using namespace probe::sim::test;

namespace {

constexpr double kFieldTotal_mgauss = 561.25;  // 56125 nT

bool at_rest(const Trajectory& tr, double t) {
  const BodyState s = tr.eval(t);
  return std::fabs(s.ang.dty) + std::fabs(s.ang.dtz) + norm(s.ref_vel_mps) < 1e-12 &&
         std::fabs(s.ang.ddty) + std::fabs(s.ang.ddtz) + norm(s.ref_acc_mps2) < 1e-12;
}

// A rig run through general attitudes (not only the thesis's 0 and 90 deg).
const char* kTumble = R"(
[scenario]
name = "tumble"
kind = "rig"
duration_s = 40.0
[[motion]]
axis = "inclination"
start_s = 2.0
end_s = 10.0
to = 35.0
[[motion]]
axis = "azimuth"
start_s = 4.0
end_s = 12.0
to = 215.0
[[motion]]
axis = "inclination"
start_s = 15.0
end_s = 22.0
to = 135.0
blend = "septic"
[[motion]]
axis = "azimuth"
start_s = 18.0
end_s = 30.0
to = -70.0
[[motion]]
axis = "stage"
start_s = 24.0
end_s = 34.0
to = 1.5
)";

}  // namespace

TEST(ProbeSimPhysics, AtRestAccelIsOneGAndFieldIsTheEarthField) {
  for (const char* name : {"case1", "verify1", "verify2"}) {
    const Scenario sc = builtin(name);
    Simulator sim(sc, 1, SimOptions::noiseless());
    const SimRun r = run(sc, 1, SimOptions::noiseless());
    size_t n = 0;
    for (size_t k = 0; k < r.samples.size(); ++k) {
      if (!at_rest(sim.trajectory(), r.samples[k].t_s)) continue;
      ++n;
      for (int u = 0; u < 2; ++u) {
        EXPECT_NEAR(norm(v3(unit(r.samples[k], u).accel_g)), 1.0, 1e-12);
        EXPECT_NEAR(norm(v3(unit(r.samples[k], u).mag_mgauss)), kFieldTotal_mgauss, 1e-9);
      }
    }
    EXPECT_GT(n, 6000u) << name;
  }
  // Sign convention: arm horizontal (Rest2 of case1), z_s up reads +1 g.
  const SimRun r = run(builtin("case1"), 1, SimOptions::noiseless());
  const SampleRow& rest2 = r.samples[static_cast<size_t>(30.0 * kSampleRate_hz)];
  EXPECT_NEAR(rest2.a->accel_g[2], 1.0, 1e-12);
  EXPECT_NEAR(r.samples[0].a->accel_g[0], 1.0, 1e-12);  // arm up: x_s up
}

TEST(ProbeSimPhysics, InclinationAndTiltCompensatedAzimuthEqualTruthAtRest) {
  for (const char* text_or_name : {"case1", "tumble"}) {
    const Scenario sc = std::string(text_or_name) == "tumble" ? parse_scenario(kTumble, "tumble.toml")
                                                              : builtin(text_or_name);
    Simulator sim(sc, 1, SimOptions::noiseless());
    const SimRun r = run(sc, 1, SimOptions::noiseless());
    size_t vertical = 0, n = 0;
    for (size_t k = 0; k < r.samples.size(); ++k) {
      if (!at_rest(sim.trajectory(), r.samples[k].t_s)) continue;
      ++n;
      const TruthRow& t = r.truth[k];
      if (t.inclination_deg < 1e-9) ++vertical;
      for (int u = 0; u < 2; ++u) {
        const Vec3 f = v3(unit(r.samples[k], u).accel_g), m = v3(unit(r.samples[k], u).mag_mgauss);
        EXPECT_NEAR(inclination_deg(f), t.inclination_deg, 1e-9);
        EXPECT_NEAR(wrap180(rig_azimuth_deg(f, m) - t.azimuth_deg), 0.0, 1e-9) << "t=" << t.t_s;
        if (t.inclination_deg > 1.0) {
          EXPECT_NEAR(wrap180(tool_azimuth_deg(f, m) - t.azimuth_deg), 0.0, 1e-9);
        }
      }
    }
    EXPECT_GT(n, 1000u);
    if (std::string(text_or_name) == "case1") {
      EXPECT_GT(vertical, 4000u);  // arm vertical: the azimuth is y_s's heading
    }
  }
}

TEST(ProbeSimPhysics, AlongArmAccelDifferenceIsMinusDTimesPerpendicularRateSquared) {
  for (const char* name : {"case1", "tumble"}) {
    Scenario sc = std::string(name) == "tumble" ? parse_scenario(kTumble, "tumble.toml") : builtin(name);
    sc.earth_rate = false;  // the accelerometers see rates relative to the (inertial) NED frame
    Simulator sim(sc, 1, SimOptions::noiseless());
    const SimRun r = run(sc, 1, SimOptions::noiseless());
    const double D = sc.rig.rho_b_m - sc.rig.rho_a_m;
    double max_centripetal = 0.0, max_err = 0.0, max_err_yz = 0.0;
    for (size_t k = 1; k + 1 < r.samples.size(); ++k) {
      const SampleRow& s = r.samples[k];
      const Vec3 wb = kRadPerDeg * v3(s.b->gyro_dps);
      EXPECT_EQ(kRadPerDeg * s.a->gyro_dps[0], wb.x);  // one rigid body: the same rate everywhere
      // The accelerometers see the instant's rate; the gyro sample is the
      // mean over the tick (checked against the instants around it below).
      const BodyState now = sim.trajectory().eval(s.t_s);
      const Vec3 w = body_rate_radps(now.ang);
      Vec3 mean{};
      for (int j = 0; j < 4; ++j)
        mean += 0.25 * body_rate_radps(sim.trajectory().eval(s.t_s - (j + 0.5) / (4.0 * kSampleRate_hz)).ang);
      EXPECT_NEAR(kRadPerDeg * s.a->gyro_dps[1], mean.y, 1e-9);
      const double dax_mps2 = (s.b->accel_g[0] - s.a->accel_g[0]) * kG_mps2;
      const double expected = -D * (w.y * w.y + w.z * w.z);
      max_err = std::max(max_err, std::fabs(dax_mps2 - expected));
      max_centripetal = std::max(max_centripetal, std::fabs(expected));
      // The rig form: w_y^2 + w_z^2 = ty'^2 + tz'^2 sin^2 ty (DESIGN.md §10).
      const BodyState b = sim.trajectory().eval(s.t_s);
      const double rig = b.ang.dty * b.ang.dty + b.ang.dtz * b.ang.dtz * std::sin(b.ang.ty) * std::sin(b.ang.ty);
      EXPECT_NEAR(w.y * w.y + w.z * w.z, rig, 1e-12);
      // Tangential axes: D (w' x x + w x (w x x)) (eq 3.3.25-3.3.26 in general form).
      // w' from the analytic encoder derivatives: d/dt (-z' cy, y', -z' sy).
      const Angles& g = b.ang;
      const Vec3 wdot{-g.ddtz * std::cos(g.ty) + g.dtz * g.dty * std::sin(g.ty), g.ddty,
                      -g.ddtz * std::sin(g.ty) - g.dtz * g.dty * std::cos(g.ty)};
      const double day = (s.b->accel_g[1] - s.a->accel_g[1]) * kG_mps2;
      const double daz = (s.b->accel_g[2] - s.a->accel_g[2]) * kG_mps2;
      max_err_yz = std::max(max_err_yz, std::fabs(day - D * (wdot.z + w.x * w.y)));
      max_err_yz = std::max(max_err_yz, std::fabs(daz - D * (-wdot.y + w.x * w.z)));
    }
    EXPECT_GT(max_centripetal, 0.01) << name;  // the rotation is really there
    EXPECT_LT(max_err, 1e-12) << name;
    EXPECT_LT(max_err_yz, 1e-12) << name;
    std::printf("[ %s ] along-arm B-A: max |centripetal| %.4f m/s^2, max error %.2e m/s^2\n", name,
                max_centripetal, max_err);
  }
}

TEST(ProbeSimPhysics, HorizontalArmReducesToTheThesisEq3_3_19) {
  // Arm horizontal (ty = 90 deg), azimuth turning: D (ty'^2 + tz'^2) exactly.
  Scenario sc = parse_scenario(R"(
[scenario]
kind = "rig"
duration_s = 12.0
earth_rate = false
[rig]
initial_inclination_deg = 90.0
[[motion]]
axis = "azimuth"
start_s = 1.0
end_s = 9.0
to = 180.0
)", "horizontal.toml");
  Simulator sim(sc, 1, SimOptions::noiseless());
  const SimRun r = run(sc, 1, SimOptions::noiseless());
  for (const SampleRow& s : r.samples) {
    const Angles a = sim.trajectory().eval(s.t_s).ang;
    const double diff = (s.b->accel_g[0] - s.a->accel_g[0]) * kG_mps2;
    EXPECT_NEAR(std::fabs(diff), 0.6 * (a.dty * a.dty + a.dtz * a.dtz), 1e-12);
  }
}

TEST(ProbeSimPhysics, SpecificForceIsTheSecondDerivativeOfTruthPositionMinusGravity) {
  const Scenario sc = parse_scenario(kTumble, "tumble.toml");
  const SimRun r = run(sc, 1, SimOptions::noiseless());
  const double dt = 1.0 / kSampleRate_hz;
  double max_err = 0.0;
  for (size_t k = 1; k + 1 < r.samples.size(); ++k) {
    const Mat3 R = sensor_axes(r.truth[k].inclination_deg * kRadPerDeg, r.truth[k].azimuth_deg * kRadPerDeg);
    for (int u = 0; u < 2; ++u) {
      auto pos = [&](size_t i) { return v3(u == 0 ? r.truth[i].a_ned_m : r.truth[i].b_ned_m); };
      const Vec3 acc = (1.0 / (dt * dt)) * (pos(k + 1) - 2.0 * pos(k) + pos(k - 1));
      const Vec3 f_ned = R.transposed() * (kG_mps2 * v3(unit(r.samples[k], u).accel_g));
      max_err = std::max(max_err, norm(f_ned + Vec3{0, 0, kG_mps2} - acc));
    }
  }
  EXPECT_LT(max_err, 2e-4);  // central-difference truncation only
}

TEST(ProbeSimPhysics, IntegratedNoiselessGyroReproducesTruthAngles) {
  for (const char* name : {"case1", "tumble", "verify2"}) {
    Scenario sc = std::string(name) == "tumble" ? parse_scenario(kTumble, "tumble.toml") : builtin(name);
    sc.earth_rate = false;
    Simulator sim(sc, 1, SimOptions::noiseless());
    // (1) Fine-step quaternion integration of the modelled body rate.
    Quat q = quat_from_matrix(sim.trajectory().eval(0.0).R.transposed());
    const int sub = 8;
    const double h = 1.0 / kSampleRate_hz / sub;
    double max_err_deg = 0.0;
    for (size_t k = 0; k + 1 < sim.tick_count(); ++k) {
      for (int j = 0; j < sub; ++j) {
        const double tm = (static_cast<double>(k) + (j + 0.5) / sub) / kSampleRate_hz;
        q = quat_integrate(q, body_rate_radps(sim.trajectory().eval(tm).ang), h);
      }
      const Mat3 est = matrix_from_quat(q).transposed();
      const Mat3 truth = sim.trajectory().eval(Simulator::tick_time_s(k + 1)).R;
      for (int i = 0; i < 3; ++i) {
        const double c = std::clamp(dot(est.row[static_cast<size_t>(i)], truth.row[static_cast<size_t>(i)]), -1.0, 1.0);
        max_err_deg = std::max(max_err_deg, std::acos(c) * kDegPerRad);
      }
    }
    EXPECT_LT(max_err_deg, 1e-4) << name;
    // (2) The 204.8 Hz gyro samples themselves (each the tick's mean rate): azimuth and
    // inclination within 0.01 deg over the whole run.
    const SimRun r = run(sc, 1, SimOptions::noiseless());
    const std::vector<double> az = gyro_azimuth(r, sim.trajectory(), 0, 1e-9);
    double max_az = 0.0;
    for (size_t k = 0; k < az.size(); ++k) max_az = std::max(max_az, std::fabs(wrap180(az[k] - r.truth[k].azimuth_deg)));
    EXPECT_LT(max_az, 0.01) << name;
    std::printf("[ %s ] gyro integration: fine step %.2e deg, 204.8 Hz samples %.2e deg\n", name, max_err_deg, max_az);
  }
}

TEST(ProbeSimPhysics, EarthRateAtRest) {
  const SimRun r = run(builtin("case1"), 1, SimOptions::noiseless());
  const double expected_dph = 7.2921150e-5 * kDegPerRad * 3600.0;  // 15.04 deg/h
  EXPECT_NEAR(norm(v3(r.samples[100].a->gyro_dps)) * 3600.0, expected_dph, 1e-9);
  // Arm up: x_s = up, so gyro x is the upward component +Omega sin(lat).
  EXPECT_NEAR(r.samples[100].a->gyro_dps[0] * 3600.0, expected_dph * std::sin(51.08 * kRadPerDeg), 1e-9);
}

TEST(ProbeSimPhysics, MeasuredDepthIsArcLengthOfImuAWithStretch) {
  Scenario sc = parse_scenario(R"(
[scenario]
kind = "rig"
duration_s = 10.0
md_stretch_m_per_km = 2.5
[[motion]]
axis = "inclination"
start_s = 1.0
end_s = 9.0
to = 90.0
)", "md.toml");
  const SimRun r = run(sc, 1, SimOptions::noiseless());
  EXPECT_NEAR(*r.samples.back().md_m, 0.4 * kPi / 2.0 * 1.0025, 1e-9);
  EXPECT_EQ(*r.samples.front().md_m, 0.0);
  for (size_t k = 1; k < r.samples.size(); ++k) EXPECT_GE(*r.samples[k].md_m, *r.samples[k - 1].md_m);
}

TEST(ProbeSimPhysics, TicksAreExactlyKOver204_8) {
  const SimRun r = run(builtin("case1"), 1, SimOptions::noiseless());
  ASSERT_EQ(r.samples.size(), 12084u);  // 0 .. 59.0 s
  for (size_t k = 0; k < r.samples.size(); ++k) {
    EXPECT_EQ(r.samples[k].t_s, static_cast<double>(k) / 204.8);
    EXPECT_EQ(r.truth[k].t_s, r.samples[k].t_s);
  }
  EXPECT_NEAR(r.truth.back().inclination_deg, 0.0, 1e-12);
  EXPECT_NEAR(r.truth[static_cast<size_t>(30 * 204.8)].inclination_deg, 90.0, 1e-12);
  EXPECT_NEAR(r.truth[static_cast<size_t>(30 * 204.8)].azimuth_deg, 90.0, 1e-12);
  // Truth positions: origin at the centre of rotation, IMUs at 0.4 and 1.0 m.
  EXPECT_NEAR(norm(v3(r.truth[5000].a_ned_m)), 0.4, 1e-12);
  EXPECT_NEAR(norm(v3(r.truth[5000].b_ned_m)), 1.0, 1e-12);
}

TEST(ProbeSimPhysics, FieldCartGeometry) {
  const Scenario sc = builtin("field65");
  Simulator sim(sc, 1, SimOptions::noiseless());
  const SimRun r = run(sc, 1, SimOptions::noiseless());
  // Each station: md from the roll measure = k m, A moved 1 m of arc, B is D ahead.
  int stations_seen = 0;
  double last_md = -1.0;
  double max_incl_dev = 0.0;
  for (size_t k = 0; k < r.samples.size(); ++k) {
    const TruthRow& t = r.truth[k];
    EXPECT_NEAR(norm(v3(t.b_ned_m) - v3(t.a_ned_m)), 0.6, 1e-12);
    max_incl_dev = std::max(max_incl_dev, std::fabs(t.inclination_deg - 90.0));
    if (r.samples[k].md_m && *r.samples[k].md_m != last_md) {
      last_md = *r.samples[k].md_m;
      EXPECT_NEAR(last_md, stations_seen, 1e-12);
      ++stations_seen;
    }
  }
  EXPECT_EQ(stations_seen, 65);
  EXPECT_LT(max_incl_dev, 2.0);  // almost flat ground
  EXPECT_GT(max_incl_dev, 0.5);
  // The straight-line distance of the last station is a bit less than 64 m of arc.
  const double chord = norm(v3(r.truth.back().a_ned_m));
  EXPECT_GT(chord, 60.0);
  EXPECT_LT(chord, 64.0);
}
