#include "probe_eval/eval.hpp"

#include "probe/output_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string_view>

namespace probe_eval {

namespace {

constexpr double kTickS = 1.0 / 204.8;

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

size_t key_index(const char* name) {
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
    if (std::string_view(kAzimuthKeys[k]) == name) return k;
  }
  return kAzimuthKeys.size();  // not reached for the compile-time key lists
}

}  // namespace

double circ_diff_deg(double a, double b) {
  // DESIGN.md §6: azimuth and toolface errors are circular, in (-180, 180].
  double d = std::fmod(a - b, 360.0);
  if (d <= -180.0) d += 360.0;
  if (d > 180.0) d -= 360.0;
  return d;
}

bool scored_tick(const probe::TruthRow& truth, double first_sample_t_s) {
  if (!truth.tool_form) return true;
  // A hair of slack on the start: t_s is a float sum of ticks in some files.
  return truth.valid && truth.t_s - first_sample_t_s >= kMaskStartS - 1e-9 &&
         truth.inclination_deg >= kMaskMinInclinationDeg && truth.inclination_deg <= kMaskMaxInclinationDeg;
}

void TickScorer::Acc::add(double e) {
  sum_sq += e * e;
  max_abs = std::max(max_abs, std::fabs(e));
  ++n;
}

Score TickScorer::Acc::score() const {
  Score s;
  s.valid_ticks = n;
  if (n > 0) {
    s.rms = std::sqrt(sum_sq / static_cast<double>(n));
    s.max_abs = max_abs;
  }
  return s;
}

void TickScorer::add(TickEstimates& e, const probe::TruthRow* t) {
  // Usable: valid and finite. A valid non-finite estimate is counted (every
  // tick, scored or not); the key "slkf" inclination is the same value in
  // both arrays and counted once.
  auto usable = [&](bool valid, float v, bool count) {
    if (!valid) return false;
    if (std::isfinite(v)) return true;
    if (count) ++nan_outputs_;
    return false;
  };
  constexpr size_t kFused = kAzimuthKeys.size() - 1;  // "slkf"
  std::array<bool, kAzimuthKeys.size()> az{}, key_inc{}, tf{};
  std::array<bool, kInclinationKeys.size()> inc{};
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
    az[k] = usable(e.azimuth_valid[k], e.azimuth_deg[k], true);
    key_inc[k] = usable(e.key_inclination_valid[k], e.key_inclination_deg[k], k != kFused);
    tf[k] = usable(e.toolface_valid[k], e.toolface_deg[k], true);
  }
  for (size_t k = 0; k < kInclinationKeys.size(); ++k) {
    inc[k] = usable(e.inclination_valid[k], e.inclination_deg[k], true);
  }
  e.scored = false;
  if (t == nullptr) return;
  tool_file_ = tool_file_ || t->tool_form;
  if (!scored_tick(*t, first_t_s_)) return;
  e.scored = true;
  ++scored_;
  std::array<double, kAzimuthKeys.size()> az_err{}, inc_err{}, tf_err{};
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
    if (az[k]) az_[k].add(az_err[k] = circ_diff_deg(static_cast<double>(e.azimuth_deg[k]), t->azimuth_deg));
    if (key_inc[k]) key_inc_[k].add(inc_err[k] = static_cast<double>(e.key_inclination_deg[k]) - t->inclination_deg);
    if (tf[k] && t->tool_form) tf_[k].add(tf_err[k] = circ_diff_deg(static_cast<double>(e.toolface_deg[k]), t->toolface_deg));
  }
  for (size_t k = 0; k < kInclinationKeys.size(); ++k) {
    if (inc[k]) inc_[k].add(static_cast<double>(e.inclination_deg[k]) - t->inclination_deg);
  }
  // The fused output's reported sigma against its error.
  const bool have[3] = {az[kFused], key_inc[kFused], tf[kFused] && t->tool_form};
  const double err[3] = {az_err[kFused], inc_err[kFused], tf_err[kFused]};
  for (size_t a = 0; a < 3; ++a) {
    const float sigma = e.fused_sigma_deg[a];
    if (!have[a] || !e.fused_sigma_valid[a] || !std::isfinite(sigma) || !(sigma > 0.0f)) continue;
    Cover& c = cover_[a];
    ++c.n;
    c.in1 += std::fabs(err[a]) <= static_cast<double>(sigma) ? 1u : 0u;
    c.in2 += std::fabs(err[a]) <= 2.0 * static_cast<double>(sigma) ? 1u : 0u;
  }
}

void TickScorer::finish(EvalResult& r) const {
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
    r.azimuth[k] = az_[k].score();
    r.key_inclination[k] = key_inc_[k].score();
    r.toolface[k] = tool_file_ ? tf_[k].score() : Score{};
  }
  for (size_t k = 0; k < kInclinationKeys.size(); ++k) r.inclination[k] = inc_[k].score();
  r.tool_file = tool_file_;
  r.scored.azimuth = scored_;
  r.scored.inclination = scored_;
  r.scored.toolface = tool_file_ ? std::optional<size_t>(scored_) : std::nullopt;
  for (size_t a = 0; a < 3; ++a) {
    Coverage c;
    c.ticks = cover_[a].n;
    if (c.ticks > 0) {
      c.within_1sigma = static_cast<double>(cover_[a].in1) / static_cast<double>(c.ticks);
      c.within_2sigma = static_cast<double>(cover_[a].in2) / static_cast<double>(c.ticks);
    }
    r.uncertainty[a] = c;
  }
}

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
  const bool tool = tick.mounting == fusion::Mounting::kTool;
  // The seven sources in the order of fusion::AzimuthSource, which is the
  // order of the JSON keys (checked by keys_match_sources), then the
  // baseline KFs, the SLF and the SL-KF.
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) {
    e.azimuth_deg[k] = o.azimuth[k].azimuth_deg;
    e.azimuth_valid[k] = o.azimuth[k].valid;
  }
  constexpr size_t kMag[2] = {static_cast<size_t>(fusion::AzimuthSource::mag_a),
                              static_cast<size_t>(fusion::AzimuthSource::mag_b)};
  constexpr size_t kGyro[2] = {static_cast<size_t>(fusion::AzimuthSource::gyro_a),
                               static_cast<size_t>(fusion::AzimuthSource::gyro_b)};
  constexpr size_t kKf[2] = {7, 8};
  constexpr size_t kSlf = 9, kSlkf = 10;
  for (size_t u = 0; u < 2; ++u) {
    const fusion::UnitOutput& uo = o.unit[u];
    if (tool) {
      // The tool-axis azimuths (the rig sources' theta_z is not one on a rolling tool).
      e.azimuth_deg[kMag[u]] = uo.tool_azimuth_deg;
      e.azimuth_valid[kMag[u]] = uo.tool_azimuth_valid;
      e.azimuth_deg[kGyro[u]] = uo.gyro_tool_azimuth_deg;
    }
    e.toolface_deg[kMag[u]] = uo.gravity_toolface_deg;
    e.toolface_valid[kMag[u]] = uo.gravity_toolface_valid;
    e.key_inclination_deg[kGyro[u]] = uo.gyro_inclination_deg;
    e.key_inclination_valid[kGyro[u]] = o.azimuth[kGyro[u]].valid;
  }
  auto take = [&e](size_t k, const fusion::ToolAngles& a) {
    e.azimuth_deg[k] = a.azimuth_deg;
    e.azimuth_valid[k] = a.azimuth_valid;
    e.key_inclination_deg[k] = a.inclination_deg;
    e.key_inclination_valid[k] = a.inclination_valid;
    e.toolface_deg[k] = a.toolface_deg;
    e.toolface_valid[k] = a.toolface_valid;
  };
  if (tool) {
    for (size_t u = 0; u < 2; ++u) take(kKf[u], tick.unit_attitude[u]);
    take(kSlf, tick.tool_attitude);
    take(kSlkf, tick.tool_attitude);
    const fusion::ToolAngles& t = tick.tool_attitude;
    e.fused_sigma_deg = {t.sigma_azimuth_deg, t.sigma_inclination_deg, t.sigma_toolface_deg};
    e.fused_sigma_valid = {t.azimuth_valid, t.inclination_valid, t.toolface_valid};
  } else {
    const fusion::KfOutput* kf[2] = {&o.kf_a, &o.kf_b};
    for (size_t u = 0; u < 2; ++u) {
      e.azimuth_deg[kKf[u]] = kf[u]->azimuth_deg;
      e.azimuth_valid[kKf[u]] = kf[u]->valid;
      e.key_inclination_deg[kKf[u]] = kf[u]->inclination_deg;
      e.key_inclination_valid[kKf[u]] = kf[u]->valid;
    }
    e.azimuth_deg[kSlf] = tick.slf.azimuth_deg;
    e.azimuth_valid[kSlf] = tick.slf.azimuth_valid;
    e.key_inclination_deg[kSlf] = tick.slf.inclination_deg;
    e.key_inclination_valid[kSlf] = tick.slf.inclination_valid;
    e.azimuth_deg[kSlkf] = tick.slkf.azimuth.angle_deg;
    e.azimuth_valid[kSlkf] = tick.slkf.azimuth.valid;
    e.key_inclination_deg[kSlkf] = tick.slkf.inclination.angle_deg;
    e.key_inclination_valid[kSlkf] = tick.slkf.inclination.valid;
    // The SL-KF's 1 sigma of each angle (SlkfAxisOutput::sigma_deg); it has no toolface on the rig.
    e.fused_sigma_deg = {tick.slkf.azimuth.sigma_deg, tick.slkf.inclination.sigma_deg, 0.0f};
    e.fused_sigma_valid = {tick.slkf.azimuth.valid, tick.slkf.inclination.valid, false};
  }
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) {
    e.slf_weight[k] = tick.slf.azimuth_weight[k];
    e.slf_modelled_error_deg[k] = tick.slf.azimuth_error_deg[k];
  }
  for (size_t k = 0; k < fusion::kInclinationSourceCount; ++k) {
    e.inclination_deg[k] = o.inclination[k].inclination_deg;
    e.inclination_valid[k] = o.inclination[k].valid;
  }
  // kInclinationKeys' "slkf": the fused inclination, as the azimuth key's.
  e.inclination_deg[2] = e.key_inclination_deg[kSlkf];
  e.inclination_valid[2] = e.key_inclination_valid[kSlkf];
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
  TickScorer scorer(samples.front().t_s);
  const bool present[2] = {samples.front().a.has_value(), samples.front().b.has_value()};
  uint64_t dropped = 0;
  size_t ticks = 0, usable = 0;
  double first_t = 0.0, last_t = 0.0;
  // The position estimators on the loop's arm (eq 5.1.13 x_c, eq 5.1.22 D).
  fusion::DadKf::Settings md = PositionEval::md_settings(), acc = PositionEval::acc_settings();
  md.geometry = acc.geometry = loop.orientation.geometry;
  PositionEval position(calibration_blob, md, acc);
  WellpathEval wellpath;

  auto on_tick = [&](const firmware::Tick& tick) {
    TickEstimates e = estimates_of(tick);
    if (ticks == 0) first_t = e.t_s;
    last_t = e.t_s;
    ++ticks;
    for (int u = 0; u < 2; ++u) dropped += (present[u] && !tick.valid[u]) ? 1u : 0u;
    if (tick.valid[0] || tick.valid[1]) ++usable;
    const long ti = truth_index(truth, e.t_s);
    scorer.add(e, ti >= 0 ? &truth[static_cast<size_t>(ti)] : nullptr);
    if (ti >= 0) {
      position.add(tick, samples[static_cast<size_t>(ti)], truth[static_cast<size_t>(ti)]);
      wellpath.add(tick, samples[static_cast<size_t>(ti)], truth[static_cast<size_t>(ti)]);
    }
    if (per_tick != nullptr) per_tick->push_back(e);
    if (observer) observer(tick, ti >= 0 ? &truth[static_cast<size_t>(ti)] : nullptr);
  };

  if (!fw_host::run_sim(samples, "", "", on_tick, result.report, err, loop, calibration_blob)) return false;
  result.ticks = ticks;
  result.usable_ticks = usable;
  result.duration_s = ticks > 0 ? last_t - first_t + kTickS : 0.0;
  scorer.finish(result);
  result.mounting = loop.mounting;
  result.crc_errors = 0;
  for (const auto& u : result.report.unit) result.crc_errors += u.counters.crc_errors;
  result.dropped_samples = dropped;
  result.overruns = result.report.timing.overruns;
  result.position = position.result();
  result.wellpath = wellpath.finish();
  result.nan_outputs = scorer.nan_outputs() + position.nan_outputs() + result.wellpath.nan_outputs;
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
  for (const char* name : kExtraInclinationKeys) inc_rms[name] = number_or_null(r.key_inclination[key_index(name)].rms);
  j["azimuth_rms_deg"] = rms;
  j["azimuth_max_abs_deg"] = max_abs;
  j["inclination_rms_deg"] = inc_rms;
  j["position_rms_m"] = nlohmann::ordered_json::parse(position_json(r.position));
  // wellpath_eval.hpp: field runs; null keys where it does not apply.
  j["wellpath"] = nlohmann::ordered_json::parse(wellpath_json(r.wellpath));
  j["health"] = nlohmann::ordered_json{{"crc_errors", r.crc_errors},
                                       {"dropped_samples", r.dropped_samples},
                                       {"overruns", r.overruns},
                                       {"nan_outputs", r.nan_outputs}};
  // Tool-file scoring (DESIGN.md §6): null where a key does not apply.
  nlohmann::ordered_json tf_rms;
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) tf_rms[kAzimuthKeys[k]] = number_or_null(r.toolface[k].rms);
  j["toolface_rms_deg"] = tf_rms;
  j["scored_ticks"] = nlohmann::ordered_json{
      {"azimuth", r.scored.azimuth},
      {"toolface", r.scored.toolface ? nlohmann::ordered_json(*r.scored.toolface) : nlohmann::ordered_json(nullptr)},
      {"inclination", r.scored.inclination}};
  nlohmann::ordered_json unc;
  static constexpr const char* kAngles[3] = {"azimuth", "inclination", "toolface"};
  for (size_t a = 0; a < 3; ++a) {
    const Coverage& c = r.uncertainty[a];
    unc[kAngles[a]] = c.ticks == 0 ? nlohmann::ordered_json(nullptr)
                                   : nlohmann::ordered_json{{"within_1sigma", number_or_null(c.within_1sigma)},
                                                            {"within_2sigma", number_or_null(c.within_2sigma)}};
  }
  j["uncertainty"] = unc;
  j["mounting"] = fusion::name(r.mounting);
  char crc[16] = "";
  if (r.calibration_crc32) std::snprintf(crc, sizeof crc, "0x%08X", static_cast<unsigned>(*r.calibration_crc32));
  j["calibration"] = nlohmann::ordered_json{
      {"blob", r.calibration_blob},
      {"crc32", r.calibration_crc32 ? nlohmann::ordered_json(crc) : nlohmann::ordered_json(nullptr)},
      {"status", r.report.calibration}};
  return j.dump();
}

std::string to_table(const EvalResult& r) {
  std::string s;
  char buf[256];
  std::snprintf(buf, sizeof buf, "scenario %s  seed %s  ticks %zu  duration %.2f s\n",
                r.scenario.empty() ? "(files)" : r.scenario.c_str(),
                r.seed ? std::to_string(*r.seed).c_str() : "-", r.ticks, r.duration_s);
  s += buf;
  if (r.tool_file) {
    std::snprintf(buf, sizeof buf,
                  "mounting %s  tool file: %zu ticks scored (valid = 1, t >= %.0f s, inclination %.0f-%.0f deg)\n",
                  fusion::name(r.mounting), r.scored.azimuth, kMaskStartS, kMaskMinInclinationDeg,
                  kMaskMaxInclinationDeg);
  } else {
    std::snprintf(buf, sizeof buf, "mounting %s  rig file: %zu ticks scored (every tick)\n", fusion::name(r.mounting),
                  r.scored.azimuth);
  }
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
  for (const char* name : kExtraInclinationKeys) {
    const Score& sc = r.key_inclination[key_index(name)];
    if (sc.rms) {
      std::snprintf(buf, sizeof buf, "  %-15s %9.3f\n", name, *sc.rms);
    } else {
      std::snprintf(buf, sizeof buf, "  %-15s %9s\n", name, "-");
    }
    s += buf;
  }
  if (r.tool_file) {
    s += "toolface          RMS (deg)  max |err| (deg)  valid ticks\n";
    for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
      const Score& sc = r.toolface[k];
      if (!sc.rms) continue;
      std::snprintf(buf, sizeof buf, "  %-15s %9.3f %16.3f %12zu\n", kAzimuthKeys[k], *sc.rms, *sc.max_abs,
                    sc.valid_ticks);
      s += buf;
    }
  }
  static constexpr const char* kAngles[3] = {"azimuth", "inclination", "toolface"};
  for (size_t a = 0; a < 3; ++a) {
    const Coverage& c = r.uncertainty[a];
    if (c.ticks == 0) continue;
    std::snprintf(buf, sizeof buf, "uncertainty (slkf %s): %.1f %% within 1 sigma, %.1f %% within 2 sigma (%zu ticks)\n",
                  kAngles[a], 100.0 * c.within_1sigma.value_or(0.0), 100.0 * c.within_2sigma.value_or(0.0), c.ticks);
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
  if (r.calibration_crc32) {
    std::snprintf(buf, sizeof buf, "calibration blob: %s (CRC-32 0x%08X)\n", r.calibration_blob.c_str(),
                  static_cast<unsigned>(*r.calibration_crc32));
  } else {
    std::snprintf(buf, sizeof buf, "calibration blob: none (identity)\n");
  }
  s += buf;
  return s;
}

bool write_ticks_csv(const std::string& path, const std::vector<TickEstimates>& ticks,
                     const std::vector<probe::TruthRow>& truth, std::string& err) {
  // Written beside its name and renamed onto it: a failed write never
  // leaves a cut file, nor truncates the last run's.
  probe::OutputFile out;
  std::string why;
  if (!out.open(path, why)) {
    err = path + ": cannot create: " + why;
    return false;
  }
  std::FILE* f = out.get();
  std::vector<std::string> header = {"t_s", "truth_azimuth_deg", "truth_inclination_deg"};
  for (const char* k : kAzimuthKeys) {
    header.push_back(std::string(k) + "_azimuth_deg");
    header.push_back(std::string(k) + "_azimuth_err_deg");
  }
  for (const char* k : kInclinationKeys) header.push_back(std::string(k) + "_inclination_deg");
  // After the estimates: the SLF's weight and modelled error per source.
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) header.push_back(std::string("slf_w_") + kAzimuthKeys[k]);
  for (size_t k = 0; k < fusion::kAzimuthSourceCount; ++k) {
    header.push_back(std::string("slf_err_") + kAzimuthKeys[k] + "_deg");
  }
  // Then every estimate's three angles, each column once (the azimuths and
  // kInclinationKeys' inclinations are above already), the truth's toolface
  // and valid, and the mask.
  enum class Angle { kNone, kKeyInclination, kToolface };
  struct Extra {
    Angle angle;
    size_t k;
  };
  std::vector<Extra> extra;
  auto add_extra = [&](const std::string& name, Angle angle, size_t k) {
    if (std::find(header.begin(), header.end(), name) != header.end()) return;
    header.push_back(name);
    extra.push_back({angle, k});
  };
  for (size_t k = 0; k < kAzimuthKeys.size(); ++k) {
    add_extra(std::string(kAzimuthKeys[k]) + "_inclination_deg", Angle::kKeyInclination, k);
    add_extra(std::string(kAzimuthKeys[k]) + "_toolface_deg", Angle::kToolface, k);
  }
  for (const char* k : kInclinationKeys) {  // acc_a, acc_b: inclination only
    add_extra(std::string(k) + "_azimuth_deg", Angle::kNone, 0);
    add_extra(std::string(k) + "_toolface_deg", Angle::kNone, 0);
  }
  for (const char* name : {"truth_toolface_deg", "truth_valid", "scored"}) header.push_back(name);
  // Last, the fused output's reported 1 sigma of each angle (empty where it
  // reports none), the figure the "uncertainty" coverage scores.
  for (const char* name : {"slkf_azimuth_sigma_deg", "slkf_inclination_sigma_deg", "slkf_toolface_sigma_deg"})
    header.push_back(name);
  for (size_t i = 0; i < header.size(); ++i) std::fprintf(f, "%s%s", i ? "," : "", header[i].c_str());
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
    for (const Extra& x : extra) {
      bool valid = false;
      float v = 0.0f;
      if (x.angle == Angle::kKeyInclination) {
        valid = e.key_inclination_valid[x.k];
        v = e.key_inclination_deg[x.k];
      } else if (x.angle == Angle::kToolface) {
        valid = e.toolface_valid[x.k];
        v = e.toolface_deg[x.k];
      }
      if (valid && std::isfinite(v)) {
        std::fprintf(f, ",%.5f", static_cast<double>(v));
      } else {
        std::fprintf(f, ",");
      }
    }
    if (t.tool_form) {
      std::fprintf(f, ",%.6f,%d", t.toolface_deg, t.valid ? 1 : 0);
    } else {
      std::fprintf(f, ",,1");  // a rig file: no toolface, every row a reference
    }
    std::fprintf(f, ",%d", e.scored ? 1 : 0);
    for (size_t a = 0; a < e.fused_sigma_deg.size(); ++a) {
      const float sigma = e.fused_sigma_deg[a];
      if (e.fused_sigma_valid[a] && std::isfinite(sigma) && sigma > 0.0f) {
        std::fprintf(f, ",%.5f", static_cast<double>(sigma));
      } else {
        std::fprintf(f, ",");
      }
    }
    std::fprintf(f, "\n");
  }
  if (!out.commit(why)) {
    err = path + ": " + why;
    return false;
  }
  return true;
}

bool write_text_file(const std::string& path, const std::string& text, std::string& err) {
  probe::OutputFile out;
  std::string why;
  if (!out.open(path, why)) {
    err = path + ": cannot create: " + why;
    return false;
  }
  if (std::fputs(text.c_str(), out.get()) < 0 || !out.commit(why)) {
    err = path + ": " + (why.empty() ? std::string("write error") : why);
    return false;
  }
  return true;
}

}  // namespace probe_eval
