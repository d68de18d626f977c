// fusion::Ahrs and fuse_units on synthetic motion: the attitude is given by
// tool inclination, azimuth and toolface as functions of time; the sensors
// see its exact body rates (central differences of the rotation in double),
// the specific force (Up in sensor axes, plus any translation) and the
// Earth field, with white noise and a constant gyro bias.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "fusion/ahrs.hpp"

namespace {

using fusion::Ahrs;
using fusion::AhrsInput;
using fusion::Vec3f;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1.0 / 204.8;

struct M3 {
  double c[3][3];  // columns: sensor x, y, z in NED
};

struct Angles {
  double inc_deg, az_deg, tf_deg;
};

// Sensor -> NED for a tool attitude (DESIGN.md §4): x_s at inclination
// (from Up) and azimuth, z_s at the toolface from the high side.
M3 attitude(const Angles& a) {
  const double i = a.inc_deg * kPi / 180, z = a.az_deg * kPi / 180, t = a.tf_deg * kPi / 180;
  const double x[3] = {std::sin(i) * std::cos(z), std::sin(i) * std::sin(z), -std::cos(i)};
  // High side: Up minus its x component, normalised (inclination kept away from 0/180 by callers).
  double h[3] = {0, 0, -1};
  const double ux = -x[2];
  for (int k = 0; k < 3; ++k) h[k] -= ux * x[k];
  const double hn = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
  for (double& v : h) v /= hn;
  const double xh[3] = {x[1] * h[2] - x[2] * h[1], x[2] * h[0] - x[0] * h[2], x[0] * h[1] - x[1] * h[0]};
  double zz[3], y[3];
  for (int k = 0; k < 3; ++k) zz[k] = std::cos(t) * h[k] + std::sin(t) * xh[k];
  y[0] = zz[1] * x[2] - zz[2] * x[1];
  y[1] = zz[2] * x[0] - zz[0] * x[2];
  y[2] = zz[0] * x[1] - zz[1] * x[0];
  M3 m;
  for (int k = 0; k < 3; ++k) {
    m.c[0][k] = x[k];
    m.c[1][k] = y[k];
    m.c[2][k] = zz[k];
  }
  return m;
}

// NED vector into sensor axes (R^T v).
void to_sensor(const M3& m, const double v[3], double out[3]) {
  for (int j = 0; j < 3; ++j) out[j] = m.c[j][0] * v[0] + m.c[j][1] * v[1] + m.c[j][2] * v[2];
}

// Body rate (deg/s) of the attitude path at t: vee(R^T dR/dt), central differences.
void body_rate(const std::function<Angles(double)>& path, double t, double w_dps[3]) {
  const double h = 1e-5;
  const M3 a = attitude(path(t - h)), b = attitude(path(t + h)), r = attitude(path(t));
  double d[3][3];  // d[j][k]: column j, NED component k of dR/dt
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 3; ++k) d[j][k] = (b.c[j][k] - a.c[j][k]) / (2 * h);
  // (R^T dR)_{ij} = col_i . dcol_j; omega = ((R^T dR)_32, (R^T dR)_13, (R^T dR)_21).
  auto rt = [&](int i, int j) { return r.c[i][0] * d[j][0] + r.c[i][1] * d[j][1] + r.c[i][2] * d[j][2]; };
  w_dps[0] = rt(2, 1) * 180 / kPi;
  w_dps[1] = rt(0, 2) * 180 / kPi;
  w_dps[2] = rt(1, 0) * 180 / kPi;
}

struct Motion {
  std::function<Angles(double)> path;
  double seconds = 60;
  double gyro_noise_dps = 0.2, accel_noise_g = 0.002, mag_noise_mgauss = 2.4;
  double bias_dps[3] = {0.0, 0.0, 0.0};
  double bias_step_at_s = -1, bias_step_dps[3] = {0.0, 0.0, 0.0};  // a bias step (a hit's shift) at that time
  double gyro_scale_x = 0.0;  // the x gyro reads (1 + this) times the rate
  double field_ned_mgauss[3] = {161.15, 0.0, 537.61};  // Calgary: Bh 16115 nT, down 53761 nT
  double field_scale_after_s = -1, field_scale = 1;    // the field scaled from that time on
  double gyro_clip_dps = 1e9;                           // the gyro's range
  /// Extra field in sensor axes (a magnet, a magnetised string) at t.
  std::function<void(double t, double m[3])> mag_extra;
  /// Extra specific force in sensor axes at t (translation, hits).
  std::function<void(double t, double f[3])> accel_extra;
  double score_from_s = 10;
  uint32_t seed = 1;
  double gap_from_s = -1, gap_s = 0;  // no samples (invalid inputs) over [from, from + gap)
};

struct Scores {
  double az_rms = 0, inc_rms = 0, tf_rms = 0, az_max = 0;
  fusion::AhrsOutput last;
  uint32_t new_field_ticks = 0, rest_ticks = 0;
  // After the gap: the largest azimuth or inclination error of a tick that
  // says both valid, and the ticks flagged lost.
  double worst_valid_after_gap = 0;
  uint32_t lost_ticks = 0;
};

double cdiff(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d <= -180) d += 360;
  if (d > 180) d -= 360;
  return d;
}

Scores run(const Motion& r, Ahrs::Settings s = {}) {
  s.earth_rate = false;
  Ahrs f;
  f.init(s);
  std::mt19937 rng(r.seed);
  std::normal_distribution<double> n01(0, 1);
  Scores sc;
  double saz = 0, sinc = 0, stf = 0;
  long n = 0;
  const long ticks = static_cast<long>(r.seconds / kDt);
  for (long k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * kDt;
    const Angles a = r.path(t);
    const M3 m = attitude(a);
    double w[3] = {0, 0, 0}, f_s[3], b_s[3];
    // The rate sample is the mean over the tick ending at t (four
    // sub-interval midpoints, as probe-sim and the device's decimation);
    // the accelerometer and magnetometer samples are the instant's.
    for (int j = 0; j < 4; ++j) {
      double wj[3];
      body_rate(r.path, t - (j + 0.5) * kDt / 4, wj);
      for (int i = 0; i < 3; ++i) w[i] += 0.25 * wj[i];
    }
    const double up[3] = {0, 0, -1};
    to_sensor(m, up, f_s);
    double field[3] = {r.field_ned_mgauss[0], r.field_ned_mgauss[1], r.field_ned_mgauss[2]};
    if (r.field_scale_after_s >= 0 && t >= r.field_scale_after_s)
      for (double& v : field) v *= r.field_scale;
    to_sensor(m, field, b_s);
    double fx[3] = {0, 0, 0}, mx[3] = {0, 0, 0};
    if (r.accel_extra) r.accel_extra(t, fx);
    if (r.mag_extra) r.mag_extra(t, mx);
    AhrsInput in;
    auto clip = [&r](double v) { return std::max(-r.gyro_clip_dps, std::min(r.gyro_clip_dps, v)); };
    double b[3] = {r.bias_dps[0], r.bias_dps[1], r.bias_dps[2]};
    if (r.bias_step_at_s >= 0 && t >= r.bias_step_at_s)
      for (int i = 0; i < 3; ++i) b[i] += r.bias_step_dps[i];
    in.gyro_dps = Vec3f{float(clip((1.0 + r.gyro_scale_x) * w[0] + b[0] + r.gyro_noise_dps * n01(rng))),
                        float(clip(w[1] + b[1] + r.gyro_noise_dps * n01(rng))),
                        float(clip(w[2] + b[2] + r.gyro_noise_dps * n01(rng)))};
    in.accel_g = Vec3f{float(f_s[0] + fx[0] + r.accel_noise_g * n01(rng)),
                       float(f_s[1] + fx[1] + r.accel_noise_g * n01(rng)),
                       float(f_s[2] + fx[2] + r.accel_noise_g * n01(rng))};
    in.mag_mgauss = Vec3f{float(b_s[0] + mx[0] + r.mag_noise_mgauss * n01(rng)),
                          float(b_s[1] + mx[1] + r.mag_noise_mgauss * n01(rng)),
                          float(b_s[2] + mx[2] + r.mag_noise_mgauss * n01(rng))};
    in.valid = !(r.gap_from_s >= 0 && t >= r.gap_from_s && t < r.gap_from_s + r.gap_s);
    f.update(in);
    if (!in.valid) continue;
    const fusion::AhrsOutput& o = f.output();
    if (r.gap_from_s >= 0 && t >= r.gap_from_s) {
      if (o.flags & fusion::kAhrsLost) ++sc.lost_ticks;
      if (o.angles.azimuth_valid && o.angles.inclination_valid) {
        sc.worst_valid_after_gap =
            std::max({sc.worst_valid_after_gap, std::fabs(cdiff(o.angles.azimuth_deg, a.az_deg)),
                      std::fabs(static_cast<double>(o.angles.inclination_deg) - a.inc_deg)});
      }
    }
    if (o.flags & fusion::kAhrsNewField) ++sc.new_field_ticks;
    if (o.flags & fusion::kAhrsRest) ++sc.rest_ticks;
    if (t < r.score_from_s) continue;
    const double ea = cdiff(o.angles.azimuth_deg, a.az_deg);
    const double ei = static_cast<double>(o.angles.inclination_deg) - a.inc_deg;
    const double et = cdiff(o.angles.toolface_deg, a.tf_deg);
    saz += ea * ea;
    sinc += ei * ei;
    stf += et * et;
    sc.az_max = std::max(sc.az_max, std::fabs(ea));
    ++n;
  }
  const double nd = static_cast<double>(n);
  sc.az_rms = std::sqrt(saz / nd);
  sc.inc_rms = std::sqrt(sinc / nd);
  sc.tf_rms = std::sqrt(stf / nd);
  sc.last = f.output();
  return sc;
}

TEST(ToolAngles, HandComputedAttitudes) {
  // Horizontal, pointing east, z_s up: inclination 90, azimuth 90, toolface 0.
  for (const Angles a : {Angles{90, 90, 0}, Angles{90, 90, 90}, Angles{30, 200, 270}, Angles{150, 10, 135}}) {
    const M3 m = attitude(a);
    const Vec3f n{float(m.c[0][0]), float(m.c[1][0]), float(m.c[2][0])};  // NED north in sensor axes
    const Vec3f e{float(m.c[0][1]), float(m.c[1][1]), float(m.c[2][1])};
    const Vec3f d{float(m.c[0][2]), float(m.c[1][2]), float(m.c[2][2])};
    const fusion::ToolAngles t = fusion::tool_angles(fusion::quat_from_ned_axes(n, e, d), 0.0f, 5.0f);
    EXPECT_NEAR(t.inclination_deg, a.inc_deg, 1e-3);
    EXPECT_NEAR(cdiff(t.azimuth_deg, a.az_deg), 0.0, 1e-3);
    EXPECT_NEAR(cdiff(t.toolface_deg, a.tf_deg), 0.0, 1e-3);
    EXPECT_TRUE(t.azimuth_valid && t.toolface_valid);
  }
  // Horizontal east rolled so that z_s points south (y_s up): by the formula,
  // h = Up, z_s = -North... toolface = atan2(x . (h x z), h . z) = atan2(1, 0) = 90.
  const M3 m = attitude(Angles{90, 90, 90});
  EXPECT_NEAR(m.c[2][0], -1.0, 1e-12);  // z_s is south
  // Declination turns the azimuth; near vertical the azimuth is not valid.
  const M3 v = attitude(Angles{3, 40, 10});
  const fusion::ToolAngles t = fusion::tool_angles(
      fusion::quat_from_ned_axes(Vec3f{float(v.c[0][0]), float(v.c[1][0]), float(v.c[2][0])},
                                 Vec3f{float(v.c[0][1]), float(v.c[1][1]), float(v.c[2][1])},
                                 Vec3f{float(v.c[0][2]), float(v.c[1][2]), float(v.c[2][2])}),
      10.0f, 5.0f);
  EXPECT_FALSE(t.azimuth_valid);
  EXPECT_FALSE(t.toolface_valid);
  EXPECT_TRUE(t.magnetic_toolface_valid);
}

TEST(Ahrs, StaticAtAnyAttitude) {
  for (const Angles a : {Angles{60, 123, 200}, Angles{20, 300, 45}, Angles{120, 5, 330}}) {
    Motion r;
    r.path = [a](double) { return a; };
    r.seconds = 30;
    const Scores s = run(r);
    EXPECT_LT(s.az_rms, 0.15) << a.inc_deg;
    EXPECT_LT(s.inc_rms, 0.05) << a.inc_deg;
    EXPECT_LT(s.tf_rms, 0.15) << a.inc_deg;
    EXPECT_TRUE(s.last.flags & fusion::kAhrsRest);
  }
}

TEST(Ahrs, DrillingRotationAboutTheToolAxis) {
  // 600 deg/s (100 rpm) about x_s at 45 deg inclination, with stick-slip
  // (the rate swinging 240..960 deg/s at 0.5 Hz, inside the 1000 deg/s
  // range), after a 5 s rest.
  Motion r;
  r.path = [](double t) {
    const double spin = t < 5 ? 0.0 : 600.0 * (t - 5) - 0.6 * 600.0 / (2 * kPi * 0.5) * std::sin(2 * kPi * 0.5 * (t - 5));
    return Angles{45, 70, std::fmod(spin, 360.0)};
  };
  r.bias_dps[0] = 0.2;
  r.bias_dps[2] = -0.3;
  r.seconds = 60;
  const Scores s = run(r);
  EXPECT_LT(s.az_rms, 0.5);
  EXPECT_LT(s.inc_rms, 0.2);
  EXPECT_LT(s.tf_rms, 1.0);
}

TEST(Ahrs, LearnsTheToolAxisGyroScaleWhileSpinning) {
  // 800 deg/s about x_s (+-15 % stick-slip at 0.3 Hz, inside the gyro's
  // range) at 50 deg inclination, with an x gyro scale error of +-5e-4: the
  // roll 0.4 deg/s wrong, which the tilt correction turns into azimuth
  // drift. Without the scale state the azimuth is 2.2 deg RMS off; learnt,
  // the scale comes within 1e-4 and the azimuth within 0.3 deg. An exact
  // gyro learns no scale.
  for (const double scale : {5e-4, -5e-4, 0.0}) {
    Motion r;
    r.path = [](double t) {
      const double spin =
          t < 5 ? 0.0 : 800.0 * (t - 5) - 0.15 * 800.0 / (2 * kPi * 0.3) * std::sin(2 * kPi * 0.3 * (t - 5));
      return Angles{50, 200, std::fmod(spin, 360.0)};
    };
    r.gyro_scale_x = scale;
    r.seconds = 120;
    r.score_from_s = 60;
    Ahrs::Settings fixed;
    fixed.scale_min_rate_dps = 1e4f;  // never spinning fast enough: no scale learnt
    const Scores learnt = run(r), not_learnt = run(r, fixed);
    EXPECT_NEAR(learnt.last.scale_error_x, scale, scale == 0.0 ? 3e-5 : 1e-4) << scale;
    EXPECT_EQ(not_learnt.last.scale_error_x, 0.0f);
    EXPECT_LT(learnt.az_rms, 0.3) << scale;
    if (scale != 0.0) {
      EXPECT_GT(not_learnt.az_rms, 1.0) << scale;
      EXPECT_LT(learnt.tf_rms, 0.2) << scale;
    }
  }
}

TEST(Ahrs, AClippedGyroDoesNotLoseTheAttitude) {
  // 1300 deg/s about x_s for 8 s, the gyro clipping at its 1000 deg/s: the
  // strapdown alone would lose 300 deg/s of roll; the filter takes the
  // accelerometer's and magnetometer's attitude while it clips.
  Motion r;
  r.path = [](double t) {
    const double spin = t < 10 ? 0.0 : (t < 18 ? 1300.0 * (t - 10) : 1300.0 * 8);
    return Angles{60, 200, std::fmod(spin, 360.0)};
  };
  r.gyro_clip_dps = 1000;
  r.seconds = 30;
  r.score_from_s = 10;
  const Scores s = run(r);
  EXPECT_LT(s.az_rms, 2.0);
  EXPECT_LT(s.tf_rms, 3.0);
  EXPECT_LT(s.inc_rms, 1.0);
  EXPECT_GT(s.last.saturated_ticks, 7u * 204u);
}

Motion sweep_run();

// A bit hit on a tool at rest: a 48 Hz ring of 5 g decaying over 80 ms
// with a 1 g, 30 ms push under it (the mean a real hit leaves).
void hit_at(double t0, double t, double f[3]) {
  const double dt = t - t0;
  if (dt < 0 || dt > 0.5) return;
  const double ring = 5.0 * std::exp(-dt / 0.08) * std::sin(2 * kPi * 48.0 * dt);
  const double push = dt < 0.03 ? 1.0 : 0.0;
  f[1] += ring + push;
  f[2] += 0.5 * ring;
}

TEST(Ahrs, AHitIsFlaggedAndDoesNotTiltTheEstimate) {
  Motion r;
  r.path = [](double) { return Angles{60, 200, 30}; };
  r.accel_extra = [](double t, double f[3]) { hit_at(20.0, t, f); };
  r.seconds = 40;
  r.score_from_s = 20;
  Ahrs::Settings blind;
  blind.hit_g = 1000.0f;  // no hit is ever seen
  const Scores seen = run(r), unseen = run(r, blind);
  EXPECT_EQ(seen.last.hits, 1u);
  EXPECT_EQ(unseen.last.hits, 0u);
  // Held through the hit, the tilt does not take its push.
  EXPECT_LT(seen.inc_rms, 0.5 * unseen.inc_rms) << seen.inc_rms << " vs " << unseen.inc_rms;
  EXPECT_LT(seen.inc_rms, 0.05);
}

TEST(Ahrs, FastMotionAndHandTranslationAreNotHits) {
  // A 700 deg/s sweep, a 960 deg/s spin about the tool axis and a hand's
  // 9.6 g back-and-forth at 3 Hz: none of it lies above 30 Hz.
  Motion sweep = sweep_run();
  Motion spin;
  spin.path = [](double t) { return Angles{60, 200, std::fmod(t < 5 ? 0.0 : 960.0 * (t - 5), 360.0)}; };
  spin.seconds = 30;
  Motion hand;
  hand.path = [](double) { return Angles{80, 100, 10}; };
  hand.accel_extra = [](double t, double f[3]) {
    const double a = t > 5 && t < 25 ? 9.6 * std::sin(2 * kPi * 3.0 * t) : 0.0;
    f[0] += a;
    f[1] += 0.3 * a;
  };
  hand.seconds = 30;
  for (const Motion* m : {&sweep, &spin, &hand}) {
    const Scores s = run(*m);
    EXPECT_EQ(s.last.hits, 0u);
    EXPECT_LT(s.last.hit_g, 0.5f);
  }
}

// A horizontal tool swept in azimuth at up to 700 deg/s (the arm sweeps of
// a hand or a rig): the turn between ticks must come from the rate samples
// as they are timed. Taken as instants (the trapezoid) the same samples
// leave the heading ~half a tick off while it turns.
Motion sweep_run() {
  Motion r;
  r.path = [](double t) {
    const double a = t < 5 ? 0.0 : 90.0 * (1 - std::cos(2 * kPi * 1.2 * (t - 5)));  // peak 2*pi*1.2*90 = 679 deg/s
    return Angles{90, 20 + a, 0};
  };
  r.seconds = 30;
  return r;
}

TEST(Ahrs, FastSweepTakesTheRateSamplesAsTimed) {
  const Scores s = run(sweep_run());
  EXPECT_LT(s.az_rms, 0.2);
  Ahrs::Settings instants;
  instants.gyro_lag_ticks = 0.0f;
  EXPECT_GT(run(sweep_run(), instants).az_rms, 2.0 * s.az_rms);
}

TEST(Ahrs, GyroBiasAtRest) {
  Motion r;
  r.path = [](double) { return Angles{80, 10, 30}; };
  r.bias_dps[0] = 0.3;
  r.bias_dps[1] = -0.2;
  r.bias_dps[2] = 0.5;
  r.seconds = 20;
  const Scores s = run(r);
  EXPECT_NEAR(s.last.bias_dps.x, 0.3, 0.02);
  EXPECT_NEAR(s.last.bias_dps.y, -0.2, 0.02);
  EXPECT_NEAR(s.last.bias_dps.z, 0.5, 0.02);
  EXPECT_GT(s.rest_ticks, 10u * 204u);
}

// At rest, the bias steps by 1 deg/s on y and z (a hit's shift at a survey
// station), twice what the rest test allows off the learnt bias: three rest
// windows later the rest is taken again and its rate becomes the bias.
// Scored from 5 s after the step.
TEST(Ahrs, ABiasStepAtRestIsLearntAtRest) {
  Motion r;
  r.path = [](double) { return Angles{80, 10, 30}; };
  r.seconds = 60;
  r.bias_step_at_s = 20;
  r.bias_step_dps[1] = 1.0;
  r.bias_step_dps[2] = -1.0;
  r.score_from_s = 25;
  const Scores s = run(r);
  EXPECT_NEAR(s.last.bias_dps.y, 1.0, 0.05);
  EXPECT_NEAR(s.last.bias_dps.z, -1.0, 0.05);
  std::printf("bias step at rest: inclination %.3f azimuth %.3f toolface %.3f deg RMS, bias %.3f %.3f\n", s.inc_rms,
              s.az_rms, s.tf_rms, double(s.last.bias_dps.y), double(s.last.bias_dps.z));
  EXPECT_LT(s.inc_rms, 0.2);
  EXPECT_LT(s.az_rms, 0.5);
}

// A drill string taking up its rotation: 15 s at rest, then the bit
// sticks: the string creeps at 1.8 deg/s about x_s for 0.6 s (under the
// rest test's 2 deg/s while the rest low-passes lag the turn), then breaks
// free at 150 deg/s^2 up to 400 deg/s. The creep is a turn, not a wrong
// bias: learnt as the x bias (which holds while spinning), it turned the
// roll 0.85 deg/s wrong and the toolface 2.7 deg off on probe-sim's drilling.
TEST(Ahrs, ASlowlyStartingSpinTeachesTheBiasNothing) {
  Motion r;
  r.path = [](double t) {
    constexpr double creep_dps = 1.8, creep_s = 0.6, accel_dps2 = 150.0, peak_dps = 400.0;
    const double tau = t - 15.0;
    double tf = 30.0;
    if (tau > 0) tf += creep_dps * std::min(tau, creep_s);
    const double u = tau - creep_s;  // time since the string broke free
    const double ramp_s = (peak_dps - creep_dps) / accel_dps2;
    if (u > 0) {
      const double v = std::min(u, ramp_s);
      tf += creep_dps * v + 0.5 * accel_dps2 * v * v;
      if (u > ramp_s) tf += peak_dps * (u - ramp_s);
    }
    return Angles{128, 270, tf};
  };
  r.seconds = 40;
  r.score_from_s = 15;
  // Noiseless, as probe-sim --noiseless: with the default noise the rest
  // low-passes' spread hides the creep from the stale-bias test.
  r.gyro_noise_dps = r.accel_noise_g = r.mag_noise_mgauss = 0.0;
  const Scores s = run(r);
  std::printf("slowly starting spin: bias x %.4f deg/s, toolface %.3f inclination %.3f azimuth %.3f deg RMS\n",
              double(s.last.bias_dps.x), s.tf_rms, s.inc_rms, s.az_rms);
  EXPECT_LT(std::fabs(s.last.bias_dps.x), 0.05);
  EXPECT_LT(s.tf_rms, 0.3);
  EXPECT_LT(s.az_rms, 0.3);
}

// Slow turning in azimuth with a magnet near the sensor for 10 s: 320
// mgauss added in sensor axes, beyond the norm test (10 % of 561 mgauss) at
// every attitude of the run.
Motion magnet_run() {
  Motion r;
  r.path = [](double t) { return Angles{70, 40 + 30 * std::sin(2 * kPi * t / 20), 15}; };
  r.mag_extra = [](double t, double m[3]) {
    if (t > 20 && t < 30) {
      m[0] = 250;
      m[1] = -200;
    }
  };
  r.seconds = 50;
  return r;
}

TEST(Ahrs, MagneticDisturbanceIsRejected) {
  const Scores s = run(magnet_run());
  EXPECT_LT(s.az_max, 1.0);
  EXPECT_GT(s.last.mag_rejected_ticks, 9u * 204u);
  // The same field accepted (no norm/dip test) pulls the heading far off:
  // the test sees a filter that does not reject.
  Ahrs::Settings open;
  open.mag_norm_frac = 100.0f;
  open.mag_dip_deg = 180.0f;
  EXPECT_GT(run(magnet_run(), open).az_max, 5.0);
}

TEST(Ahrs, ASteadyNewFieldWhileTurningBecomesTheReference) {
  // Another site: the Earth field 30 % stronger from 10 s on (beyond the
  // 10 % norm test), the tool turning at 60 deg/s. The filter refuses it
  // at first, then takes it as the new reference after mag_new_s of a
  // steady field while turning, and steers the heading by it again.
  Motion r;
  r.path = [](double t) { return Angles{70, std::fmod(60.0 * t, 360.0), 0}; };
  r.field_scale_after_s = 10;
  r.field_scale = 1.3;
  r.seconds = 70;
  r.score_from_s = 45;
  const Scores s = run(r);
  EXPECT_GT(s.new_field_ticks, 0u);
  EXPECT_NEAR(s.last.field_ref_mgauss, 1.3 * 561.25, 0.05 * 561.25);
  EXPECT_LT(s.last.mag_rejected_ticks, 30u * 205u);  // refused for ~20 s, not for the rest of the run
  EXPECT_FALSE(s.last.flags & fusion::kAhrsMagRejected);
  EXPECT_LT(s.az_rms, 0.5);
}

TEST(Ahrs, BadInputIsSkippedAndOutputsStayFinite) {
  Ahrs f;
  f.init(Ahrs::Settings{});
  AhrsInput in;
  in.gyro_dps = Vec3f{0, 0, 0};
  in.accel_g = Vec3f{0, 0, 1};
  in.mag_mgauss = Vec3f{161, 0, -537};
  in.valid = true;
  for (int k = 0; k < 100; ++k) f.update(in);
  const float before = f.output().angles.inclination_deg;
  in.gyro_dps.x = std::nanf("");
  f.update(in);
  EXPECT_TRUE(f.output().flags & fusion::kAhrsBadInput);
  EXPECT_FLOAT_EQ(f.output().angles.inclination_deg, before);
  in.gyro_dps = Vec3f{0, 0, 0};
  in.accel_g = Vec3f{0, 0, 0};  // no gravity at all (free fall): nothing to align, nothing non-finite
  in.mag_mgauss = Vec3f{0, 0, 0};
  for (int k = 0; k < 10; ++k) f.update(in);
  const fusion::AhrsOutput& o = f.output();
  EXPECT_TRUE(std::isfinite(o.angles.inclination_deg) && std::isfinite(o.angles.azimuth_deg) &&
              std::isfinite(o.angles.toolface_deg) && std::isfinite(o.q.w));
  in.accel_g = Vec3f{0, 0, 1};
  in.gyro_dps = Vec3f{999, 0, 0};
  f.update(in);
  EXPECT_TRUE(f.output().flags & fusion::kAhrsGyroSaturated);
  EXPECT_EQ(f.output().saturated_ticks, 1u);
}

// An IMU 3 cm off the tool axis along y_s while the tool spins at
// 900 deg/s about it: 0.75 g of centripetal acceleration towards the axis,
// turning with the tool. With Settings::lever_arm_m the filter takes it off;
// without, the tilt low-pass sees what the spin does not average out.
TEST(Ahrs, TheLeverArmsCentripetalAccelerationIsTakenOff) {
  constexpr double kRateDps = 900.0, kOffsetM = 0.03;
  Motion r;
  r.path = [](double t) { return Angles{60, 120, 30 + (t > 10 ? kRateDps * (t - 10) : 0.0)}; };
  r.accel_extra = [](double t, double f[3]) {
    const double w = t > 10 ? kRateDps * kPi / 180 : 0.0;
    f[1] += -w * w * kOffsetM / 9.80665;  // w x (w x r), r = (0, offset, 0)
  };
  r.seconds = 40;
  r.score_from_s = 15;
  Ahrs::Settings lever;
  lever.lever_arm_m = Vec3f{0.0f, float(kOffsetM), 0.0f};
  const Scores with = run(r, lever), without = run(r);
  std::printf("3 cm off the axis at 900 deg/s: inclination %.3f / %.3f, toolface %.3f / %.3f deg RMS (lever arm / none)\n",
              with.inc_rms, without.inc_rms, with.tf_rms, without.tf_rms);
  EXPECT_LT(with.inc_rms, 0.1);
  EXPECT_LT(with.tf_rms, 0.3);
  EXPECT_LT(with.inc_rms, 0.75 * without.inc_rms);  // measured 0.025 against 0.043 deg
  EXPECT_LT(with.tf_rms, 0.75 * without.tf_rms);    // 0.042 against 0.064 deg
}

TEST(Ahrs, ALeverArmBeyondAToolsRadiusIsRefused) {
  Ahrs f;
  Ahrs::Settings s;
  s.lever_arm_m = Vec3f{0.0f, 0.6f, 0.0f};
  EXPECT_EQ(f.init(s), Ahrs::Status::kSettingsAdjusted);
  EXPECT_EQ(f.settings().lever_arm_m.y, 0.0f);
  EXPECT_TRUE(f.set_lever_arm(Vec3f{0.0f, 0.02f, -0.5f}));
  EXPECT_FALSE(f.set_lever_arm(Vec3f{0.0f, std::nanf(""), 0.0f}));
  EXPECT_FALSE(f.set_lever_arm(Vec3f{0.0f, 0.0f, -0.51f}));
  EXPECT_EQ(f.settings().lever_arm_m.z, -0.5f);
}

TEST(Ahrs, InvalidSettingsAreReplaced) {
  Ahrs f;
  Ahrs::Settings s;
  s.acc_tau_s = -1.0f;
  s.dt_s = std::nanf("");
  EXPECT_EQ(f.init(s), Ahrs::Status::kSettingsAdjusted);
  EXPECT_FLOAT_EQ(f.settings().acc_tau_s, Ahrs::Settings{}.acc_tau_s);
  EXPECT_FLOAT_EQ(f.settings().dt_s, Ahrs::Settings{}.dt_s);
  EXPECT_EQ(f.init(Ahrs::Settings{}), Ahrs::Status::kOk);
}

TEST(ToolFusion, WeighsTheUnitsByTheirHeadingVariance) {
  fusion::AhrsOutput a, b;
  a.flags = b.flags = 0;
  const M3 ma = attitude(Angles{60, 100, 20}), mb = attitude(Angles{60, 104, 20});
  auto q_of = [](const M3& m) {
    return fusion::quat_from_ned_axes(Vec3f{float(m.c[0][0]), float(m.c[1][0]), float(m.c[2][0])},
                                      Vec3f{float(m.c[0][1]), float(m.c[1][1]), float(m.c[2][1])},
                                      Vec3f{float(m.c[0][2]), float(m.c[1][2]), float(m.c[2][2])});
  };
  a.q = q_of(ma);
  b.q = q_of(mb);
  a.angles = fusion::tool_angles(a.q, 0, 5);
  b.angles = fusion::tool_angles(b.q, 0, 5);
  a.angles.sigma_azimuth_deg = 1.0f;
  b.angles.sigma_azimuth_deg = 3.0f;  // B disturbed: 1/9 of A's weight
  a.angles.sigma_inclination_deg = b.angles.sigma_inclination_deg = 0.1f;
  a.angles.sigma_toolface_deg = b.angles.sigma_toolface_deg = 0.2f;
  const fusion::ToolFusionOutput r = fusion::fuse_units(&a, &b, 0, 5);
  EXPECT_NEAR(r.weight_a, 0.9, 1e-4);
  EXPECT_NEAR(r.angles.azimuth_deg, 100.4, 0.02);
  EXPECT_NEAR(r.angles.sigma_azimuth_deg, std::sqrt(1.0 / (1.0 + 1.0 / 9.0)), 1e-3);
  const fusion::ToolFusionOutput only_b = fusion::fuse_units(nullptr, &b, 0, 5);
  EXPECT_NEAR(only_b.angles.azimuth_deg, 104.0, 1e-3);
  EXPECT_FALSE(fusion::fuse_units(nullptr, nullptr, 0, 5).angles.azimuth_valid);
}

}  // namespace

TEST(Ahrs, AfterALongGapNoAngleIsValidUntilTheAttitudeIsFoundAgain) {
  // The unit's samples stop for 3 s while the tool turns at 20 deg/s in
  // azimuth and 5 deg/s in inclination. Nothing turns the attitude in the
  // gap: coasting on from where it stopped would be 60 deg off in azimuth,
  // flagged valid. The first sample fit for the TRIAD restarts it; a gap of
  // a few ticks is bridged with the next rate instead.
  Motion m;
  m.path = [](double t) { return Angles{40 + 5 * std::sin(0.1 * t), 30 + 20 * t, 20}; };
  m.seconds = 30;
  m.gap_from_s = 15;
  m.gap_s = 3;
  const Scores lost = run(m);
  EXPECT_LT(lost.worst_valid_after_gap, 1.5);
  EXPECT_LT(lost.lost_ticks, 3u);  // the rotation's centripetal term is small: the first sample restarts it
  m.gap_s = 8 * kDt;
  const Scores bridged = run(m);
  EXPECT_LT(bridged.worst_valid_after_gap, 0.5);
  EXPECT_EQ(bridged.lost_ticks, 0u);
  // Translating while the samples come back (1 g sideways for 1 s): lost
  // until the specific force is gravity again, no angle valid meanwhile.
  m.gap_s = 3;
  m.accel_extra = [](double t, double f[3]) {
    if (t >= 18 && t < 19) f[1] += 1.0;
  };
  const Scores moving = run(m);
  EXPECT_LT(moving.worst_valid_after_gap, 1.5);
  EXPECT_GE(moving.lost_ticks, 200u);
  std::printf("[ahrs] after a 3 s gap: worst valid error %.2f deg (bridged 8 ticks %.2f deg; moving %.2f deg, "
              "%u ticks lost)\n", lost.worst_valid_after_gap, bridged.worst_valid_after_gap,
              moving.worst_valid_after_gap, moving.lost_ticks);
}
