#include "probe_eval/wellpath_eval.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <span>
#include <utility>

namespace probe_eval {

namespace wp = fusion::wellpath;

namespace {

constexpr double kPi = 3.14159265358979323846;

double circ_diff_deg(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d <= -180.0) d += 360.0;
  if (d > 180.0) d -= 360.0;
  return d;
}

double circ_mean2_deg(double a, double b) {
  double m = b + 0.5 * circ_diff_deg(a, b);
  m = std::fmod(m, 360.0);
  return m < 0.0 ? m + 360.0 : m;
}

// Horizontal error of a path against the stations' GNSS positions, stations
// 1..n-1 (station 0 is the tie-on).
HorizontalScore score(const std::vector<wp::Position>& p, const std::vector<WellpathStation>& st,
                      uint64_t& nan_outputs) {
  HorizontalScore s;
  if (p.size() != st.size() || st.size() < 2) return s;
  double sum = 0.0, mx = 0.0;
  size_t n = 0;
  for (size_t k = 1; k < st.size(); ++k) {
    if (!std::isfinite(p[k].north_m) || !std::isfinite(p[k].east_m)) {
      ++nan_outputs;
      return HorizontalScore{};
    }
    const double e = std::hypot(p[k].north_m - st[k].gnss_n_m, p[k].east_m - st[k].gnss_e_m);
    sum += e * e;
    mx = std::max(mx, e);
    ++n;
  }
  s.rms_m = std::sqrt(sum / static_cast<double>(n));
  s.max_m = mx;
  return s;
}

// Stations at which unit A's and unit B's local level stood down.
std::pair<size_t, size_t> outside_counts(const std::vector<uint32_t>& flags) {
  size_t a = 0, b = 0;
  for (uint32_t f : flags) {
    a += (f & fusion::kWpLocalOutsideA) != 0u ? 1u : 0u;
    b += (f & fusion::kWpLocalOutsideB) != 0u ? 1u : 0u;
  }
  return {a, b};
}

wp::Position tie_on(const WellpathStation& s0) { return wp::Position{s0.gnss_n_m, s0.gnss_e_m, s0.gnss_d_m}; }

// A path through the stations by `method`, double precision (host tool, as
// probe-wellpath). Empty when the path refuses the stations.
std::vector<wp::Position> path_of(wp::Method method, const std::vector<WellpathStation>& st,
                                  const std::vector<wp::StationD>& stations) {
  std::vector<wp::PathPoint<double>> out(stations.size());
  std::vector<double> scratch(wp::asc_scratch_size(stations.size()));
  const wp::PathResult r = wp::compute_path<double>(method, std::span<const wp::StationD>(stations), tie_on(st[0]),
                                                    std::span<wp::PathPoint<double>>(out),
                                                    std::span<double>(scratch));
  std::vector<wp::Position> p;
  if (r.status != wp::Status::kOk) return p;
  for (const auto& o : out) p.push_back(o.position);
  return p;
}

enum class Source { kA, kB, kSlkf };

// Stations of one source; empty if any station lacks it.
std::vector<wp::StationD> stations_of(const std::vector<WellpathStation>& st, Source src) {
  std::vector<wp::StationD> s;
  for (const WellpathStation& w : st) {
    wp::StationD d;
    d.md_m = w.survey.md_m;
    if (src == Source::kSlkf) {
      if (!w.slkf_valid) return {};
      d.inc_deg = w.slkf_inc_deg;
      d.azi_deg = w.slkf_azi_deg;
    } else {
      const fusion::WellpathUnitStation& u = w.survey.unit[src == Source::kA ? 0 : 1];
      if (!u.valid) return {};
      d.inc_deg = u.inc_deg;
      d.azi_deg = u.azi_deg;
    }
    s.push_back(d);
  }
  return s;
}

std::string num(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", *v);
  return buf;
}

// Set the eq 5.2.7-5.2.8 references from station 0 (the tie-on rest).
fusion::WellpathAnfis::Settings two_level_settings(const std::vector<WellpathStation>& st, bool local_models) {
  fusion::WellpathAnfis::Settings s;
  for (size_t u = 0; u < fusion::kWellpathUnits; ++u) {
    const fusion::WellpathUnitStation& r = st.front().survey.unit[u];
    if (r.valid) {
      s.ref_field_mgauss[u] = r.field_mgauss;
      s.ref_horizontal_mgauss[u] = r.horizontal_mgauss;
    }
  }
  s.local_models = local_models;
  s.tie_on = tie_on(st.front());
  return s;
}

}  // namespace

bool run_two_level(const std::vector<WellpathStation>& st, bool local_models, std::vector<wp::Position>& positions,
                   std::vector<float>* weights_a, std::vector<uint32_t>* flags, bool local_coverage) {
  positions.clear();
  if (weights_a != nullptr) weights_a->clear();
  if (flags != nullptr) flags->clear();
  if (st.empty()) return false;
  fusion::WellpathAnfis f;
  fusion::WellpathAnfis::Settings s = two_level_settings(st, local_models);
  s.local_coverage = local_coverage;
  f.init(s);
  for (const WellpathStation& w : st) {
    if (f.update(w.survey) != wp::Status::kOk) return false;
    positions.push_back(f.output().position);
    if (weights_a != nullptr) weights_a->push_back(f.output().weight_a);
    if (flags != nullptr) flags->push_back(f.output().flags);
  }
  return true;
}

HorizontalScore horizontal_score(const std::vector<wp::Position>& p, const std::vector<WellpathStation>& st) {
  uint64_t nan_outputs = 0;
  return score(p, st, nan_outputs);
}

void WellpathEval::close_station() {
  if (!in_station_) return;
  in_station_ = false;
  if (avg_.count(0) < s_.min_ticks && avg_.count(1) < s_.min_ticks) return;
  cur_.survey = avg_.get();
  for (size_t u = 0; u < fusion::kWellpathUnits; ++u) {
    if (avg_.count(u) < s_.min_ticks) cur_.survey.unit[u].valid = false;
  }
  cur_.slkf_valid = slkf_inc_.count() >= s_.min_ticks;
  cur_.slkf_azi_deg = slkf_azi_.mean_deg();
  cur_.slkf_inc_deg = slkf_inc_.mean();
  if (n_truth_ == 0) return;
  cur_.gnss_n_m = sum_n_ / n_truth_;
  cur_.gnss_e_m = sum_e_ / n_truth_;
  cur_.gnss_d_m = sum_d_ / n_truth_;
  cur_.ref_azi_deg = static_cast<double>(ref_azi_.mean_deg());
  stations_.push_back(cur_);
}

void WellpathEval::add(const firmware::Tick& tick, const probe::SampleRow& sample, const probe::TruthRow& truth) {
  const double t_s = static_cast<double>(tick.t_ns) * 1e-9;
  if (!sample.md_m.has_value()) {
    close_station();
    return;
  }
  if (!in_station_) {
    // An md event: the cart has stopped at a station (the roll measure is read).
    in_station_ = true;
    station_t0_s_ = t_s;
    avg_.reset(*sample.md_m);
    cur_ = WellpathStation{};
    cur_.t_start_s = t_s;
    slkf_azi_.reset();
    ref_azi_.reset();
    slkf_inc_.reset();
    sum_n_ = sum_e_ = sum_d_ = 0.0;
    n_truth_ = 0;
  }
  if (t_s - station_t0_s_ < s_.settle_s || !tick.fused) return;
  cur_.t_end_s = t_s;
  ++cur_.ticks;
  const fusion::OrientationOutput& o = tick.orientation;
  for (size_t u = 0; u < fusion::kWellpathUnits; ++u) {
    const fusion::AzimuthOutput& az = o.azimuth[u == 0 ? static_cast<size_t>(fusion::AzimuthSource::mag_a)
                                                       : static_cast<size_t>(fusion::AzimuthSource::mag_b)];
    const fusion::InclinationOutput& in = o.inclination[u];
    if (!az.valid || !in.valid || !o.unit[u].present) continue;
    const fusion::UnitOutput& uo = o.unit[u];
    const float bh = uo.field_mgauss * std::cos(fusion::deg_to_rad(uo.dip_deg));
    avg_.add(u, in.mwd_inclination_deg, az.azimuth_deg, uo.field_mgauss, bh);
  }
  if (tick.slkf.azimuth.valid && tick.slkf.inclination.valid) {
    slkf_azi_.add(tick.slkf.azimuth.angle_deg);
    slkf_inc_.add(180.0f - tick.slkf.inclination.angle_deg);  // rig theta_y -> MWD
  }
  ref_azi_.add(static_cast<float>(truth.azimuth_deg));
  if (!truth.have_position[0]) return;  // the GNSS position: only rows that know it
  sum_n_ += truth.a_ned_m[0];
  sum_e_ += truth.a_ned_m[1];
  sum_d_ += truth.a_ned_m[2];
  ++n_truth_;
}

WellpathResult WellpathEval::finish() {
  close_station();
  WellpathResult r;
  r.stations = stations_;
  const auto& st = r.stations;
  if (st.size() < 3 || std::hypot(st[0].gnss_n_m, std::hypot(st[0].gnss_e_m, st[0].gnss_d_m)) > 0.05) return r;
  r.applies = true;
  const auto a = stations_of(st, Source::kA), b = stations_of(st, Source::kB), k = stations_of(st, Source::kSlkf);
  if (!a.empty()) {
    r.mcm = score(path_of(wp::Method::kMinimumCurvature, st, a), st, r.nan_outputs);
    r.spline = score(path_of(wp::Method::kAdvancedSplineCurve, st, a), st, r.nan_outputs);
  }
  if (!b.empty()) r.spline_undisturbed = score(path_of(wp::Method::kAdvancedSplineCurve, st, b), st, r.nan_outputs);
  if (!k.empty()) r.spline_slkf = score(path_of(wp::Method::kAdvancedSplineCurve, st, k), st, r.nan_outputs);
  std::vector<wp::Position> p;
  if (run_two_level(st, true, p, &r.anfis_weight_a, &r.anfis_flags)) r.anfis = score(p, st, r.nan_outputs);
  if (run_two_level(st, false, p, nullptr)) r.anfis_no_local = score(p, st, r.nan_outputs);
  return r;
}

std::string wellpath_json(const WellpathResult& r) {
  auto group = [&](bool max) {
    auto v = [&](const HorizontalScore& s) { return num(max ? s.max_m : s.rms_m); };
    return "{\"mcm\":" + v(r.mcm) + ",\"spline\":" + v(r.spline) + ",\"anfis\":" + v(r.anfis) +
           ",\"spline_undisturbed\":" + v(r.spline_undisturbed) + ",\"spline_slkf\":" + v(r.spline_slkf) +
           ",\"anfis_no_local\":" + v(r.anfis_no_local) + "}";
  };
  // Stations at which a unit's local level stood down (null: no two-level path).
  std::string outside = "{\"a\":null,\"b\":null}";
  if (r.anfis.rms_m && !r.anfis_flags.empty()) {
    const auto [a, b] = outside_counts(r.anfis_flags);
    outside = "{\"a\":" + std::to_string(a) + ",\"b\":" + std::to_string(b) + "}";
  }
  return "{\"horizontal_rms_m\":" + group(false) + ",\"horizontal_max_m\":" + group(true) +
         ",\"anfis_local_outside\":" + outside + "}";
}

std::string wellpath_table(const WellpathResult& r) {
  if (!r.applies) return "";
  std::string s;
  char buf[160];
  std::snprintf(buf, sizeof buf, "well path (%zu stations)  horizontal RMS (m)  max (m)\n", r.stations.size());
  s += buf;
  const std::pair<const char*, const HorizontalScore*> rows[] = {
      {"mcm", &r.mcm},       {"spline", &r.spline},           {"anfis", &r.anfis},
      {"spline_undisturbed", &r.spline_undisturbed}, {"spline_slkf", &r.spline_slkf},
      {"anfis_no_local", &r.anfis_no_local}};
  for (const auto& [name, sc] : rows) {
    if (sc->rms_m) {
      std::snprintf(buf, sizeof buf, "  %-20s %18.3f %8.3f\n", name, *sc->rms_m, *sc->max_m);
    } else {
      std::snprintf(buf, sizeof buf, "  %-20s %18s %8s\n", name, "-", "-");
    }
    s += buf;
  }
  if (!r.anfis_weight_a.empty()) {
    float mn = 1.0f;
    for (float w : r.anfis_weight_a) mn = std::min(mn, w);
    std::snprintf(buf, sizeof buf, "  two-level weight of IMU A: min %.3f over the stations\n",
                  static_cast<double>(mn));
    s += buf;
  }
  if (!r.anfis_flags.empty()) {
    const auto [a, b] = outside_counts(r.anfis_flags);
    std::snprintf(buf, sizeof buf,
                  "  local level stood down (outside its training coverage): A %zu, B %zu of %zu stations\n", a, b,
                  r.anfis_flags.size());
    s += buf;
  }
  return s;
}

bool write_wellpath_training(const std::string& dir, const WellpathResult& r, std::string& err) {
  if (!r.applies) return true;  // not a field run: nothing to teach
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    err = dir + ": cannot create: " + ec.message();
    return false;
  }
  auto open = [&](const std::string& name, const char* header) -> std::FILE* {
    const std::string path = dir + "/" + name;
    const bool fresh = !std::filesystem::exists(path);
    std::FILE* f = std::fopen(path.c_str(), "ab");
    if (f == nullptr) {
      err = path + ": cannot open";
      return nullptr;
    }
    if (fresh) std::fprintf(f, "%s\n", header);
    return f;
  };
  std::FILE* g = open("wellpath_global.csv", "d_ddtgfs_mgauss,d_ddgfhi_mgauss,azi_diff_deg,weight_a,err_a_deg,err_b_deg,md_m");
  if (g == nullptr) return false;
  std::FILE* l[2] = {open("wellpath_local_a.csv", "azi_deg,inc_deg,correction_deg,md_m"),
                     open("wellpath_local_b.csv", "azi_deg,inc_deg,correction_deg,md_m")};
  if (l[0] == nullptr || l[1] == nullptr) {
    std::fclose(g);
    if (l[0] != nullptr) std::fclose(l[0]);
    if (l[1] != nullptr) std::fclose(l[1]);
    return false;
  }
  const auto& st = r.stations;
  const auto ref = two_level_settings(st, false);
  auto dev = [&](const fusion::WellpathUnitStation& u, size_t unit, float& t, float& h) {
    t = fusion::WellpathAnfis::ddtgfs_mgauss(u.field_mgauss, ref.ref_field_mgauss[unit]);
    h = fusion::WellpathAnfis::ddgfhi_mgauss(u.horizontal_mgauss, ref.ref_horizontal_mgauss[unit]);
  };
  for (size_t k = 0; k < st.size(); ++k) {
    const auto& ua = st[k].survey.unit[0];
    const auto& ub = st[k].survey.unit[1];
    if (ua.valid && ub.valid) {
      std::array<float, 2> t{}, h{};
      dev(ua, 0, t[0], h[0]);
      dev(ub, 1, t[1], h[1]);
      const fusion::WellpathGlobalFeatures f = fusion::WellpathAnfis::global_features(t, h, ua.azi_deg, ub.azi_deg);
      const double ea = circ_diff_deg(ua.azi_deg, st[k].ref_azi_deg);
      const double eb = circ_diff_deg(ub.azi_deg, st[k].ref_azi_deg);
      const float w = fusion::WellpathAnfis::teaching_weight_a(static_cast<float>(ea), static_cast<float>(eb));
      std::fprintf(g, "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f\n", static_cast<double>(f.d_ddtgfs_mgauss),
                   static_cast<double>(f.d_ddgfhi_mgauss), static_cast<double>(f.azi_diff_deg),
                   static_cast<double>(w), ea, eb, st[k].survey.md_m);
    }
    if (k + 1 >= st.size()) continue;
    // Local rows: the step k -> k+1 of each clean unit against the GNSS step.
    const double dn = st[k + 1].gnss_n_m - st[k].gnss_n_m, de = st[k + 1].gnss_e_m - st[k].gnss_e_m;
    if (std::hypot(dn, de) < 0.2) continue;  // too short a step for a heading from GNSS
    const double gnss_heading = std::atan2(de, dn) * 180.0 / kPi;
    for (size_t u = 0; u < 2; ++u) {
      const auto& s0 = st[k].survey.unit[u];
      const auto& s1 = st[k + 1].survey.unit[u];
      if (!s0.valid || !s1.valid) continue;
      float t0, h0, t1, h1;
      dev(s0, u, t0, h0);
      dev(s1, u, t1, h1);
      const float lim = WellpathEval::kCleanField_mgauss;
      if (t0 > lim || h0 > lim || t1 > lim || h1 > lim) continue;
      // A field added across the Earth's changes |B| and |B_h| only to second
      // order but turns the azimuth: the units must also agree.
      const auto& o0 = st[k].survey.unit[1 - u];
      const auto& o1 = st[k + 1].survey.unit[1 - u];
      if (!o0.valid || !o1.valid ||
          std::fabs(circ_diff_deg(s0.azi_deg, o0.azi_deg)) > WellpathEval::kCleanAzimuthDiff_deg ||
          std::fabs(circ_diff_deg(s1.azi_deg, o1.azi_deg)) > WellpathEval::kCleanAzimuthDiff_deg) {
        continue;
      }
      const double azi = circ_mean2_deg(s1.azi_deg, s0.azi_deg);
      const double inc = 0.5 * (static_cast<double>(s0.inc_deg) + static_cast<double>(s1.inc_deg));
      std::fprintf(l[u], "%.6g,%.6g,%.6g,%.4f\n", azi, inc, circ_diff_deg(gnss_heading, azi),
                   st[k].survey.md_m);
    }
  }
  bool ok = std::ferror(g) == 0 && std::ferror(l[0]) == 0 && std::ferror(l[1]) == 0;
  ok = (std::fclose(g) == 0) && ok;
  ok = (std::fclose(l[0]) == 0) && ok;
  ok = (std::fclose(l[1]) == 0) && ok;
  if (!ok) err = dir + "/wellpath_*.csv: write error";
  return ok;
}

}  // namespace probe_eval
