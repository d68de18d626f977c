// Scenario files: the built-ins load, the parameter file reproduces a run, bad
// files are rejected with one clear line naming the file and the key.
#include <gtest/gtest.h>

#include <cmath>

#include "sim_test_util.hpp"

using namespace probe;
using namespace probe::sim;
using namespace probe::sim::test;

namespace {

std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "bad.toml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

const char* kHead = "[scenario]\nkind = \"rig\"\nduration_s = 20.0\n";

}  // namespace

TEST(ProbeSimScenario, BuiltInsLoad) {
  const std::vector<std::string> names = list_scenarios();
  for (const char* n : {"case1", "case2", "verify1", "verify2", "field65"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
    const Scenario sc = builtin(n);
    EXPECT_EQ(sc.name, n);
    EXPECT_FALSE(sc.description.empty());
  }
  EXPECT_EQ(builtin("case1").duration_s, 59.0);
  EXPECT_EQ(builtin("field65").kind, ScenarioKind::kField);
  EXPECT_THROW(find_scenario("no-such-scenario"), ScenarioError);
  EXPECT_EQ(find_scenario(find_scenario("case1")), find_scenario("case1"));  // a path works too
}

TEST(ProbeSimScenario, ParamsFileReproducesTheRun) {
  for (const char* n : {"case1", "field65"}) {
    const Scenario sc = builtin(n);
    Simulator sim(sc, 77, SimOptions{});
    const std::string text = scenario_to_toml(sim.resolved(), 77);
    const Scenario again = parse_scenario(text, "params.toml");
    // Any seed reproduces the per-unit constants; the same seed reproduces everything.
    const SimRun a = run(sc, 77, SimOptions{});
    const SimRun b = run(again, 77, SimOptions{});
    ASSERT_EQ(a.samples.size(), b.samples.size());
    for (size_t k = 0; k < a.samples.size(); ++k) {
      ASSERT_EQ(a.samples[k].a->gyro_dps, b.samples[k].a->gyro_dps) << n << " tick " << k;
      ASSERT_EQ(a.samples[k].b->mag_mgauss, b.samples[k].b->mag_mgauss) << n << " tick " << k;
      ASSERT_EQ(a.samples[k].md_m, b.samples[k].md_m);
      ASSERT_EQ(a.truth[k].a_ned_m, b.truth[k].a_ned_m);
    }
    // Written again from the reloaded file: identical but for the source line.
    Scenario again_src = Simulator(again, 77, SimOptions{}).resolved();
    again_src.source = sim.resolved().source;
    EXPECT_EQ(scenario_to_toml(again_src, 77), text);
  }
}

TEST(ProbeSimScenario, BadFilesGiveOneClearLine) {
  struct Case {
    std::string text, needle;
  };
  const std::vector<Case> cases = {
      {"[scenario]\nkind = \"rig\"\nduration_s = 10\nduraton = 3\n", "key 'scenario.duraton': unknown key"},
      {"[scenario]\nkind = \"boat\"\n", "key 'scenario.kind': 'boat' is not one of 'rig', 'field'"},
      {"[scenario]\nduration_s = \"long\"\n", "key 'scenario.duration_s': expected a number"},
      {"[scenario]\nduration_s = -1.0\n", "key 'scenario.duration_s': value -1 is out of range"},
      {"[scenario\n", "bad.toml:1:"},
      {"[rig]\nimu_a_m = 0.4\n", "key 'scenario': missing [scenario] table"},
      {std::string(kHead) + "[[motion]]\naxis = \"inclination\"\nstart_s = 1\nend_s = 5\nto = 90\n"
                            "[[motion]]\naxis = \"inclination\"\nstart_s = 4\nend_s = 8\nto = 0\n",
       "key 'motion': two 'inclination' segments overlap in time"},
      {std::string(kHead) + "[[motion]]\naxis = \"inclination\"\nstart_s = 5\nend_s = 1\nto = 90\n",
       "key 'motion[0].end_s': must be after start_s"},
      {std::string(kHead) + "[[motion]]\naxis = \"incl\"\nend_s = 1\nto = 90\n", "key 'motion[0].axis'"},
      {std::string(kHead) + "[[motion]]\naxis = \"inclination\"\nstart_s = 1\nend_s = 30\nto = 90\n",
       "key 'motion[0].end_s': is after the end of the run"},
      {std::string(kHead) + "[[magnet]]\nposition_m = [0, 0.1]\n", "key 'magnet[0].position_m': expected an array of 3 numbers"},
      {std::string(kHead) + "[[magnet]]\nposition_m = [0, 0.1, 0]\nstart_s = 3\n", "key 'magnet[0].end_s': missing"},
      {std::string(kHead) + "[[magnet]]\nposition_m = [0, 0.1, 0]\nstation = 3\n", "key 'magnet[0].station': only for kind"},
      {std::string(kHead) + "[[shock]]\nt_s = 3\n", "key 'shock[0].force_n': missing"},
      {std::string(kHead) + "[[shock]]\nt_s = 3\nforce_n = 300\ndirection = [0, 0, 0]\n",
       "key 'shock[0].direction': direction must not be zero"},
      {std::string(kHead) + "[imu.gyro]\nwhite_rms_dps = 0.1\n",
       "key 'imu.gyro.white_rms_dps': the white noise RMS is below the per-sample noise of the random walk"},
      {std::string(kHead) + "[imu.a.accel]\nwhite_rms_mg = -2\n", "key 'imu.a.accel.white_rms_mg': value -2 is out of range"},
      {std::string(kHead) + "[imu.b.mag]\nsoft_iron = [1, 2]\n", "key 'imu.b.mag.soft_iron'"},
      {std::string(kHead) + "[imu.c]\npresent = true\n", "key 'imu.c': unknown key"},
      {"[scenario]\nkind = \"rig\"\nmd_stretch_m_per_km = 3\n", "key 'scenario.md_stretch_m_per_km': value 3 is out of range"},
      {"[scenario]\nkind = \"field\"\n[field]\nstations = 1\n", "key 'field.stations': value 1 is out of range"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_NE(e.find("bad.toml"), std::string::npos) << c.text;
    EXPECT_NE(e.find(c.needle), std::string::npos) << "got: " << e << "\nfor:\n" << c.text;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  // A missing file.
  EXPECT_THROW(load_scenario_file("/nonexistent/x.toml"), ScenarioError);
}

TEST(ProbeSimScenario, PerUnitOverridesAndAbsentUnit) {
  const Scenario sc = parse_scenario(std::string(kHead) +
                                         "[imu.gyro]\nwhite_rms_dps = 0.3\n"
                                         "[imu.b.gyro]\nwhite_rms_dps = 0.5\nbias_dps = [0.1, 0.2, 0.3]\n"
                                         "[imu.b]\npresent = false\n",
                                     "ok.toml");
  EXPECT_DOUBLE_EQ(sc.units[0].gyro.noise.white_rms, 0.3);
  EXPECT_DOUBLE_EQ(sc.units[1].gyro.noise.white_rms, 0.5);
  EXPECT_DOUBLE_EQ(sc.units[1].gyro.bias.z, 0.3);
  const SimRun r = run(sc, 1, SimOptions{});
  EXPECT_TRUE(r.samples[0].a.has_value());
  EXPECT_FALSE(r.samples[0].b.has_value());
}

TEST(ProbeSimScenario, FieldTruthCarriesGnssNoiseOfTheReceiver) {
  const Scenario sc = builtin("field65");
  SimOptions o = SimOptions::noiseless();
  o.truth_noise = true;
  const SimRun noisy = run(sc, 4, o);
  const SimRun clean = run(sc, 4, SimOptions::noiseless());
  double sn = 0, se = 0, sd = 0;
  for (size_t k = 0; k < noisy.truth.size(); ++k) {
    const Vec3 d = v3(noisy.truth[k].a_ned_m) - v3(clean.truth[k].a_ned_m);
    sn += d.x * d.x;
    se += d.y * d.y;
    sd += d.z * d.z;
    EXPECT_EQ(noisy.truth[k].azimuth_deg, clean.truth[k].azimuth_deg);
  }
  const double n = static_cast<double>(noisy.truth.size());
  EXPECT_NEAR(std::sqrt(sn / n), 0.008, 0.0025);
  EXPECT_NEAR(std::sqrt(se / n), 0.008, 0.0025);
  EXPECT_NEAR(std::sqrt(sd / n), 0.015, 0.0045);
}
