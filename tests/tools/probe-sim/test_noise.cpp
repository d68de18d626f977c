// ADIS16448 error model: noise RMS (Table 3.3.1), Allan-deviation slopes and
// levels, determinism and stream independence.
#include <gtest/gtest.h>

#include <cmath>

#include "sim_test_util.hpp"

using namespace probe;
using namespace probe::sim;
using namespace probe::sim::test;

namespace {

constexpr double kDt = 1.0 / 204.8;

std::vector<double> generate(const ChannelNoiseSpec& spec, double dt, size_t n, uint64_t seed = 7) {
  ChannelNoise ch(spec, dt, seed, "test.channel");
  std::vector<double> y(n);
  for (double& v : y) v = ch.next();
  return y;
}

double rms(const std::vector<double>& y) {
  double s = 0.0, m = 0.0;
  for (double v : y) m += v;
  m /= static_cast<double>(y.size());
  for (double v : y) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(y.size() - 1));
}

double slope(const std::vector<double>& y, double dt, size_t m1, size_t m2) {
  return std::log(allan_dev(y, dt, m2) / allan_dev(y, dt, m1)) / std::log(static_cast<double>(m2) / static_cast<double>(m1));
}

}  // namespace

TEST(ProbeSimNoise, OutputNoiseRmsPerChannelMatchesTable3_3_1) {
  // Full error model vs ideal sensors, same seed, no disturbances: the
  // difference at rest is the noise (+ constant biases, removed per rest).
  const Scenario sc = builtin("case1");
  SimOptions noisy = SimOptions::noiseless();
  noisy.sensor_errors = true;
  const SimRun a = run(sc, 11, noisy);
  const SimRun b = run(sc, 11, SimOptions::noiseless());
  const double rests[3][2] = {{0.0, 11.0}, {19.0, 40.0}, {48.0, 59.0}};
  const double expected[3] = {0.27, 5.1e-3, 2.4};
  const char* names[3] = {"gyro dps", "accel g", "mag mgauss"};
  for (int u = 0; u < 2; ++u) {
    for (int sensor = 0; sensor < 3; ++sensor) {
      for (int axis = 0; axis < 3; ++axis) {
        double ss = 0.0;
        size_t n = 0;
        for (const auto& rest : rests) {
          std::vector<double> d;
          for (size_t k = 0; k < a.samples.size(); ++k) {
            const double t = a.samples[k].t_s;
            if (t < rest[0] + 0.5 || t > rest[1] - 0.5) continue;
            const UnitSample& x = unit(a.samples[k], u);
            const UnitSample& y = unit(b.samples[k], u);
            const auto& xs = sensor == 0 ? x.gyro_dps : (sensor == 1 ? x.accel_g : x.mag_mgauss);
            const auto& ys = sensor == 0 ? y.gyro_dps : (sensor == 1 ? y.accel_g : y.mag_mgauss);
            d.push_back(xs[static_cast<size_t>(axis)] - ys[static_cast<size_t>(axis)]);
          }
          const double r = rms(d);
          ss += r * r * static_cast<double>(d.size());
          n += d.size();
        }
        const double measured = std::sqrt(ss / static_cast<double>(n));
        EXPECT_NEAR(measured / expected[sensor], 1.0, 0.05) << "unit " << u << " " << names[sensor] << " axis " << axis;
        if (u == 0 && axis == 0) std::printf("[ noise RMS ] %-10s configured %.4g measured %.4g\n", names[sensor], expected[sensor], measured);
      }
    }
  }
}

TEST(ProbeSimNoise, AngleRandomWalkAllanSlopeAndLevel) {
  // Gyro with the datasheet split: 0.27 deg/s RMS per sample, ARW 0.66 deg/sqrt(h).
  ChannelNoiseSpec g = default_unit_spec(0).gyro.noise;
  g.bias_instability = 0.0;
  const std::vector<double> y = generate(g, kDt, 1u << 20);
  EXPECT_NEAR(rms(y) / 0.27, 1.0, 0.02);
  const double N = 0.66 / 60.0;  // deg/s/sqrt(s)
  for (size_t m : {205u, 1024u, 4096u}) {
    const double tau = static_cast<double>(m) * kDt;
    EXPECT_NEAR(allan_dev(y, kDt, m) * std::sqrt(tau) / N, 1.0, 0.05) << "tau " << tau;
  }
  const double s = slope(y, kDt, 205, 4096);
  EXPECT_NEAR(s, -0.5, 0.025);
  std::printf("[ gyro ARW ] rms %.4f dps, ADEV(1 s) %.5f (N %.5f), slope 1-20 s %.3f\n", rms(y),
              allan_dev(y, kDt, 205) * std::sqrt(205 * kDt), N, s);
  // The angle-white-noise part has slope -1 at short tau (dominates below 0.1 s).
  EXPECT_LT(slope(y, kDt, 1, 4), -0.6);
}

TEST(ProbeSimNoise, VelocityRandomWalkAndMagWhiteNoise) {
  ChannelNoiseSpec a = default_unit_spec(0).accel.noise;
  a.bias_instability = 0.0;
  const std::vector<double> y = generate(a, kDt, 1u << 20, 9);
  EXPECT_NEAR(rms(y) / 5.1e-3, 1.0, 0.02);
  const double N = 0.11 / 60.0 / 9.80665;  // g/sqrt(s)
  EXPECT_NEAR(allan_dev(y, kDt, 1024) * std::sqrt(1024 * kDt) / N, 1.0, 0.05);
  EXPECT_NEAR(slope(y, kDt, 205, 4096), -0.5, 0.025);
  std::printf("[ accel VRW ] rms %.3f mg, ADEV*sqrt(tau) %.3e g/sqrt(s) (N %.3e), slope %.3f\n", rms(y) * 1e3,
              allan_dev(y, kDt, 1024) * std::sqrt(1024 * kDt), N, slope(y, kDt, 205, 4096));

  const ChannelNoiseSpec m = default_unit_spec(0).mag.noise;  // plain white 2.4 mgauss
  const std::vector<double> z = generate(m, kDt, 1u << 19, 10);
  EXPECT_NEAR(rms(z) / 2.4, 1.0, 0.02);
  EXPECT_NEAR(slope(z, kDt, 1, 256), -0.5, 0.025);
  EXPECT_NEAR(allan_dev(z, kDt, 16) / (2.4 / 4.0), 1.0, 0.05);
}

TEST(ProbeSimNoise, BiasInstabilityIsAFlatAllanFloor) {
  // Flicker bank alone, generated at 10 Hz (its shortest time constant is 2 s).
  for (const auto& [value, label] : {std::pair{14.5 / 3600.0, "gyro 14.5 deg/h"}, std::pair{0.25e-3, "accel 0.25 mg"}}) {
    ChannelNoiseSpec f;
    f.bias_instability = value;
    const double dt = 0.1;
    const std::vector<double> y = generate(f, dt, 3'000'000, 12);
    double lo = 1e9, hi = 0.0;
    for (size_t m : {200u, 400u, 632u, 1000u, 2000u}) {  // tau 20-200 s, the band's middle
      const double r = allan_dev(y, dt, m) / value;
      lo = std::min(lo, r);
      hi = std::max(hi, r);
    }
    EXPECT_NEAR(lo, 1.0, 0.08) << label;
    EXPECT_NEAR(hi, 1.0, 0.08) << label;
    const double s = slope(y, dt, 200, 2000);
    EXPECT_NEAR(s, 0.0, 0.05) << label;
    std::printf("[ %s ] ADEV/B over tau 20-200 s in [%.3f, %.3f], slope %.3f\n", label, lo, hi, s);
  }
}

TEST(ProbeSimNoise, RateRandomWalkSlopeIsPlusHalf) {
  ChannelNoiseSpec f;
  f.rate_random_walk = 1e-4;
  const double dt = 0.1;
  const std::vector<double> y = generate(f, dt, 2'000'000, 13);
  const double s = slope(y, dt, 100, 10000);  // tau 10-1000 s
  EXPECT_NEAR(s, 0.5, 0.025);
  EXPECT_NEAR(allan_dev(y, dt, 1000) / (1e-4 * std::sqrt(100.0 / 3.0)), 1.0, 0.05);
  std::printf("[ rate random walk ] slope %.3f, ADEV(100 s)/(K sqrt(tau/3)) %.3f\n", s,
              allan_dev(y, dt, 1000) / (1e-4 * std::sqrt(100.0 / 3.0)));
}

TEST(ProbeSimNoise, GaussMarkovAllanFormulaMatchesSimulation) {
  ChannelNoiseSpec f;
  f.bias_instability = 0.01;
  ChannelNoise ch(f, 0.1, 3, "gm");
  std::vector<double> y(2'000'000);
  for (double& v : y) v = ch.next();
  for (size_t m : {50u, 500u, 5000u}) {
    EXPECT_NEAR(allan_dev(y, 0.1, m) / ch.flicker_allan_dev(static_cast<double>(m) * 0.1), 1.0, 0.08);
  }
}

TEST(ProbeSimNoise, DeterministicForASeedIndependentAcrossSeeds) {
  const Scenario sc = builtin("case1");
  const SimRun a = run(sc, 42, SimOptions{});
  const SimRun b = run(sc, 42, SimOptions{});
  const SimRun c = run(sc, 43, SimOptions{});
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (size_t k = 0; k < a.samples.size(); ++k) {
    for (int u = 0; u < 2; ++u) {
      const UnitSample& x = unit(a.samples[k], u);
      const UnitSample& y = unit(b.samples[k], u);
      ASSERT_EQ(x.gyro_dps, y.gyro_dps);
      ASSERT_EQ(x.accel_g, y.accel_g);
      ASSERT_EQ(x.mag_mgauss, y.mag_mgauss);
      ASSERT_EQ(x.temp_c, y.temp_c);
    }
    ASSERT_EQ(a.samples[k].md_m, b.samples[k].md_m);
  }
  // Independent seeds: different constants and uncorrelated noise (biases removed).
  double ma = 0, mc = 0;
  size_t n = 0;
  for (size_t k = 0; k < a.samples.size() && a.samples[k].t_s < 10.5; ++k, ++n) {
    ma += a.samples[k].a->gyro_dps[1];
    mc += c.samples[k].a->gyro_dps[1];
  }
  ma /= static_cast<double>(n);
  mc /= static_cast<double>(n);
  double cov = 0, va = 0, vc = 0;
  for (size_t k = 0; k < n; ++k) {
    const double p = a.samples[k].a->gyro_dps[1] - ma, q = c.samples[k].a->gyro_dps[1] - mc;
    cov += p * q;
    va += p * p;
    vc += q * q;
  }
  EXPECT_LT(std::fabs(cov / std::sqrt(va * vc)), 0.06);
  EXPECT_NE(a.resolved.units[0].gyro.bias.x, c.resolved.units[0].gyro.bias.x);
}

TEST(ProbeSimNoise, ChannelsHaveSeparateStreams) {
  // Changing the accelerometer's noise must not change a single gyro or
  // magnetometer number, nor the other unit's.
  Scenario sc = builtin("case1");
  const SimRun a = run(sc, 5, SimOptions{});
  sc.units[0].accel.noise.white_rms = 9e-3;
  sc.units[0].accel.noise.bias_instability = 0.0;
  const SimRun b = run(sc, 5, SimOptions{});
  bool accel_differs = false;
  for (size_t k = 0; k < a.samples.size(); ++k) {
    ASSERT_EQ(a.samples[k].a->gyro_dps, b.samples[k].a->gyro_dps);
    ASSERT_EQ(a.samples[k].a->mag_mgauss, b.samples[k].a->mag_mgauss);
    ASSERT_EQ(a.samples[k].b->accel_g, b.samples[k].b->accel_g);
    accel_differs = accel_differs || a.samples[k].a->accel_g != b.samples[k].a->accel_g;
  }
  EXPECT_TRUE(accel_differs);
  // And unit A's and B's noise are independent.
  double cov = 0, va = 0, vb = 0, ma = 0, mb = 0;
  for (size_t k = 0; k < 2000; ++k) {
    ma += a.samples[k].a->mag_mgauss[1] / 2000.0;
    mb += a.samples[k].b->mag_mgauss[1] / 2000.0;
  }
  for (size_t k = 0; k < 2000; ++k) {
    const double p = a.samples[k].a->mag_mgauss[1] - ma;
    const double q = a.samples[k].b->mag_mgauss[1] - mb;
    cov += p * q;
    va += p * p;
    vb += q * q;
  }
  EXPECT_LT(std::fabs(cov / std::sqrt(va * vb)), 0.08);
}

TEST(ProbeSimNoise, QuantizedToTheRegisterLsbAndSaturated) {
  const SimRun r = run(builtin("case1"), 3, SimOptions{});
  for (size_t k = 0; k < r.samples.size(); k += 7) {
    for (int u = 0; u < 2; ++u) {
      const UnitSample& s = unit(r.samples[k], u);
      for (size_t i = 0; i < 3; ++i) {
        EXPECT_NEAR(s.gyro_dps[i] / 0.04, std::nearbyint(s.gyro_dps[i] / 0.04), 1e-6);
        EXPECT_NEAR(s.accel_g[i] * 1200.0, std::nearbyint(s.accel_g[i] * 1200.0), 1e-6);
        EXPECT_NEAR(s.mag_mgauss[i] / 0.1429, std::nearbyint(s.mag_mgauss[i] / 0.1429), 1e-6);
        EXPECT_LE(std::fabs(s.accel_g[i]), 18.0);
        EXPECT_LE(std::fabs(s.gyro_dps[i]), 1000.0);
      }
      EXPECT_NEAR((s.temp_c - 31.0) / 0.07386, std::nearbyint((s.temp_c - 31.0) / 0.07386), 1e-6);
    }
  }
}
