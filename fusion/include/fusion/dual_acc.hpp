#pragma once
// Angular rate from two tri-axis accelerometers a distance D apart on one
// rigid arm (thesis §4.1.1, eq 4.1.1-4.1.7; §3.3, eq 3.3.19, 3.3.25-3.3.26;
// DESIGN.md §10), in the general form (any inclination, with the w_x cross
// terms), and the three accelerometer azimuth sources built on it.
//
// dual_acc_sample(): from (f_B - f_A) the rate perpendicular to the arm,
// W = sqrt(|(f_B - f_A)_x| g / D) (eq 4.1.3, no sign), the tangential terms
// alpha_z + w_x w_y and -alpha_y + w_x w_z, and f_c, the specific force at
// the centre of rotation. A ratio source - TangentialRate (integrated
// tangential accelerations) or AngleRate (one IMU's magnetometer azimuth and
// gravity inclination) - gives the direction; AccAzimuth splits W by it into
// azimuth and inclination rates and integrates them. With the arm vertical an
// azimuth rotation is a spin about the arm, which no accelerometer sees.
//
// Below threshold_dps (140 deg/s) a source still integrates but is not valid
// (kAccBelowThreshold); the other kAcc* flags say when the azimuth is not
// observable or the direction is held or missing. Derivation and choices:
// fusion/README.md "Dual-accelerometer rate (dual_acc.hpp)".
#include <array>
#include <cstdint>

#include "fusion/angles.hpp"
#include "fusion/geometry.hpp"
#include "mathf/vec3f.hpp"

namespace fusion {

using mathf::Vec3f;

struct DualAccSample {
  float centripetal_radps2 = 0.0f;  ///< -(f_B - f_A)_x g / D = w_y^2 + w_z^2 (signed, raw)
  float perp_rate_dps = 0.0f;       ///< W = sqrt(|centripetal|), eq 4.1.3
  float tangential_y_radps2 = 0.0f; ///< (f_B - f_A)_y g / D = alpha_z + w_x w_y
  float tangential_z_radps2 = 0.0f; ///< (f_B - f_A)_z g / D = -alpha_y + w_x w_z
  Vec3f centre_accel_g;             ///< f_c
  float centre_inclination_deg = 0.0f;  ///< rig theta_y of f_c
  bool centre_inclination_valid = false;
  bool valid = false;               ///< finite inputs and geometry
};

DualAccSample dual_acc_sample(const Vec3f& accel_a_g, const Vec3f& accel_b_g, const Geometry& geometry);

/// Why an accelerometer azimuth step did not produce a usable rate.
// AccFlag bits (uint32_t constants, so they mix with plain masks without casts).
inline constexpr uint32_t kAccNoDirection = 1u << 0;     ///< ratio source not moving / not available: rates 0
inline constexpr uint32_t kAccBelowThreshold = 1u << 1;  ///< W < threshold: weak signal
inline constexpr uint32_t kAccNearVertical = 1u << 2;    ///< sin(ty) below the floor: azimuth rate ill-conditioned
inline constexpr uint32_t kAccRatioInvalid = 1u << 3;    ///< the ratio source has no rates this tick
/// The ratio source had no rates this tick; its last direction (at most
/// Settings::direction_hold_s old) split W instead. Informational.
inline constexpr uint32_t kAccDirectionHeld = 1u << 4;
/// The azimuth rate is not observable from the accelerations: the split would
/// divide W by sin(ty) below the floor (arm near vertical, azimuth-dominated
/// motion). Azimuth held (rate 0); the inclination rate is still integrated.
inline constexpr uint32_t kAccAzimuthUnobservable = 1u << 5;
/// The ratio source's azimuth rate is below ratio_min_rate_dps while it moves
/// (pure inclination motion): the azimuth is held, not fed the ratio noise.
/// Informational: a held azimuth is the right value then.
inline constexpr uint32_t kAccNoAzimuthRate = 1u << 6;

/// Rates the ratio factors come from (rig angle rates, deg/s).
struct RatioRates {
  float azimuth_rate_dps = 0.0f;
  float inclination_rate_dps = 0.0f;
  bool valid = false;
};

/// Ratio source 1: (w_y, w_z) from integrated tangential accelerations.
class TangentialRate {
 public:
  void init(float dt_s, float min_sin);
  void reset();  ///< back to rest (w = 0)
  void mark_gap() { have_prev_ = false; }
  /// An untrusted tick (shock, settling): no integration. The RIG rates
  /// (theta_z', theta_y') are held, not (w_y, w_z): w_z = -theta_z' sin ty
  /// turns with the inclination, and a held w_z would resume as a wrong
  /// direction that the integration never corrects (an integration constant).
  void hold(float inclination_deg);
  void step(float tangential_y_radps2, float tangential_z_radps2, float inclination_deg);
  /// Magnitude constraint from the centripetal term: |(w_y, w_z)| = W (eq 4.1.3).
  /// The integrated tangential accelerations keep only the DIRECTION, so their
  /// drift cannot grow without bound; at rest (W ~ 0) the state returns to 0.
  /// Call after step() with a trusted (corrected) W only.
  void constrain_magnitude(float perp_rate_dps);
  RatioRates rates() const;  ///< theta_z'_r = -w_z / sin ty (floored), theta_y'_r = w_y
  float w_y_radps() const { return wy_; }
  float w_z_radps() const { return wz_; }

 private:
  float dt_s_ = kTickDt_s_f, min_sin_ = 0.05f;
  float wy_ = 0.0f, wz_ = 0.0f, sin_ty_ = 1.0f;
  float prev_ay_ = 0.0f, prev_az_ = 0.0f;
  float held_tz_ = 0.0f;  // rig azimuth rate held through untrusted ticks (rad/s)
  bool have_prev_ = false, holding_ = false;
};

/// Ratio sources 2/3: rig rates of one IMU's magnetometer azimuth and gravity
/// inclination by a backward difference over `window` ticks.
class AngleRate {
 public:
  static constexpr uint32_t kMaxWindow = 64;
  void init(float dt_s, uint32_t window);
  void reset();
  void push(float azimuth_deg, float inclination_deg);
  RatioRates rates() const;

 private:
  std::array<float, kMaxWindow + 1> az_{}, inc_{};
  uint32_t window_ = 20, head_ = 0, count_ = 0;
  float dt_s_ = kTickDt_s_f;
};

/// One accelerometer azimuth (acc_tangential, acc_ratio_a, acc_ratio_b):
/// splits W by a ratio source and integrates theta_z (and theta_y).
class AccAzimuth {
 public:
  struct Settings {
    float dt_s = kTickDt_s_f;
    float threshold_dps = 140.0f;
    float ratio_min_rate_dps = 1.0f;
    float min_sin = 0.05233596f;  ///< sin(3 deg)
    /// Ticks without ratio rates (shock, a reset backward difference) reuse
    /// the last direction for at most this long: the rig's direction of
    /// motion changes slowly, a zero rate while the arm moves is always wrong.
    float direction_hold_s = 0.5f;
    /// First-order low-pass of the ratio rates before the split (0: none).
    /// The magnetometer+gravity rates carry ~10 deg/s of noise on a
    /// 20 deg/s rig motion: a split by the raw direction shrinks and flips
    /// the azimuth rate (E[cos] of a noisy angle), a bias the integral keeps.
    float direction_tc_s = 0.0f;
    /// A ratio source whose own perpendicular rate disagrees with W by more
    /// than consistency_rel W + consistency_abs_dps (W above the latter) gives
    /// no direction this tick (the held one is used): both measure |w_perp|,
    /// so a disagreement is a disturbed magnetometer, not motion. <0: off.
    float consistency_rel = -1.0f;
    float consistency_abs_dps = 3.0f;
  };
  void init(const Settings& settings);
  void start(float azimuth_deg, float inclination_deg);
  /// Missed ticks: no trapezoid across the gap, and no held direction (its age is unknown).
  void mark_gap() {
    have_prev_ = false;
    direction_age_s_ = 1.0e9f;
    have_filt_ = false;
  }
  /// One tick; returns AccFlag bits. Integrates theta_z, theta_y by the trapezoid.
  uint32_t step(float perp_rate_dps, const RatioRates& ratio, float inclination_deg);
  bool started() const { return started_; }
  float azimuth_deg() const { return azimuth_deg_; }        ///< [0, 360)
  float inclination_deg() const { return inclination_deg_; }
  float azimuth_rate_dps() const { return prev_dz_; }
  float inclination_rate_dps() const { return prev_dy_; }

 private:
  /// The split of W into azimuth and inclination rates: dz = gz W, dy = gy W.
  struct Split {
    float gz = 0.0f, gy = 0.0f;
    bool have_dir = false;
    bool no_az_rate = false;  ///< pure inclination motion: the azimuth holds
  };
  // ratio_split and integrate are steps of step(), inline: called once, in
  // dual_acc.cpp (where they are defined), they fold back into it.
  /// The split from the ratio source's rates (low-passed with direction_tc_s),
  /// held or refused where they disagree with W.
  inline Split ratio_split(const RatioRates& ratio, float w, float sin_inclination, float max_gain, uint32_t& flags);
  /// Trapezoidal integration of this tick's rates (deg/s).
  inline void integrate(float dz_dps, float dy_dps);
  Settings s_;
  float azimuth_deg_ = 0.0f, inclination_deg_ = 0.0f;
  float prev_dz_ = 0.0f, prev_dy_ = 0.0f;
  float last_gz_ = 0.0f, last_gy_ = 0.0f;  // last split gains rz/perp_r, ry/perp_r
  float direction_age_s_ = 1.0e9f;         // since the last ratio direction
  float filt_rz_ = 0.0f, filt_ry_ = 0.0f;   // low-passed ratio rates (direction_tc_s)
  bool have_filt_ = false;
  bool have_prev_ = false, started_ = false;
};

}  // namespace fusion
