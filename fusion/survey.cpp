#include "fusion/survey.hpp"

#include <cmath>

namespace fusion {

SurveyTaker::Status SurveyTaker::init(const Settings& settings) {
  const Settings def;
  s_ = settings;
  bool adjusted = false;
  if (s_.window_ticks < 1 || s_.window_ticks > 1000000) {
    s_.window_ticks = def.window_ticks;
    adjusted = true;
  }
  if (s_.max_wait_ticks < s_.window_ticks) {
    s_.max_wait_ticks = s_.window_ticks;
    adjusted = true;
  }
  if (!finite(s_.still_rate_dps) || s_.still_rate_dps <= 0.0f) {
    s_.still_rate_dps = def.still_rate_dps;
    adjusted = true;
  }
  if (!finite(s_.still_accel_g) || s_.still_accel_g <= 0.0f) {
    s_.still_accel_g = def.still_accel_g;
    adjusted = true;
  }
  if (s_.method == wellpath::Method::kAdvancedSplineCurve ||
      (s_.method != wellpath::Method::kMinimumCurvature && s_.method != wellpath::Method::kBalancedTangential &&
       s_.method != wellpath::Method::kRadiusOfCurvature)) {
    s_.method = def.method;  // the running path cannot be global (wellpath.hpp)
    adjusted = true;
  }
  auto fix = [&adjusted](double& v) {
    if (!std::isfinite(v) || std::fabs(v) > wellpath::kMaxDepth_m) {
      v = 0.0;
      adjusted = true;
    }
  };
  fix(s_.tie_north_m);
  fix(s_.tie_east_m);
  fix(s_.tie_tvd_m);
  path_ = wellpath::SurveyPath(s_.method);
  result_ = SurveyResult{};
  pending_ = false;
  waited_ = flags_ = 0;
  still_az_.reset();
  block_az_.reset();
  last_block_az_.reset();
  still_inc_.reset();
  block_inc_.reset();
  last_block_inc_.reset();
  return adjusted ? Status::kSettingsAdjusted : Status::kOk;
}

bool SurveyTaker::request(double md_m) {
  if (!std::isfinite(md_m) || std::fabs(md_m) > wellpath::kMaxDepth_m) {
    result_.flags = kSurveyBadDepth;
    return false;
  }
  flags_ = pending_ ? kSurveySuperseded : 0u;
  pending_ = true;
  md_m_ = md_m;
  waited_ = 0;
  // The still window must lie after the event (the pipe stops, then surveys).
  still_az_.reset();
  still_inc_.reset();
  return true;
}

bool SurveyTaker::update(const SurveyInput& in) {
  const bool angles = in.angles_valid && finite(in.inc_deg) && finite(in.azi_deg) && in.inc_deg >= 0.0f &&
                      in.inc_deg <= 180.0f;
  bool still = false;
  if (in.imu_valid) {
    const Vec3f w{in.gyro_dps[0], in.gyro_dps[1], in.gyro_dps[2]};
    const Vec3f f{in.accel_g[0], in.accel_g[1], in.accel_g[2]};
    still = finite(w) && finite(f) && norm(w) < s_.still_rate_dps && std::fabs(norm(f) - 1.0f) < s_.still_accel_g;
  }
  // Block averages of every window_ticks valid ticks: the fallback.
  if (angles) {
    block_az_.add(in.azi_deg);
    block_inc_.add(in.inc_deg);
    if (block_az_.count() >= s_.window_ticks) {
      last_block_az_ = block_az_;
      last_block_inc_ = block_inc_;
      block_az_.reset();
      block_inc_.reset();
    }
  }
  if (!pending_) return false;
  ++waited_;
  if (angles && still) {
    still_az_.add(in.azi_deg);
    still_inc_.add(in.inc_deg);
  } else {
    still_az_.reset();
    still_inc_.reset();
  }
  if (still_az_.count() >= s_.window_ticks) {
    finish(still_az_, still_inc_, flags_);
    return true;
  }
  if (waited_ < s_.max_wait_ticks) return false;
  // Timed out: the most recent full block (or what the current one has).
  const CircularStats& az = last_block_az_.count() > 0 ? last_block_az_ : block_az_;
  const LinearStats& inc = last_block_az_.count() > 0 ? last_block_inc_ : block_inc_;
  if (az.count() == 0) {
    pending_ = false;
    result_.flags = flags_ | kSurveyNoAngles;
    return false;
  }
  finish(az, inc, flags_ | kSurveyNotStill);
  return true;
}

void SurveyTaker::finish(const CircularStats& az, const LinearStats& inc, uint32_t flags) {
  pending_ = false;
  SurveyResult r;
  r.sequence = result_.sequence + 1;
  r.station.md_m = md_m_;
  float i = inc.mean();
  r.station.inc_deg = i < 0.0f ? 0.0f : (i > 180.0f ? 180.0f : i);
  r.station.azi_deg = az.mean_deg();
  r.inc_std_deg = inc.stddev();
  r.azi_std_deg = az.stddev_deg();
  r.samples = az.count();
  const bool had_station = path_.started();
  if (!path_.started()) {
    const wellpath::Position tie{s_.tie_north_m, s_.tie_east_m, s_.tie_tvd_from_md ? md_m_ : s_.tie_tvd_m};
    r.path_status = path_.reset(r.station, tie);
  } else {
    r.path_status = path_.add(r.station);
  }
  if (r.path_status != wellpath::Status::kOk) flags |= kSurveyRejected;
  r.position = path_.position();
  r.dls_deg_30m = r.path_status == wellpath::Status::kOk ? path_.dls_deg_30m() : 0.0f;
  r.dls_valid = had_station && r.path_status == wellpath::Status::kOk;
  r.flags = flags;
  result_ = r;
}

}  // namespace fusion
