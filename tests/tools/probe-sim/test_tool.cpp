// The tool's general rigid-body motion (tool_motion.hpp) and the tool
// scenarios: kinematics against numerical differentiation, the truth angles
// of DESIGN.md §4/§5 at hand-computed attitudes, the rig as the special case,
// and what each built-in tool scenario promises.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "sim_test_util.hpp"
#include "test_common/temp_dir.hpp"

using namespace probe;
using namespace probe::sim;
using namespace probe::sim::test;

namespace {

const char* const kToolScenarios[] = {"drilling", "freehand", "sweep", "rotation_magnet", "axial_interference",
                                      "saturation"};

/// Body rate from the attitude alone: w = 2 vec(q* dq/dt), q body -> NED, with
/// dq/dt by the 4th-order central difference (hemisphere kept continuous).
Vec3 rate_from_quaternions(const Trajectory& tr, double t, double h) {
  auto q_at = [&](double tt) { return quat_from_matrix(tr.eval(tt).R.transposed()); };
  const Quat q0 = q_at(t);
  Quat q[4] = {q_at(t - 2 * h), q_at(t - h), q_at(t + h), q_at(t + 2 * h)};
  for (Quat& p : q) {
    if (p.w * q0.w + p.x * q0.x + p.y * q0.y + p.z * q0.z < 0.0) p = {-p.w, -p.x, -p.y, -p.z};
  }
  auto d = [&](double Quat::*c) { return (q[0].*c - 8.0 * (q[1].*c) + 8.0 * (q[2].*c) - q[3].*c) / (12.0 * h); };
  const Quat dq{d(&Quat::w), d(&Quat::x), d(&Quat::y), d(&Quat::z)};
  const Quat conj{q0.w, -q0.x, -q0.y, -q0.z};
  const Quat w = quat_mul(conj, dq);
  return {2.0 * w.x, 2.0 * w.y, 2.0 * w.z};
}

/// 5-point first and second derivatives of an IMU's position.
void position_derivatives(const Trajectory& tr, int u, double t, double h, Vec3& v, Vec3& a) {
  const Vec3 p2m = tr.eval(t - 2 * h).unit_pos_m(u), p1m = tr.eval(t - h).unit_pos_m(u), p0 = tr.eval(t).unit_pos_m(u),
             p1p = tr.eval(t + h).unit_pos_m(u), p2p = tr.eval(t + 2 * h).unit_pos_m(u);
  v = (1.0 / (12.0 * h)) * (p2m - 8.0 * p1m + 8.0 * p1p - p2p);
  a = (1.0 / (12.0 * h * h)) * (-1.0 * p2m + 16.0 * p1m - 30.0 * p0 + 16.0 * p1p - p2p);
}

bool body_at_rest(const BodyState& s) {
  return norm(s.omega_s_radps) + norm(s.alpha_s_radps2) + norm(s.unit_vel_mps(0)) + norm(s.unit_vel_mps(1)) +
             norm(s.unit_acc_mps2(0)) + norm(s.unit_acc_mps2(1)) ==
         0.0;
}

Mat3 rows(Vec3 x, Vec3 y, Vec3 z) { return Mat3{{x, y, z}}; }

std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "bad.toml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// ---- the attitude convention ------------------------------------------------

TEST(ProbeSimTool, TruthAnglesAtHandComputedAttitudes) {
  const double s = std::sqrt(0.5);
  struct Case {
    const char* what;
    Mat3 R;
    double incl, azi, tf;
  };
  // Rows x_s, y_s, z_s in NED; y_s = z_s x x_s. Up = (0, 0, -1).
  const Case cases[] = {
      // Horizontal, pointing east: the high side h is Up. z_s south:
      // h . z = 0, h x z = (0,0,-1) x (-1,0,0) = (0,1,0) = x_s -> atan2(1, 0) = 90.
      {"east, z_s south", rows({0, 1, 0}, {0, 0, -1}, {-1, 0, 0}), 90.0, 90.0, 90.0},
      // z_s north: h x z = (0,0,-1) x (1,0,0) = (0,-1,0) = -x_s -> atan2(-1, 0) = 270.
      {"east, z_s north", rows({0, 1, 0}, {0, 0, 1}, {1, 0, 0}), 90.0, 90.0, 270.0},
      {"east, z_s up", rows({0, 1, 0}, {1, 0, 0}, {0, 0, -1}), 90.0, 90.0, 0.0},
      {"east, z_s down", rows({0, 1, 0}, {-1, 0, 0}, {0, 0, 1}), 90.0, 90.0, 180.0},
      // North-east, 45 deg below horizontal: x = (1/2, 1/2, s), inclination
      // from Up 135; h = (1/2, 1/2, -s); x x h = (-s, s, 0) (north-west,
      // level) is toolface 90.
      {"NE down 45, z_s = h", rows({0.5, 0.5, s}, {s, -s, 0}, {0.5, 0.5, -s}), 135.0, 45.0, 0.0},
      {"NE down 45, z_s = x x h", rows({0.5, 0.5, s}, {0.5, 0.5, -s}, {-s, s, 0}), 135.0, 45.0, 90.0},
      // Pointing south, 30 deg above horizontal (inclination 60 from Up),
      // z_s west: h = (1/2, 0, -cos30); h . z = 0, h x z = (-cos30, 0, -1/2)
      // = x_s -> toolface 90 (a right-hand quarter turn about a southward
      // axis takes Up to west).
      {"S up 30, z_s west", rows({-std::cos(kPi / 6), 0, -0.5}, {0.5, 0, -std::cos(kPi / 6)}, {0, -1, 0}), 60.0,
       180.0, 90.0},
  };
  for (const Case& c : cases) {
    // A rotation: rows orthonormal and right-handed.
    EXPECT_NEAR(dot(cross(c.R.row[2], c.R.row[0]), c.R.row[1]), 1.0, 1e-12) << c.what;
    const ToolAnglesDeg a = tool_angles_deg(c.R);
    EXPECT_NEAR(a.inclination, c.incl, 1e-9) << c.what;
    EXPECT_NEAR(wrap180(a.azimuth - c.azi), 0.0, 1e-9) << c.what;
    EXPECT_NEAR(wrap180(a.toolface - c.tf), 0.0, 1e-9) << c.what;
    EXPECT_GE(a.toolface, 0.0);
    EXPECT_LT(a.toolface, 360.0);
  }
  // The parametrisation: T is the gravity toolface wherever x_s is not vertical.
  double worst = 0.0;
  for (double I : {5.0, 30.0, 60.0, 90.0, 120.0, 150.0, 175.0}) {
    for (double A = 0.0; A < 360.0; A += 37.0) {
      for (double T = 0.0; T < 360.0; T += 29.0) {
        const ToolAnglesDeg a = tool_angles_deg(tool_axes(I * kRadPerDeg, A * kRadPerDeg, T * kRadPerDeg));
        worst = std::max({worst, std::fabs(a.inclination - I), std::fabs(wrap180(a.azimuth - A)),
                          std::fabs(wrap180(a.toolface - T))});
      }
    }
  }
  EXPECT_LT(worst, 1e-9);
  // Vertical: no heading, no high side; the convention gives 0 for both.
  const ToolAnglesDeg up = tool_angles_deg(tool_axes(0.0, 0.7, 1.1));
  EXPECT_NEAR(up.inclination, 0.0, 1e-12);
  EXPECT_EQ(up.azimuth, 0.0);
  EXPECT_EQ(up.toolface, 0.0);
}

TEST(ProbeSimTool, RigIsTheSpecialCaseToolfaceZero) {
  double worst_R = 0.0, worst_w = 0.0;
  for (double I = 0.0; I <= 180.0; I += 15.0) {
    for (double A = -170.0; A < 360.0; A += 41.0) {
      const Mat3 rig = sensor_axes(I * kRadPerDeg, A * kRadPerDeg);
      const Mat3 tool = tool_axes(I * kRadPerDeg, A * kRadPerDeg, 0.0);
      for (size_t r = 0; r < 3; ++r) worst_R = std::max(worst_R, norm(rig.row[r] - tool.row[r]));
      // Rates and the hand-tumble roll (kinematics.hpp) against the tool's formula.
      for (double roll : {0.0, 33.0, -120.0}) {
        Angles a;
        a.ty = I * kRadPerDeg;
        a.tz = A * kRadPerDeg;
        a.dty = 0.7;
        a.dtz = -1.3;
        a.roll = roll * kRadPerDeg;
        a.droll = roll == 0.0 ? 0.0 : 2.1;
        Vec3 w, al;
        tool_body_rate({a.ty, a.dty, 0.0}, {a.tz, a.dtz, 0.0}, {a.roll, a.droll, 0.0}, w, al);
        worst_w = std::max(worst_w, norm(w - body_rate_radps(a)));
      }
    }
  }
  EXPECT_LT(worst_R, 1e-15);
  EXPECT_LT(worst_w, 1e-14);
}

TEST(ProbeSimTool, Case1MotionAsAToolEqualsTheRig) {
  // The case1 motion (no disturbances) as a tool with the IMUs at 0.4 and
  // 1.0 m on x_s: the general formulas (alpha x r + w x (w x r), the tool
  // rates) give the rig's samples (chain-rule d2u/dt2, DESIGN.md §4 rates).
  const Scenario rig = parse_scenario(R"(
[scenario]
kind = "rig"
duration_s = 59.0
[[motion]]
axis = "inclination"
start_s = 11.0
end_s = 19.0
to = 90.0
[[motion]]
axis = "azimuth"
start_s = 11.0
end_s = 19.0
to = 90.0
[[motion]]
axis = "inclination"
start_s = 40.0
end_s = 48.0
to = 0.0
[[motion]]
axis = "azimuth"
start_s = 40.0
end_s = 48.0
to = 0.0
)", "rig.toml");
  const Scenario tool = parse_scenario(R"(
[scenario]
kind = "tool"
duration_s = 59.0
[tool]
imu_a_m = [0.4, 0, 0]
imu_b_m = [1.0, 0, 0]
initial_inclination_deg = 0.0
[[tool.motion]]
axis = "inclination"
start_s = 11.0
end_s = 19.0
to = 90.0
[[tool.motion]]
axis = "azimuth"
start_s = 11.0
end_s = 19.0
to = 90.0
[[tool.motion]]
axis = "inclination"
start_s = 40.0
end_s = 48.0
to = 0.0
[[tool.motion]]
axis = "azimuth"
start_s = 40.0
end_s = 48.0
to = 0.0
)", "tool.toml");
  EXPECT_EQ(rig.mounting, ScenarioMounting::kRig);
  EXPECT_EQ(tool.mounting, ScenarioMounting::kTool);
  const SimRun a = run(rig, 5, SimOptions::noiseless());
  const SimRun b = run(tool, 5, SimOptions::noiseless());
  ASSERT_EQ(a.samples.size(), b.samples.size());
  double dg = 0, da = 0, dm = 0, dp = 0, dz = 0;
  for (size_t k = 0; k < a.samples.size(); ++k) {
    for (int u = 0; u < 2; ++u) {
      dg = std::max(dg, norm(v3(unit(a.samples[k], u).gyro_dps) - v3(unit(b.samples[k], u).gyro_dps)));
      da = std::max(da, norm(v3(unit(a.samples[k], u).accel_g) - v3(unit(b.samples[k], u).accel_g)));
      dm = std::max(dm, norm(v3(unit(a.samples[k], u).mag_mgauss) - v3(unit(b.samples[k], u).mag_mgauss)));
    }
    dp = std::max(dp, norm(v3(a.truth[k].b_ned_m) - v3(b.truth[k].b_ned_m)));
    EXPECT_NEAR(a.truth[k].inclination_deg, b.truth[k].inclination_deg, 1e-9);
    EXPECT_FALSE(a.truth[k].tool_form);
    EXPECT_TRUE(b.truth[k].tool_form);
    if (a.truth[k].inclination_deg > 1.0) {  // the rig theta_z is the tool-axis azimuth off vertical
      dz = std::max(dz, std::fabs(wrap180(a.truth[k].azimuth_deg - b.truth[k].azimuth_deg)));
      EXPECT_NEAR(wrap180(b.truth[k].toolface_deg), 0.0, 1e-9);  // the rig never rolls
    }
  }
  EXPECT_LT(dg, 1e-12);
  EXPECT_LT(da, 1e-12);
  EXPECT_LT(dm, 1e-9);
  EXPECT_LT(dp, 1e-14);
  EXPECT_LT(dz, 1e-9);
  std::printf("[ case1 as a tool ] max differences: gyro %.1e dps, accel %.1e g, mag %.1e mgauss, azimuth %.1e deg\n",
              dg, da, dm, dz);
}

// ---- the kinematics against numerical differentiation -----------------------

TEST(ProbeSimTool, BodyRateIsTheQuaternionDerivativeAndAlphaItsDerivative) {
  // Stated tolerances: w to 1e-6 rad/s (5-point difference, h = 1e-4 s);
  // alpha to 1e-4 rad/s^2 of the analytic w's difference.
  for (const char* name : kToolScenarios) {
    const Simulator sim(builtin(name), 1001, SimOptions::noiseless());
    const Trajectory& tr = sim.trajectory();
    const double T = sim.resolved().duration_s;
    double max_w = 0.0, err_w = 0.0, err_a = 0.0;
    const double h = 1e-4;
    for (double t = 3e-3; t < T - 1e-3; t += 0.0137) {
      const BodyState s = tr.eval(t);
      ASSERT_TRUE(s.general);
      max_w = std::max(max_w, norm(s.omega_s_radps));
      err_w = std::max(err_w, norm(rate_from_quaternions(tr, t, h) - s.omega_s_radps));
      const Vec3 da = (1.0 / (2.0 * h)) * (tr.eval(t + h).omega_s_radps - tr.eval(t - h).omega_s_radps);
      err_a = std::max(err_a, norm(da - s.alpha_s_radps2) / std::max(1.0, norm(s.alpha_s_radps2)));
    }
    EXPECT_LT(err_w, 1e-6) << name;
    EXPECT_LT(err_a, 1e-4) << name;
    std::printf("[ %s ] |w| up to %.0f deg/s; w vs quaternion derivative %.1e rad/s, alpha %.1e (relative)\n", name,
                max_w * kDegPerRad, err_w, err_a);
  }
}

TEST(ProbeSimTool, SpecificForceIsTheSecondDifferenceOfPositionPlusGravity) {
  // f = a - g at each IMU (sensor axes, the noiseless accelerometer sample)
  // against the 5-point second difference of the IMU's position (h = 2e-4 s):
  // within 1e-5 m/s^2; velocity within 1e-8 m/s.
  for (const char* name : kToolScenarios) {
    Scenario sc = builtin(name);
    const SimRun r = run(sc, 1001, SimOptions::noiseless());
    const Simulator sim(sc, 1001, SimOptions::noiseless());
    const Trajectory& tr = sim.trajectory();
    double err_f = 0.0, err_v = 0.0, max_dyn = 0.0, max_lever = 0.0;
    const double h = 2e-4;
    for (size_t k = 2; k + 2 < r.samples.size(); k += 7) {
      const double t = r.samples[k].t_s;
      const BodyState s = tr.eval(t);
      for (int u = 0; u < 2; ++u) {
        Vec3 v, a;
        position_derivatives(tr, u, t, h, v, a);
        const Vec3 f_ned = to_ned(s.R, kG_mps2 * v3(unit(r.samples[k], u).accel_g));
        err_f = std::max(err_f, norm(f_ned + Vec3{0, 0, kG_mps2} - a));
        err_v = std::max(err_v, norm(v - s.unit_vel_mps(u)));
        max_dyn = std::max(max_dyn, norm(a) / kG_mps2);
        // The rotation's share (tangential + centripetal) at this IMU.
        max_lever = std::max(max_lever, norm(s.unit_acc_mps2(u) - s.ref_acc_mps2) / kG_mps2);
      }
      // Truth positions are the trajectory's.
      EXPECT_EQ(v3(r.truth[k].a_ned_m).x, s.unit_pos_m(0).x);
    }
    EXPECT_LT(err_f, 1e-5) << name;
    EXPECT_LT(err_v, 1e-8) << name;
    std::printf("[ %s ] specific force vs d2p/dt2 + g: %.1e m/s^2 (|a| up to %.2f g, rotation's share %.2f g)\n", name,
                err_f, max_dyn, max_lever);
  }
}

TEST(ProbeSimTool, OffAxisImusSeeTheLeverArmTerms) {
  // IMU B 0.1 m off the axis, spun about x_s: a centripetal w^2 r towards the
  // axis and a tangential alpha r, nothing along x_s; A on the axis sees none.
  const Scenario sc = parse_scenario(R"(
[scenario]
kind = "tool"
duration_s = 10.0
earth_rate = false
[tool]
imu_a_m = [0, 0, 0]
imu_b_m = [0.6, 0.1, 0]
initial_inclination_deg = 90.0
[[tool.motion]]
axis = "toolface"
kind = "rate"
start_s = 1.0
end_s = 9.0
rate = 600.0
ramp_s = 2.0
)", "spin.toml");
  const SimRun r = run(sc, 1, SimOptions::noiseless());
  const Simulator sim(sc, 1, SimOptions::noiseless());
  double worst = 0.0;
  for (size_t k = 0; k < r.samples.size(); k += 3) {
    const BodyState s = sim.trajectory().eval(r.samples[k].t_s);
    const double w = s.omega_s_radps.x, al = s.alpha_s_radps2.x;
    const Vec3 diff = kG_mps2 * (v3(r.samples[k].b->accel_g) - v3(r.samples[k].a->accel_g));
    worst = std::max(worst, norm(diff - Vec3{0.0, -w * w * 0.1, al * 0.1}));
  }
  EXPECT_LT(worst, 1e-11);
}

TEST(ProbeSimTool, RateSegmentsIntegrateTheirRate) {
  ToolSegment s;
  s.kind = ToolSegmentKind::kRate;
  s.t0_s = 2.0;
  s.t1_s = 12.0;
  s.rate = 720.0;
  s.ramp_s = 1.5;
  // Without stick-slip: Omega (T - ramp) exactly.
  ToolAxis plain(10.0, {s}, {});
  EXPECT_NEAR(plain.eval(20.0).pos, 10.0 + 720.0 * (10.0 - 1.5), 1e-9);
  EXPECT_NEAR(plain.eval(7.0).vel, 720.0, 1e-12);
  // With stick-slip: against a fine Simpson rule of the rate, and the rate
  // between 0.1x and 1.9x.
  s.stick_slip = 0.9;
  s.stick_slip_hz = 0.37;
  s.stick_slip_phase_rad = 1.0;
  ToolAxis ss(0.0, {s}, {});
  double simpson = 0.0, lo = 1e9, hi = 0.0;
  const int n = 200000;
  const double h = (s.t1_s - s.t0_s) / n;
  for (int i = 0; i <= n; ++i) {
    const double t = s.t0_s + i * h;
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    const double r = rate_profile(s, t).pos;
    simpson += w * r;
    if (t > s.t0_s + s.ramp_s && t < s.t1_s - s.ramp_s) {
      lo = std::min(lo, r);
      hi = std::max(hi, r);
    }
  }
  simpson *= h / 3.0;
  EXPECT_NEAR(ss.eval(s.t1_s + 1.0).pos, simpson, 1e-7);
  EXPECT_NEAR(lo / 720.0, 0.1, 0.01);
  EXPECT_NEAR(hi / 720.0, 1.9, 0.01);
  // The angle's derivative is the rate (central difference).
  for (double t : {2.3, 3.49, 3.5, 3.51, 7.77, 10.6, 11.99}) {
    const double d = (ss.eval(t + 1e-5).pos - ss.eval(t - 1e-5).pos) / 2e-5;
    EXPECT_NEAR(d, ss.eval(t).vel, 1e-5) << t;
  }
}

// ---- the built-in tool scenarios ---------------------------------------------

TEST(ProbeSimToolScenarios, LoadRunAndWriteAToolTruth) {
  const std::vector<std::string> names = list_scenarios();
  const auto dir = test_common::fresh_dir("tool_truth");
  for (const char* name : kToolScenarios) {
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
    const Scenario sc = builtin(name);
    EXPECT_EQ(sc.kind, ScenarioKind::kTool) << name;
    EXPECT_EQ(sc.mounting, ScenarioMounting::kTool) << name;
    EXPECT_FALSE(sc.description.empty());
    Simulator sim(sc, 1001);
    EXPECT_TRUE(sim.tool_truth());
    EXPECT_EQ(sim.tick_count(), static_cast<size_t>(std::floor(sc.duration_s * 204.8 + 1e-9)) + 1) << name;
    // Rest for >= 5 s at the start: no motion, no hit, no disturbance yet.
    for (double t = 0.0; t <= 5.0; t += 0.001) ASSERT_TRUE(body_at_rest(sim.trajectory().eval(t))) << name << " t=" << t;
    for (const ShockHit& h : sc.shocks) EXPECT_GT(h.t_s, 5.0) << name;
    for (const MagnetSpec& m : sc.magnets) EXPECT_TRUE(m.windowed && m.t_on_s >= 5.0) << name;
    for (const FieldOffsetSpec& f : sc.field_offsets) EXPECT_GE(f.start_s, 5.0) << name;
    // The truth file: tool form, written and read back.
    const std::string path = (dir / (std::string(name) + ".t.csv")).string();
    CsvError err;
    TruthCsvWriter w;
    ASSERT_TRUE(w.open(path, err, false, sim.tool_truth())) << err.message;
    std::vector<TruthRow> written;
    SampleRow row;
    TruthRow tr;
    while (!sim.done()) {
      sim.step(row, tr);
      ASSERT_TRUE(tr.tool_form && tr.valid);
      ASSERT_GE(tr.azimuth_deg, 0.0);
      ASSERT_LT(tr.azimuth_deg, 360.0);
      ASSERT_GE(tr.toolface_deg, 0.0);
      ASSERT_LT(tr.toolface_deg, 360.0);
      w.write(tr);
      written.push_back(tr);
    }
    ASSERT_TRUE(w.close(err)) << err.message;
    std::vector<TruthRow> back;
    ASSERT_TRUE(read_truth_csv(path, back, err)) << err.message;
    ASSERT_EQ(back.size(), written.size());
    EXPECT_TRUE(back[100].tool_form);
    EXPECT_TRUE(back[100].valid);
    EXPECT_NEAR(back.back().toolface_deg, written.back().toolface_deg, 1e-6);
    EXPECT_NEAR(back.back().b_ned_m[2], written.back().b_ned_m[2], 1e-9);
  }
  std::filesystem::remove_all(dir);
}

TEST(ProbeSimToolScenarios, SensorsAtRestGiveTheTruthAngles) {
  // Noiseless, at rest: inclination from the accelerometer, the tilt-
  // compensated tool-axis azimuth, and the gravity toolface, which in sensor
  // axes is atan2(f_y, f_z) (h = the part of f = Up across x_s).
  for (const char* name : kToolScenarios) {
    const Scenario sc = builtin(name);
    const Simulator sim(sc, 1001, SimOptions::noiseless());
    const SimRun r = run(sc, 1001, SimOptions::noiseless());
    size_t n = 0;
    double worst = 0.0;
    for (size_t k = 0; k < r.samples.size(); k += 3) {
      if (!body_at_rest(sim.trajectory().eval(r.samples[k].t_s))) continue;
      ++n;
      const TruthRow& t = r.truth[k];
      for (int u = 0; u < 2; ++u) {
        const Vec3 f = v3(unit(r.samples[k], u).accel_g), m = v3(unit(r.samples[k], u).mag_mgauss);
        const double tf = wrap360(std::atan2(f.y, f.z) * kDegPerRad);
        worst = std::max({worst, std::fabs(inclination_deg(f) - t.inclination_deg),
                          std::fabs(wrap180(tool_azimuth_deg(f, m) - t.azimuth_deg)),
                          std::fabs(wrap180(tf - t.toolface_deg))});
      }
    }
    EXPECT_GT(n, 1000u / 3) << name;
    EXPECT_LT(worst, 1e-9) << name;
  }
}

TEST(ProbeSimToolScenarios, DrawsComeFromTheSeedAndTheParamsFileReproducesThem) {
  const Scenario sc = builtin("drilling");
  const Simulator s1(sc, 1, SimOptions{}), s2(sc, 2, SimOptions{});
  const double i1 = s1.resolved().tool.initial_inclination_deg.value();
  const double i2 = s2.resolved().tool.initial_inclination_deg.value();
  EXPECT_NE(i1, i2);
  for (double i : {i1, i2}) {
    EXPECT_GE(i, 120.0);  // MWD 30-60 deg: x_s points down the hole
    EXPECT_LE(i, 150.0);
  }
  EXPECT_FALSE(s1.resolved().tool.initial_inclination_deg.ranged());
  EXPECT_TRUE(sc.tool.initial_inclination_deg.ranged());
  for (const char* name : {"drilling", "freehand"}) {
    const Scenario base = builtin(name);
    const Simulator sim(base, 77, SimOptions{});
    const std::string text = scenario_to_toml(sim.resolved(), 77);
    const Scenario again = parse_scenario(text, "params.toml");
    const SimRun a = run(base, 77, SimOptions{});
    const SimRun b = run(again, 77, SimOptions{});
    ASSERT_EQ(a.samples.size(), b.samples.size());
    for (size_t k = 0; k < a.samples.size(); ++k) {
      ASSERT_EQ(a.samples[k].a->gyro_dps, b.samples[k].a->gyro_dps) << name << " tick " << k;
      ASSERT_EQ(a.samples[k].b->accel_g, b.samples[k].b->accel_g) << name << " tick " << k;
      ASSERT_EQ(a.samples[k].md_m, b.samples[k].md_m);
      ASSERT_EQ(a.truth[k].toolface_deg, b.truth[k].toolface_deg);
    }
    Scenario again_src = Simulator(again, 77, SimOptions{}).resolved();
    again_src.source = sim.resolved().source;
    EXPECT_EQ(scenario_to_toml(again_src, 77), text) << name;
  }
}

TEST(ProbeSimToolScenarios, DrillingRollsAt60RpmAndMoreWithStickSlipAndRestsAtStations) {
  const Scenario sc = builtin("drilling");
  for (uint64_t seed : {1001u, 7u}) {
    const SimRun r = run(sc, seed, SimOptions{});
    const Simulator sim(sc, seed, SimOptions::noiseless());
    double max_roll = 0.0, min_roll_rot1 = 1e9, max_gx = 0.0, max_lat = 0.0, max_hit_b = 0.0;
    for (size_t k = 0; k < r.samples.size(); ++k) {
      const double t = r.samples[k].t_s;
      const BodyState s = sim.trajectory().eval(t);
      const double roll = s.omega_s_radps.x * kDegPerRad;
      max_roll = std::max(max_roll, roll);
      if (t > 20.0 && t < 35.0) min_roll_rot1 = std::min(min_roll_rot1, roll);
      max_gx = std::max(max_gx, std::fabs(r.samples[k].a->gyro_dps[0]));
      const Vec3 acc_s = s.R * s.ref_acc_mps2;  // vibration: across the hole
      max_lat = std::max(max_lat, std::hypot(acc_s.y, acc_s.z) / kG_mps2);
      for (const ShockHit& h : sc.shocks) {
        if (t > h.t_s && t < h.t_s + 0.2) max_hit_b = std::max(max_hit_b, norm(v3(r.samples[k].b->accel_g)));
      }
      // The survey stations: at rest, md constant.
      for (auto [a, b] : {std::pair{0.0, 15.0}, {40.0, 52.0}, {68.0, 80.0}, {103.0, 115.0}}) {
        if (t >= a && t <= b) {
          ASSERT_TRUE(body_at_rest(s)) << "t=" << t;
        }
      }
      if (k > 0) {
        ASSERT_GE(*r.samples[k].md_m, *r.samples[k - 1].md_m);
      }
    }
    // Rotary 1's stick-slip: the rate falls near 0 and rises towards 2x the mean.
    const ToolMotionSpec& rot1 = sim.resolved().tool.motion[0];
    ASSERT_EQ(rot1.kind, ToolMotionKind::kRate);
    const double mean = rot1.rate.value();
    EXPECT_GE(max_roll, 360.0);  // >= 60 rpm
    EXPECT_LT(min_roll_rot1, 0.25 * mean);
    EXPECT_GT(max_gx, 360.0);
    EXPECT_LE(max_gx, 1000.0);
    EXPECT_GT(max_lat, 0.1);
    EXPECT_GT(max_hit_b, 2.0);
    const double md_end = *r.samples.back().md_m;
    EXPECT_GT(md_end, 0.2);
    EXPECT_LT(md_end, 0.8);
    std::printf("[ drilling seed %llu ] incl %.1f (MWD %.1f), rotary 1 mean %.0f rpm stick-slip %.2f at %.2f Hz: "
                "roll %.0f..%.0f deg/s; max roll %.0f deg/s (%.0f rpm); gyro x up to %.1f; lateral %.2f g; "
                "B in hits %.1f g; md %.3f m\n",
                static_cast<unsigned long long>(seed), sim.resolved().tool.initial_inclination_deg.value(),
                180.0 - sim.resolved().tool.initial_inclination_deg.value(), mean / 6.0, rot1.stick_slip.value(),
                rot1.stick_slip_hz.value(), min_roll_rot1, max_roll, max_roll, max_roll / 6.0, max_gx, max_lat,
                max_hit_b, md_end);
    // The slide: toolface held at the drawn set point.
    double set = -1.0;
    for (const ToolMotionSpec& m : sim.resolved().tool.motion) {
      if (m.channel == ToolChannel::kToolface && m.kind == ToolMotionKind::kMove) set = m.to.value();
    }
    ASSERT_GE(set, 0.0);
    for (double t = 56.0; t <= 68.0; t += 0.5) {
      const ToolAnglesDeg a = tool_angles_deg(sim.trajectory().eval(t).R);
      EXPECT_NEAR(wrap180(a.toolface - set), 0.0, 1e-9) << t;
    }
  }
}

TEST(ProbeSimToolScenarios, SweepFreehandRotationRatesAndSizes) {
  struct Stat {
    double max_w_dps = 0.0, max_dyn_g = 0.0, max_disp_m = 0.0, max_gyro = 0.0, max_accel = 0.0;
  };
  std::map<std::string, Stat> st;
  for (const char* name : {"sweep", "freehand", "rotation_magnet"}) {
    const Scenario sc = builtin(name);
    const SimRun r = run(sc, 1001, SimOptions{});
    const Simulator sim(sc, 1001, SimOptions::noiseless());
    Stat& s = st[name];
    for (size_t k = 0; k < r.samples.size(); ++k) {
      const BodyState b = sim.trajectory().eval(r.samples[k].t_s);
      s.max_w_dps = std::max(s.max_w_dps, norm(b.omega_s_radps) * kDegPerRad);
      s.max_disp_m = std::max(s.max_disp_m, norm(b.ref_pos_m));
      for (int u = 0; u < 2; ++u) {
        s.max_dyn_g = std::max(s.max_dyn_g, norm(b.unit_acc_mps2(u)) / kG_mps2);
        for (size_t i = 0; i < 3; ++i) {
          s.max_gyro = std::max(s.max_gyro, std::fabs(unit(r.samples[k], u).gyro_dps[i]));
          s.max_accel = std::max(s.max_accel, std::fabs(unit(r.samples[k], u).accel_g[i]));
        }
      }
    }
    std::printf("[ %s ] max |w| %.0f deg/s, max |a| at an IMU %.2f g, max centre displacement %.2f m, "
                "gyro up to %.1f deg/s, accel up to %.2f g\n",
                name, s.max_w_dps, s.max_dyn_g, s.max_disp_m, s.max_gyro, s.max_accel);
    EXPECT_LT(s.max_gyro, 1000.0) << name;  // inside the ranges
    EXPECT_LT(s.max_accel, 18.0) << name;
  }
  EXPECT_GE(st["sweep"].max_w_dps, 300.0);
  EXPECT_LE(st["sweep"].max_w_dps, 700.0 + 1e-6);
  EXPECT_GE(st["freehand"].max_w_dps, 200.0);
  EXPECT_GE(st["freehand"].max_dyn_g, 2.0);
  EXPECT_GE(st["freehand"].max_disp_m, 0.2);
  // rotation_magnet: 60 deg/s about the vertical (NED down) in the plateau.
  const Scenario rm = builtin("rotation_magnet");
  const Simulator sim(rm, 1, SimOptions::noiseless());
  for (double t = 12.5; t < 55.5; t += 0.731) {
    const BodyState b = sim.trajectory().eval(t);
    const Vec3 w_ned = to_ned(b.R, b.omega_s_radps) * kDegPerRad;
    EXPECT_NEAR(w_ned.z, 60.0, 1e-9);
    EXPECT_NEAR(std::hypot(w_ned.x, w_ned.y), 0.0, 1e-9);
  }
}

TEST(ProbeSimToolScenarios, RotationMagnetDisturbsOnlyImuB) {
  SimOptions magnets_only = SimOptions::noiseless();
  magnets_only.magnets = true;
  const Scenario sc = builtin("rotation_magnet");
  const Simulator sim(sc, 1, magnets_only);
  const SimRun r = run(sc, 1, magnets_only);
  std::array<double, 2> worst{};
  int passes = 0;
  bool near = false;
  for (size_t k = 0; k < r.samples.size(); ++k) {
    const BodyState b = sim.trajectory().eval(r.samples[k].t_s);
    for (int u = 0; u < 2; ++u) {
      const double d = norm(v3(unit(r.samples[k], u).mag_mgauss) - sim.ideal_input(b, u).field_mgauss);
      worst[static_cast<size_t>(u)] = std::max(worst[static_cast<size_t>(u)], d);
      if (u == 1) {
        if (!near && d > 100.0) ++passes;
        near = d > 100.0 ? true : (d < 50.0 ? false : near);
      }
    }
  }
  std::printf("[ rotation_magnet ] disturbance up to %.1f mgauss at A, %.1f at B; B passes it %d times\n", worst[0],
              worst[1], passes);
  EXPECT_LT(worst[0], 5.0);
  EXPECT_GT(worst[1], 100.0);
  EXPECT_GE(passes, 6);
}

TEST(ProbeSimToolScenarios, AxialInterferenceAppearsAfterTheStartDuringATemperatureRamp) {
  SimOptions magnets_only = SimOptions::noiseless();
  magnets_only.magnets = true;
  const Scenario sc = builtin("axial_interference");
  const Simulator sim(sc, 3, magnets_only);
  const SimRun r = run(sc, 3, magnets_only);
  for (size_t k = 0; k < r.samples.size(); k += 5) {
    const double t = r.samples[k].t_s;
    const BodyState b = sim.trajectory().eval(t);
    const Vec3 db = v3(r.samples[k].b->mag_mgauss) - sim.ideal_input(b, 1).field_mgauss;
    const Vec3 da = v3(r.samples[k].a->mag_mgauss) - sim.ideal_input(b, 0).field_mgauss;
    EXPECT_LT(norm(da), 1e-9);
    if (t <= 20.0) {
      EXPECT_LT(norm(db), 1e-9) << t;
    }
    if (t >= 22.0) {
      EXPECT_NEAR(db.x, 35.0, 1e-9) << t;  // along x_s, whatever the attitude
      EXPECT_NEAR(std::hypot(db.y, db.z), 0.0, 1e-9);
    }
  }
  // The temperature ramp and the residual coefficients (sensor errors on).
  const SimRun e = run(sc, 3, SimOptions{});
  EXPECT_NEAR(e.samples[100].a->temp_c, 25.0, 0.3);
  EXPECT_NEAR(e.samples.back().b->temp_c, 75.0, 0.3);
  EXPECT_NEAR(e.resolved.units[0].gyro.tempco, 0.002, 1e-15);
  EXPECT_NEAR(e.resolved.units[1].mag.tempco, -0.04, 1e-15);
  EXPECT_NEAR(e.resolved.units[0].temp.ramp_c, 50.0, 0.0);
}

TEST(ProbeSimToolScenarios, SaturationClipsTheGyroAndTheAccelerometer) {
  const Scenario sc = builtin("saturation");
  const SimRun r = run(sc, 1001, SimOptions{});
  const Simulator sim(sc, 1001, SimOptions::noiseless());
  double max_true = 0.0, max_gx = 0.0, max_acc_a = 0.0, over_s = 0.0;
  size_t clipped_gyro = 0, clipped_acc = 0;
  for (size_t k = 0; k < r.samples.size(); ++k) {
    const double w = sim.trajectory().eval(r.samples[k].t_s).omega_s_radps.x * kDegPerRad;
    max_true = std::max(max_true, std::fabs(w));
    if (std::fabs(w) > 1000.0) over_s += 1.0 / kSampleRate_hz;
    for (int u = 0; u < 2; ++u) {
      const double gx = std::fabs(unit(r.samples[k], u).gyro_dps[0]);
      max_gx = std::max(max_gx, gx);
      if (gx == 1000.0) ++clipped_gyro;
    }
    for (size_t i = 0; i < 3; ++i) {
      const double a = std::fabs(r.samples[k].a->accel_g[i]);
      max_acc_a = std::max(max_acc_a, a);
      if (a == 18.0) ++clipped_acc;
    }
  }
  std::printf("[ saturation ] true roll rate up to %.0f deg/s (%.1f s over 1000), gyro x up to %.2f (%zu clipped "
              "samples), accel A up to %.2f g (%zu clipped)\n",
              max_true, over_s, max_gx, clipped_gyro, max_acc_a, clipped_acc);
  EXPECT_GT(max_true, 1200.0);
  EXPECT_EQ(max_gx, 1000.0);
  EXPECT_GT(clipped_gyro, 1000u);
  EXPECT_EQ(max_acc_a, 18.0);
  EXPECT_GT(clipped_acc, 0u);
}

TEST(ProbeSimToolScenarios, BadToolFilesGiveOneClearLine) {
  const std::string head = "[scenario]\nkind = \"tool\"\nduration_s = 20.0\n";
  struct Case {
    std::string text, needle;
  };
  const std::vector<Case> cases = {
      {head + "[[tool.motion]]\naxis = \"roll\"\nend_s = 3\nto = 1\n", "key 'tool.motion[0].axis'"},
      {head + "[[tool.motion]]\naxis = \"toolface\"\nkind = \"rate\"\nstart_s = 1\nend_s = 5\nrate = 10\n"
              "[[tool.motion]]\naxis = \"toolface\"\nkind = \"rate\"\nstart_s = 4\nend_s = 8\nrate = 10\n",
       "key 'tool.motion': two 'toolface' move/rate segments overlap in time"},
      {head + "[[tool.motion]]\naxis = \"toolface\"\nkind = \"rate\"\nend_s = 5\nrate = 10\nrate_rpm = 3\n",
       "key 'tool.motion[0].rate': give one of rate and rate_rpm"},
      {head + "[[tool.motion]]\naxis = \"north\"\nkind = \"rate\"\nend_s = 5\nrate_rpm = 3\n",
       "key 'tool.motion[0].rate_rpm': only for inclination, azimuth and toolface"},
      {head + "[[tool.motion]]\naxis = \"toolface\"\nkind = \"rate\"\nend_s = 5\nrate = 10\nramp_s = 3\n",
       "key 'tool.motion[0].ramp_s': must be > 0 and at most half the segment"},
      {head + "[[tool.motion]]\naxis = \"east\"\nkind = \"oscillate\"\nend_s = 5\nfreq_hz = 3\n",
       "key 'tool.motion[0].amplitude': give one of amplitude"},
      {head + "[[tool.motion]]\naxis = \"east\"\nkind = \"oscillate\"\nend_s = 5\nfreq_hz = [3, 1]\namplitude = 1\n",
       "key 'tool.motion[0].freq_hz': range [lo, hi] needs lo <= hi"},
      {head + "[[tool.motion]]\naxis = \"east\"\nkind = \"move\"\nend_s = 5\nto = 1\nwrap = true\n",
       "key 'tool.motion[0].wrap': only for inclination"},
      {head + "[[tool.motion]]\naxis = \"east\"\nkind = \"move\"\nend_s = 5\nto = 1\nrate = 3\n",
       "key 'tool.motion[0].rate': unknown key"},
      {head + "[[tool.motion]]\naxis = \"east\"\nend_s = 30\nto = 1\n", "is after the end of the run"},
      {head + "[tool]\ninitial_inclination_deg = [10, 200]\n", "key 'tool.initial_inclination_deg': value out of range"},
      {head + "[tool]\nmd = \"tape\"\n", "key 'tool.md'"},
      {head + "[rig]\nimu_a_m = 0.4\n", "key 'rig': only for kind = \"rig\""},
      {"[scenario]\nkind = \"rig\"\n[tool]\nimu_a_m = [0, 0, 0]\n", "key 'tool': only for kind = \"tool\""},
      {"[scenario]\nkind = \"rig\"\nmounting = \"arm\"\n", "key 'scenario.mounting': 'arm' is not one of 'rig', 'tool'"},
      {head + "[[field_offset]]\nunit = \"b\"\n", "key 'field_offset[0].offset_mgauss': missing"},
      {head + "[imu.temp]\nramp_c = 10\nramp_start_s = 5\nramp_end_s = 5\n",
       "key 'imu.temp.ramp_end_s': must be after ramp_start_s"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_NE(e.find("bad.toml"), std::string::npos) << c.text;
    EXPECT_NE(e.find(c.needle), std::string::npos) << "got: " << e << "\nfor:\n" << c.text;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
}
