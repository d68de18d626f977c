#pragma once
// Test-only inputs for the soak: one recorded pass of sample rows replayed
// cyclically, row i of pass k at t0 + (k*n + i)*dt, so whatever the pass
// contains (a magnet, hammer hits) repeats every pass. The rows must be
// evenly spaced (rig and field runs of probe-sim are: t_k = k/204.8 s);
// `uniform()` says whether they are.
#include <cstdint>
#include <vector>

#include "firmware/probe_loop.hpp"
#include "hal/sim/sample.hpp"
#include "probe/csv.hpp"

namespace soak {

class LoopingSampleSource final : public hal::sim::SampleSource {
 public:
  /// `unit` 0 = A, 1 = B. `total_rows`: rows in the whole run (the source is
  /// exhausted half a row after the last one). The rows must outlive it.
  LoopingSampleSource(const std::vector<probe::SampleRow>& pass, int unit, uint64_t total_rows);

  bool sample_at(int64_t t_ns, hal::sim::PhysicalSample& out) override;

  /// Global row index (k*n + i) of the row nearest `t_ns`; the first row
  /// before the run starts (the probe boots on a still rig), −1 past the end.
  int64_t index_at(int64_t t_ns) const;
  const probe::SampleRow& row(int64_t g) const { return pass_[static_cast<size_t>(g % rows_per_pass())]; }
  int64_t pass_of(int64_t g) const { return g / rows_per_pass(); }
  int64_t rows_per_pass() const { return static_cast<int64_t>(pass_.size()); }
  double t0_s() const { return t0_s_; }
  double dt_s() const { return dt_s_; }
  double period_s() const { return dt_s_ * static_cast<double>(pass_.size()); }
  uint64_t total_rows() const { return total_rows_; }
  /// Every row at t0 + i*dt within 1 µs, at least two rows, both units in each.
  bool uniform() const;

 private:
  const std::vector<probe::SampleRow>& pass_;
  int unit_;
  uint64_t total_rows_;
  double t0_s_ = 0.0;
  double dt_s_ = 1.0;
};

/// The md_m column looped with the rows: pass k reads md + k*span, span =
/// last md − first md of the pass, so the depth keeps increasing as on a trip
/// in (and is continuous across the seam when the pass starts and ends still).
class LoopingDepthInput final : public firmware::DepthInput {
 public:
  explicit LoopingDepthInput(const LoopingSampleSource& rows);
  bool md_at(int64_t t_ns, double& md_m) override;
  /// The md a global row index reads (false: that row has none).
  bool md_of(int64_t g, double& md_m) const;
  double span_m() const { return span_m_; }

 private:
  const LoopingSampleSource& rows_;
  double span_m_ = 0.0;
};

}  // namespace soak
