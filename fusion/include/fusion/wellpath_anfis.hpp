#pragma once
// Two-level ANFIS well-path filter (thesis §5.2.1-5.2.3, Fig 5.2.1, 5.2.3):
// station angles of IMU A and IMU B in, one horizontal path out, robust to a
// magnetic disturbance on one of the two IMUs (the field65 scenario).
//
// More: fusion/README.md "Header notes", wellpath_anfis.hpp.

// Untrained models (the generated tables absent, as in a first retraining)
// give zero correction and w_A = 0.5 (kWpLocalUntrained / kWpGlobalUntrained).
// The local level stands down (zero correction, kWpLocalOutsideA/B) at a
// station whose (azimuth, inclination) lies outside the cells its training
// data covered (generated/wellpath_local_*_coverage.hpp, anfis/coverage.hpp):
// there a clustered model only carries its nearest rules' slopes on.
//
// Probe path (DESIGN.md §3): float maths (positions double, wellpath.hpp's
// precision note), no heap, no exceptions, every output finite for every
// input; the Fusion shape Settings -> init -> update -> output().
#include <array>
#include <cstddef>
#include <cstdint>

#include "fusion/angles.hpp"
#include "fusion/wellpath.hpp"

namespace fusion {

inline constexpr std::size_t kWellpathUnits = 2;

/// One IMU's survey at a station, averaged over the station's still window.
struct WellpathUnitStation {
  float inc_deg = 90.0f;            ///< MWD inclination of the tool axis (0 = down), [0, 180]
  float azi_deg = 0.0f;             ///< this unit's magnetometer azimuth, [0, 360)
  float field_mgauss = 0.0f;        ///< |B|, calibrated
  float horizontal_mgauss = 0.0f;   ///< tilt-compensated horizontal field |B| cos(dip)
  bool valid = false;
};

struct WellpathStationInput {
  double md_m = 0.0;  ///< measured depth of the station (IMU A's point on the string)
  std::array<WellpathUnitStation, kWellpathUnits> unit{};
};

/// The global model's inputs (eq 5.2.7-5.2.8 as differences A - B).
struct WellpathGlobalFeatures {
  float d_ddtgfs_mgauss = 0.0f;  ///< DDTGFS_A - DDTGFS_B
  float d_ddgfhi_mgauss = 0.0f;  ///< DDGFHI_A - DDGFHI_B
  float azi_diff_deg = 0.0f;     ///< |azi_A - azi_B| (circular, raw survey azimuths), [0, 180]
};

// WellpathAnfisOutput::flags bits.
inline constexpr uint32_t kWpUnitAMissing = 1u << 0;         ///< IMU A invalid: B alone (w_A = 0)
inline constexpr uint32_t kWpUnitBMissing = 1u << 1;         ///< IMU B invalid: A alone (w_A = 1)
inline constexpr uint32_t kWpNoUnits = 1u << 2;              ///< neither unit valid: station refused
inline constexpr uint32_t kWpLocalUntrained = 1u << 3;       ///< no local tables: zero correction
inline constexpr uint32_t kWpGlobalUntrained = 1u << 4;      ///< no global table: w_A = 0.5
inline constexpr uint32_t kWpModelClamped = 1u << 5;         ///< an ANFIS input outside its trained range (clamped)
inline constexpr uint32_t kWpModelFallback = 1u << 6;        ///< an ANFIS gave its fallback (no firing / rejected)
inline constexpr uint32_t kWpBadStation = 1u << 8;           ///< md not finite / not increasing, or the path refused it
inline constexpr uint32_t kWpLocalOutsideA = 1u << 9;        ///< IMU A's station outside its local model's training coverage: zero correction
inline constexpr uint32_t kWpLocalOutsideB = 1u << 10;       ///< the same for IMU B
inline constexpr uint32_t kWpLocalOutside = kWpLocalOutsideA | kWpLocalOutsideB;

struct WellpathAnfisOutput {
  uint32_t stations = 0;                 ///< stations accepted so far
  wellpath::Station station{};           ///< the fused, corrected station (A's md)
  wellpath::Position position{};         ///< of IMU A at this station
  float weight_a = 0.5f;                 ///< global filter's weight of IMU A, [0, 1]
  std::array<float, kWellpathUnits> ddtgfs_mgauss{};  ///< eq 5.2.7 per unit
  std::array<float, kWellpathUnits> ddgfhi_mgauss{};  ///< eq 5.2.8 per unit
  std::array<float, kWellpathUnits> azi_deg{};        ///< per unit, locally corrected
  std::array<float, kWellpathUnits> inc_deg{};
  std::array<float, kWellpathUnits> correction_deg{}; ///< local filter outputs
  WellpathGlobalFeatures features{};
  uint32_t flags = 0;                    ///< kWp* bits of the last update
  wellpath::Status path_status = wellpath::Status::kOk;
};

class WellpathAnfis {
 public:
  struct Settings {
    /// eq 5.2.7-5.2.8 references per unit: B and B_h, mgauss. Default the
    /// thesis's Calgary field (DESIGN.md §4); the probe sets them from each
    /// unit's rest window, so a unit's residual scale error cancels.
    std::array<float, kWellpathUnits> ref_field_mgauss = {561.25f, 561.25f};
    std::array<float, kWellpathUnits> ref_horizontal_mgauss = {161.15f, 161.15f};
    bool local_models = true;   ///< false: zero correction (the global level alone)
    /// false: each local model everywhere, also outside its training
    /// coverage (for comparisons; the probe keeps it true)
    bool local_coverage = true;
    bool global_model = true;   ///< false: w_A = 0.5
    wellpath::Position tie_on{};///< position of the first station
  };
  enum class Status : uint8_t { kOk, kSettingsAdjusted };

  Status init(const Settings& settings);
  /// One station (md increasing). Returns the path's status; on anything but
  /// kOk the path is unchanged and output() holds the refused station's flags.
  wellpath::Status update(const WellpathStationInput& in);
  const WellpathAnfisOutput& output() const { return out_; }
  const Settings& settings() const { return s_; }

  // ---- the pieces, public for the training export and the tests ----------

  /// eq 5.2.7 / 5.2.8 of one unit against its references. Non-finite: 0.
  static float ddtgfs_mgauss(float field_mgauss, float ref_mgauss);
  static float ddgfhi_mgauss(float horizontal_mgauss, float ref_mgauss);
  /// The global model's features from the two units (A first).
  static WellpathGlobalFeatures global_features(const std::array<float, kWellpathUnits>& ddtgfs,
                                                const std::array<float, kWellpathUnits>& ddgfhi,
                                                float azi_a_deg, float azi_b_deg);
  /// The global ANFIS (Fig 5.2.3): w_A in [0, 1]; 0.5 untrained. Adds kWp* bits to flags.
  static float global_weight_a(const WellpathGlobalFeatures& f, uint32_t& flags);
  /// The local ANFIS of unit u (0 = A, 1 = B): heading correction, deg,
  /// clamped to +-kMaxCorrection_deg; 0 untrained. Adds kWp* bits to flags.
  /// The model's output wherever it is asked; update() first asks local_covered().
  static float local_correction_deg(std::size_t unit, float azi_deg, float inc_deg, uint32_t& flags);
  /// True when (azi, inc) lies in a cell that unit u's local training data
  /// covered; false for non-finite input or an inclination outside the
  /// training range. True everywhere without a coverage description.
  static bool local_covered(std::size_t unit, float azi_deg, float inc_deg);
  /// Teaching weight of IMU A (Fig 5.2.3): from each unit's azimuth error
  /// against the reference, the inverse-variance weight with a noise floor,
  /// w_A = (e_B^2 + s^2) / (e_A^2 + e_B^2 + 2 s^2), s = kTeachingFloor_deg:
  /// 0.5 when both are equally good (or equally bad, as the thesis asks),
  /// towards 0 when A is much worse.
  static float teaching_weight_a(float err_a_deg, float err_b_deg);
  /// Circular weighted mean of two azimuths, w_A on a; finite for any input.
  static float fuse_azimuth_deg(float azi_a_deg, float azi_b_deg, float weight_a);

  static constexpr float kMaxCorrection_deg = 10.0f;
  static constexpr float kTeachingFloor_deg = 0.5f;

 private:
  Settings s_{};
  WellpathAnfisOutput out_{};
  bool have_prev_ = false;
  double prev_md_m_ = 0.0;
  wellpath::Station prev_fused_{};
};

/// Averages one station's still window into a WellpathStationInput (probe
/// path): per unit the circular mean azimuth, the mean inclination, |B| and
/// |B_h|, over the ticks the caller adds. Ticks whose unit is not valid are
/// skipped; a unit with no valid tick comes out invalid.
class WellpathStationAverager {
 public:
  void reset(double md_m);
  void add(std::size_t unit, float inc_deg, float azi_deg, float field_mgauss, float horizontal_mgauss);
  uint32_t count(std::size_t unit) const { return unit < kWellpathUnits ? inc_[unit].count() : 0u; }
  WellpathStationInput get() const;

 private:
  double md_m_ = 0.0;
  std::array<CircularStats, kWellpathUnits> azi_{};
  std::array<LinearStats, kWellpathUnits> inc_{}, field_{}, horizontal_{};
};

}  // namespace fusion
