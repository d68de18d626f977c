#pragma once
// Ahrs: one IMU's full attitude (sensor -> NED quaternion) from its gyro,
// accelerometer and magnetometer, at any attitude and rate; ToolFusion: the
// tool's attitude from both units' (inverse-variance). Settings -> init ->
// update -> output(), with flags. The attitude is the product
//   q = Rz(heading) * q_tilt * q_gyro
// of a strapdown integration of the bias-corrected rates (q_gyro), a tilt
// correction that aligns the low-passed specific force, expressed in the
// strapdown frame, with Up (q_tilt), and a heading offset about Down pulled
// towards the magnetometer while its field is the Earth's (norm and dip).
// Low-passing in the strapdown frame (not in sensor axes) keeps rotation,
// centripetal terms and hand-held translation out of the tilt: they average
// out over acc_tau_s there, gravity does not. Gyro bias: at rest from the
// low-passed rate, in motion from the tilt and heading corrections (they
// are the bias seen through the attitude). A hit (content above 30 Hz
// beyond 1 g) holds the tilt's input. Derivations and choices:
// fusion/README.md "Full attitude". Probe path: no heap, floats, every
// output finite for every input.
#include <array>
#include <cstdint>

#include "fusion/gyro_attitude.hpp"
#include "fusion/tool_attitude.hpp"
#include "fusion/angles.hpp"
#include "mathf/vec3f.hpp"

namespace fusion {

using mathf::Vec3f;

// AhrsOutput::flags bits.
inline constexpr uint32_t kAhrsNotStarted = 1u << 0;      ///< no usable sample yet (no tilt)
inline constexpr uint32_t kAhrsNoHeading = 1u << 1;       ///< no magnetometer heading yet
inline constexpr uint32_t kAhrsMagRejected = 1u << 2;     ///< info: field not the Earth's this tick (norm/dip)
inline constexpr uint32_t kAhrsRest = 1u << 3;            ///< info: at rest (bias taken from the rate)
inline constexpr uint32_t kAhrsGyroSaturated = 1u << 4;   ///< info: a gyro axis at its range this tick
inline constexpr uint32_t kAhrsAccelSaturated = 1u << 5;  ///< info: an accelerometer axis at its range
inline constexpr uint32_t kAhrsBadInput = 1u << 6;        ///< non-finite input: tick skipped
inline constexpr uint32_t kAhrsNewField = 1u << 7;        ///< info: a new steady field was taken as the reference
inline constexpr uint32_t kAhrsHit = 1u << 8;             ///< info: a hit this tick or within hit_hold_s
inline constexpr uint32_t kAhrsRateShared = 1u << 9;      ///< info: this tick's rate is the other unit's (AhrsInput::rate_shared)
/// A clipped gyro while a hit or a clipped accelerometer leaves no gravity
/// for the TRIAD: the attitude coasts on the clipped rates, its toolface
/// (and, with a clipped y or z axis, its inclination and azimuth) not valid.
inline constexpr uint32_t kAhrsCoasting = 1u << 10;
/// Back from a gap longer than Settings::gap_bridge_ticks (the unit out,
/// its samples lost): nothing turned the attitude while the tool may have,
/// so no angle is valid until a sample fit for the TRIAD (specific force
/// within kTriadGravityTolG of 1 g, no hit, a field) restarts it.
inline constexpr uint32_t kAhrsLost = 1u << 11;

struct AhrsInput {
  Vec3f gyro_dps;
  Vec3f accel_g;      ///< specific force, +1 g up at rest
  Vec3f mag_mgauss;
  bool valid = false;
  bool mag_valid = true;  ///< false: no magnetometer this tick (6-axis update)
  bool rate_shared = false;  ///< gyro_dps is the other unit's (its own is hit or clipped): flagged kAhrsRateShared
};

struct AhrsOutput {
  Quatf q;               ///< sensor -> NED (magnetic north unless declination is set)
  ToolAngles angles;     ///< inclination, azimuth (+declination), toolface
  Vec3f bias_dps;        ///< estimated gyro bias
  float scale_error_x = 0.0f;  ///< estimated x_s gyro scale error (rate_x = (1 - this) (sample_x - bias_x))
  float bias_sigma_dps = 0.0f;
  float field_ref_mgauss = 0.0f, dip_ref_deg = 0.0f;  ///< the accepted Earth field
  float field_mgauss = 0.0f, dip_deg = 0.0f;          ///< the last field's norm and dip
  float heading_innovation_rms_deg = 0.0f;  ///< field heading minus the filter's, RMS over ~mag_tau_s
  uint32_t flags = kAhrsNotStarted | kAhrsNoHeading;
  uint32_t mag_rejected_ticks = 0;  ///< count of ticks whose field was refused
  uint32_t saturated_ticks = 0;     ///< ticks with a saturated gyro or accelerometer axis
  uint32_t hits = 0;                ///< hits seen (one per hit_hold_s window)
  float hit_g = 0.0f;               ///< this tick's specific force above hit_hp_hz, |.| in g
};

class Ahrs {
 public:
  struct Settings {
    float dt_s = kTickDt_s_f;
    /// Sample timing, in ticks before the sample's tick. A rate sample is
    /// the mean over the tick that ends at it (0.5); the accelerometer and
    /// magnetometer samples are the tick's instant (0). What real recordings
    /// (BROAD) and probe-sim give; an ADIS16448 averaging four 819.2 Hz
    /// samples is 0.375 on every channel.
    float gyro_lag_ticks = 0.5f;
    float sample_lag_ticks = 0.0f;
    float declination_deg = 0.0f;
    float latitude_deg = 51.08f;      ///< Earth-rate compensation (0 with earth_rate false)
    bool earth_rate = true;
    float acc_tau_s = 3.0f;           ///< low-pass of the strapdown-frame specific force
    /// Heading from the magnetometer: a Kalman gain on a field whose error
    /// is mag_heading_sigma_deg, correlated over mag_corr_s, held between
    /// the time constants mag_tau_min_s and mag_tau_s.
    float mag_tau_s = 9.0f;
    float mag_tau_min_s = 2.0f;
    float mag_corr_s = 10.0f;
    // Magnetic disturbance: a field whose norm differs from the reference by
    // more than mag_norm_frac or whose dip by more than mag_dip_deg is refused;
    // it must agree for mag_min_ok_s before it steers the heading again.
    float mag_norm_frac = 0.1f;
    float mag_dip_deg = 10.0f;
    float mag_min_ok_s = 0.5f;
    // A refused field that stays steady in the Earth frame for mag_new_s
    // while the tool turns (mean |rate| >= mag_new_min_rate_dps) becomes the
    // new reference (a magnetised drill string, another site); refused for
    // longer than mag_max_reject_s, the current field is taken regardless.
    float mag_new_s = 20.0f;
    float mag_new_min_rate_dps = 20.0f;
    float mag_max_reject_s = 60.0f;
    // Rest: rate and specific force within rest_gyro_dps / rest_accel_g of
    // their rest_tau_s low-passes for rest_min_s, and the low-passed rate
    // within rest_rate_dps (or 3 sigma of the bias) of the bias: a slow
    // smooth turn passes the first two tests near its turning points.
    float rest_gyro_dps = 2.0f;
    float rest_rate_dps = 0.5f;
    float rest_accel_g = 0.05f;
    float rest_min_s = 1.5f;
    float rest_tau_s = 0.5f;
    // Bias Kalman filter (per axis): initial sigma, random walk, and the
    // measurement noise of a rest and of a correction in motion.
    float bias_sigma_init_dps = 0.5f;
    float bias_walk_dps_per_s = 0.001f;
    float bias_sigma_rest_dps = 0.03f;
    float bias_sigma_motion_dps = 0.1f;
    float bias_sigma_mag_dps = 0.2f;  ///< the heading correction's measurement of the vertical bias
    float bias_max_dps = 5.0f;        ///< clip
    // Scale error of the x_s gyro: while the tool has spun one way about
    // x_s faster than scale_min_rate_dps for scale_spin_s (a drill string,
    // not a hand's swing), the corrections' x rate error is the scale's: at
    // 900 deg/s, 1e-4 turns the roll 0.09 deg/s wrong, and the tilt
    // correction turns cos(inclination) of that into azimuth drift. Within
    // +-scale_max, starting at 0 with scale_sigma_init.
    float scale_min_rate_dps = 100.0f;
    float scale_spin_s = 2.0f;
    float scale_sigma_init = 0.002f;
    float scale_max = 0.01f;
    // Saturation (ADIS16448: 1000 deg/s, 18 g): an axis within 2 % of its range.
    float gyro_range_dps = 1000.0f;
    float accel_range_g = 18.0f;
    /// After the gyro clips, the attitude stays the accelerometer's and
    /// magnetometer's (TRIAD) this long before the strapdown takes over.
    float saturation_hold_s = 0.25f;
    /// A gap in the unit's samples (invalid inputs) up to this many ticks
    /// is bridged with the next sample's rate, one step for each tick
    /// missed; a longer one leaves the attitude unknown (kAhrsLost). 16
    /// ticks (78 ms), as the rig's gyro sources (orientation.hpp
    /// gyro_bridge_gap_ticks).
    uint32_t gap_bridge_ticks = 16;
    /// Hit (a bit, a hammer, a tap): the specific force's content above
    /// hit_hp_hz (second-order Butterworth high-pass) beyond hit_g. Rotation,
    /// centripetal terms, hand-held translation and drill-string vibration
    /// stay below it: BROAD's hand-held trials reach 0.7 g there, probe-sim's
    /// lateral vibration 0.6 g, its bit hits 5 g and the BROAD taps 11 g.
    /// While it is above, and hit_hold_s after (its ringing tail), the tilt
    /// low-pass pauses and the tilt correction teaches the bias nothing.
    /// 0.05 s: longer holds let the tilt miss what the BROAD taps really
    /// turned the IMU (broad24 toolface 0.44 -> 0.47 deg at 0.2 s).
    float hit_hp_hz = 30.0f;
    float hit_g = 1.0f;
    float hit_hold_s = 0.05f;
    // Uncertainty model: gyro angle random walk and the heading noise of one
    // magnetometer sample.
    float arw_deg_per_sqrt_s = 0.01f;
    float mag_heading_sigma_deg = 1.0f;
    float vertical_limit_deg = 5.0f;  ///< azimuth and gravity toolface undefined this close to vertical
    /// This IMU's position from the tool axis, sensor axes, m
    /// (fusion::axis_offset_m; within +-0.5 m per axis): the specific force
    /// there is the axis's plus alpha x r + w x (w x r), which update()
    /// takes off before any use (tilt, hit, rest, the TRIAD's gravity test).
    Vec3f lever_arm_m;
  };

  enum class Status : uint8_t { kOk, kSettingsAdjusted };
  /// Resets everything; invalid settings are replaced by defaults (kSettingsAdjusted).
  Status init(const Settings& s);
  void set_declination(float declination_deg);
  /// A new Settings::lever_arm_m (the geometry changed at run time); false,
  /// and nothing changes, where it is not finite or beyond +-0.5 m.
  bool set_lever_arm(const Vec3f& r_m);
  void update(const AhrsInput& in);
  const AhrsOutput& output() const { return out_; }
  const Settings& settings() const { return s_; }
  /// How hard the last tick rang the unit (its specific force above
  /// hit_hp_hz, |.| in g), or the current hit window's peak if larger: what
  /// the loop compares across units before their next updates.
  float hit_level_g() const;

 private:
  struct Highpass2 {  // second-order Butterworth high-pass, per axis; starts on its first sample
    float b0 = 0.0f, b1 = 0.0f, b2 = 0.0f, a1 = 0.0f, a2 = 0.0f;
    Vec3f x1, x2, y1, y2;
    bool started = false;
    void init(float fc_hz, float dt_s);
    Vec3f step(const Vec3f& x);
  };
  struct Lowpass2 {  // second-order Butterworth, per axis; starts on the mean of its first samples
    float a1 = 0.0f, a2 = 0.0f, a3 = 0.0f;
    Vec3f ic1, ic2, sum, y;  // y: the last output
    uint32_t n = 0, warm = 1;
    void init(float tau_s, float dt_s);
    Vec3f step(const Vec3f& x);
  };
  /// The lever arm's acceleration (g) at this tick's rate (bias-corrected).
  Vec3f lever_accel_g(const Vec3f& w_dps);
  void predict(const Vec3f& w_dps);
  bool restart_from_triad(const Vec3f& accel_g, const Vec3f& mag_mgauss);
  /// A coasting tick's validity: no toolface; with y or z clipped, nothing.
  void coast_validity(bool yz_clipped);
  void skip_input();
  /// Bridges a short gap in the inputs; true while the attitude is lost after a longer one.
  bool back_from_gap(const Vec3f& w_dps);
  void relocate(const Vec3f& accel_g, const Vec3f* mag_mgauss, bool accel_sat);
  void correct_tilt(const Vec3f& accel_g);
  void correct_heading(const Vec3f& mag_mgauss, const Vec3f& w_dps);
  void detect_rest(const Vec3f& gyro_dps, const Vec3f& accel_g, const Vec3f* mag_mgauss);
  void detect_hit(const Vec3f& accel_g);
  void bias_measure(const Vec3f& z_dps, float sigma_dps);
  void publish();

  Settings s_;
  AhrsOutput out_;
  Quatf q_gyro_, q_tilt_;
  Quatf q_sample_;  // q_gyro_ at the samples' own time (sample lag)
  float heading_rad_ = 0.0f;  // rotation about Down applied last
  bool started_ = false, have_heading_ = false;
  Lowpass2 acc_lp_;
  Highpass2 hit_hp_;
  uint32_t hit_hold_ = 0;   // ticks left in the hit window
  float hit_peak_g_ = 0.0f;  // the current hit window's largest content
  uint32_t tilt_hold_ = 0;  // ticks the tilt's (delayed) input stays held
  static constexpr uint32_t kTiltDelay = 2;
  Vec3f f_hist_[kTiltDelay];  // the last kTiltDelay tilt inputs (strapdown frame)
  uint32_t hist_i_ = 0, hist_n_ = 0;
  Vec3f bias_;
  float bias_var_ = 0.0f;
  float scale_x_ = 0.0f, scale_var_ = 0.0f;  // x_s gyro scale error and its variance
  float rate_x_dps_ = 0.0f;     // this tick's bias-corrected x rate (the scale's regressor)
  float spin_x_lp_dps_ = 0.0f;  // its scale_spin_s low-pass (sustained rotation)
  float var_tilt_ = 0.0f, var_heading_ = 0.0f;  // rad^2
  Vec3f tilt_corr_rad_;       // this tick's tilt correction, NED
  // Rest detector.
  Vec3f rest_w_lp_, rest_f_lp_, rest_m_lp_;
  Vec3f rest_f0_, rest_m0_;  // the low-passes when the current steady stretch began
  bool rest_lp_started_ = false;
  uint32_t rest_ticks_ = 0, steady_ticks_ = 0, off_bias_ticks_ = 0;
  // Magnetic reference and candidate.
  float ref_norm_ = 0.0f, ref_dip_ = 0.0f;
  bool have_ref_ = false;
  uint32_t mag_ok_ticks_ = 0, reject_ticks_ = 0;
  uint32_t mag_n_ = 0;  // heading corrections taken (the running-mean start)
  float innov_var_deg2_ = 0.0f;
  uint32_t sat_hold_ = 0;  // ticks left on the TRIAD attitude after a clipped gyro
  uint32_t triad_ok_ticks_ = 0;  // ticks in a row with gravity fit for the TRIAD
  uint32_t gap_ticks_ = 0;       // invalid inputs since the last valid one, once started
  bool lost_ = false;            // kAhrsLost: waiting for a TRIAD after a long gap
  // The last two ticks' rates (bias-corrected, dps), specific force and field:
  // a clipped-gyro TRIAD takes the sample of two ticks ago, so a hit's onset
  // is seen by the gravity test before its sample is used.
  struct Past {
    Vec3f w_dps, accel_g, mag_mgauss;
    bool mag_valid = false;
  };
  Past past_[2];  // [0]: one tick ago, [1]: two
  uint32_t past_n_ = 0;
  Vec3f lever_w_;  // the previous tick's rate, rad/s, for the lever arm's alpha
  bool have_lever_w_ = false;
  Vec3f prev_w_;  // the previous tick's rate, rad/s (trapezoidal integration)
  bool have_prev_w_ = false;
  float cand_norm_ = 0.0f, cand_dip_ = 0.0f, cand_s_ = 0.0f, cand_turn_deg_ = 0.0f;
  bool have_cand_ = false;
  Vec3f earth_rate_ned_dps_;
};

/// Both magnetometers sit on one body with aligned axes, so undisturbed
/// they read the same field. Where the two low-passed readings part by more
/// than disagree_mgauss, the unit whose field is further from its accepted
/// Earth field (norm in shares of mag_norm_frac, dip in shares of
/// mag_dip_deg) is the disturbed one: a magnet near one unit, or a
/// magnetised collar's axial field on one magnetometer, which the single
/// unit's norm and dip test cannot see when it is small.
class MagConsistency {
 public:
  struct Settings {
    float dt_s = kTickDt_s_f;
    float tau_s = 0.25f;             ///< low-pass of the difference (noise 2.4 mgauss per axis: 0.6 after it)
    float disagree_mgauss = 15.0f;
    float mag_norm_frac = 0.1f, mag_dip_deg = 10.0f;
  };
  void init(const Settings& s);
  /// Returns the unit to be given no magnetometer this tick (0 or 1), or -1.
  /// `prev_*`: the units' filters after the previous tick.
  int update(const Vec3f& mag_a, const Vec3f& mag_b, const AhrsOutput& prev_a, const AhrsOutput& prev_b);
  float difference_mgauss() const { return norm(diff_); }
  uint32_t disagreeing_ticks() const { return disagreeing_; }
  void reset() { have_ = false; }

 private:
  Settings s_;
  Vec3f diff_;
  bool have_ = false;
  uint32_t disagreeing_ = 0;
};

/// The tool's attitude from both units' (their sensor axes aligned on one
/// body): the inverse-variance mean of the two quaternions, tilt and heading
/// weighted apart; one unit's when the other has none.
struct ToolFusionOutput {
  Quatf q;
  ToolAngles angles;
  float weight_a = 0.0f;  ///< heading weight of unit A (B has 1 - this)
};
ToolFusionOutput fuse_units(const AhrsOutput* a, const AhrsOutput* b, float declination_deg,
                            float vertical_limit_deg);

/// The angles of a sensor -> NED attitude (tool convention, tool_attitude.hpp).
ToolAngles tool_angles(const Quatf& q, float declination_deg, float vertical_limit_deg);

}  // namespace fusion
