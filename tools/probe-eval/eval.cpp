#include "probe_eval/eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace probe_eval {

namespace {

constexpr double kTickS = 1.0 / 204.8;

// Circular difference in (−180, 180] (DESIGN §6: azimuth errors are circular).
double circ_diff_deg(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d <= -180.0) d += 360.0;
  if (d > 180.0) d -= 360.0;
  return d;
}

struct Accumulator {
  double sum_sq = 0.0;
  double max_abs = 0.0;
  size_t n = 0;
  void add(double e) {
    sum_sq += e * e;
    max_abs = std::max(max_abs, std::fabs(e));
    ++n;
  }
  Score score() const {
    Score s;
    s.valid_ticks = n;
    if (n > 0) {
      s.rms = std::sqrt(sum_sq / static_cast<double>(n));
      s.max_abs = max_abs;
    }
    return s;
  }
};

// Truth row for a tick time (ticks are on the sample grid; nearest row).
long truth_index(const std::vector<probe::TruthRow>& truth, double t_s) {
  auto it = std::lower_bound(truth.begin(), truth.end(), t_s,
                             [](const probe::TruthRow& r, double t) { return r.t_s < t; });
  long i = static_cast<long>(it - truth.begin());
  if (i > 0 && (i == static_cast<long>(truth.size()) ||
                std::fabs(truth[static_cast<size_t>(i - 1)].t_s - t_s) <
                    std::fabs(truth[static_cast<size_t>(i)].t_s - t_s))) {
    --i;
  }
  if (i < 0 || i >= static_cast<long>(truth.size())) return -1;
  if (std::fabs(truth[static_cast<size_t>(i)].t_s - t_s) > 0.5 * kTickS) return -1;
  return i;
}

nlohmann::json number_or_null(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return *v;
}

}  // namespace

static bool keys_match_sources() {
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) {
    if (std::string(fusion::name(static_cast<fusion::AzimuthSource>(k))) != kAzimuthKeys[k]) return false;
  }
  for (size_t k = 0; k < fusion::kInclinationSourceCount; ++k) {
    if (std::string(fusion::name(static_cast<fusion::InclinationSource>(k))) != kInclinationKeys[k]) return false;
  }
  return std::string(kAzimuthKeys[7]) == "kf_a" && std::string(kAzimuthKeys[8]) == "kf_b";
}

TickEstimates estimates_of(const firmware::Tick& tick) {
  TickEstimates e;
  e.t_s = static_cast<double>(tick.t_ns) * 1e-9;
  const fusion::OrientationOutput& o = tick.orientation;
  // The seven sources in the order of fusion::AzimuthSource, which is the
  // order of the JSON keys (checked below), then the baseline KFs, the SLF
  // and the SL-KF.
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) {
    e.azimuth_deg[k] = o.azimuth[k].azimuth_deg;
    e.azimuth_valid[k] = o.azimuth[k].valid;
  }
  e.azimuth_deg[7] = o.kf_a.azimuth_deg;
  e.azimuth_valid[7] = o.kf_a.valid;
  e.azimuth_deg[8] = o.kf_b.azimuth_deg;
  e.azimuth_valid[8] = o.kf_b.valid;
  e.azimuth_deg[9] = tick.slf.azimuth_deg;
  e.azimuth_valid[9] = tick.slf.azimuth_valid;
  e.azimuth_deg[10] = tick.slkf.azimuth.angle_deg;
  e.azimuth_valid[10] = tick.slkf.azimuth.valid;
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) {
    e.slf_weight[k] = tick.slf.azimuth_weight[k];
    e.slf_modelled_error_deg[k] = tick.slf.azimuth_error_deg[k];
  }
  e.inclination_deg[2] = tick.slkf.inclination.angle_deg;
  e.inclination_valid[2] = tick.slkf.inclination.valid;
  for (size_t k = 0; k < fusion::kInclinationSourceCount; ++k) {
    e.inclination_deg[k] = o.inclination[k].inclination_deg;
    e.inclination_valid[k] = o.inclination[k].valid;
  }
  return e;
}

bool check_truth_matches(const std::vector<probe::SampleRow>& samples,
                         const std::vector<probe::TruthRow>& truth, const std::string& samples_name,
                         const std::string& truth_name, std::string& err) {
  if (samples.size() != truth.size()) {
    err = truth_name + " has " + std::to_string(truth.size()) + " rows but " + samples_name + " has " +
          std::to_string(samples.size()) + ": not the truth of these samples";
    return false;
  }
  for (size_t i = 0; i < samples.size(); ++i) {
    if (std::fabs(samples[i].t_s - truth[i].t_s) > 1e-6) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "%s row %zu: t_s %.6f does not match %s's %.6f", truth_name.c_str(),
                    i + 2, truth[i].t_s, samples_name.c_str(), samples[i].t_s);
      err = buf;
      return false;
    }
  }
  return true;
}

bool evaluate(const std::vector<probe::SampleRow>& samples, const std::vector<probe::TruthRow>& truth,
              EvalResult& result, std::string& err, std::vector<TickEstimates>* per_tick,
              const std::vector<uint8_t>* calibration_blob, const TickObserver& observer,
              const firmware::LoopSettings& loop) {
  if (!keys_match_sources()) {
    err = "internal: fusion source names differ from the probe-eval keys";
    return false;
  }
  std::array<Accumulator, kAzimuthKeys.size()> az{};
  std::array<Accumulator, kInclinationKeys.size()> inc{};
  const bool present[2] = {samples.front().a.has_value(), samples.front().b.has_value()};
  uint64_t dropped = 0, nan_outputs = 0;
  size_t ticks = 0;
  double first_t = 0.0, last_t = 0.0;
  PositionEval position(calibration_blob);
  WellpathEval wellpath;

  auto on_tick = [&](const firmware::Tick& tick) {
    const TickEstimates e = estimates_of(tick);
    if (ticks == 0) first_t = e.t_s;
    last_t = e.t_s;
    ++ticks;
    for (int u = 0; u < 2; ++u) dropped += (present[u] && !tick.valid[u]) ? 1u : 0u;
    const long ti = truth_index(truth, e.t_s);
    for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
      if (!e.azimuth_valid[k]) continue;
      if (!std::isfinite(e.azimuth_deg[k])) {
        ++nan_outputs;
        continue;
      }
      if (ti >= 0) {
        az[k].add(circ_diff_deg(static_cast<double>(e.azimuth_deg[k]),
                                truth[static_cast<size_t>(ti)].azimuth_deg));
      }
    }
    for (size_t k = 0; k < kInclinationKeys.size(); ++k) {
      if (!e.inclination_valid[k]) continue;
      if (!std::isfinite(e.inclination_deg[k])) {
        ++nan_outputs;
        continue;
      }
      if (ti >= 0) {
        inc[k].add(static_cast<double>(e.inclination_deg[k]) - truth[static_cast<size_t>(ti)].inclination_deg);
      }
    }
    if (ti >= 0) {
      position.add(tick, samples[static_cast<size_t>(ti)], truth[static_cast<size_t>(ti)]);
      wellpath.add(tick, samples[static_cast<size_t>(ti)], truth[static_cast<size_t>(ti)]);
    }
    if (per_tick != nullptr) per_tick->push_back(e);
    if (observer) observer(tick, ti >= 0 ? &truth[static_cast<size_t>(ti)] : nullptr);
  };

  if (!fw_host::run_sim(samples, "", "", on_tick, result.report, err, loop, calibration_blob)) return false;
  result.ticks = ticks;
  result.duration_s = ticks > 0 ? last_t - first_t + kTickS : 0.0;
  for (size_t k = 0; k < az.size(); ++k) result.azimuth[k] = az[k].score();
  for (size_t k = 0; k < inc.size(); ++k) result.inclination[k] = inc[k].score();
  result.crc_errors = 0;
  for (const auto& u : result.report.unit) result.crc_errors += u.counters.crc_errors;
  result.dropped_samples = dropped;
  result.overruns = result.report.timing.overruns;
  result.position = position.result();
  result.wellpath = wellpath.finish();
  result.nan_outputs = nan_outputs + position.nan_outputs() + result.wellpath.nan_outputs;
  return true;
}

std::string to_json(const EvalResult& r) {
  nlohmann::ordered_json j;
  j["scenario"] = r.scenario.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.scenario);
  j["seed"] = r.seed ? nlohmann::ordered_json(*r.seed) : nlohmann::ordered_json(nullptr);
  j["ticks"] = r.ticks;
  j["duration_s"] = number_or_null(r.duration_s);
  nlohmann::ordered_json rms, max_abs, inc_rms;
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
    rms[kAzimuthKeys[k]] = number_or_null(r.azimuth[k].rms);
    max_abs[kAzimuthKeys[k]] = number_or_null(r.azimuth[k].max_abs);
  }
  for (size_t k = 0; k < kInclinationKeys.size(); ++k) {
    inc_rms[kInclinationKeys[k]] = number_or_null(r.inclination[k].rms);
  }
  j["azimuth_rms_deg"] = rms;
  j["azimuth_max_abs_deg"] = max_abs;
  j["inclination_rms_deg"] = inc_rms;
  j["position_rms_m"] = nlohmann::ordered_json::parse(position_json(r.position));
  // Issue 7 (wellpath_eval.hpp): field runs; null keys where it does not apply.
  j["wellpath"] = nlohmann::ordered_json::parse(wellpath_json(r.wellpath));
  j["health"] = nlohmann::ordered_json{{"crc_errors", r.crc_errors},
                                       {"dropped_samples", r.dropped_samples},
                                       {"overruns", r.overruns},
                                       {"nan_outputs", r.nan_outputs}};
  return j.dump();
}

std::string to_table(const EvalResult& r) {
  std::string s;
  char buf[256];
  std::snprintf(buf, sizeof buf, "scenario %s  seed %s  ticks %zu  duration %.2f s\n",
                r.scenario.empty() ? "(files)" : r.scenario.c_str(),
                r.seed ? std::to_string(*r.seed).c_str() : "-", r.ticks, r.duration_s);
  s += buf;
  s += "azimuth source    RMS (deg)  max |err| (deg)  valid ticks\n";
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
    const Score& sc = r.azimuth[k];
    if (sc.rms) {
      std::snprintf(buf, sizeof buf, "  %-15s %9.3f %16.3f %12zu\n", kAzimuthKeys[k], *sc.rms, *sc.max_abs,
                    sc.valid_ticks);
    } else {
      std::snprintf(buf, sizeof buf, "  %-15s %9s %16s %12zu\n", kAzimuthKeys[k], "-", "-", sc.valid_ticks);
    }
    s += buf;
  }
  s += "inclination       RMS (deg)\n";
  for (size_t k = 0; k < kInclinationKeys.size(); ++k) {
    const Score& sc = r.inclination[k];
    if (sc.rms) {
      std::snprintf(buf, sizeof buf, "  %-15s %9.3f\n", kInclinationKeys[k], *sc.rms);
    } else {
      std::snprintf(buf, sizeof buf, "  %-15s %9s\n", kInclinationKeys[k], "-");
    }
    s += buf;
  }
  s += wellpath_table(r.wellpath);
  std::snprintf(buf, sizeof buf,
                "health: crc errors %llu, dropped samples %llu, overruns %llu, non-finite outputs %llu\n"
                "calibration: %s\n",
                static_cast<unsigned long long>(r.crc_errors), static_cast<unsigned long long>(r.dropped_samples),
                static_cast<unsigned long long>(r.overruns), static_cast<unsigned long long>(r.nan_outputs),
                r.report.calibration.c_str());
  s += buf;
  return s;
}

bool write_ticks_csv(const std::string& path, const std::vector<TickEstimates>& ticks,
                     const std::vector<probe::TruthRow>& truth, std::string& err) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    err = path + ": cannot create";
    return false;
  }
  std::fprintf(f, "t_s,truth_azimuth_deg,truth_inclination_deg");
  for (const char* k : kAzimuthKeys) std::fprintf(f, ",%s_azimuth_deg,%s_azimuth_err_deg", k, k);
  for (const char* k : kInclinationKeys) std::fprintf(f, ",%s_inclination_deg", k);
  // After the estimates: the SLF's weight and modelled error per source.
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) std::fprintf(f, ",slf_w_%s", kAzimuthKeys[k]);
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) std::fprintf(f, ",slf_err_%s_deg", kAzimuthKeys[k]);
  std::fprintf(f, "\n");
  for (const TickEstimates& e : ticks) {
    const long ti = truth_index(truth, e.t_s);
    if (ti < 0) continue;
    const probe::TruthRow& t = truth[static_cast<size_t>(ti)];
    std::fprintf(f, "%.6f,%.6f,%.6f", e.t_s, t.azimuth_deg, t.inclination_deg);
    for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
      if (e.azimuth_valid[k] && std::isfinite(e.azimuth_deg[k])) {
        const double a = static_cast<double>(e.azimuth_deg[k]);
        std::fprintf(f, ",%.5f,%.5f", a, circ_diff_deg(a, t.azimuth_deg));
      } else {
        std::fprintf(f, ",,");
      }
    }
    for (size_t k = 0; k < kInclinationKeys.size(); ++k) {
      if (e.inclination_valid[k] && std::isfinite(e.inclination_deg[k])) {
        std::fprintf(f, ",%.5f", static_cast<double>(e.inclination_deg[k]));
      } else {
        std::fprintf(f, ",");
      }
    }
    for (float w : e.slf_weight) std::fprintf(f, ",%.5f", static_cast<double>(std::isfinite(w) ? w : 0.0f));
    for (float m : e.slf_modelled_error_deg) std::fprintf(f, ",%.4f", static_cast<double>(std::isfinite(m) ? m : 0.0f));
    std::fprintf(f, "\n");
  }
  const bool bad = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || bad) {
    err = path + ": write error";
    return false;
  }
  return true;
}

}  // namespace probe_eval
