// Scenario files: TOML in, TOML out (README.md "Scenario files").
#include "probe_sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "probe/line_source.hpp"
#include "probe/number_text.hpp"
#include "probe_sim/rng.hpp"

#ifndef PROBE_SIM_SOURCE_SCENARIO_DIR
#define PROBE_SIM_SOURCE_SCENARIO_DIR ""
#endif

namespace probe::sim {

namespace {

constexpr double kDt_s = 1.0 / 204.8;

std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  // TOML floats need a '.' or exponent; integers print as e.g. "3" -> "3.0".
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

/// A TOML table being read: remembers the keys used, so unknown keys (typos)
/// are reported, and names every problem as FILE: key 'a.b[2].c': reason.
class Tab {
 public:
  Tab(const toml::table& t, std::string path, const std::string& file)
      : t_(&t), path_(std::move(path)), file_(&file) {}

  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    throw ScenarioError(*file_ + ": key '" + full(key) + "': " + why);
  }
  std::string full(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  bool has(const char* key) const { return t_->contains(key); }

  const toml::node* get(const char* key) {
    used_.insert(key);
    return t_->get(key);
  }

  std::optional<double> opt_num(const char* key) {
    const toml::node* n = get(key);
    if (!n) return std::nullopt;
    if (auto v = n->value_exact<double>()) return check_finite(key, *v);
    if (auto v = n->value_exact<int64_t>()) return static_cast<double>(*v);
    fail(key, "expected a number");
  }
  double num(const char* key, double def, double lo = -1e300, double hi = 1e300) {
    const double v = opt_num(key).value_or(def);
    if (v < lo || v > hi) {
      std::ostringstream o;
      o << "value " << v << " is out of range [" << lo << ", " << hi << "]";
      fail(key, o.str());
    }
    return v;
  }
  void num_into(const char* key, double& dst, double scale, double lo = -1e300, double hi = 1e300) {
    if (auto v = opt_num(key)) {
      if (*v < lo || *v > hi) {
        std::ostringstream o;
        o << "value " << *v << " is out of range [" << lo << ", " << hi << "]";
        fail(key, o.str());
      }
      dst = *v * scale;
    }
  }
  int integer(const char* key, int def, int lo, int hi) {
    const toml::node* n = get(key);
    if (!n) return def;
    auto v = n->value_exact<int64_t>();
    if (!v) fail(key, "expected an integer");
    if (*v < lo || *v > hi) fail(key, "value " + std::to_string(*v) + " is out of range [" +
                                          std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(*v);
  }
  uint64_t unsigned_integer(const char* key, uint64_t def) {
    const toml::node* n = get(key);
    if (!n) return def;
    auto v = n->value_exact<int64_t>();
    if (!v) fail(key, "expected an integer");
    if (*v < 0) fail(key, "must be >= 0");
    return static_cast<uint64_t>(*v);
  }
  bool boolean(const char* key, bool def) {
    const toml::node* n = get(key);
    if (!n) return def;
    auto v = n->value_exact<bool>();
    if (!v) fail(key, "expected true or false");
    return *v;
  }
  std::string str(const char* key, const std::string& def) {
    const toml::node* n = get(key);
    if (!n) return def;
    auto v = n->value_exact<std::string>();
    if (!v) fail(key, "expected a string");
    return *v;
  }
  std::string choice(const char* key, const std::string& def, std::initializer_list<const char*> ok) {
    const std::string v = str(key, def);
    std::string list;
    for (const char* o : ok) {
      if (v == o) return v;
      list += list.empty() ? std::string("'") + o + "'" : std::string(", '") + o + "'";
    }
    fail(key, "'" + v + "' is not one of " + list);
  }
  std::vector<double> numbers(const char* key, size_t n) {
    const toml::node* nd = get(key);
    std::vector<double> out;
    if (!nd) return out;
    const toml::array* a = nd->as_array();
    if (!a || a->size() != n) fail(key, "expected an array of " + std::to_string(n) + " numbers");
    for (const toml::node& e : *a) {
      if (auto v = e.value_exact<double>()) out.push_back(check_finite(key, *v));
      else if (auto w = e.value_exact<int64_t>()) out.push_back(static_cast<double>(*w));
      else fail(key, "expected an array of " + std::to_string(n) + " numbers");
    }
    return out;
  }
  /// A number, or a range [lo, hi] drawn per seed (tool scenarios).
  Draw draw(const char* key, Draw def, double lo = -1e300, double hi = 1e300) {
    const toml::node* nd = get(key);
    if (!nd) return def;
    Draw d;
    if (const toml::array* a = nd->as_array()) {
      const char* why = "expected a number or a range [lo, hi]";
      if (a->size() != 2) fail(key, why);
      double v[2];
      for (size_t i = 0; i < 2; ++i) {
        const toml::node* e = a->get(i);
        if (auto x = e->value_exact<double>()) v[i] = check_finite(key, *x);
        else if (auto w = e->value_exact<int64_t>()) v[i] = static_cast<double>(*w);
        else fail(key, why);
      }
      if (v[1] < v[0]) fail(key, "range [lo, hi] needs lo <= hi");
      d = {v[0], v[1]};
    } else {
      const double v = opt_num(key).value();
      d = Draw::fixed(v);
    }
    if (d.lo < lo || d.hi > hi) {
      std::ostringstream o;
      o << "value out of range [" << lo << ", " << hi << "]";
      fail(key, o.str());
    }
    return d;
  }
  void vec_into(const char* key, Vec3& dst, double scale) {
    auto v = numbers(key, 3);
    if (!v.empty()) dst = {v[0] * scale, v[1] * scale, v[2] * scale};
  }
  Vec3 vec(const char* key, Vec3 def) {
    vec_into(key, def, 1.0);
    return def;
  }
  Vec3 direction(const char* key, Vec3 def) {
    const Vec3 v = vec(key, def);
    if (norm(v) == 0.0) fail(key, "direction must not be zero");
    return v;
  }
  void arr6_into(const char* key, std::array<double, 6>& dst) {
    auto v = numbers(key, 6);
    for (size_t i = 0; i < v.size(); ++i) dst[i] = v[i];
  }
  /// 3x3 matrix as [[..],[..],[..]], or its diagonal as [a, b, c].
  void mat_into(const char* key, Mat3& dst) {
    const toml::node* nd = get(key);
    if (!nd) return;
    const toml::array* a = nd->as_array();
    const char* why = "expected [[3 numbers] x 3] or a diagonal [3 numbers]";
    if (!a || a->size() != 3) fail(key, why);
    if (a->get(0)->is_array()) {
      for (size_t r = 0; r < 3; ++r) {
        const toml::array* row = a->get(r)->as_array();
        if (!row || row->size() != 3) fail(key, why);
        for (size_t c = 0; c < 3; ++c) {
          auto v = row->get(c)->value<double>();
          if (!v) fail(key, why);
          dst.row[r][static_cast<int>(c)] = *v;
        }
      }
    } else {
      Vec3 d;
      for (size_t i = 0; i < 3; ++i) {
        auto v = a->get(i)->value<double>();
        if (!v) fail(key, why);
        d[static_cast<int>(i)] = *v;
      }
      dst = Mat3::diag(d);
    }
  }
  std::optional<Tab> sub(const char* key) {
    const toml::node* n = get(key);
    if (!n) return std::nullopt;
    const toml::table* t = n->as_table();
    if (!t) fail(key, "expected a table");
    return Tab(*t, full(key), *file_);
  }
  std::vector<Tab> tables(const char* key) {
    std::vector<Tab> out;
    const toml::node* n = get(key);
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(key, "expected an array of tables ([[" + std::string(key) + "]])");
    for (size_t i = 0; i < a->size(); ++i) {
      const toml::table* t = a->get(i)->as_table();
      if (!t) fail(key, "expected an array of tables ([[" + std::string(key) + "]])");
      out.emplace_back(*t, full(key) + "[" + std::to_string(i) + "]", *file_);
    }
    return out;
  }
  /// Report the first key that nobody asked for.
  void done() const {
    for (const auto& [k, v] : *t_) {
      if (!used_.count(std::string(k.str()))) fail(std::string(k.str()), "unknown key");
    }
  }

 private:
  double check_finite(const char* key, double v) const {
    if (!std::isfinite(v)) fail(key, "must be finite");
    return v;
  }
  const toml::table* t_;
  std::string path_;
  const std::string* file_;
  std::set<std::string> used_;
};

// ---- sensor parameter keys (shared by reader and writer) -------------------

enum class SensorKind { kGyro, kAccel, kMag };

/// Calls f(key, double&, scale, min) / f(key, Vec3&, scale) / f(key, array6&)
/// / f(key, Mat3&) for every parameter of the sensor kind. `scale` converts the
/// file's unit (named in the key) to the model's output unit.
template <class F>
void visit_sensor(SensorKind k, SensorSpec& s, F&& f) {
  ChannelNoiseSpec& n = s.noise;
  switch (k) {
    case SensorKind::kGyro:
      f("white_rms_dps", n.white_rms, 1.0);
      f("arw_deg_per_sqrt_h", n.random_walk, 1.0 / 60.0);
      f("bias_instability_deg_per_h", n.bias_instability, 1.0 / 3600.0);
      f("rrw_deg_per_h_per_sqrt_h", n.rate_random_walk, 1.0 / 3600.0 / 60.0);
      f("bias_dps", s.bias, 1.0);
      f("turn_on_bias_sigma_dps", s.bias_sigma, 1.0);
      f("tempco_dps_per_c", s.tempco, 1.0);
      f("range_dps", s.range, 1.0);
      f("lsb_dps", s.lsb, 1.0);
      break;
    case SensorKind::kAccel:
      f("white_rms_mg", n.white_rms, 1e-3);
      f("vrw_m_per_s_per_sqrt_h", n.random_walk, 1.0 / 60.0 / kG_mps2);
      f("bias_instability_mg", n.bias_instability, 1e-3);
      f("rrw_mg_per_sqrt_h", n.rate_random_walk, 1e-3 / 60.0);
      f("bias_mg", s.bias, 1e-3);
      f("turn_on_bias_sigma_mg", s.bias_sigma, 1e-3);
      f("tempco_mg_per_c", s.tempco, 1e-3);
      f("range_g", s.range, 1.0);
      f("lsb_g", s.lsb, 1.0);
      break;
    case SensorKind::kMag:
      f("white_rms_mgauss", n.white_rms, 1.0);
      f("pink_mgauss", n.bias_instability, 1.0);
      f("rrw_mgauss_per_sqrt_h", n.rate_random_walk, 1.0 / 60.0);
      f("hard_iron_mgauss", s.hard_iron, 1.0);
      f("hard_iron_sigma_mgauss", s.hard_iron_sigma, 1.0);
      f("soft_iron", s.soft_iron);
      f("soft_iron_sigma", s.soft_iron_sigma, 1.0);
      f("tempco_mgauss_per_c", s.tempco, 1.0);
      f("range_mgauss", s.range, 1.0);
      f("lsb_mgauss", s.lsb, 1.0);
      break;
  }
  f("flicker_tau_min_s", n.flicker_tau_min_s, 1.0);
  f("flicker_tau_max_s", n.flicker_tau_max_s, 1.0);
  f("scale_factor", s.scale_factor, 1.0);
  f("scale_factor_sigma", s.scale_factor_sigma, 1.0);
  f("misalignment_deg", s.misalignment_deg);
  f("misalignment_sigma_deg", s.misalignment_sigma_deg, 1.0);
}

template <class F>
void visit_temp(TempSpec& t, F&& f) {
  f("ambient_c", t.ambient_c, 1.0);
  f("self_heating_c", t.self_heating_c, 1.0);
  f("self_heating_tau_s", t.self_heating_tau_s, 1.0);
  f("reference_c", t.reference_c, 1.0);
  f("white_rms_c", t.white_rms_c, 1.0);
  f("lsb_c", t.lsb_c, 1.0);
}

template <class F>
void visit_shock_model(ShockModelSpec& m, F&& f) {
  f("accel_gain_g_per_n", m.accel_gain_g_per_n, 1.0);
  f("accel_decay_length_m", m.accel_decay_length_m, 1.0);
  f("accel_cross_axis", m.accel_cross_axis, 1.0);
  f("accel_bias_shift_mg_per_kn", m.accel_bias_shift_mg_per_kn, 1.0);
  f("gyro_gain_dps_per_n", m.gyro_gain_dps_per_n, 1.0);
  f("gyro_decay_length_m", m.gyro_decay_length_m, 1.0);
  f("torsion_fraction", m.torsion_fraction, 1.0);
  f("rectified_angle_deg_per_kn", m.rectified_angle_deg_per_kn, 1.0);
  f("rectified_duration_s", m.rectified_duration_s, 1.0);
  f("gyro_bias_shift_dps_per_kn", m.gyro_bias_shift_dps_per_kn, 1.0);
  f("bias_shift_recovery_s", m.bias_shift_recovery_s, 1.0);
  f("mag_gain_mgauss_per_n", m.mag_gain_mgauss_per_n, 1.0);
}

/// Reader visitor: every key optional, overrides the current value.
struct ReadVisitor {
  Tab& t;
  /// Signs matter only for these; every other scalar is a size and must be >= 0.
  static bool is_signed(const std::string& k) {
    return k.find("tempco") != std::string::npos || k.find("shift") != std::string::npos ||
           k.find("rectified_angle") != std::string::npos || k.find("torsion") != std::string::npos;
  }
  void operator()(const char* k, double& v, double scale) {
    t.num_into(k, v, scale, is_signed(k) ? -1e300 : 0.0);
  }
  void operator()(const char* k, Vec3& v, double scale) { t.vec_into(k, v, scale); }
  void operator()(const char* k, std::array<double, 6>& v) { t.arr6_into(k, v); }
  void operator()(const char* k, Mat3& v) { t.mat_into(k, v); }
};

/// Writer visitor: key = value in the file's unit.
struct WriteVisitor {
  std::ostringstream& o;
  void operator()(const char* k, double& v, double scale) { o << k << " = " << fmt(v / scale) << "\n"; }
  void operator()(const char* k, Vec3& v, double scale) {
    o << k << " = [" << fmt(v.x / scale) << ", " << fmt(v.y / scale) << ", " << fmt(v.z / scale) << "]\n";
  }
  void operator()(const char* k, std::array<double, 6>& v) {
    o << k << " = [";
    for (size_t i = 0; i < 6; ++i) o << (i ? ", " : "") << fmt(v[i]);
    o << "]\n";
  }
  void operator()(const char* k, Mat3& m) {
    o << k << " = [";
    for (size_t r = 0; r < 3; ++r) {
      o << (r ? ", " : "") << "[" << fmt(m.row[r].x) << ", " << fmt(m.row[r].y) << ", " << fmt(m.row[r].z) << "]";
    }
    o << "]\n";
  }
};

const char* kSensorNames[3] = {"gyro", "accel", "mag"};

SensorSpec& sensor_of(UnitSpec& u, int k) { return k == 0 ? u.gyro : (k == 1 ? u.accel : u.mag); }

void check_sensor(const Tab& t, SensorKind k, const SensorSpec& s) {
  const ChannelNoiseSpec& n = s.noise;
  const char* white = k == SensorKind::kGyro ? "white_rms_dps" : (k == SensorKind::kAccel ? "white_rms_mg" : "white_rms_mgauss");
  const double arw_per_sample = n.random_walk / std::sqrt(kDt_s);
  if (n.white_rms > 0.0 && n.white_rms < arw_per_sample * (1.0 - 1e-12)) {
    std::ostringstream o;
    o << "the white noise RMS is below the per-sample noise of the random walk at 204.8 Hz ("
      << (k == SensorKind::kAccel ? arw_per_sample * 1e3 : arw_per_sample) << ")";
    t.fail(white, o.str());
  }
  if (!(n.flicker_tau_min_s > kDt_s) || !(n.flicker_tau_max_s > n.flicker_tau_min_s)) {
    t.fail("flicker_tau_min_s", "need 1/204.8 s < flicker_tau_min_s < flicker_tau_max_s");
  }
}

void read_unit(Tab& imu, const char* key, std::array<UnitSpec, 2>& units, int first, int last) {
  for (int k = 0; k < 3; ++k) {
    if (auto s = imu.sub(kSensorNames[k])) {
      for (int u = first; u <= last; ++u) {
        ReadVisitor rv{*s};
        visit_sensor(static_cast<SensorKind>(k), sensor_of(units[static_cast<size_t>(u)], k), rv);
      }
      s->done();
      for (int u = first; u <= last; ++u) check_sensor(*s, static_cast<SensorKind>(k), sensor_of(units[static_cast<size_t>(u)], k));
    }
  }
  if (auto s = imu.sub("temp")) {
    for (int u = first; u <= last; ++u) {
      TempSpec& T = units[static_cast<size_t>(u)].temp;
      ReadVisitor rv{*s};
      visit_temp(T, rv);
      // The ramp (tool scenarios): written back only when set.
      s->num_into("ramp_c", T.ramp_c, 1.0, -200.0, 200.0);
      s->num_into("ramp_start_s", T.ramp_start_s, 1.0, 0.0, 1e6);
      s->num_into("ramp_end_s", T.ramp_end_s, 1.0, 0.0, 1e6);
      if (T.ramp_c != 0.0 && !(T.ramp_end_s > T.ramp_start_s)) s->fail("ramp_end_s", "must be after ramp_start_s");
    }
    s->done();
  }
  (void)key;
}

AxisSegment read_segment(Tab& m, double duration) {
  AxisSegment seg;
  seg.t0_s = m.num("start_s", 0.0, 0.0, 1e6);
  if (!m.has("end_s")) m.fail("end_s", "missing");
  seg.t1_s = m.num("end_s", 0.0, 0.0, 1e6);
  if (seg.t1_s <= seg.t0_s) m.fail("end_s", "must be after start_s");
  if (duration > 0.0 && seg.t1_s > duration + 1e-9) m.fail("end_s", "is after the end of the run (duration_s)");
  if (!m.has("to")) m.fail("to", "missing");
  seg.to = m.num("to", 0.0);
  seg.blend = m.choice("blend", "quintic", {"quintic", "septic"}) == "septic" ? Blend::kSeptic : Blend::kQuintic;
  return seg;
}

constexpr const char* kChannelNames[9] = {"inclination", "azimuth", "toolface", "north", "east",
                                           "down",        "x0",      "y0",       "z0"};
bool is_angle(ToolChannel c) { return static_cast<int>(c) <= static_cast<int>(ToolChannel::kToolface); }
const char* channel_name(ToolChannel c) { return kChannelNames[static_cast<int>(c)]; }

ToolMotionSpec read_tool_motion(Tab& m, double duration) {
  ToolMotionSpec ms;
  const std::string axis = m.choice("axis", "", {"inclination", "azimuth", "toolface", "north", "east", "down",
                                                 "x0", "y0", "z0"});
  for (int i = 0; i < 9; ++i) {
    if (axis == kChannelNames[i]) ms.channel = static_cast<ToolChannel>(i);
  }
  const std::string kind = m.choice("kind", "move", {"move", "rate", "oscillate"});
  ms.kind = kind == "move" ? ToolMotionKind::kMove : (kind == "rate" ? ToolMotionKind::kRate : ToolMotionKind::kOscillate);
  ms.start_s = m.num("start_s", 0.0, 0.0, 1e6);
  if (!m.has("end_s")) m.fail("end_s", "missing");
  ms.end_s = m.num("end_s", 0.0, 0.0, 1e6);
  if (ms.end_s <= ms.start_s) m.fail("end_s", "must be after start_s");
  if (ms.end_s > duration + 1e-9) m.fail("end_s", "is after the end of the run (duration_s)");
  const double half = 0.5 * (ms.end_s - ms.start_s);
  const bool angle = is_angle(ms.channel);
  switch (ms.kind) {
    case ToolMotionKind::kMove:
      if (!m.has("to")) m.fail("to", "missing");
      ms.to = m.draw("to", {}, ms.channel == ToolChannel::kInclination ? 0.0 : -1e6,
                     ms.channel == ToolChannel::kInclination ? 180.0 : 1e6);
      if (m.has("wrap") && !angle) m.fail("wrap", "only for inclination, azimuth and toolface");
      ms.wrap = m.boolean("wrap", false);
      ms.blend = m.choice("blend", "quintic", {"quintic", "septic"}) == "septic" ? Blend::kSeptic : Blend::kQuintic;
      break;
    case ToolMotionKind::kRate:
      if (m.has("rate") == m.has("rate_rpm")) m.fail("rate", "give one of rate and rate_rpm");
      if (m.has("rate_rpm")) {
        if (!angle) m.fail("rate_rpm", "only for inclination, azimuth and toolface");
        const Draw rpm = m.draw("rate_rpm", {}, -1e4, 1e4);
        ms.rate = {rpm.lo * 6.0, rpm.hi * 6.0};  // 1 rpm = 6 deg/s
      } else {
        ms.rate = m.draw("rate", {}, -1e5, 1e5);
      }
      ms.ramp_s = m.num("ramp_s", std::min(1.0, half), 0.0, 1e6);
      if (ms.ramp_s <= 0.0 || ms.ramp_s > half + 1e-12) m.fail("ramp_s", "must be > 0 and at most half the segment");
      ms.stick_slip = m.draw("stick_slip", Draw::fixed(0.0), 0.0, 1.0);
      ms.stick_slip_hz = m.draw("stick_slip_hz", Draw::fixed(0.0), 0.0, 1e3);
      ms.stick_slip_phase_deg = m.draw("stick_slip_phase_deg", Draw::fixed(0.0));
      if (ms.stick_slip.hi > 0.0 && ms.stick_slip_hz.lo <= 0.0) m.fail("stick_slip_hz", "must be > 0 with a stick_slip");
      break;
    case ToolMotionKind::kOscillate: {
      if (!m.has("freq_hz")) m.fail("freq_hz", "missing");
      ms.freq_hz = m.draw("freq_hz", {}, 1e-6, 1e4);
      const int given = (m.has("amplitude") ? 1 : 0) + (m.has("rate_amplitude") ? 1 : 0) +
                        (m.has("accel_amplitude") ? 1 : 0);
      if (given != 1) m.fail("amplitude", "give one of amplitude, rate_amplitude and accel_amplitude");
      if (m.has("amplitude")) {
        ms.amplitude = m.draw("amplitude", {}, -1e6, 1e6);
      } else if (m.has("rate_amplitude")) {
        ms.amplitude = m.draw("rate_amplitude", {}, -1e6, 1e6);
        ms.amplitude_kind = AmplitudeKind::kRate;
      } else {
        ms.amplitude = m.draw("accel_amplitude", {}, -1e6, 1e6);
        ms.amplitude_kind = AmplitudeKind::kAccel;
      }
      ms.phase_deg = m.draw("phase_deg", Draw::fixed(0.0));
      ms.ramp_s = m.num("ramp_s", std::min(0.5, half), 0.0, 1e6);
      if (ms.ramp_s <= 0.0 || ms.ramp_s > half + 1e-12) m.fail("ramp_s", "must be > 0 and at most half the window");
      break;
    }
  }
  m.done();
  return ms;
}

void check_disjoint(const Tab& t, const char* what, std::vector<AxisSegment>& segs) {
  std::sort(segs.begin(), segs.end(), [](const AxisSegment& a, const AxisSegment& b) { return a.t0_s < b.t0_s; });
  for (size_t i = 1; i < segs.size(); ++i) {
    if (segs[i].t0_s < segs[i - 1].t1_s - 1e-12) {
      t.fail("motion", std::string("two '") + what + "' segments overlap in time");
    }
  }
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& origin) {
  if (const std::string why = probe::toml_text_problem(text); !why.empty()) {
    throw ScenarioError(origin + ": " + why + " (not TOML)");
  }
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ScenarioError(origin + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                        ": TOML syntax error: " + probe::quote_text(e.description(), 200));
  }
  Tab top(root, "", origin);
  Scenario sc;
  sc.source = origin;
  sc.name = std::filesystem::path(origin).stem().string();

  auto head = top.sub("scenario");
  if (!head) top.fail("scenario", "missing [scenario] table");
  sc.name = head->str("name", sc.name);
  sc.description = head->str("description", "");
  const std::string kind = head->choice("kind", "rig", {"rig", "field", "tool"});
  sc.kind = kind == "field" ? ScenarioKind::kField : (kind == "tool" ? ScenarioKind::kTool : ScenarioKind::kRig);
  sc.mounting = head->choice("mounting", kind == "tool" ? "tool" : "rig", {"rig", "tool"}) == "tool"
                    ? ScenarioMounting::kTool
                    : ScenarioMounting::kRig;
  sc.duration_s = head->num("duration_s", sc.kind == ScenarioKind::kField ? 0.0 : 59.0, 0.0, 1e6);
  if (sc.kind != ScenarioKind::kField && sc.duration_s <= 0.0) head->fail("duration_s", "must be > 0");
  sc.earth_rate = head->boolean("earth_rate", true);
  sc.latitude_deg = head->num("latitude_deg", sc.latitude_deg, -90.0, 90.0);
  sc.md_stretch_m_per_km = head->num("md_stretch_m_per_km", 0.0, -2.5, 2.5);
  sc.field_total_nT = head->num("earth_field_total_nT", sc.field_total_nT, 1.0, 1e6);
  sc.field_horizontal_nT = head->num("earth_field_horizontal_nT", sc.field_horizontal_nT, 0.0, 1e6);
  if (sc.field_horizontal_nT > sc.field_total_nT) head->fail("earth_field_horizontal_nT", "exceeds the total field");
  head->done();

  if (sc.kind == ScenarioKind::kRig) {
    if (top.has("field")) top.fail("field", "only for kind = \"field\"");
    if (top.has("tool")) top.fail("tool", "only for kind = \"tool\"");
    if (auto r = top.sub("rig")) {
      sc.rig.rho_a_m = r->num("imu_a_m", sc.rig.rho_a_m, 0.0, 100.0);
      sc.rig.rho_b_m = r->num("imu_b_m", sc.rig.rho_b_m, 0.0, 100.0);
      sc.rig.stage_dir_ned = r->direction("stage_direction_ned", sc.rig.stage_dir_ned);
      sc.rig.inclination_deg.initial = r->num("initial_inclination_deg", 0.0, 0.0, 180.0);
      sc.rig.azimuth_deg.initial = r->num("initial_azimuth_deg", 0.0);
      sc.rig.stage_m.initial = r->num("initial_stage_m", 0.0);
      sc.rig.roll_deg.initial = r->num("initial_roll_deg", 0.0);
      r->done();
    }
    for (Tab& m : top.tables("motion")) {
      const std::string axis = m.choice("axis", "", {"inclination", "azimuth", "stage", "roll"});
      AxisSegment seg = read_segment(m, sc.duration_s);
      if (axis == "inclination") {
        if (seg.to < 0.0 || seg.to > 180.0) m.fail("to", "inclination must be in [0, 180]");
        sc.rig.inclination_deg.segments.push_back(seg);
      } else if (axis == "azimuth") {
        sc.rig.azimuth_deg.segments.push_back(seg);
      } else if (axis == "roll") {
        sc.rig.roll_deg.segments.push_back(seg);
      } else {
        sc.rig.stage_m.segments.push_back(seg);
      }
      m.done();
    }
    check_disjoint(top, "inclination", sc.rig.inclination_deg.segments);
    check_disjoint(top, "azimuth", sc.rig.azimuth_deg.segments);
    check_disjoint(top, "stage", sc.rig.stage_m.segments);
    check_disjoint(top, "roll", sc.rig.roll_deg.segments);
  } else if (sc.kind == ScenarioKind::kTool) {
    if (top.has("rig")) top.fail("rig", "only for kind = \"rig\"");
    if (top.has("field")) top.fail("field", "only for kind = \"field\"");
    if (top.has("motion")) top.fail("motion", "only for kind = \"rig\" (a tool moves by [[tool.motion]])");
    if (auto t = top.sub("tool")) {
      ToolSpec& ts = sc.tool;
      ts.lever_a_m = t->vec("imu_a_m", ts.lever_a_m);
      ts.lever_b_m = t->vec("imu_b_m", ts.lever_b_m);
      if (norm(ts.lever_a_m) > 100.0) t->fail("imu_a_m", "farther than 100 m from the reference point");
      if (norm(ts.lever_b_m) > 100.0) t->fail("imu_b_m", "farther than 100 m from the reference point");
      ts.initial_inclination_deg = t->draw("initial_inclination_deg", ts.initial_inclination_deg, 0.0, 180.0);
      ts.initial_azimuth_deg = t->draw("initial_azimuth_deg", ts.initial_azimuth_deg, -1e4, 1e4);
      ts.initial_toolface_deg = t->draw("initial_toolface_deg", ts.initial_toolface_deg, -1e4, 1e4);
      ts.md_axial = t->choice("md", "none", {"none", "axial"}) == "axial";
      ts.initial_md_m = t->num("initial_md_m", ts.initial_md_m, -1e6, 1e6);
      for (Tab& m : t->tables("motion")) ts.motion.push_back(read_tool_motion(m, sc.duration_s));
      // Base segments (move, rate) of one channel must not overlap.
      for (int c = 0; c < 9; ++c) {
        std::vector<AxisSegment> segs;
        for (const ToolMotionSpec& m : ts.motion) {
          if (static_cast<int>(m.channel) == c && m.kind != ToolMotionKind::kOscillate) {
            AxisSegment g;
            g.t0_s = m.start_s;
            g.t1_s = m.end_s;
            segs.push_back(g);
          }
        }
        std::sort(segs.begin(), segs.end(), [](const AxisSegment& a, const AxisSegment& b) { return a.t0_s < b.t0_s; });
        for (size_t i = 1; i < segs.size(); ++i) {
          if (segs[i].t0_s < segs[i - 1].t1_s - 1e-12) {
            t->fail("motion", std::string("two '") + kChannelNames[c] + "' move/rate segments overlap in time");
          }
        }
      }
      t->done();
    }
  } else {
    if (top.has("rig")) top.fail("rig", "only for kind = \"rig\"");
    if (top.has("tool")) top.fail("tool", "only for kind = \"tool\"");
    if (top.has("motion")) top.fail("motion", "only for kind = \"rig\" (the field cart's motion is set by [field])");
    if (auto f = top.sub("field")) {
      FieldSpec& fs = sc.field;
      fs.stations = f->integer("stations", fs.stations, 2, 100000);
      fs.spacing_m = f->num("spacing_m", fs.spacing_m, 0.01, 1000.0);
      fs.separation_m = f->num("separation_m", fs.separation_m, 0.0, 100.0);
      fs.first_rest_s = f->num("first_rest_s", fs.first_rest_s, 0.0, 1e5);
      fs.move_s = f->num("move_s", fs.move_s, 0.05, 1e5);
      fs.rest_s = f->num("rest_s", fs.rest_s, 0.0, 1e5);
      fs.path.heading0_deg = f->num("heading0_deg", fs.path.heading0_deg);
      fs.path.turn_deg = f->num("turn_deg", fs.path.turn_deg, -180.0, 180.0);
      fs.path.grade0_deg = f->num("grade0_deg", fs.path.grade0_deg, -30.0, 30.0);
      fs.path.grade_amp_deg = f->num("grade_amp_deg", fs.path.grade_amp_deg, 0.0, 30.0);
      fs.path.grade_wavelength_m = f->num("grade_wavelength_m", fs.path.grade_wavelength_m, 0.1, 1e6);
      fs.gnss_horizontal_sigma_m = f->num("gnss_horizontal_sigma_m", fs.gnss_horizontal_sigma_m, 0.0, 100.0);
      fs.gnss_vertical_sigma_m = f->num("gnss_vertical_sigma_m", fs.gnss_vertical_sigma_m, 0.0, 100.0);
      fs.gnss_correlation_s = f->num("gnss_correlation_s", fs.gnss_correlation_s, 0.0, 1e6);
      fs.roll_measure_sigma_m = f->num("roll_measure_sigma_m", fs.roll_measure_sigma_m, 0.0, 10.0);
      f->done();
    }
    FieldSpec& fs = sc.field;
    fs.path.length_m = fs.spacing_m * static_cast<double>(fs.stations - 1);
    // The run: first rest, then (move, rest) per station; one more rest_s at the end.
    sc.duration_s = fs.first_rest_s + static_cast<double>(fs.stations - 1) * (fs.move_s + fs.rest_s);
  }

  for (Tab& m : top.tables("magnet")) {
    MagnetSpec mg;
    const std::string frame = m.choice("frame", "sensor", {"sensor", "earth"});
    mg.frame = frame == "earth" ? MagnetFrame::kEarth : MagnetFrame::kSensor;
    const std::string unit = m.choice("unit", "b", {"a", "b"});
    if (mg.frame == MagnetFrame::kEarth && m.has("unit")) m.fail("unit", "only for frame = \"sensor\"");
    mg.anchor_unit = unit == "a" ? 0 : 1;
    if (!m.has("position_m")) m.fail("position_m", "missing");
    mg.position_m = m.vec("position_m", {});
    if (mg.frame == MagnetFrame::kSensor && norm(mg.position_m) < 0.005) {
      m.fail("position_m", "closer than 5 mm to the IMU");
    }
    mg.moment_dir = m.direction("moment_dir", mg.moment_dir);
    mg.moment_am2 = m.num("moment_am2", mg.moment_am2, 0.0, 1e4);
    mg.stack_count = m.integer("stack_count", 1, 1, 100);
    mg.stack_pitch_m = m.num("stack_pitch_m", mg.stack_pitch_m, 0.0, 1.0);
    mg.ramp_s = m.num("ramp_s", mg.ramp_s, 0.0, 1e5);
    mg.approach_dir = m.vec("approach_dir", {});
    mg.approach_distance_m = m.num("approach_distance_m", mg.approach_distance_m, 0.0, 1e3);
    const bool has_window = m.has("start_s") || m.has("end_s");
    if (m.has("station")) {
      if (sc.kind != ScenarioKind::kField) m.fail("station", "only for kind = \"field\"");
      if (has_window) m.fail("station", "give either station or start_s/end_s");
      mg.station = m.integer("station", 0, 0, sc.field.stations - 1);
      mg.windowed = true;
    } else if (has_window) {
      if (!m.has("start_s") || !m.has("end_s")) m.fail(m.has("start_s") ? "end_s" : "start_s", "missing");
      mg.windowed = true;
      mg.t_on_s = m.num("start_s", 0.0, 0.0, 1e6);
      mg.t_off_s = m.num("end_s", 0.0, 0.0, 1e6);
      if (mg.t_off_s <= mg.t_on_s) m.fail("end_s", "must be after start_s");
    }
    m.done();
    sc.magnets.push_back(mg);
  }

  for (Tab& f : top.tables("field_offset")) {
    FieldOffsetSpec o;
    o.unit = f.choice("unit", "b", {"a", "b"}) == "a" ? 0 : 1;
    if (!f.has("offset_mgauss")) f.fail("offset_mgauss", "missing");
    o.offset_mgauss = f.vec("offset_mgauss", {});
    o.start_s = f.num("start_s", 0.0, 0.0, 1e6);
    o.ramp_s = f.num("ramp_s", o.ramp_s, 0.0, 1e5);
    if (f.has("end_s")) {
      o.end_s = f.num("end_s", 0.0, 0.0, 1e6);
      if (o.end_s <= o.start_s) f.fail("end_s", "must be after start_s");
    }
    f.done();
    sc.field_offsets.push_back(o);
  }

  if (auto sm = top.sub("shock_model")) {
    ReadVisitor rv{*sm};
    visit_shock_model(sc.shock_model, rv);
    if (sm->has("modes")) {
      sc.shock_model.modes.clear();
      for (Tab& md : sm->tables("modes")) {
        ShockMode mode;
        mode.freq_hz = md.num("freq_hz", mode.freq_hz, 0.1, 1e5);
        mode.damping = md.num("damping", mode.damping, 1e-4, 0.99);
        mode.weight = md.num("weight", mode.weight);
        md.done();
        sc.shock_model.modes.push_back(mode);
      }
    }
    if (sc.shock_model.accel_decay_length_m <= 0.0) sm->fail("accel_decay_length_m", "must be > 0");
    if (sc.shock_model.gyro_decay_length_m <= 0.0) sm->fail("gyro_decay_length_m", "must be > 0");
    if (sc.shock_model.rectified_duration_s < 0.0) sm->fail("rectified_duration_s", "must be >= 0");
    if (sc.shock_model.bias_shift_recovery_s < 0.0) sm->fail("bias_shift_recovery_s", "must be >= 0");
    sm->done();
  }
  for (Tab& s : top.tables("shock")) {
    ShockHit h;
    if (!s.has("t_s")) s.fail("t_s", "missing");
    h.t_s = s.num("t_s", 0.0, 0.0, 1e6);
    if (!s.has("force_n")) s.fail("force_n", "missing");
    h.force_n = s.num("force_n", 0.0, 0.0, 1e5);
    h.distance_m[0] = s.num("distance_a_m", h.distance_m[0], 0.0, 100.0);
    h.distance_m[1] = s.num("distance_b_m", h.distance_m[1], 0.0, 100.0);
    h.direction = s.direction("direction", h.direction);
    s.done();
    sc.shocks.push_back(h);
  }

  if (auto imu = top.sub("imu")) {
    read_unit(*imu, "imu", sc.units, 0, 1);  // [imu.gyro] etc.: both units
    for (int u = 0; u < 2; ++u) {
      if (auto one = imu->sub(u == 0 ? "a" : "b")) {
        sc.units[static_cast<size_t>(u)].present = one->boolean("present", true);
        sc.units[static_cast<size_t>(u)].unit_seed =
            one->unsigned_integer("unit_seed", sc.units[static_cast<size_t>(u)].unit_seed);
        read_unit(*one, u == 0 ? "a" : "b", sc.units, u, u);
        one->done();
      }
    }
    imu->done();
  }
  top.done();
  return sc;
}

Scenario load_scenario_file(const std::string& path) {
  std::string text, err;
  if (!probe::read_text_file(path, kScenarioFileLimits, text, err)) throw ScenarioError(err);
  return parse_scenario(text, path);
}

namespace {
std::string toml_str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') {
      o += "\\n";
      continue;
    }
    o += c;
  }
  return o + "\"";
}
std::string vec_str(const Vec3& v) { return "[" + fmt(v.x) + ", " + fmt(v.y) + ", " + fmt(v.z) + "]"; }
const char* blend_str(Blend b) { return b == Blend::kSeptic ? "septic" : "quintic"; }
std::string draw_str(const Draw& d) { return d.ranged() ? "[" + fmt(d.lo) + ", " + fmt(d.hi) + "]" : fmt(d.lo); }
}  // namespace

ToolSpec resolve_tool_spec(const ToolSpec& spec, uint64_t seed) {
  ToolSpec t = spec;
  auto draw = [seed](Draw& d, const std::string& name) {
    if (!d.ranged()) return;
    RandomStream r(seed, "tool." + name);
    d = Draw::fixed(d.lo + (d.hi - d.lo) * r.uniform());
  };
  draw(t.initial_inclination_deg, "initial_inclination_deg");
  draw(t.initial_azimuth_deg, "initial_azimuth_deg");
  draw(t.initial_toolface_deg, "initial_toolface_deg");
  for (size_t i = 0; i < t.motion.size(); ++i) {
    ToolMotionSpec& m = t.motion[i];
    const std::string p = "motion[" + std::to_string(i) + "].";
    draw(m.to, p + "to");
    draw(m.rate, p + "rate");
    draw(m.stick_slip, p + "stick_slip");
    draw(m.stick_slip_hz, p + "stick_slip_hz");
    draw(m.stick_slip_phase_deg, p + "stick_slip_phase_deg");
    draw(m.freq_hz, p + "freq_hz");
    draw(m.phase_deg, p + "phase_deg");
    draw(m.amplitude, p + "amplitude");
    if (m.kind == ToolMotionKind::kOscillate && m.amplitude_kind != AmplitudeKind::kAmplitude) {
      const double w = 2.0 * kPi * m.freq_hz.value();
      const double a = m.amplitude.value() / (m.amplitude_kind == AmplitudeKind::kRate ? w : w * w);
      m.amplitude = Draw::fixed(a);
      m.amplitude_kind = AmplitudeKind::kAmplitude;
    }
  }
  return t;
}

ToolMotion tool_motion_of(const ToolSpec& t) {
  std::array<std::vector<ToolSegment>, 9> segs;
  std::array<std::vector<ToolOscillation>, 9> osc;
  for (const ToolMotionSpec& m : t.motion) {
    const size_t c = static_cast<size_t>(m.channel);
    if (m.kind == ToolMotionKind::kOscillate) {
      ToolOscillation o;
      o.t0_s = m.start_s;
      o.t1_s = m.end_s;
      o.ramp_s = m.ramp_s;
      o.freq_hz = m.freq_hz.value();
      o.amplitude = m.amplitude.value();
      o.phase_rad = m.phase_deg.value() * kRadPerDeg;
      osc[c].push_back(o);
      continue;
    }
    ToolSegment g;
    g.t0_s = m.start_s;
    g.t1_s = m.end_s;
    if (m.kind == ToolMotionKind::kMove) {
      g.kind = ToolSegmentKind::kMove;
      g.to = m.to.value();
      g.wrap = m.wrap;
      g.blend = m.blend;
    } else {
      g.kind = ToolSegmentKind::kRate;
      g.rate = m.rate.value();
      g.ramp_s = m.ramp_s;
      g.stick_slip = m.stick_slip.value();
      g.stick_slip_hz = m.stick_slip_hz.value();
      g.stick_slip_phase_rad = m.stick_slip_phase_deg.value() * kRadPerDeg;
    }
    segs[c].push_back(g);
  }
  ToolMotion tm;
  tm.inclination_deg = ToolAxis(t.initial_inclination_deg.value(), segs[0], osc[0]);
  tm.azimuth_deg = ToolAxis(t.initial_azimuth_deg.value(), segs[1], osc[1]);
  tm.toolface_deg = ToolAxis(t.initial_toolface_deg.value(), segs[2], osc[2]);
  for (size_t c = 0; c < 6; ++c) tm.position_m[c] = ToolAxis(0.0, segs[3 + c], osc[3 + c]);
  tm.lever_s_m = {t.lever_a_m, t.lever_b_m};
  return tm;
}

std::string scenario_to_toml(const Scenario& s_in, uint64_t seed) {
  Scenario s = s_in;
  std::ostringstream o;
  o << "# probe-sim parameter set actually used (generated). Reproduce the run with\n"
    << "#   probe-sim --scenario THIS_FILE --seed " << seed << " ...\n"
    << "# Per-unit constants (drawn from each unit's unit_seed, turn-on biases from the\n"
    << "# run seed) are written as explicit values with their sigmas set to 0, so this\n"
    << "# file reproduces them for any seed.\n"
    << "# Source scenario: " << s.source << "\n\n";
  o << "[scenario]\nname = " << toml_str(s.name) << "\ndescription = " << toml_str(s.description)
    << "\nkind = \"" << (s.kind == ScenarioKind::kRig ? "rig" : (s.kind == ScenarioKind::kField ? "field" : "tool"))
    << "\"\nmounting = \"" << (s.mounting == ScenarioMounting::kTool ? "tool" : "rig") << "\"\n";
  if (s.kind != ScenarioKind::kField) o << "duration_s = " << fmt(s.duration_s) << "\n";
  o << "earth_rate = " << (s.earth_rate ? "true" : "false") << "\nlatitude_deg = " << fmt(s.latitude_deg)
    << "\nmd_stretch_m_per_km = " << fmt(s.md_stretch_m_per_km)
    << "\nearth_field_total_nT = " << fmt(s.field_total_nT)
    << "\nearth_field_horizontal_nT = " << fmt(s.field_horizontal_nT) << "\n\n";
  if (s.kind == ScenarioKind::kRig) {
    o << "[rig]\nimu_a_m = " << fmt(s.rig.rho_a_m) << "\nimu_b_m = " << fmt(s.rig.rho_b_m)
      << "\nstage_direction_ned = " << vec_str(s.rig.stage_dir_ned)
      << "\ninitial_inclination_deg = " << fmt(s.rig.inclination_deg.initial)
      << "\ninitial_azimuth_deg = " << fmt(s.rig.azimuth_deg.initial)
      << "\ninitial_stage_m = " << fmt(s.rig.stage_m.initial);
    // Hand tumble only: scenarios without roll keep their file as it was.
    if (s.rig.roll_deg.initial != 0.0 || !s.rig.roll_deg.segments.empty()) {
      o << "\ninitial_roll_deg = " << fmt(s.rig.roll_deg.initial);
    }
    o << "\n\n";
    auto axis = [&](const char* name, const AxisSpec& a) {
      for (const AxisSegment& g : a.segments) {
        o << "[[motion]]\naxis = \"" << name << "\"\nstart_s = " << fmt(g.t0_s) << "\nend_s = " << fmt(g.t1_s)
          << "\nto = " << fmt(g.to) << "\nblend = \"" << blend_str(g.blend) << "\"\n\n";
      }
    };
    axis("inclination", s.rig.inclination_deg);
    axis("azimuth", s.rig.azimuth_deg);
    axis("stage", s.rig.stage_m);
    axis("roll", s.rig.roll_deg);
  } else if (s.kind == ScenarioKind::kTool) {
    const ToolSpec& t = s.tool;
    o << "[tool]\nimu_a_m = " << vec_str(t.lever_a_m) << "\nimu_b_m = " << vec_str(t.lever_b_m)
      << "\ninitial_inclination_deg = " << draw_str(t.initial_inclination_deg)
      << "\ninitial_azimuth_deg = " << draw_str(t.initial_azimuth_deg)
      << "\ninitial_toolface_deg = " << draw_str(t.initial_toolface_deg)
      << "\nmd = \"" << (t.md_axial ? "axial" : "none") << "\"\ninitial_md_m = " << fmt(t.initial_md_m) << "\n\n";
    for (const ToolMotionSpec& m : t.motion) {
      static const char* kinds[3] = {"move", "rate", "oscillate"};
      o << "[[tool.motion]]\naxis = \"" << channel_name(m.channel) << "\"\nkind = \""
        << kinds[static_cast<int>(m.kind)] << "\"\nstart_s = " << fmt(m.start_s) << "\nend_s = " << fmt(m.end_s)
        << "\n";
      switch (m.kind) {
        case ToolMotionKind::kMove:
          o << "to = " << draw_str(m.to) << "\n";
          if (is_angle(m.channel)) o << "wrap = " << (m.wrap ? "true" : "false") << "\n";
          o << "blend = \"" << blend_str(m.blend) << "\"\n";
          break;
        case ToolMotionKind::kRate:
          o << "rate = " << draw_str(m.rate) << "\nramp_s = " << fmt(m.ramp_s)
            << "\nstick_slip = " << draw_str(m.stick_slip) << "\nstick_slip_hz = " << draw_str(m.stick_slip_hz)
            << "\nstick_slip_phase_deg = " << draw_str(m.stick_slip_phase_deg) << "\n";
          break;
        case ToolMotionKind::kOscillate: {
          static const char* amp[3] = {"amplitude", "rate_amplitude", "accel_amplitude"};
          o << "freq_hz = " << draw_str(m.freq_hz) << "\n" << amp[static_cast<int>(m.amplitude_kind)] << " = "
            << draw_str(m.amplitude) << "\nphase_deg = " << draw_str(m.phase_deg) << "\nramp_s = " << fmt(m.ramp_s)
            << "\n";
          break;
        }
      }
      o << "\n";
    }
  } else {
    const FieldSpec& f = s.field;
    o << "[field]\nstations = " << f.stations << "\nspacing_m = " << fmt(f.spacing_m)
      << "\nseparation_m = " << fmt(f.separation_m) << "\nfirst_rest_s = " << fmt(f.first_rest_s)
      << "\nmove_s = " << fmt(f.move_s) << "\nrest_s = " << fmt(f.rest_s)
      << "\nheading0_deg = " << fmt(f.path.heading0_deg) << "\nturn_deg = " << fmt(f.path.turn_deg)
      << "\ngrade0_deg = " << fmt(f.path.grade0_deg) << "\ngrade_amp_deg = " << fmt(f.path.grade_amp_deg)
      << "\ngrade_wavelength_m = " << fmt(f.path.grade_wavelength_m)
      << "\ngnss_horizontal_sigma_m = " << fmt(f.gnss_horizontal_sigma_m)
      << "\ngnss_vertical_sigma_m = " << fmt(f.gnss_vertical_sigma_m)
      << "\ngnss_correlation_s = " << fmt(f.gnss_correlation_s)
      << "\nroll_measure_sigma_m = " << fmt(f.roll_measure_sigma_m) << "\n\n";
  }
  for (const MagnetSpec& m : s.magnets) {
    o << "[[magnet]]\nframe = \"" << (m.frame == MagnetFrame::kSensor ? "sensor" : "earth") << "\"\n";
    if (m.frame == MagnetFrame::kSensor) o << "unit = \"" << (m.anchor_unit == 0 ? "a" : "b") << "\"\n";
    o << "position_m = " << vec_str(m.position_m) << "\nmoment_dir = " << vec_str(m.moment_dir)
      << "\nmoment_am2 = " << fmt(m.moment_am2) << "\nstack_count = " << m.stack_count
      << "\nstack_pitch_m = " << fmt(m.stack_pitch_m) << "\nramp_s = " << fmt(m.ramp_s)
      << "\napproach_dir = " << vec_str(m.approach_dir)
      << "\napproach_distance_m = " << fmt(m.approach_distance_m) << "\n";
    if (m.station >= 0) {
      o << "station = " << m.station << "\n";
    } else if (m.windowed) {
      o << "start_s = " << fmt(m.t_on_s) << "\nend_s = " << fmt(m.t_off_s) << "\n";
    }
    o << "\n";
  }
  for (const FieldOffsetSpec& f : s.field_offsets) {
    o << "[[field_offset]]\nunit = \"" << (f.unit == 0 ? "a" : "b") << "\"\noffset_mgauss = " << vec_str(f.offset_mgauss)
      << "\nstart_s = " << fmt(f.start_s) << "\nramp_s = " << fmt(f.ramp_s) << "\n";
    if (f.end_s >= 0.0) o << "end_s = " << fmt(f.end_s) << "\n";
    o << "\n";
  }
  o << "[shock_model]\n";
  WriteVisitor wv{o};
  visit_shock_model(s.shock_model, wv);
  for (const ShockMode& m : s.shock_model.modes) {
    o << "[[shock_model.modes]]\nfreq_hz = " << fmt(m.freq_hz) << "\ndamping = " << fmt(m.damping)
      << "\nweight = " << fmt(m.weight) << "\n";
  }
  o << "\n";
  for (const ShockHit& h : s.shocks) {
    o << "[[shock]]\nt_s = " << fmt(h.t_s) << "\nforce_n = " << fmt(h.force_n)
      << "\ndistance_a_m = " << fmt(h.distance_m[0]) << "\ndistance_b_m = " << fmt(h.distance_m[1])
      << "\ndirection = " << vec_str(h.direction) << "\n\n";
  }
  for (int u = 0; u < 2; ++u) {
    UnitSpec& us = s.units[static_cast<size_t>(u)];
    const char* un = u == 0 ? "a" : "b";
    o << "[imu." << un << "]\npresent = " << (us.present ? "true" : "false")
      << "\nunit_seed = " << us.unit_seed << "\n\n";
    for (int k = 0; k < 3; ++k) {
      o << "[imu." << un << "." << kSensorNames[k] << "]\n";
      visit_sensor(static_cast<SensorKind>(k), sensor_of(us, k), wv);
      o << "\n";
    }
    o << "[imu." << un << ".temp]\n";
    visit_temp(us.temp, wv);
    if (us.temp.ramp_c != 0.0) {
      o << "ramp_c = " << fmt(us.temp.ramp_c) << "\nramp_start_s = " << fmt(us.temp.ramp_start_s)
        << "\nramp_end_s = " << fmt(us.temp.ramp_end_s) << "\n";
    }
    o << "\n";
  }
  return o.str();
}

std::vector<std::string> scenario_search_dirs() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("PROBE_SIM_SCENARIOS"); env && *env) dirs.emplace_back(env);
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back((exe.parent_path().parent_path() / "share" / "probe-sim" / "scenarios").string());
  if (std::string(PROBE_SIM_SOURCE_SCENARIO_DIR).size()) dirs.emplace_back(PROBE_SIM_SOURCE_SCENARIO_DIR);
  return dirs;
}

std::string find_scenario(const std::string& name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool looks_like_path = name.find('/') != std::string::npos ||
                               (name.size() > 5 && name.compare(name.size() - 5, 5, ".toml") == 0);
  if (looks_like_path) {
    if (!fs::is_regular_file(name, ec)) throw ScenarioError(name + ": no such scenario file");
    return name;
  }
  for (const std::string& d : scenario_search_dirs()) {
    const fs::path p = fs::path(d) / (name + ".toml");
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  std::string known;
  for (const std::string& n : list_scenarios()) known += (known.empty() ? "" : ", ") + n;
  throw ScenarioError("unknown scenario '" + name + "' (built in: " + known + "; or give a path to a .toml file)");
}

std::vector<std::string> list_scenarios() {
  namespace fs = std::filesystem;
  std::vector<std::string> names;
  std::error_code ec;
  for (const std::string& d : scenario_search_dirs()) {
    if (!fs::is_directory(d, ec)) continue;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
    }
    if (!names.empty()) break;
  }
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace probe::sim
