#pragma once
// The probe simulator: a scenario in, one sample row and one truth row per
// 204.8 Hz tick out (DESIGN.md §5). t_k = k / 204.8 s exactly.
#include <memory>
#include <optional>
#include <vector>

#include "probe/csv.hpp"
#include "probe_sim/imu_model.hpp"
#include "probe_sim/kinematics.hpp"
#include "probe_sim/magnet.hpp"
#include "probe_sim/rng.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/shock.hpp"
#include "probe_sim/tool_motion.hpp"

namespace probe::sim {

constexpr double kSampleRate_hz = 204.8;     ///< 819.2 SPS / 2^2 (SMPL_PRD D = 2)
constexpr double kInternalRate_hz = 819.2;   ///< ADIS16448 internal sample rate

struct SimOptions {
  bool sensor_errors = true;  ///< noise, biases, scale/misalignment, iron, quantization, saturation
  bool magnets = true;        ///< magnetic disturbances
  bool shocks = true;         ///< impact-hammer hits
  bool truth_noise = true;    ///< GNSS noise on field truth positions, roll-measure error
  /// --noiseless: ideal sensors and none of the disturbances (pure rigid-body physics).
  static SimOptions noiseless() { return {false, false, false, false}; }
};

class Simulator {
 public:
  /// Resolves the per-run constants from the seed. Throws ScenarioError if the
  /// scenario cannot be run (e.g. a station magnet on a rig).
  Simulator(const Scenario& scenario, uint64_t seed, SimOptions options = {});

  size_t tick_count() const { return ticks_; }
  static double tick_time_s(size_t k) { return static_cast<double>(k) / kSampleRate_hz; }
  bool done() const { return next_ >= ticks_; }
  /// Produce the next tick (k = 0, 1, ...). Must not be called when done().
  void step(SampleRow& sample, TruthRow& truth);

  /// The scenario with the per-run constants folded in (what the params file holds).
  const Scenario& resolved() const { return sc_; }
  const Trajectory& trajectory() const { return *traj_; }
  /// The truth rows are in the tool-file form (kind = "tool"): open the
  /// TruthCsvWriter with tool_form = true.
  bool tool_truth() const { return sc_.kind == ScenarioKind::kTool; }
  /// Ideal (error-free, undisturbed) sensor inputs of IMU `unit` in state s.
  PhysicalInput ideal_input(const BodyState& s, int unit) const;
  Vec3 earth_field_ned_mgauss() const { return b_ned_; }
  Vec3 earth_rate_ned_dps() const { return w_earth_ned_dps_; }
  /// Field runs: rest interval [start, end] of station k.
  std::pair<double, double> station_rest_s(int k) const;

 private:
  Scenario sc_;
  uint64_t seed_;
  SimOptions opt_;
  std::unique_ptr<Trajectory> traj_;
  std::unique_ptr<MagnetField> magnets_;
  std::unique_ptr<FieldOffsets> field_offsets_;
  std::unique_ptr<ShockModel> shocks_;
  std::vector<ImuModel> imus_;
  Vec3 b_ned_, w_earth_ned_dps_;
  size_t ticks_ = 0;
  size_t next_ = 0;
  double md_true_m_ = 0.0;      // rig: arc length of IMU A so far
  double prev_t_s_ = 0.0;
  std::vector<double> roll_error_m_;  // field: per-station roll-measure error
  Vec3 gnss_err_m_;
  RandomStream gnss_rng_;
};

}  // namespace probe::sim
