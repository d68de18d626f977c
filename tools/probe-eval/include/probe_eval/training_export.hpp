#pragma once
// Training data for the SLF and SL-KF error models (thesis §4.1.2 "error
// teaching signal", §4.2.1): per tick, every model's inputs exactly as the
// probe computes them (fusion::Slf::features(), SlkfAxisOutput::*_features)
// and the teaching signal |estimate - reference| from the truth CSV. One CSV
// per model, appended run after run (a header when the file is new), read by
// `probe-train fit` (anfis/models/manifest.txt, scripts/train-models.sh).
//
// Row selection: every `stride`-th tick, and every `event_stride`-th tick
// while something is happening (shock indicator above 0.02 g, a field anomaly
// above 5 mgauss, or a magnetometer error above 5 deg), so the short disturbances
// are not drowned by the quiet stretches and the files stay small.
//
// Acceleration correction (fusion/acc_correction.hpp, thesis §3.3.2): per
// axis, the three model inputs of the tick and the teaching residual
// (a_B - a_A)_j - D k_gyro_j / g from the truth's dynamic-acceleration
// columns, on every event_stride-th tick where the correction is trusted
// (the regime where its output is used), into acc_corr_{x,y,z}.csv.
#include <cstdio>
#include <string>

#include "firmware/probe_loop.hpp"
#include "fusion/slf.hpp"
#include "probe/csv.hpp"

namespace probe_eval {

class TrainingExport {
 public:
  struct Settings {
    unsigned stride = 64;
    unsigned event_stride = 8;
  };
  TrainingExport() = default;
  TrainingExport(const TrainingExport&) = delete;
  TrainingExport& operator=(const TrainingExport&) = delete;
  ~TrainingExport();

  /// Open (append to) the CSVs in `dir`, creating it. False with `err`.
  bool open(const std::string& dir, const Settings& s, const firmware::LoopSettings& loop, std::string& err);
  /// Feed every reported tick (the probe-eval observer).
  void observe(const firmware::Tick& tick, const probe::TruthRow* truth);
  /// Flush and close; false with `err` on a write error or when the shadow
  /// SLF disagreed with the loop's (the features would not be the probe's).
  bool close(std::string& err);
  unsigned long rows_written() const { return rows_; }

 private:
  enum File : int {
    kMag, kGyro, kAccAz, kInclAcc, kInclGyro, kRateAzGyro, kRateAzAngle, kRateIncGyro, kRateIncAngle,
    kQAz, kRAz, kQInc, kRInc, kAccCorrX, kAccCorrY, kAccCorrZ, kFileCount
  };
  void row(File f, const float* x, int n, float target);
  Settings s_;
  std::FILE* files_[kFileCount] = {};
  fusion::Slf shadow_;
  unsigned long tick_ = 0, rows_ = 0;
  bool have_prev_truth_ = false;
  double prev_truth_az_ = 0.0, prev_truth_inc_ = 0.0;
  bool diverged_ = false;
  float d_m_ = 0.6f;              // IMU separation of the loop (the residual's D)
  unsigned long corr_tick_ = 0;
};

}  // namespace probe_eval
