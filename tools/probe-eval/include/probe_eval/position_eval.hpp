#pragma once
// position_rms_m of DESIGN.md §6: the DAD-KF with measured depth
// ("dadkf_md"), without it ("dadkf_acc") and the plain double integration
// ("double_integration"), per IMU and NED axis, against the truth CSV's
// a_n_m..b_d_m. Fed once per firmware tick with the tick, its sample row
// (for md_m, which the firmware loop does not carry) and its truth row.
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "firmware/probe_loop.hpp"
#include "fusion/calibration.hpp"
#include "fusion/dadkf.hpp"
#include "fusion/position.hpp"
#include "probe/csv.hpp"

namespace probe_eval {

/// The attitude the position filters are fed with.
struct PositionAngles {
  float azimuth_deg = 0.0f, inclination_deg = 0.0f;          ///< rig theta_z, theta_y
  float azimuth_rate_dps = 0.0f, inclination_rate_dps = 0.0f;
  bool valid = false;
};

/// Which fused attitude feeds the position filters.
enum class AngleSource : uint8_t {
  /// The firmware's choice (firmware/probe_loop.cpp position(), and
  /// surface_link's reported_attitude()): the SL-KF, IMU A's baseline KF
  /// until the SL-KF has started. The thesis feeds the SL-KF angles to the
  /// position filters (§5.1.3: "orientation angles ... calculated based on
  /// the design introduced in Section 4.1"); the default.
  kReported,
  kKfA,  ///< IMU A's baseline KF only (an ablation)
  kSlkf, ///< the SL-KF only (invalid until it has started)
};

/// THE one place that chooses the angle source for the position filters.
/// Rates from the given calibrated gyro projected on the rig axes with the
/// chosen inclination (BaselineKf::rig_rates_dps), as the firmware loop does.
///
/// Why the reported attitude (seeds 9001-9005, md mode): the polar
/// measurement is rho u(ty, tz), so its error is rho times the angle error
/// (x: rho cos ty cos tz d ty - rho sin ty sin tz d tz, and so on; 1 deg at
/// IMU A = 7 mm). kf_a's azimuth is 2.5 deg off during rotation 1 (hits,
/// magnet) and 0.6 deg for the rest of the horizontal rest; the SL-KF's
/// 1.1 and 0.14 deg. A per-axis mix (SL-KF azimuth, kf_a inclination) was
/// measured and is no better in md mode (z 2.5 against 1.7 mm), and would
/// make the positions disagree with the reported attitude.
PositionAngles position_angles(const firmware::Tick& tick, const float gyro_dps[3],
                               AngleSource source = AngleSource::kReported);

/// RMS per NED axis of one estimator, IMU A and B; empty when never valid.
struct PositionScore {
  std::optional<std::array<double, 3>> a, b;
  size_t valid_ticks = 0;
  /// The DAD-KF's radii in use at its last valid tick (NaN: none; not in the JSON).
  float rho_a_m = NAN, rho_b_m = NAN;
};

struct PositionResult {
  PositionScore dadkf_md, dadkf_acc, double_integration;
};

/// The "position_rms_m" object as JSON text:
/// {"dadkf_md":{"a":[n,e,d],"b":[n,e,d]}|null, "dadkf_acc":..., "double_integration":...}.
std::string position_json(const PositionResult& r);

class PositionEval {
 public:
  /// `calibration_blob`: the same blob the simulated board holds (null or
  /// unusable: identity), applied to the raw samples of each tick exactly as
  /// the firmware loop does before its fusion.
  explicit PositionEval(const std::vector<uint8_t>* calibration_blob = nullptr,
                        const fusion::DadKf::Settings& md = md_settings(),
                        const fusion::DadKf::Settings& acc = acc_settings(),
                        AngleSource source = AngleSource::kReported);
  void add(const firmware::Tick& tick, const probe::SampleRow& sample, const probe::TruthRow& truth);
  /// All null when the run is not a rig run (the truth's IMU A does not
  /// start at rho_A u(theta0) from its origin: a field run's origin is the
  /// first station), or for dadkf_md when no tick had md.
  PositionResult result() const;

  const fusion::DadKf& dadkf_md() const { return md_; }
  const fusion::DadKf& dadkf_acc() const { return acc_; }
  const fusion::DoubleIntegrator& double_integration(int unit) const { return di_[unit]; }
  /// Non-finite outputs seen (must stay 0).
  uint64_t nan_outputs() const { return nan_; }

  static fusion::DadKf::Settings md_settings();
  static fusion::DadKf::Settings acc_settings();

 private:
  struct Acc3 {
    std::array<double, 3> sum_sq{};
    size_t n = 0;
    void add(const float est[3], const std::array<double, 3>& truth);
    std::optional<std::array<double, 3>> rms() const;
  };
  struct Scores {
    Acc3 a, b;
    float rho_a_m = NAN, rho_b_m = NAN;
    PositionScore score() const;
  };
  fusion::calib::CalibrationSet cal_;
  AngleSource source_ = AngleSource::kReported;
  fusion::DadKf md_, acc_;
  fusion::DoubleIntegrator di_[2];
  bool di_started_ = false;
  bool any_md_ = false;
  bool applies_ = true;  // the truth is in the rig frame (see add())
  int64_t last_t_ns_ = 0;
  bool have_last_ = false;
  Scores s_md_, s_acc_, s_di_;
  uint64_t nan_ = 0;
};

}  // namespace probe_eval
