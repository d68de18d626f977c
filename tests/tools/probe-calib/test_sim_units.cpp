// The probe-sim changes calibration relies on: per-unit constants come from
// the unit identity (unit_seed), not the run seed; the hand-tumble roll axis
// is kinematically consistent; the calibration scenarios cover the sphere.
#include <gtest/gtest.h>

#include <cmath>

#include "calib_test_util.hpp"
#include "probe_sim/kinematics.hpp"

using namespace calib_test;
namespace ps = probe::sim;

namespace {

ps::Scenario with_iron_sigmas(ps::Scenario sc) {
  for (ps::UnitSpec& u : sc.units) {
    u.mag.hard_iron_sigma = 5.0;
    u.mag.soft_iron_sigma = 0.01;
  }
  return sc;
}

void expect_same_constants(const ps::SensorSpec& a, const ps::SensorSpec& b) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.scale_factor[i], b.scale_factor[i]);
    EXPECT_EQ(a.hard_iron[i], b.hard_iron[i]);
    EXPECT_EQ(a.soft_iron.row[static_cast<size_t>(i)][i], b.soft_iron.row[static_cast<size_t>(i)][i]);
  }
  EXPECT_EQ(a.misalignment_deg, b.misalignment_deg);
}

}  // namespace

TEST(CalibrationSim, UnitConstantsFollowTheUnitNotTheRun) {
  const ps::Scenario sc = with_iron_sigmas(builtin("case1"));
  const ps::Scenario r1 = ps::Simulator(sc, 1).resolved();
  const ps::Scenario r2 = ps::Simulator(sc, 2).resolved();
  for (size_t u = 0; u < 2; ++u) {
    expect_same_constants(r1.units[u].gyro, r2.units[u].gyro);
    expect_same_constants(r1.units[u].accel, r2.units[u].accel);
    expect_same_constants(r1.units[u].mag, r2.units[u].mag);
    // The turn-on bias is run-to-run repeatability: it follows the run seed.
    EXPECT_NE(r1.units[u].gyro.bias.x, r2.units[u].gyro.bias.x);
    EXPECT_NE(r1.units[u].accel.bias.y, r2.units[u].accel.bias.y);
    EXPECT_NE(r1.units[u].gyro.scale_factor.x, 0.0);
  }
  EXPECT_EQ(r1.units[0].unit_seed, ps::kDefaultUnitSeed[0]);
  EXPECT_EQ(r1.units[1].unit_seed, ps::kDefaultUnitSeed[1]);
  EXPECT_NE(r1.units[0].gyro.scale_factor.x, r1.units[1].gyro.scale_factor.x);
  // Another unit (serial) has other constants; the drawn part follows the
  // unit in either slot (the explicit per-slot values, e.g. unit A's eq 3.3.9
  // hard iron, stay with the slot's scenario keys).
  ps::Scenario other = sc;
  other.units[0].unit_seed = ps::kDefaultUnitSeed[1];
  const ps::Scenario r3 = ps::Simulator(other, 1).resolved();
  expect_same_constants(r3.units[0].gyro, r1.units[1].gyro);
  expect_same_constants(r3.units[0].accel, r1.units[1].accel);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r3.units[0].mag.hard_iron[i] - sc.units[0].mag.hard_iron[i],
                r1.units[1].mag.hard_iron[i] - sc.units[1].mag.hard_iron[i], 1e-12);
  }
  EXPECT_NE(r3.units[0].gyro.scale_factor.x, r1.units[0].gyro.scale_factor.x);
}

TEST(CalibrationSim, UnitSeedIsAScenarioKeyAndRoundTrips) {
  const ps::Scenario sc = ps::parse_scenario(
      "[scenario]\nkind = \"rig\"\nduration_s = 5.0\n[imu.a]\nunit_seed = 777\n[imu.b]\nunit_seed = 778\n", "u.toml");
  EXPECT_EQ(sc.units[0].unit_seed, 777u);
  EXPECT_EQ(sc.units[1].unit_seed, 778u);
  const ps::Simulator sim(sc, 3);
  const ps::Scenario again = ps::parse_scenario(ps::scenario_to_toml(sim.resolved(), 3), "params.toml");
  EXPECT_EQ(again.units[0].unit_seed, 777u);
  EXPECT_THROW(ps::parse_scenario("[scenario]\nduration_s = 5.0\n[imu.a]\nunit_seed = -1\n", "bad.toml"),
               ps::ScenarioError);
  EXPECT_THROW(ps::parse_scenario("[scenario]\nduration_s = 5.0\n[imu.a]\nunit_seed = 1.5\n", "bad.toml"),
               ps::ScenarioError);
}

TEST(CalibrationSim, HandTumbleRollIsKinematicallyConsistent) {
  // dC/dt = C [w]x with C = Rᵀ (v_ned = C v_s) and w the modelled body rate,
  // on the tumble (all three axes moving); the IMUs stay on the arm axis.
  const ps::Scenario sc = builtin("tumble");
  ps::Simulator sim(sc, 1, ps::SimOptions::noiseless());
  const ps::Trajectory& tr = sim.trajectory();
  const double h = 1e-5;
  double max_err = 0.0, max_rate = 0.0, max_roll = 0.0;
  for (double t = 0.0; t < sc.duration_s; t += 0.37) {
    const ps::BodyState s = tr.eval(t);
    const ps::Mat3 Cp = tr.eval(t + h).R.transposed(), Cm = tr.eval(t - h).R.transposed();
    const ps::Mat3 C = s.R.transposed();
    const ps::Vec3 w = ps::body_rate_radps(s.ang);
    max_rate = std::max(max_rate, ps::norm(w));
    max_roll = std::max(max_roll, std::fabs(s.ang.roll));
    for (int col = 0; col < 3; ++col) {
      // Column j of dC/dt = C (w x e_j).
      ps::Vec3 ej;
      ej[col] = 1.0;
      const ps::Vec3 pred = C * ps::cross(w, ej);
      for (int row = 0; row < 3; ++row) {
        const double num = (Cp.row[static_cast<size_t>(row)][col] - Cm.row[static_cast<size_t>(row)][col]) / (2 * h);
        max_err = std::max(max_err, std::fabs(num - pred[row]));
      }
    }
    // Rows stay orthonormal and right-handed.
    EXPECT_NEAR(ps::dot(ps::cross(s.R.row[0], s.R.row[1]), s.R.row[2]), 1.0, 1e-12);
  }
  std::printf("[ tumble ] dC/dt vs C[w]x: max error %.2e rad/s (max rate %.3f rad/s, max |roll| %.0f deg)\n", max_err,
              max_rate, max_roll * 180.0 / 3.14159265358979);
  EXPECT_LT(max_err, 1e-6);
  EXPECT_GT(max_roll, 1.0);
}

TEST(CalibrationSim, TumbleCoversTheSphereForFieldAndGravity) {
  const SimRun r = simulate(builtin("tumble"), 4, ps::SimOptions::noiseless());
  std::vector<V3> m, f;
  for (const probe::SampleRow& row : r.samples) {
    m.emplace_back(row.a->mag_mgauss[0], row.a->mag_mgauss[1], row.a->mag_mgauss[2]);
    f.emplace_back(row.a->accel_g[0], row.a->accel_g[1], row.a->accel_g[2]);
  }
  const probe::calib::Coverage cm = probe::calib::sphere_coverage(m, V3::Zero());
  const probe::calib::Coverage cf = probe::calib::sphere_coverage(f, V3::Zero());
  std::printf("[ tumble ] coverage of 26 direction bins: field %.2f, gravity %.2f\n", cm.fraction, cf.fraction);
  EXPECT_EQ(cm.fraction, 1.0);
  EXPECT_EQ(cf.fraction, 1.0);
  // The level turn keeps one tilt: x_s horizontal after 13 s.
  const SimRun lt = simulate(builtin("level_turn"), 4, ps::SimOptions::noiseless());
  EXPECT_NEAR(lt.truth.back().inclination_deg, 90.0, 1e-12);
  EXPECT_NEAR(lt.truth.back().azimuth_deg, 90.0, 1e-9);
}
