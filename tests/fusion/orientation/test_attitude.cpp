// Inclination, tilt-compensated azimuths and toolfaces at any attitude
// (fusion/attitude.hpp), against exact sensor vectors from probe-sim's
// kinematics (DESIGN.md §4 axes).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fusion/attitude.hpp"
#include "helpers.hpp"
#include "probe_sim/kinematics.hpp"

using namespace fusion;
using probe::sim::Mat3;
using probe::sim::Vec3;

namespace {
const Vec3 kFieldNed{161.15, 0.0, 537.61};  // Calgary, mgauss (DESIGN.md §4)
const Vec3 kUpForceNed{0.0, 0.0, -1.0};     // specific force at rest, g

Vec3f to_f(const Vec3& v) { return {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)}; }

// Rotation about x_s by phi (a roll the rig cannot make): rows are the new sensor axes in NED.
Mat3 roll(const Mat3& R, double phi) {
  const Vec3 x = R.row[0], y = R.row[1], z = R.row[2];
  const double c = std::cos(phi), s = std::sin(phi);
  return Mat3{{x, c * y + s * z, c * z - s * y}};
}
}  // namespace

TEST(Attitude, RigGridExact) {
  const double incs[] = {0.0, 0.01, 0.5, 1.0, 5.0, 30.0, 45.0, 89.5, 90.0, 90.5, 135.0, 175.0, 179.5, 180.0};
  const double azis[] = {0.0, 0.3, 45.0, 90.0, 179.9, 180.0, 270.0, 359.7};
  double worst_inc = 0.0, worst_azi = 0.0, worst_tool = 0.0;
  for (double ty : incs) {
    for (double tz : azis) {
      const Mat3 R = probe::sim::sensor_axes(ty * probe::sim::kRadPerDeg, tz * probe::sim::kRadPerDeg);
      const AttitudeFix fx = attitude_fix(to_f(R * kUpForceNed), to_f(R * kFieldNed));
      ASSERT_TRUE(fx.inclination_valid());
      ASSERT_TRUE(fx.rig_azimuth_valid()) << ty << " " << tz;  // defined with the arm vertical too
      worst_inc = std::fmax(worst_inc, std::fabs(static_cast<double>(fx.rig_inclination_deg) - ty));
      EXPECT_NEAR(fx.mwd_inclination_deg, 180.0 - ty, 0.01);
      worst_azi = std::fmax(worst_azi, std::fabs(orient_test::circ_err(fx.rig_azimuth_deg, tz)));
      EXPECT_GE(fx.rig_azimuth_deg, 0.0f);
      EXPECT_LT(fx.rig_azimuth_deg, 360.0f);
      if (ty >= 5.0 && ty <= 175.0) {
        ASSERT_TRUE(fx.tool_azimuth_valid());
        worst_tool = std::fmax(worst_tool, std::fabs(orient_test::circ_err(fx.tool_azimuth_deg, tz)));
      } else if (ty < 4.9 || ty > 175.1) {
        EXPECT_TRUE(fx.flags & kAttToolVertical) << ty;
        EXPECT_FALSE(fx.tool_azimuth_valid());
      } else {
        // within 0.1 deg of the 5 deg limit: either is fine
      }
      EXPECT_NEAR(fx.dip_deg, 73.31, 0.01);
    }
  }
  std::printf("[attitude grid] worst |err|: inclination %.2e deg, rig azimuth %.2e deg, tool azimuth %.2e deg\n",
              worst_inc, worst_azi, worst_tool);
  EXPECT_LT(worst_inc, 0.01);
  EXPECT_LT(worst_azi, 0.01);
  EXPECT_LT(worst_tool, 0.01);
}

TEST(Attitude, EquationTwoTenIsTheLevelCase) {
  // Arm horizontal, z_s up: the tilt-compensated result equals eq 2.10 on the
  // two horizontal axes; tilted, eq 2.10 is wrong and ours is not.
  const Mat3 R = probe::sim::sensor_axes(90.0 * probe::sim::kRadPerDeg, 30.0 * probe::sim::kRadPerDeg);
  const Vec3 b = R * kFieldNed;
  const AttitudeFix fx = attitude_fix(to_f(R * kUpForceNed), to_f(b));
  // Level: B_sx = Bh cos 30, B_sy = Bh sin 30 with these axes, so eq 2.10 is atan2(B_sy, B_sx).
  const double eq210 = probe::sim::wrap360(std::atan2(b.y, b.x) * probe::sim::kDegPerRad);
  EXPECT_NEAR(orient_test::circ_err(fx.tool_azimuth_deg, eq210), 0.0, 0.01);
  const Mat3 T = probe::sim::sensor_axes(60.0 * probe::sim::kRadPerDeg, 30.0 * probe::sim::kRadPerDeg);
  const Vec3 bt = T * kFieldNed;
  const double eq210_tilted = probe::sim::wrap360(std::atan2(bt.y, bt.x) * probe::sim::kDegPerRad);
  const AttitudeFix ft = attitude_fix(to_f(T * kUpForceNed), to_f(bt));
  EXPECT_NEAR(orient_test::circ_err(ft.tool_azimuth_deg, 30.0), 0.0, 0.01);
  EXPECT_GT(std::fabs(orient_test::circ_err(eq210_tilted, 30.0)), 5.0);
}

TEST(Attitude, ArbitraryAttitudeWithRoll) {
  // A free tool (roll about x_s): tool azimuth and the heading of y_s stay exact.
  double worst = 0.0;
  for (double ty : {10.0, 60.0, 90.0, 120.0, 170.0}) {
    for (double tz : {0.0, 100.0, 359.0}) {
      for (double phi : {-170.0, -60.0, 0.0, 30.0, 80.0}) {
        const Mat3 R = roll(probe::sim::sensor_axes(ty * probe::sim::kRadPerDeg, tz * probe::sim::kRadPerDeg),
                            phi * probe::sim::kRadPerDeg);
        const AttitudeFix fx = attitude_fix(to_f(R * kUpForceNed), to_f(R * kFieldNed));
        const Vec3 x = R.row[0], y = R.row[1];
        const double tool = probe::sim::wrap360(std::atan2(x.y, x.x) * probe::sim::kDegPerRad);
        const double rig = probe::sim::wrap360(std::atan2(y.x, -y.y) * probe::sim::kDegPerRad);
        ASSERT_TRUE(fx.tool_azimuth_valid());
        worst = std::fmax(worst, std::fabs(orient_test::circ_err(fx.tool_azimuth_deg, tool)));
        if (fx.rig_azimuth_valid()) worst = std::fmax(worst, std::fabs(orient_test::circ_err(fx.rig_azimuth_deg, rig)));
        EXPECT_NEAR(fx.rig_inclination_deg, ty, 0.01);  // roll about x_s keeps theta_y
        // Gravity toolface: a roll of +phi from the rig's z_s-up attitude is GTF = phi.
        if (fx.gravity_toolface_valid() && std::fabs(ty - 90.0) < 1e-9) {
          EXPECT_NEAR(orient_test::circ_err(fx.gravity_toolface_deg, phi), 0.0, 0.01) << phi;
        }
      }
    }
  }
  EXPECT_LT(worst, 0.01);
  // y_s vertical (tool horizontal, rolled 90 deg): the rig azimuth is flagged, the tool azimuth is fine.
  const Mat3 R = roll(probe::sim::sensor_axes(90.0 * probe::sim::kRadPerDeg, 40.0 * probe::sim::kRadPerDeg),
                      90.0 * probe::sim::kRadPerDeg);
  const AttitudeFix fx = attitude_fix(to_f(R * kUpForceNed), to_f(R * kFieldNed));
  EXPECT_TRUE(fx.flags & kAttRigAxisVertical);
  EXPECT_FALSE(fx.rig_azimuth_valid());
  EXPECT_TRUE(fx.tool_azimuth_valid());
  EXPECT_NEAR(orient_test::circ_err(fx.tool_azimuth_deg, 40.0), 0.0, 0.01);
}

TEST(Attitude, MagneticToolfaceVerticalToolAndDeclination) {
  // Tool pointing down (MWD inclination 0), z_s at azimuth alpha: MTF = alpha.
  for (double alpha : {0.0, 33.0, 200.0}) {
    const double a = alpha * probe::sim::kRadPerDeg;
    const Vec3 x{0, 0, 1}, z{std::cos(a), std::sin(a), 0};
    const Mat3 R{{x, probe::sim::cross(z, x), z}};
    const AttitudeFix fx = attitude_fix(to_f(R * kUpForceNed), to_f(R * kFieldNed), 10.0f);
    EXPECT_NEAR(fx.mwd_inclination_deg, 0.0, 0.01);
    EXPECT_TRUE(fx.magnetic_toolface_valid());
    EXPECT_NEAR(orient_test::circ_err(fx.magnetic_toolface_deg, alpha), 0.0, 0.01);
    EXPECT_FALSE(fx.gravity_toolface_valid());  // high side undefined at vertical
    EXPECT_FALSE(fx.tool_azimuth_valid());
    // Rig azimuth (heading of y_s) + declination 10.
    const double rig = probe::sim::wrap360(std::atan2(R.row[1].x, -R.row[1].y) * probe::sim::kDegPerRad) + 10.0;
    EXPECT_NEAR(orient_test::circ_err(fx.rig_azimuth_deg, rig), 0.0, 0.01);
  }
}

TEST(Attitude, DegenerateInputsAreFlaggedAndFinite) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const Vec3f good_f{0, 0, 1}, good_b{100, 0, -500};
  struct Case { Vec3f f, b; uint32_t expect; };
  const Case cases[] = {
      {{0, 0, 0}, good_b, kAttNoGravity},
      {{nan, 0, 1}, good_b, kAttNonFinite},
      {good_f, {0, inf, 0}, kAttNonFinite},
      {good_f, {0, 0, 0}, kAttNoField},
      {good_f, {0, 0, -500}, kAttNoHorizontalField},  // field parallel to gravity
      {{1e30f, 1e30f, 1e30f}, {1e30f, -1e30f, 3e38f}, 0u},
      {{1e-30f, 0, 0}, good_b, kAttNoGravity},
  };
  for (const Case& c : cases) {
    const AttitudeFix fx = attitude_fix(c.f, c.b);
    if (c.expect) {
      EXPECT_TRUE(fx.flags & c.expect);
    }
    for (float v : {fx.rig_inclination_deg, fx.mwd_inclination_deg, fx.rig_azimuth_deg, fx.tool_azimuth_deg,
                    fx.gravity_toolface_deg, fx.magnetic_toolface_deg, fx.gravity_g, fx.field_mgauss,
                    fx.horizontal_field_mgauss, fx.dip_deg})
      EXPECT_TRUE(std::isfinite(v));
  }
}

// The flag thresholds (sin of each limit angle, fusion/attitude.cpp
// sin_limit's series) against the exact angle: x_s 0.01 deg inside the limit
// from vertical is flagged, 0.01 deg outside is not, for every limit from 0.5
// to 89 deg, and limits above 89 deg act as 89.
TEST(Attitude, SinLimitOfEveryClampedAngle) {
  constexpr double kPi = 3.14159265358979323846;
  const auto flags_at = [](double theta_deg, float limit_deg) {
    AttitudeLimits lim;
    lim.toolface_min_deg = limit_deg;
    lim.tool_vertical_deg = limit_deg;
    const double t = theta_deg * kPi / 180.0;
    // x_s theta from up; the field across x_s so only the gravity flags move.
    return attitude_fix({static_cast<float>(std::cos(t)), static_cast<float>(std::sin(t)), 0.0f}, {0, 0, 500}, 0.0f,
                        lim)
        .flags;
  };
  for (int k = 1; k <= 178; ++k) {
    const float limit = 0.5f * static_cast<float>(k);
    const uint32_t in = flags_at(static_cast<double>(limit) - 0.01, limit),
                   out = flags_at(static_cast<double>(limit) + 0.01, limit);
    EXPECT_TRUE(in & kAttToolfaceUndefined) << limit;
    EXPECT_TRUE(in & kAttToolVertical) << limit;
    EXPECT_FALSE(out & kAttToolfaceUndefined) << limit;
    EXPECT_FALSE(out & kAttToolVertical) << limit;
  }
  EXPECT_TRUE(flags_at(88.99, 120.0f) & kAttToolVertical);
  EXPECT_FALSE(flags_at(89.01, 120.0f) & kAttToolVertical);
}
