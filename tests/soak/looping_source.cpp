#include "looping_source.hpp"

#include <cmath>

namespace soak {

LoopingSampleSource::LoopingSampleSource(const std::vector<probe::SampleRow>& pass, int unit, uint64_t total_rows)
    : pass_(pass), unit_(unit), total_rows_(total_rows) {
  if (pass_.size() >= 2) {
    t0_s_ = pass_.front().t_s;
    dt_s_ = (pass_.back().t_s - pass_.front().t_s) / static_cast<double>(pass_.size() - 1);
  }
}

bool LoopingSampleSource::uniform() const {
  if (pass_.size() < 2 || !(dt_s_ > 0.0)) return false;
  for (size_t i = 0; i < pass_.size(); ++i) {
    if (std::fabs(pass_[i].t_s - (t0_s_ + static_cast<double>(i) * dt_s_)) > 1e-6) return false;
    if (!pass_[i].a || !pass_[i].b) return false;
  }
  return true;
}

int64_t LoopingSampleSource::index_at(int64_t t_ns) const {
  if (pass_.empty()) return -1;
  const double t_s = static_cast<double>(t_ns) * 1e-9;
  if (t_s <= t0_s_) return 0;
  const auto g = static_cast<int64_t>(std::llround((t_s - t0_s_) / dt_s_));
  return static_cast<uint64_t>(g) < total_rows_ ? g : -1;
}

bool LoopingSampleSource::sample_at(int64_t t_ns, hal::sim::PhysicalSample& out) {
  const int64_t g = index_at(t_ns);
  if (g < 0) return false;
  const probe::SampleRow& r = row(g);
  const auto& u = unit_ == 0 ? r.a : r.b;
  if (!u) return true;  // a gap in this unit's data: the chip keeps its last values
  for (size_t k = 0; k < 3; ++k) {
    out.gyro_dps[k] = static_cast<float>(u->gyro_dps[k]);
    out.accel_g[k] = static_cast<float>(u->accel_g[k]);
    out.mag_mgauss[k] = static_cast<float>(u->mag_mgauss[k]);
  }
  out.temp_c = static_cast<float>(u->temp_c);
  return true;
}

LoopingDepthInput::LoopingDepthInput(const LoopingSampleSource& rows) : rows_(rows) {
  const int64_t n = rows_.rows_per_pass();
  if (n > 0 && rows_.row(0).md_m && rows_.row(n - 1).md_m) span_m_ = *rows_.row(n - 1).md_m - *rows_.row(0).md_m;
}

bool LoopingDepthInput::md_of(int64_t g, double& md_m) const {
  if (g < 0) return false;
  const probe::SampleRow& r = rows_.row(g);
  if (!r.md_m) return false;
  md_m = *r.md_m + static_cast<double>(rows_.pass_of(g)) * span_m_;
  return true;
}

bool LoopingDepthInput::md_at(int64_t t_ns, double& md_m) { return md_of(rows_.index_at(t_ns), md_m); }

}  // namespace soak
