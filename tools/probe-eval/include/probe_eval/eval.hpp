#pragma once
// probe-eval's core: run the whole chain on samples, score every estimate
// against the truth, and produce the JSON object of DESIGN.md §6.
#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "firmware/probe_loop.hpp"
#include "fw_host/run.hpp"
#include "probe/csv.hpp"
#include "probe_eval/position_eval.hpp"
#include "probe_eval/wellpath_eval.hpp"

namespace probe_eval {

/// The azimuth keys of the JSON contract, in order.
inline constexpr std::array<const char*, 11> kAzimuthKeys = {
    "mag_a", "mag_b", "gyro_a", "gyro_b", "acc_tangential", "acc_ratio_a", "acc_ratio_b",
    "kf_a",  "kf_b",  "slf",    "slkf"};
/// The inclination keys of the JSON contract.
inline constexpr std::array<const char*, 3> kInclinationKeys = {"acc_a", "acc_b", "slkf"};

/// What the firmware estimated on one tick (invalid where a source had no
/// estimate, or does not exist yet).
struct TickEstimates {
  double t_s = 0.0;
  std::array<float, kAzimuthKeys.size()> azimuth_deg{};
  std::array<bool, kAzimuthKeys.size()> azimuth_valid{};
  std::array<float, kInclinationKeys.size()> inclination_deg{};
  std::array<bool, kInclinationKeys.size()> inclination_valid{};
  /// The SLF's weight and modelled |error| of each azimuth source (fusion::AzimuthSource order).
  std::array<float, fusion::kAzimuthSourceCount> slf_weight{}, slf_modelled_error_deg{};
};

/// Pull the estimates out of a firmware tick.
TickEstimates estimates_of(const firmware::Tick& tick);

/// RMS and max |error| of one key over the run; empty when never valid.
struct Score {
  std::optional<double> rms;
  std::optional<double> max_abs;
  size_t valid_ticks = 0;
};

struct EvalResult {
  std::string scenario;          ///< name, or "" for --samples runs
  std::optional<long long> seed;
  size_t ticks = 0;
  double duration_s = 0.0;
  std::array<Score, kAzimuthKeys.size()> azimuth{};
  std::array<Score, kInclinationKeys.size()> inclination{};
  PositionResult position;       ///< position_rms_m (position_eval.hpp)
  WellpathResult wellpath;       ///< wellpath (wellpath_eval.hpp): field runs
  uint64_t crc_errors = 0;
  uint64_t dropped_samples = 0;  ///< ticks where a present unit gave no valid sample
  uint64_t overruns = 0;
  uint64_t nan_outputs = 0;      ///< non-finite estimates (must be 0)
  fw_host::RunReport report;
};

/// Check that the truth matches the samples tick for tick. False with a
/// one-line reason naming the files.
bool check_truth_matches(const std::vector<probe::SampleRow>& samples,
                         const std::vector<probe::TruthRow>& truth, const std::string& samples_name,
                         const std::string& truth_name, std::string& err);

/// Run the chain on `samples` and score it against `truth`. `per_tick`, when
/// not null, receives every tick's estimates (for --out-dir).
/// `calibration_blob`: what the simulated board's storage holds (null: erased).
/// `observer`, when set, sees every reported tick with its truth row (null
/// when the tick has none): the training export and other per-tick consumers.
using TickObserver = std::function<void(const firmware::Tick&, const probe::TruthRow*)>;
bool evaluate(const std::vector<probe::SampleRow>& samples, const std::vector<probe::TruthRow>& truth,
              EvalResult& result, std::string& err, std::vector<TickEstimates>* per_tick = nullptr,
              const std::vector<uint8_t>* calibration_blob = nullptr, const TickObserver& observer = {},
              const firmware::LoopSettings& loop = {});

/// The JSON object (one line). Non-finite numbers are written as null.
std::string to_json(const EvalResult& r);
/// A readable table for people.
std::string to_table(const EvalResult& r);
/// Per-tick CSV of every source and the truth, for plotting.
bool write_ticks_csv(const std::string& path, const std::vector<TickEstimates>& ticks,
                     const std::vector<probe::TruthRow>& truth, std::string& err);

}  // namespace probe_eval
