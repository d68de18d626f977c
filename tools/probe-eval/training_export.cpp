#include "probe_eval/training_export.hpp"

#include <cmath>
#include <filesystem>

#include "fusion/angles.hpp"

namespace probe_eval {

namespace {

struct FileSpec {
  const char* name;
  const char* header;
};

// Column names: the feature enums of fusion/slf.hpp and fusion/slkf.hpp, in
// order (each squashed to u = d/(d+s), slf.hpp; the names give d's unit),
// then the teaching signal in its own unit (not squashed).
constexpr FileSpec kFiles[] = {
    {"slf_mag.csv", "d_other_mag_deg,d_own_gyro_deg,d_other_gyro_deg,field_anomaly_mgauss,dip_anomaly_deg,shock_g,err_sq"},
    {"slf_gyro.csv", "d_own_mag_deg,d_other_mag_deg,d_other_gyro_deg,shock_g,own_mag_anomaly_mgauss,other_mag_anomaly_mgauss,shock_dose_gs,err_sq"},
    {"slf_acc_azimuth.csv", "d_mag_a_deg,d_mag_b_deg,d_gyro_a_deg,d_gyro_b_deg,err_sq"},
    {"slf_incl_acc.csv", "d_other_acc_deg,d_own_gyro_deg,d_other_gyro_deg,gravity_anomaly_g,err_deg"},
    {"slf_incl_gyro.csv", "d_own_acc_deg,d_other_acc_deg,d_other_gyro_deg,shock_g,err_deg"},
    {"slf_rate_az_gyro.csv", "d_other_gyro_dps,d_angle_rate_dps,shock_g,err_dps"},
    {"slf_rate_az_angle.csv", "d_gyro_a_dps,d_gyro_b_dps,shock_g,err_dps"},
    {"slf_rate_inc_gyro.csv", "d_other_gyro_dps,d_angle_rate_dps,shock_g,err_dps"},
    {"slf_rate_inc_angle.csv", "d_gyro_a_dps,d_gyro_b_dps,shock_g,err_dps"},
    {"slkf_q_az.csv", "rate_disagreement_dps,fused_rate_error_dps,shock_g,err_dps"},
    {"slkf_r_az.csv", "innovation_deg,fused_angle_error_deg,shock_g,err_deg"},
    {"slkf_q_inc.csv", "rate_disagreement_dps,fused_rate_error_dps,shock_g,err_dps"},
    {"slkf_r_inc.csv", "innovation_deg,fused_angle_error_deg,shock_g,err_deg"},
    // fusion::AccCorrFeature order (fusion/acc_correction.hpp), not squashed.
    {"acc_corr_x.csv", "err1_g,err2_g,perp_rate_dps,resid_g"},
    {"acc_corr_y.csv", "err1_g,err2_g,perp_rate_dps,resid_g"},
    {"acc_corr_z.csv", "err1_g,err2_g,perp_rate_dps,resid_g"},
};

float circ_abs(double a, double b) {
  return std::fabs(fusion::circular_diff_deg(static_cast<float>(a), static_cast<float>(b)));
}

}  // namespace

TrainingExport::~TrainingExport() {
  for (std::FILE*& f : files_) {
    if (f != nullptr) std::fclose(f);
    f = nullptr;
  }
}

bool TrainingExport::open(const std::string& dir, const Settings& s, const firmware::LoopSettings& loop,
                          std::string& err) {
  s_ = s;
  if (s_.stride == 0) s_.stride = 1;
  if (s_.event_stride == 0) s_.event_stride = 1;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    err = dir + ": cannot create: " + ec.message();
    return false;
  }
  static_assert(sizeof kFiles / sizeof kFiles[0] == kFileCount, "one spec per file");
  for (int i = 0; i < kFileCount; ++i) {
    const std::string path = dir + "/" + kFiles[i].name;
    const bool fresh = !std::filesystem::exists(path) || std::filesystem::file_size(path, ec) == 0;
    files_[i] = std::fopen(path.c_str(), "ab");
    if (files_[i] == nullptr) {
      err = path + ": cannot open for appending";
      return false;
    }
    if (fresh) std::fprintf(files_[i], "%s\n", kFiles[i].header);
  }
  fusion::Slf::Settings ss = loop.slf;
  ss.dt_s = loop.orientation.dt_s;
  shadow_.init(ss);
  d_m_ = loop.orientation.geometry.d_m();
  return true;
}

void TrainingExport::row(File f, const float* x, int n, float target) {
  if (!std::isfinite(target)) return;
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(x[i])) return;
  }
  std::FILE* fp = files_[f];
  for (int i = 0; i < n; ++i) std::fprintf(fp, "%.4g,", static_cast<double>(x[i]));
  std::fprintf(fp, "%.4g\n", static_cast<double>(target));
  ++rows_;
}

void TrainingExport::observe(const firmware::Tick& tick, const probe::TruthRow* truth) {
  if (!tick.fused) return;
  shadow_.update(tick.orientation);
  // Acceleration correction: independent of the SLF (scripts/train-models.sh round 1).
  const fusion::AccCorrectionOutput& ac = tick.orientation.acc_correction;
  if (truth != nullptr && truth->have_dyn && ac.features_valid && ac.trusted &&
      (corr_tick_++ % s_.event_stride) == 0) {
    for (std::size_t j = 0; j < 3; ++j) {
      const double true_diff = truth->b_dyn_g[j] - truth->a_dyn_g[j];
      const float kg = j == 0 ? ac.k_gyro_radps2.x : (j == 1 ? ac.k_gyro_radps2.y : ac.k_gyro_radps2.z);
      const double resid = true_diff - static_cast<double>(d_m_ * kg / fusion::kG_mps2_f);
      const float target = static_cast<float>(std::fmax(-fusion::kResidualClip_g, std::fmin(fusion::kResidualClip_g, resid)));
      row(static_cast<File>(kAccCorrX + static_cast<int>(j)), ac.features[j].data(),
          static_cast<int>(fusion::kAccCorrFeatureCount), target);
    }
  }
  const fusion::SlfOutput& so = shadow_.output();
  if (so.azimuth_valid != tick.slf.azimuth_valid ||
      (so.azimuth_valid && so.azimuth_deg != tick.slf.azimuth_deg)) {
    diverged_ = true;
  }
  if (truth == nullptr) {
    have_prev_truth_ = false;
    return;
  }
  const double dt = static_cast<double>(shadow_.settings().dt_s);
  float true_az_rate = 0.0f, true_inc_rate = 0.0f;
  const bool have_rate = have_prev_truth_ && dt > 0.0;
  if (have_rate) {
    true_az_rate = fusion::circular_diff_deg(static_cast<float>(truth->azimuth_deg),
                                             static_cast<float>(prev_truth_az_)) /
                   static_cast<float>(dt);
    true_inc_rate = static_cast<float>((truth->inclination_deg - prev_truth_inc_) / dt);
  }
  prev_truth_az_ = truth->azimuth_deg;
  prev_truth_inc_ = truth->inclination_deg;
  have_prev_truth_ = true;

  const fusion::SlfFeatures& f = shadow_.features();
  const fusion::OrientationOutput& o = tick.orientation;
  // Is something happening? (denser sampling, see the header)
  bool event = so.shock_g > 0.02f;
  for (std::size_t u = 0; u < 2; ++u) event = event || (f.mag_valid[u] && f.mag[u][fusion::kMagFieldAnomaly] > fusion::squash(5.0f, fusion::kFieldScaleMgauss));
  for (std::size_t k = 0; k < 2; ++k) {
    const fusion::AzimuthOutput& m = o.azimuth[k];
    event = event || (m.valid && circ_abs(m.azimuth_deg, truth->azimuth_deg) > 5.0f);
  }
  const unsigned stride = event ? s_.event_stride : s_.stride;
  ++tick_;
  if (tick_ % stride != 0) return;

  const fusion::AzimuthSource mag[2] = {fusion::AzimuthSource::mag_a, fusion::AzimuthSource::mag_b};
  const fusion::AzimuthSource gyro[2] = {fusion::AzimuthSource::gyro_a, fusion::AzimuthSource::gyro_b};
  const fusion::AzimuthSource acc[3] = {fusion::AzimuthSource::acc_tangential, fusion::AzimuthSource::acc_ratio_a,
                                        fusion::AzimuthSource::acc_ratio_b};
  for (std::size_t u = 0; u < 2; ++u) {
    if (f.mag_valid[u]) {
      // Azimuth error models learn the squashed error (fusion/slf.hpp, squashed_error).
      row(kMag, f.mag[u].data(), fusion::kMagFeatureCount,
          fusion::squashed_error(circ_abs(o[mag[u]].azimuth_deg, truth->azimuth_deg)));
    }
    if (f.gyro_valid[u]) {
      row(kGyro, f.gyro[u].data(), fusion::kGyroFeatureCount,
          fusion::squashed_error(circ_abs(o[gyro[u]].azimuth_deg, truth->azimuth_deg)));
    }
    if (f.incl_acc_valid[u]) {
      row(kInclAcc, f.incl_acc[u].data(), fusion::kInclAccFeatureCount,
          static_cast<float>(std::fabs(static_cast<double>(o.inclination[u].inclination_deg) - truth->inclination_deg)));
    }
    if (f.incl_gyro_valid[u]) {
      row(kInclGyro, f.incl_gyro[u].data(), fusion::kInclGyroFeatureCount,
          static_cast<float>(std::fabs(static_cast<double>(o.unit[u].gyro_inclination_deg) - truth->inclination_deg)));
    }
    if (have_rate && f.az_rate_valid[u]) {
      row(kRateAzGyro, f.rate_az_gyro[u].data(), fusion::kRateGyroFeatureCount,
          std::fabs(f.az_rate_dps[u] - true_az_rate));
    }
    if (have_rate && f.inc_rate_valid[u]) {
      row(kRateIncGyro, f.rate_inc_gyro[u].data(), fusion::kRateGyroFeatureCount,
          std::fabs(f.inc_rate_dps[u] - true_inc_rate));
    }
  }
  for (std::size_t k = 0; k < 3; ++k) {
    if (f.acc_valid[k]) {
      row(kAccAz, f.acc[k].data(), fusion::kAccAzFeatureCount,
          fusion::squashed_error(circ_abs(o[acc[k]].azimuth_deg, truth->azimuth_deg)));
    }
  }
  if (have_rate && f.az_rate_valid[2]) {
    row(kRateAzAngle, f.rate_az_angle.data(), fusion::kRateAngleFeatureCount,
        std::fabs(f.az_rate_dps[2] - true_az_rate));
  }
  if (have_rate && f.inc_rate_valid[2]) {
    row(kRateIncAngle, f.rate_inc_angle.data(), fusion::kRateAngleFeatureCount,
        std::fabs(f.inc_rate_dps[2] - true_inc_rate));
  }
  // SL-KF uncertainty models: the loop's own features of this tick.
  const fusion::SlkfAxisOutput& ka = tick.slkf.azimuth;
  const fusion::SlkfAxisOutput& ki = tick.slkf.inclination;
  if (have_rate && ka.valid && so.azimuth_rate.valid) {
    row(kQAz, ka.q_features.data(), fusion::kSlkfQFeatureCount, std::fabs(so.azimuth_rate.rate_dps - true_az_rate));
  }
  if (ka.valid && so.azimuth_valid) {
    row(kRAz, ka.r_features.data(), fusion::kSlkfRFeatureCount, circ_abs(so.azimuth_deg, truth->azimuth_deg));
  }
  if (have_rate && ki.valid && so.inclination_rate.valid) {
    row(kQInc, ki.q_features.data(), fusion::kSlkfQFeatureCount,
        std::fabs(so.inclination_rate.rate_dps - true_inc_rate));
  }
  if (ki.valid && so.inclination_valid) {
    row(kRInc, ki.r_features.data(), fusion::kSlkfRFeatureCount,
        static_cast<float>(std::fabs(static_cast<double>(so.inclination_deg) - truth->inclination_deg)));
  }
}

bool TrainingExport::close(std::string& err) {
  bool ok = true;
  for (int i = 0; i < kFileCount; ++i) {
    if (files_[i] == nullptr) continue;
    if (std::ferror(files_[i]) != 0) ok = false;
    if (std::fclose(files_[i]) != 0) ok = false;
    files_[i] = nullptr;
  }
  if (!ok) {
    err = "training export: write error";
    return false;
  }
  if (diverged_) {
    err = "training export: the shadow SLF disagreed with the loop's (internal error)";
    return false;
  }
  return true;
}

}  // namespace probe_eval
