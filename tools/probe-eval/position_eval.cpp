#include "probe_eval/position_eval.hpp"

#include <cmath>
#include <cstdio>
#include <span>

#include "fusion/baseline_kf.hpp"

namespace probe_eval {

PositionAngles position_angles(const firmware::Tick& tick, const float gyro_dps[3], AngleSource source) {
  PositionAngles p;
  const fusion::SlkfOutput& k = tick.slkf;
  const fusion::KfOutput& kf = tick.orientation.kf_a;
  const bool slkf_ok = k.azimuth.valid && k.inclination.valid;
  const bool use_slkf = source == AngleSource::kSlkf || (source == AngleSource::kReported && slkf_ok);
  if (use_slkf) {
    p.azimuth_deg = k.azimuth.angle_deg;
    p.inclination_deg = k.inclination.angle_deg;
    p.valid = slkf_ok && tick.fused;
  } else {
    p.azimuth_deg = kf.azimuth_deg;
    p.inclination_deg = kf.inclination_deg;
    p.valid = kf.valid && tick.fused;
  }
  float dz = 0.0f, dy = 0.0f;
  fusion::BaselineKf::rig_rates_dps(fusion::Vec3f{gyro_dps[0], gyro_dps[1], gyro_dps[2]}, p.inclination_deg, dz, dy);
  p.azimuth_rate_dps = dz;
  p.inclination_rate_dps = dy;
  return p;
}

fusion::DadKf::Settings PositionEval::md_settings() {
  fusion::DadKf::Settings s;
  s.mode = fusion::DadKf::Mode::kMeasuredDepth;
  return s;
}

fusion::DadKf::Settings PositionEval::acc_settings() {
  fusion::DadKf::Settings s;
  s.mode = fusion::DadKf::Mode::kAccelerometers;
  return s;
}

PositionEval::PositionEval(const std::vector<uint8_t>* blob, const fusion::DadKf::Settings& md,
                           const fusion::DadKf::Settings& acc, AngleSource source)
    : source_(source) {
  cal_ = fusion::calib::CalibrationSet::identity();
  if (blob != nullptr && !blob->empty()) {
    const fusion::calib::LoadedCalibration lc = fusion::calib::load(std::span<const uint8_t>(*blob));
    cal_ = lc.set;  // identity unless kOk (calibration.hpp)
  }
  md_.init(md);
  acc_.init(acc);
}

void PositionEval::Acc3::add(const float est[3], const std::array<double, 3>& truth) {
  for (size_t j = 0; j < 3; ++j) {
    const double e = static_cast<double>(est[j]) - truth[j];
    sum_sq[j] += e * e;
  }
  ++n;
}

std::optional<std::array<double, 3>> PositionEval::Acc3::rms() const {
  if (n == 0) return std::nullopt;
  std::array<double, 3> r{};
  for (size_t j = 0; j < 3; ++j) r[j] = std::sqrt(sum_sq[j] / static_cast<double>(n));
  return r;
}

PositionScore PositionEval::Scores::score() const {
  PositionScore s;
  s.a = a.rms();
  s.b = b.rms();
  s.valid_ticks = a.n;
  s.rho_a_m = rho_a_m;
  s.rho_b_m = rho_b_m;
  return s;
}

namespace {

bool all_finite(const float v[3]) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

}  // namespace

void PositionEval::add(const firmware::Tick& tick, const probe::SampleRow& sample, const probe::TruthRow& truth) {
  if (!tick.fused) return;
  // Calibrated sensor values, as the loop feeds its fusion (probe_loop.cpp).
  fusion::DadKfInput in;
  float* accel[2] = {in.accel_a_g, in.accel_b_g};
  float* gyro[2] = {in.gyro_a_dps, in.gyro_b_dps};
  bool ok[2] = {false, false};
  for (int u = 0; u < 2; ++u) {
    if (!tick.valid[u]) continue;
    const adis16448::Sample& s = tick.sample[u];
    fusion::calib::ImuVectors raw, cal;
    for (size_t k = 0; k < 3; ++k) {
      raw.gyro_dps[k] = s.gyro_dps[k];
      raw.accel_g[k] = s.accel_g[k];
      raw.mag_mgauss[k] = s.mag_mgauss[k];
    }
    const uint8_t bad = fusion::calib::apply(cal_.unit[static_cast<size_t>(u)], raw, cal);
    for (size_t k = 0; k < 3; ++k) {
      accel[u][k] = cal.accel_g[k];
      gyro[u][k] = cal.gyro_dps[k];
    }
    ok[u] = (bad & (fusion::calib::kApplyAccelInvalid | fusion::calib::kApplyGyroInvalid)) == 0;
  }
  in.a_valid = ok[0];
  in.b_valid = ok[1];
  // Rates from IMU A's gyro, or B's when A gave nothing this tick.
  const PositionAngles ang = position_angles(tick, ok[0] || !ok[1] ? in.gyro_a_dps : in.gyro_b_dps, source_);
  in.azimuth_deg = ang.azimuth_deg;
  in.inclination_deg = ang.inclination_deg;
  in.azimuth_rate_dps = ang.azimuth_rate_dps;
  in.inclination_rate_dps = ang.inclination_rate_dps;
  in.angles_valid = ang.valid;
  in.md_valid = sample.md_m.has_value();
  any_md_ = any_md_ || in.md_valid;
  in.md_m = sample.md_m.value_or(0.0);
  in.dt_s = 1.0f / 204.8f;
  if (have_last_) {
    const int64_t d = tick.t_ns - last_t_ns_;
    if (d > 0 && d < 1'000'000'000) in.dt_s = static_cast<float>(static_cast<double>(d) * 1e-9);
  }
  last_t_ns_ = tick.t_ns;
  have_last_ = true;

  md_.update(in);
  acc_.update(in);

  // The thesis's baseline: each IMU's accelerations, gravity removed with the
  // same fused attitude, integrated twice from the same initial positions.
  if (in.angles_valid) {
    const fusion::RigAxes axes = fusion::rig_axes(in.inclination_deg, in.azimuth_deg);
    if (!di_started_) {
      const fusion::Vec3f u = axes.x_s;
      const auto& st = md_.settings();
      di_[0].reset(st.geometry.rho_a_m * u);
      di_[1].reset(st.geometry.rho_b_m * u);
      di_started_ = true;
      // The lab-scale model puts IMU A at rho_A u from the centre of
      // rotation. A truth whose frame is not that (a field run: origin at
      // the first station) is not a run these estimators apply to: null
      // (as is a truth that does not know where IMU A started).
      const double dn = static_cast<double>(st.geometry.rho_a_m * u.x) - truth.a_ned_m[0];
      const double de = static_cast<double>(st.geometry.rho_a_m * u.y) - truth.a_ned_m[1];
      const double dd = static_cast<double>(st.geometry.rho_a_m * u.z) - truth.a_ned_m[2];
      applies_ = truth.have_position[0] && std::sqrt(dn * dn + de * de + dd * dd) < 0.05;
    } else {
      for (int u = 0; u < 2; ++u) {
        if (!ok[u]) continue;
        const fusion::Vec3f f{accel[u][0], accel[u][1], accel[u][2]};
        di_[u].update(fusion::kinematic_accel_ned_mps2(f, axes), in.dt_s);
      }
    }
  }

  auto score = [&](const fusion::DadKfOutput& o, Scores& sc) {
    if (!o.valid) return;
    if (!all_finite(o.pos_a_ned_m) || !all_finite(o.pos_b_ned_m)) {
      ++nan_;
      return;
    }
    sc.rho_a_m = o.rho_a_m;
    sc.rho_b_m = o.rho_b_m;
    // Scored only where the truth knows the position.
    if (truth.have_position[0]) sc.a.add(o.pos_a_ned_m, truth.a_ned_m);
    if (truth.have_position[1]) sc.b.add(o.pos_b_ned_m, truth.b_ned_m);
  };
  score(md_.output(), s_md_);
  score(acc_.output(), s_acc_);
  if (di_started_) {
    const fusion::Vec3f pa = di_[0].pos_ned_m(), pb = di_[1].pos_ned_m();
    const float a3[3] = {pa.x, pa.y, pa.z}, b3[3] = {pb.x, pb.y, pb.z};
    if (!all_finite(a3) || !all_finite(b3)) {
      ++nan_;
    } else {
      if (truth.have_position[0]) s_di_.a.add(a3, truth.a_ned_m);
      if (truth.have_position[1]) s_di_.b.add(b3, truth.b_ned_m);
    }
  }
}

PositionResult PositionEval::result() const {
  PositionResult r;
  if (!applies_) return r;
  if (any_md_) r.dadkf_md = s_md_.score();  // no md in the run: the key does not apply (null)
  r.dadkf_acc = s_acc_.score();
  r.double_integration = s_di_.score();
  return r;
}

std::string position_json(const PositionResult& r) {
  auto num = [](double v) {
    if (!std::isfinite(v)) return std::string("null");
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  auto axes = [&](const std::optional<std::array<double, 3>>& v) {
    if (!v) return std::string("null");
    return "[" + num((*v)[0]) + "," + num((*v)[1]) + "," + num((*v)[2]) + "]";
  };
  auto one = [&](const PositionScore& s) {
    if (!s.a && !s.b) return std::string("null");
    return "{\"a\":" + axes(s.a) + ",\"b\":" + axes(s.b) + "}";
  };
  return "{\"dadkf_md\":" + one(r.dadkf_md) + ",\"dadkf_acc\":" + one(r.dadkf_acc) +
         ",\"double_integration\":" + one(r.double_integration) + "}";
}

}  // namespace probe_eval
