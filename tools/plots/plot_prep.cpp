// probe-plot-prep: derives the thesis's plotted quantities from a sample CSV
// and a truth CSV, one whitespace-separated row per tick, for gnuplot:
//   t_s truth_az mag_az_a mag_az_b gyro_az_a gyro_az_b acc_rate_dps truth_rate_dps truth_incl
// * mag_az: simple tilt-compensated magnetic azimuth (rig azimuth, the heading
//   of y_s, DESIGN.md §4) from the accelerometer tilt, after removing the
//   units' hard and soft iron read from the params file beside the samples
//   (an ideal calibration; without the file the raw field is used).
// * gyro_az: quaternion integration of the gyro from the true initial
//   attitude, bias = mean over the first rest (Fig 4.1.8).
// * acc_rate: sqrt(|a_Bx - a_Ax| g / D), eq 4.1.3 (Fig 4.1.9), against the
//   true perpendicular rate sqrt(ty'^2 + tz'^2 sin^2 ty) from the truth angles.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "probe/csv.hpp"
#include "probe_sim/attitude.hpp"
#include "probe_sim/kinematics.hpp"
#include "probe_sim/scenario.hpp"

using namespace probe;
using namespace probe::sim;

namespace {
Vec3 v3(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }
int fail(const std::string& m) {
  std::fprintf(stderr, "probe-plot-prep: %s\n", m.c_str());
  return 2;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"probe-plot-prep: azimuths and rates from sample + truth CSVs, for probe-plot"};
  std::string samples_path, truth_path, params_path, out_path;
  double rest_s = 0.0;
  app.add_option("--samples", samples_path, "sample CSV")->required();
  app.add_option("--truth", truth_path, "truth CSV")->required();
  app.add_option("--params", params_path, "parameter file (default: SAMPLES.params.toml if it exists)");
  app.add_option("--rest-s", rest_s, "gyro bias from t < this (default: until the truth first moves, max 10 s)");
  app.add_option("--out", out_path, "data file to write")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string w = e.what();
    if (auto nl = w.find('\n'); nl != std::string::npos) w.resize(nl);
    return fail(w + " (see --help)");
  }
  std::vector<SampleRow> s;
  std::vector<TruthRow> t;
  CsvError err;
  if (!read_sample_csv(samples_path, s, err)) return fail(err.message);
  if (!read_truth_csv(truth_path, t, err)) return fail(err.message);
  if (s.size() != t.size() || s.empty()) return fail("sample and truth files have different tick counts");
  if (!s[0].a || !s[0].b) return fail("both IMUs are needed");

  std::array<Vec3, 2> hard{};
  std::array<Vec3, 2> soft{Vec3{1, 1, 1}, Vec3{1, 1, 1}};
  double D_m = 0.6;
  if (params_path.empty() && std::filesystem::exists(samples_path + ".params.toml")) {
    params_path = samples_path + ".params.toml";
  }
  if (!params_path.empty()) {
    try {
      const Scenario sc = load_scenario_file(params_path);
      for (size_t u = 0; u < 2; ++u) {
        hard[u] = sc.units[u].mag.hard_iron;
        const Mat3& S = sc.units[u].mag.soft_iron;
        soft[u] = {S.row[0].x, S.row[1].y, S.row[2].z};
      }
      D_m = sc.kind == ScenarioKind::kRig ? sc.rig.rho_b_m - sc.rig.rho_a_m : sc.field.separation_m;
      // A --noiseless run has ideal sensors: no iron to remove.
      std::FILE* f = std::fopen(params_path.c_str(), "r");
      char line[256];
      while (f && std::fgets(line, sizeof line, f)) {
        if (std::string(line).find("--noiseless") != std::string::npos && line[0] == '#' &&
            std::string(line).find("run with") != std::string::npos) {
          hard = {};
          soft = {Vec3{1, 1, 1}, Vec3{1, 1, 1}};
        }
      }
      if (f) std::fclose(f);
    } catch (const ScenarioError& e) {
      return fail(e.what());
    }
  }
  if (rest_s <= 0.0) {
    rest_s = 10.0;
    for (const TruthRow& r : t) {
      if (std::fabs(r.azimuth_deg - t[0].azimuth_deg) > 1e-9 || std::fabs(r.inclination_deg - t[0].inclination_deg) > 1e-9) {
        rest_s = std::min(rest_s, r.t_s - 0.5);
        break;
      }
    }
  }
  std::array<Vec3, 2> bias{};
  int nb = 0;
  for (const SampleRow& r : s) {
    if (r.t_s >= rest_s) break;
    bias[0] += v3(r.a->gyro_dps);
    bias[1] += v3(r.b->gyro_dps);
    ++nb;
  }
  for (auto& b : bias) b = nb > 0 ? (1.0 / nb) * b : Vec3{};
  const Mat3 R0 = sensor_axes(t[0].inclination_deg * kRadPerDeg, t[0].azimuth_deg * kRadPerDeg);
  std::array<Quat, 2> q{quat_from_matrix(R0.transposed()), quat_from_matrix(R0.transposed())};

  std::FILE* out = std::fopen(out_path.c_str(), "w");
  if (!out) return fail(out_path + ": cannot write");
  std::fprintf(out, "# t_s truth_az mag_az_a mag_az_b gyro_az_a gyro_az_b acc_rate_dps truth_rate_dps truth_incl\n");
  for (size_t k = 0; k < s.size(); ++k) {
    const UnitSample* u[2] = {&*s[k].a, &*s[k].b};
    double mag_az[2], gyro_az[2];
    for (size_t i = 0; i < 2; ++i) {
      const Vec3 m = v3(u[i]->mag_mgauss) - hard[i];
      mag_az[i] = rig_azimuth_deg(v3(u[i]->accel_g), {m.x / soft[i].x, m.y / soft[i].y, m.z / soft[i].z});
      if (k > 0) {
        const UnitSample& prev = i == 0 ? *s[k - 1].a : *s[k - 1].b;
        const Vec3 w = 0.5 * (v3(prev.gyro_dps) + v3(u[i]->gyro_dps)) - bias[i];
        q[i] = quat_integrate(q[i], kRadPerDeg * w, s[k].t_s - s[k - 1].t_s);
      }
      gyro_az[i] = rig_azimuth_deg(matrix_from_quat(q[i]).transposed());
    }
    const double acc_rate = std::sqrt(std::fabs(u[1]->accel_g[0] - u[0]->accel_g[0]) * kG_mps2 / D_m) * kDegPerRad;
    double truth_rate = 0.0;
    if (k > 0 && k + 1 < s.size()) {
      const double dt = t[k + 1].t_s - t[k - 1].t_s;
      const double dy = (t[k + 1].inclination_deg - t[k - 1].inclination_deg) / dt;
      const double dz = wrap180(t[k + 1].azimuth_deg - t[k - 1].azimuth_deg) / dt;
      const double sy = std::sin(t[k].inclination_deg * kRadPerDeg);
      truth_rate = std::sqrt(dy * dy + dz * dz * sy * sy);
    }
    // Azimuths in (-180, 180] so that noise around north does not jump by 360.
    std::fprintf(out, "%.6f %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f\n", s[k].t_s, wrap180(t[k].azimuth_deg),
                 wrap180(mag_az[0]), wrap180(mag_az[1]), wrap180(gyro_az[0]), wrap180(gyro_az[1]), acc_rate,
                 truth_rate, t[k].inclination_deg);
  }
  std::fclose(out);
  return 0;
}
