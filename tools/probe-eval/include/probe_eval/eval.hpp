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

/// The azimuth keys whose inclination extends "inclination_rms_deg" (after
/// kInclinationKeys, in this order).
inline constexpr std::array<const char*, 3> kExtraInclinationKeys = {"slf", "kf_a", "kf_b"};

/// What the firmware estimated on one tick (invalid where a source had no
/// estimate, or does not exist yet).
struct TickEstimates {
  double t_s = 0.0;
  std::array<float, kAzimuthKeys.size()> azimuth_deg{};
  std::array<bool, kAzimuthKeys.size()> azimuth_valid{};
  /// Per kInclinationKeys (acc_a, acc_b, slkf).
  std::array<float, kInclinationKeys.size()> inclination_deg{};
  std::array<bool, kInclinationKeys.size()> inclination_valid{};
  /// Per kAzimuthKeys: the inclination and gravity toolface that estimate
  /// carries (valid false where it has none). The key "slkf" has the same
  /// inclination here as in inclination_deg.
  std::array<float, kAzimuthKeys.size()> key_inclination_deg{};
  std::array<bool, kAzimuthKeys.size()> key_inclination_valid{};
  std::array<float, kAzimuthKeys.size()> toolface_deg{};
  std::array<bool, kAzimuthKeys.size()> toolface_valid{};
  /// The fused output's (key "slkf") reported 1-sigma of azimuth,
  /// inclination, toolface, deg (valid false where it reports none).
  std::array<float, 3> fused_sigma_deg{};
  std::array<bool, 3> fused_sigma_valid{};
  /// The SLF's weight and modelled |error| of each azimuth source (fusion::AzimuthSource order).
  std::array<float, fusion::kAzimuthSourceCount> slf_weight{}, slf_modelled_error_deg{};
  /// Set by evaluate(): the tick passed the scoring mask (scored_tick()).
  bool scored = false;
};

/// Pull the estimates out of a firmware tick, read per tick.mounting: on
/// kRig the thesis's sources (rig theta_z, theta_y; no toolface but the
/// magnetometers' gravity toolface); on kTool the tool-axis azimuths, the
/// units' full attitudes (kf_a, kf_b) and the tool's (slf, slkf).
TickEstimates estimates_of(const firmware::Tick& tick);

/// RMS and max |error| of one key over the run; empty when never valid.
struct Score {
  std::optional<double> rms;
  std::optional<double> max_abs;
  size_t valid_ticks = 0;
};

/// The mask of DESIGN.md §6: a rig file's row (tool_form false) is always
/// scored; a tool file's only with valid = 1, t_s at least kMaskStartS after
/// the first sample, and the truth inclination in [kMaskMinInclinationDeg,
/// kMaskMaxInclinationDeg].
inline constexpr double kMaskStartS = 3.0;
inline constexpr double kMaskMinInclinationDeg = 10.0;
inline constexpr double kMaskMaxInclinationDeg = 170.0;
bool scored_tick(const probe::TruthRow& truth, double first_sample_t_s);

/// Circular difference a - b in (-180, 180], deg.
double circ_diff_deg(double a, double b);

/// Fractions of scored ticks whose |error| is within the reported 1 and 2 sigma.
struct Coverage {
  std::optional<double> within_1sigma, within_2sigma;
  size_t ticks = 0;
};

/// Ticks that passed the mask, per angle (toolface: empty on a rig file).
struct ScoredTicks {
  size_t azimuth = 0;
  std::optional<size_t> toolface;
  size_t inclination = 0;
};

struct EvalResult {
  std::string scenario;          ///< name, or "" for --samples runs
  std::optional<long long> seed;
  size_t ticks = 0;
  /// Ticks with a valid sample from at least one unit: 0 is a run with
  /// nothing usable (probe-eval exits non-zero).
  size_t usable_ticks = 0;
  double duration_s = 0.0;
  std::array<Score, kAzimuthKeys.size()> azimuth{};
  std::array<Score, kInclinationKeys.size()> inclination{};
  /// Per kAzimuthKeys: inclination (JSON: kExtraInclinationKeys) and gravity
  /// toolface (JSON "toolface_rms_deg", null on a rig file).
  std::array<Score, kAzimuthKeys.size()> key_inclination{};
  std::array<Score, kAzimuthKeys.size()> toolface{};
  bool tool_file = false;        ///< the truth is in the tool-file form (DESIGN.md §5)
  fusion::Mounting mounting = fusion::Mounting::kRig;  ///< what the loop ran with
  ScoredTicks scored;
  /// The fused output's reported sigma against its error: azimuth, inclination, toolface.
  std::array<Coverage, 3> uncertainty{};
  PositionResult position;       ///< position_rms_m (position_eval.hpp)
  WellpathResult wellpath;       ///< wellpath (wellpath_eval.hpp): field runs
  uint64_t crc_errors = 0;
  uint64_t dropped_samples = 0;  ///< ticks where a present unit gave no valid sample
  uint64_t overruns = 0;
  uint64_t nan_outputs = 0;      ///< non-finite estimates (must be 0)
  fw_host::RunReport report;
  /// The calibration in the board's storage: "sim", "none" or the file's
  /// path, and the CRC-32 of its bytes (none: empty).
  std::string calibration_blob = "none";
  std::optional<uint32_t> calibration_crc32;
};

/// Check that the truth matches the samples tick for tick. False with a
/// one-line reason naming the files.
bool check_truth_matches(const std::vector<probe::SampleRow>& samples,
                         const std::vector<probe::TruthRow>& truth, const std::string& samples_name,
                         const std::string& truth_name, std::string& err);

/// The scoring of evaluate() tick by tick, apart from the firmware: feed it
/// each tick's estimates and truth row (null: the tick has none), then
/// finish() fills the angle scores, scored ticks and uncertainty of a result
/// (and tool_file). Marks each tick's `scored`.
class TickScorer {
 public:
  explicit TickScorer(double first_sample_t_s) : first_t_s_(first_sample_t_s) {}
  void add(TickEstimates& e, const probe::TruthRow* truth);
  void finish(EvalResult& r) const;
  /// Non-finite estimates seen (valid but NaN or Inf), every tick.
  uint64_t nan_outputs() const { return nan_outputs_; }

 private:
  struct Acc {
    double sum_sq = 0.0, max_abs = 0.0;
    size_t n = 0;
    void add(double e);
    Score score() const;
  };
  struct Cover {
    size_t n = 0, in1 = 0, in2 = 0;
  };
  double first_t_s_;
  std::array<Acc, kAzimuthKeys.size()> az_{}, key_inc_{}, tf_{};
  std::array<Acc, kInclinationKeys.size()> inc_{};
  std::array<Cover, 3> cover_{};
  size_t scored_ = 0;
  bool tool_file_ = false;
  uint64_t nan_outputs_ = 0;
};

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
/// Per-tick CSV of every source and the truth, for plotting: per estimate E
/// (kAzimuthKeys, acc_a, acc_b) E_azimuth_deg, E_inclination_deg,
/// E_toolface_deg (empty where E has none; each column once), the truth's
/// toolface and valid, and whether the tick was scored.
/// Written to a temporary beside `path` and renamed onto it (probe::OutputFile).
bool write_ticks_csv(const std::string& path, const std::vector<TickEstimates>& ticks,
                     const std::vector<probe::TruthRow>& truth, std::string& err);
/// `text` as the whole of `path`, through a temporary renamed onto it.
bool write_text_file(const std::string& path, const std::string& text, std::string& err);

}  // namespace probe_eval
