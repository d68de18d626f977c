#pragma once
// OrientationCore: every azimuth and inclination source of thesis §2.2.4,
// §3.3 and §4.1.1 for the two IMUs, plus the baseline KF (§4.1.3), per
// 204.8 Hz tick. The Fusion shape (STYLE §9): Settings -> init -> update ->
// output(), with flags saying why a source is not valid.
//
// The seven azimuth sources the SLF will weigh (§4.1.2, Fig 4.1.3):
//   mag_a, mag_b          tilt-compensated magnetometer rig azimuth (attitude.hpp)
//   gyro_a, gyro_b        quaternion gyro integration (gyro_attitude.hpp, eq 2.3)
//   acc_tangential        dual-acc rate split by integrated tangential accelerations
//   acc_ratio_a           ... split by IMU A's magnetometer+gravity angle rates
//   acc_ratio_b           ... split by IMU B's (dual_acc.hpp, eq 4.1.2-4.1.7)
// All azimuths are the RIG azimuth theta_z (heading of y_s, DESIGN.md §4,
// defined with the arm vertical) plus declination_deg; the tool-axis azimuth
// is given per unit too (undefined at vertical). Inclinations acc_a, acc_b
// are the rig theta_y (0 = x_s up) with the MWD value (0 = x_s down) beside.
//
// More: fusion/README.md "Header notes", orientation.hpp.
#include <array>
#include <cstddef>
#include <cstdint>

#include "fusion/acc_correction.hpp"
#include "fusion/attitude.hpp"
#include "fusion/baseline_kf.hpp"
#include "fusion/dual_acc.hpp"
#include "fusion/geometry.hpp"
#include "fusion/gyro_attitude.hpp"

namespace fusion {

/// One IMU's calibrated sample, sensor axes (DESIGN.md §4 units).
struct ImuInput {
  float gyro_dps[3] = {0.0f, 0.0f, 0.0f};
  float accel_g[3] = {0.0f, 0.0f, 0.0f};    ///< specific force, +1 g up at rest
  float mag_mgauss[3] = {0.0f, 0.0f, 0.0f};  ///< calibrated (hard/soft iron removed)
  float temp_c = 0.0f;
  /// A one-off turn (body axes of this tick, deg) that the gyro-carried
  /// states (the gyro attitude, the carried gravity and field) add before
  /// this tick's rate: the shock gate's bridge correction (kShockGateCorrected).
  float turn_deg[3] = {0.0f, 0.0f, 0.0f};
  bool valid = false;  ///< false: the unit gave nothing this tick (or never)
};

enum class AzimuthSource : uint8_t { mag_a, mag_b, gyro_a, gyro_b, acc_tangential, acc_ratio_a, acc_ratio_b };
inline constexpr std::size_t kAzimuthSourceCount = 7;
/// "mag_a", ..., "acc_ratio_b" (the probe-eval JSON keys, DESIGN.md §6); "?" out of range.
const char* name(AzimuthSource s);

enum class InclinationSource : uint8_t { acc_a, acc_b };
inline constexpr std::size_t kInclinationSourceCount = 2;
const char* name(InclinationSource s);

inline constexpr std::size_t kUnitA = 0, kUnitB = 1, kUnitCount = 2;

/// Why a source is not valid (bit field). Bits in kSrcInformational do not
/// invalidate; any other bit does.
// SourceFlag bits (uint32_t constants, so they mix with plain masks without casts).
inline constexpr uint32_t kSrcUnitMissing = 1u << 0;        ///< ImuInput.valid false for a unit the source needs
inline constexpr uint32_t kSrcBadInput = 1u << 1;           ///< non-finite or out-of-limit values (unit treated as missing)
inline constexpr uint32_t kSrcNeedsBothUnits = 1u << 2;     ///< a dual-IMU source with one unit absent
inline constexpr uint32_t kSrcInitialising = 1u << 3;       ///< init window (rest) or KF learning not complete
inline constexpr uint32_t kSrcNoGravity = 1u << 4;          ///< |f| too small: no down direction
inline constexpr uint32_t kSrcNoField = 1u << 5;            ///< zero field, or no horizontal component
inline constexpr uint32_t kSrcAxisVertical = 1u << 6;       ///< the axis whose heading is wanted is near vertical
inline constexpr uint32_t kSrcHeld = 1u << 7;               ///< value held from the last valid tick
inline constexpr uint32_t kSrcBelowRateThreshold = 1u << 8; ///< dual-acc: W below acc_rate_threshold_dps (weak signal)
inline constexpr uint32_t kSrcNoRatioDirection = 1u << 9;   ///< dual-acc: the ratio source gives no direction this tick
inline constexpr uint32_t kSrcNotStarted = 1u << 10;        ///< gyro: the rest window gave no attitude; retrying
inline constexpr uint32_t kSrcNearVertical = 1u << 11;      ///< info: dual-acc azimuth rate ill-conditioned (theta_y small)
inline constexpr uint32_t kSrcGap = 1u << 12;               ///< info, sticky: an integrated source missed ticks
inline constexpr uint32_t kSrcDynamic = 1u << 13;           ///< info: tilt from the gyro-propagated gravity (accelerometer disturbed)
inline constexpr uint32_t kSrcKfFloored = 1u << 14;         ///< info: a KF Q or R variance was floored
inline constexpr uint32_t kSrcAccelDisturbed = 1u << 15;    ///< | |f| - 1 g | > accel_gate_g and no gyro-held gravity
inline constexpr uint32_t kSrcAzimuthUnobservable = 1u << 16; ///< dual-acc: azimuth rate not observable from the accelerations (arm near vertical): held
inline constexpr uint32_t kSrcNoAzimuthRate = 1u << 17;     ///< info: dual-acc: pure inclination motion, azimuth held (right value)
/// dual-acc on a rolling tool (no_roll_constraint false): the split of W into
/// azimuth and inclination rates needs the rig's no-roll sensor frame, and
/// with both units on the tool axis a roll gives them no difference at all.
inline constexpr uint32_t kSrcRigOnly = 1u << 18;
inline constexpr uint32_t kSrcInformational =
    kSrcNearVertical | kSrcGap | kSrcDynamic | kSrcKfFloored | kSrcNoAzimuthRate;
inline constexpr bool flags_valid(uint32_t flags) { return (flags & ~kSrcInformational) == 0; }

struct AzimuthOutput {
  float azimuth_deg = 0.0f;  ///< [0, 360), true if declination is set
  bool valid = false;
  uint32_t flags = kSrcInitialising;
};

struct InclinationOutput {
  float inclination_deg = 0.0f;      ///< rig theta_y, [0, 180], 0 = x_s up
  float mwd_inclination_deg = 180.0f;///< 180 - theta_y, 0 = x_s (tool axis) down
  bool valid = false;
  uint32_t flags = kSrcUnitMissing;
};

struct KfOutput {
  float azimuth_deg = 0.0f;      ///< rig theta_z, [0, 360)
  float inclination_deg = 0.0f;  ///< rig theta_y, [0, 180]
  bool valid = false;
  uint32_t flags = kSrcInitialising;
  float var_azimuth_deg2 = 0.0f, var_inclination_deg2 = 0.0f;  ///< P diagonal
  float q_azimuth_deg2 = 0.0f, q_inclination_deg2 = 0.0f;      ///< constant Q (per tick)
  float r_azimuth_deg2 = 0.0f, r_inclination_deg2 = 0.0f;      ///< constant R
};

/// The dual-accelerometer rate of this tick (dual_acc.hpp).
struct DualAccOutput {
  float perp_rate_dps = 0.0f;        ///< W = sqrt(w_y^2 + w_z^2) from |f_Bx - f_Ax|/D
  float centripetal_radps2 = 0.0f;   ///< signed -(f_Bx - f_Ax) g/D
  float tangential_y_radps2 = 0.0f;  ///< (f_By - f_Ay) g/D
  float tangential_z_radps2 = 0.0f;  ///< (f_Bz - f_Az) g/D
  float centre_inclination_deg = 0.0f;
  bool valid = false;                ///< both units present; W above the threshold (or corrected)
  uint32_t flags = kSrcNeedsBothUnits;
  /// The values above come from the acceleration correction (acc_correction.hpp:
  /// trusted this tick, or below the threshold where the raw value is noise).
  bool corrected = false;
};

/// Per-unit extras (telemetry, borehole conventions, diagnostics).
struct UnitOutput {
  bool present = false;                 ///< usable input this tick
  float tool_azimuth_deg = 0.0f;        ///< magnetometer azimuth of x_s (+declination)
  bool tool_azimuth_valid = false;      ///< false near vertical (held) or without field
  uint32_t tool_azimuth_flags = kSrcUnitMissing;
  float gravity_toolface_deg = 0.0f;    ///< from the high side to z_s, clockwise looking along +x_s
  bool gravity_toolface_valid = false;
  float magnetic_toolface_deg = 0.0f;   ///< from the field's cross-axial projection to z_s
  bool magnetic_toolface_valid = false;
  float gyro_inclination_deg = 0.0f;    ///< gyro theta_y
  float gyro_tool_azimuth_deg = 0.0f;
  float field_mgauss = 0.0f, gravity_g = 0.0f, dip_deg = 0.0f;
  float gyro_bias_dps[3] = {0.0f, 0.0f, 0.0f};  ///< turn-on bias, then the latest rest's (RestBias)
  uint32_t gyro_rest_updates = 0;       ///< in-run bias updates taken (Settings::gyro_rest_bias)
  uint32_t gyro_rest_refused = 0;       ///< rests whose bias moved by more than rest_bias_max_change_dps
  uint32_t gyro_rest_headings = 0;      ///< rests that turned the heading to the magnetometers' (rest_heading_mag_agree_deg)
  /// The gyro source waits to re-anchor and the field, turned by the gyro,
  /// has not yet stood still (Settings::reanchor_still_s): a magnet coming
  /// or going. Not judged (false) while the gyro source runs.
  bool field_moving = false;
};

struct OrientationOutput {
  uint32_t tick = 0;  ///< updates so far
  std::array<AzimuthOutput, kAzimuthSourceCount> azimuth{};
  std::array<InclinationOutput, kInclinationSourceCount> inclination{};
  KfOutput kf_a, kf_b;
  DualAccOutput dual_acc;
  AccCorrectionOutput acc_correction;  ///< the dynamic-acceleration correction (acc_correction.hpp)
  std::array<UnitOutput, kUnitCount> unit{};

  const AzimuthOutput& operator[](AzimuthSource s) const { return azimuth[static_cast<std::size_t>(s)]; }
  const InclinationOutput& operator[](InclinationSource s) const {
    return inclination[static_cast<std::size_t>(s)];
  }
};

class OrientationCore {
 public:
  struct Settings {
    /// IMU A at rho_A, IMU B at rho_B from the centre of rotation (§4.1.3,
    /// geometry.hpp): the dual-accelerometer rates and f_c, and the
    /// acceleration correction. The loop hands the same to the DAD-KF.
    Geometry geometry{};
    float declination_deg = 0.0f;      ///< true = magnetic + declination, every azimuth
    float dt_s = kTickDt_s_f;        ///< 4.8828125 ms (DESIGN.md §4)
    float latitude_deg = 51.08f;       ///< for Earth-rate compensation (Calgary)
    bool earth_rate_compensation = true;
    bool gyro_bias_from_rest = true;   ///< gyro sources: subtract the rest-window mean rate
    /// And re-estimate it at every later rest (RestBias, gyro_attitude.hpp):
    /// a shock's bias shift otherwise drifts the gyro sources for the rest
    /// of the run. Off: the turn-on bias only (the thesis's gyro source).
    bool gyro_rest_bias = true;
    RestBias::Settings rest_bias{};      ///< dt_s is taken from dt_s above
    /// A rest whose bias differs from the current one by more than this on
    /// any axis is refused (counted): a shock shifts it by ~0.1 deg/s, a slow
    /// turn taken for a rest could be anything.
    float rest_bias_max_change_dps = 0.5f;
    /// | |f| - 1 g | above this on either unit is a hit on the body: both
    /// gyros mark it, and the first rest after it also undoes what the
    /// shifted bias put into their attitudes since (update_bias). Hammer hits
    /// reach 27-46 g at IMU A; walking the rig by hand stays below 0.5 g.
    float rest_bias_shock_g = 2.0f;
    bool rest_bias_undo = true;
    /// At such a rest (gyro_rest_bias) each gyro source's heading is also held
    /// to its own magnetometer azimuth, where both units' magnetometer
    /// azimuths are valid and agree within this (deg; 0: never). Levelling
    /// gives the tilt back, but a hit's false turn about the vertical stays in
    /// the integral's heading for good: case1's hits drift gyro_a by 0.33 deg
    /// a pass, 10 deg in 30 minutes, and where a magnet then takes the
    /// magnetometers' weight the SLF follows the drifted gyros. A magnet near
    /// one unit moves its azimuth by tens of degrees (case1: 42), the two
    /// undisturbed azimuths part by a few tenths: two that agree confirm each
    /// other.
    float rest_heading_mag_agree_deg = 2.0f;
    /// ... held to within this of it (deg): a gyro heading closer to the
    /// magnetometer's is kept (the magnetometer azimuth is itself good to
    /// about a degree: case1's mag_a, 1.6 deg worst), one further is turned
    /// back to this distance (GyroIntegrator::turn_heading).
    float rest_heading_band_deg = 1.0f;
    /// A gap of at most this many ticks in a unit's samples (a CRC error, a
    /// missed read) is bridged: the gyro integral takes the first sample's
    /// rate for each tick it missed, instead of re-anchoring on that one
    /// sample's specific force and field (GyroIntegrator::reanchor), which in
    /// motion is tilted by the rig's own acceleration (case1 at 18 deg/s: 3
    /// deg of tilt, 10 deg of azimuth at Calgary's dip). 16 ticks is 78 ms: a
    /// rate held that long errs by its change over it; longer gaps re-anchor.
    uint32_t gyro_bridge_gap_ticks = 16;
    /// A re-anchor takes its heading from the sample's field only where that
    /// field is the Earth's: its norm within reanchor_field_frac and its dip
    /// within reanchor_dip_deg of the unit's own at the start rest. A magnet
    /// near the unit when it comes back would otherwise turn the gyro source
    /// by what it turns the field (30 deg with case1's magnet on IMU B) for
    /// as long as the source runs; the source waits for a sample that fits.
    float reanchor_field_frac = 0.03f;
    float reanchor_dip_deg = 3.0f;
    /// ... and, where the other unit's magnetometer azimuth is valid and its
    /// own field passes the same norm and dip tests, where the two
    /// magnetometer azimuths agree within this (deg; 0: no such test). A
    /// magnet's field across the horizontal component turns the heading more
    /// than it moves the norm and the dip: at a 73 deg dip, 120 mgauss turns it
    /// ~37 deg and moves the norm 2 % and the dip 3.8 deg, and case1's magnet
    /// on IMU B passed both tests with B's azimuth 39 deg from A's. The cost:
    /// a unit beside a partner whose field is off without failing the tests
    /// waits until the two agree (or the partner drops out).
    float reanchor_mag_agree_deg = 3.0f;
    /// ... and where the field, turned by the gyro, has stayed within
    /// reanchor_still_mgauss of itself for reanchor_still_s (0 s: no such
    /// test). A magnet that comes or goes moves the field in the sensor frame
    /// where no rotation does; alone, a unit cannot otherwise tell it from
    /// the Earth's: case1's magnet on B, ramping away with A out, left B's
    /// field 1 % and 2.7 deg of dip off its reference with its heading 40 deg
    /// off, and the gyro source carried that for good. 4 mgauss is ~1.4 deg of
    /// heading across Calgary's 164 mgauss horizontal field.
    float reanchor_still_s = 0.25f;
    float reanchor_still_mgauss = 4.0f;
    uint32_t init_samples = 1000;      ///< rest window for the initial attitude (ticks, ~4.9 s)
    uint32_t kf_init_samples = 1000;   ///< rest window for the KF's Q and R (§4.1.3)
    float kf_min_q_deg2 = 1.0e-10f;    ///< KF variance floors (noiseless data)
    float kf_min_r_deg2 = 1.0e-4f;
    // Dual accelerometers (dual_acc.hpp).
    float acc_rate_threshold_dps = 140.0f;   ///< W below: weak signal, not valid (Kionix, §3.3)
    float acc_ratio_min_rate_dps = 1.0f;     ///< ratio source slower than this: no direction
    float acc_min_inclination_deg = 3.0f;    ///< sin(theta_y) floor for the azimuth rate
    uint32_t ratio_window_samples = 20;      ///< backward difference of the mag/gravity angles
    /// With acc_correction_dual_acc: low-pass time constant of the mag/gravity
    /// ratio rates before the split (AccAzimuth::Settings::direction_tc_s).
    float acc_ratio_direction_tc_s = 0.25f;
    /// Dynamic-acceleration correction (thesis §3.3.2, acc_correction.hpp).
    /// On: while the correction is trusted, (1) the dual-acc sources take W
    /// and the tangential terms from the corrected accelerations and are
    /// valid below acc_rate_threshold_dps (at rest, W ~ 0, a missing ratio
    /// direction does not invalidate: the rate is zero either way); below
    /// the threshold and untrusted they integrate the corrected (gyro-based)
    /// values, not the noise-dominated raw ones, and stay invalid; (2) each
    /// unit's gravity gate and pull use f - a_dyn instead of f. Off: raw
    /// accelerations everywhere (an ablation setting).
    bool acc_correction = true;
    /// Part (1) above, separately: OFF by default. With the split fixed
    /// (dual_acc.hpp) acc_ratio_a is 3 deg RMS on case1, 1 deg on verify1
    /// (seeds 9001-9005), but acc_ratio_b (magnet-disturbed direction) is
    /// 18/6 deg and acc_tangential 31/4 deg, and the SLF tables are trained
    /// on the sources with it off: with it on the case1 SLF is 2.12 deg
    /// RMS instead of 1.15. Turn it on only with tables trained on it.
    /// On, it also takes the split's inclination and the ratio sources'
    /// angles from the units' carried gravity instead of f_c.
    bool acc_correction_dual_acc = false;
    /// Its geometry and dt are taken from the fields above.
    AccCorrection::Settings acc_correction_settings{};
    // Attitude conditioning (attitude.hpp).
    AttitudeLimits limits;
    // Gravity for the tilt compensation. Each unit carries a gravity direction
    // propagated by its gyro every tick and pulled towards the accelerometer
    // (time constant gravity_tc_s) while that is trusted. The accelerometer is
    // not trusted while | |f| - 1 g | > accel_gate_g (shock, saturation at
    // 18 g, fast rotation) and for accel_settle_s after; then the inclinations
    // report the carried gravity (kSrcDynamic, still valid) for at most
    // gravity_hold_max_s, and hold after that (kSrcAccelDisturbed).
    float accel_gate_g = 0.05f;
    float gravity_hold_max_s = 2.0f;
    /// After a gate trip the accelerometer must pass the gate this long
    /// before it is trusted again: a disturbance perpendicular to gravity
    /// changes |f| only to second order (0.3 g sideways is |f| = 1.044 g, a
    /// 17 deg tilt), so single samples of a ringing shock slip through.
    float accel_settle_s = 0.5f;
    /// Time constant of the pull of the carried gravity towards the
    /// accelerometer; the magnetometer azimuths use the carried gravity for
    /// their tilt compensation (0: the raw accelerometer of the tick).
    float gravity_tc_s = 0.5f;
    /// The same for the magnetic field: each unit carries its field vector
    /// in sensor axes, turned by its gyro every tick (b' = b x w, as the
    /// gravity) and pulled towards the magnetometer with this time constant
    /// (0: the raw magnetometer of the tick). The ADIS16448's 2.4 mgauss of
    /// white noise per axis is 0.85 deg of azimuth per tick at B_h = 161
    /// mgauss; averaged over ~2 tau/dt ticks it is ~0.1 deg, and because the
    /// gyro turns the carried vector there is no lag while the arm turns.
    /// A real field change (a magnet) would reach the source with this lag
    /// (case1: mag_b still 4.8 deg off 0.25 s after the magnet had gone,
    /// 12 deg in the raw reading's place), so a reading more than
    /// field_jump_mgauss from the carried vector restarts the average from
    /// it (the 1/n start of carry_field):
    /// the source follows a changing field at once and smooths a steady
    /// one. 15 mgauss is 6 sigma of one axis's noise and beyond 3.6 times
    /// the rms length of the 3-axis noise vector (4.2 mgauss).
    float field_tc_s = 0.25f;
    float field_jump_mgauss = 15.0f;
    /// The arm cannot roll about x_s (lab rig, field cart: y_s is horizontal,
    /// DESIGN.md §4), so the carried gravity keeps a zero y_s component. Set
    /// false for a free tool (borehole), where roll is real.
    bool no_roll_constraint = true;
    /// Scales the baseline KF's learned Q (1 = the thesis's Fig 4.1.11 filter).
    /// The Fig 4.1.12 experiment ("the gyroscope error caused by the shocks
    /// was known and put into the Q matrix") is a larger value; a test knob.
    float kf_q_scale = 1.0f;
    // Input sanity: beyond these the unit is treated as missing (kSrcBadInput).
    float max_rate_dps = 2000.0f;     ///< ADIS16448 range 1000 deg/s
    float max_accel_g = 50.0f;        ///< range 18 g
    float max_field_mgauss = 10000.0f;///< range 1900 mgauss
  };

  enum class Status : uint8_t { kOk, kSettingsAdjusted };

  /// Resets everything. Invalid settings (non-finite, D <= 0, dt outside
  /// (0, 1] s, ...) are replaced by their defaults: kSettingsAdjusted.
  Status init(const Settings& settings);
  /// The settings the surface may change while the probe runs (set-d, the
  /// rho keys, set-reference): the geometry and the declination, taken from
  /// the next update on without a restart. Every azimuth source turns with
  /// the declination at once; the baseline KFs see it as a step in their
  /// measurement and converge to it. Out of range (!geometry_valid,
  /// |declination| > 180, non-finite): nothing changes, false.
  bool set_runtime(const Geometry& geometry, float declination_deg);
  void update(const ImuInput& a, const ImuInput& b);
  const OrientationOutput& output() const { return out_; }
  const Settings& settings() const { return s_; }

 private:
  struct UnitState {
    GyroIntegrator gyro;
    RestBias rest;
    BaselineKf kf;
    AngleRate angle_rate;
    Vec3f sum_f, sum_m, sum_w;
    uint32_t init_count = 0;
    bool gap = false;
    bool reanchor = false;  // a gap since the gyro last had a sample: re-anchor it at the next one
    uint32_t gap_run = 0;   // ticks missed in the gap reanchor stands for
    Vec3f still_field;          // while reanchor: the field at the start of its still run, turned by the gyro
    uint32_t still_ticks = 0;   // ... and the run's length (0: none)
    float init_azimuth_deg = 0.0f, init_inclination_deg = 0.0f;
    bool mag_ever_valid = false;
    float ref_field_mgauss = 0.0f, ref_dip_deg = 0.0f;  // the field at the start rest (reanchor_field_frac)
    bool have_field_ref = false;
    Vec3f down;               // gravity tracker: unit down in sensor axes
    bool have_down = false;
    uint32_t absent_run = 0;  // ticks absent since the last sample (the carried gravity did not turn)
    uint32_t down_age = 0;    // ticks propagated by the gyro since the last good accelerometer
    uint32_t accel_quiet = 0xFFFFFFFFu;  // ticks since the gravity gate last tripped
    uint32_t rest_updates = 0, rest_refused = 0;  // RestBias offers taken / refused
    uint32_t rest_headings = 0;  // rests that set the gyro heading (anchor_rest_headings)
    bool rested = false;         // a rest's bias was taken this tick: its heading is anchor_rest_headings' to set
    Vec3f field;              // carried magnetic field, sensor axes, mgauss (field_tc_s)
    bool have_field = false;
    uint32_t field_n = 0;     // readings since the carried field (re)started
  };
  /// One unit's outputs: its UnitOutput, magnetometer and gyro azimuth
  /// sources, gravity inclination and baseline KF.
  struct UnitOutputs {
    UnitOutput& unit;
    AzimuthOutput& mag;
    AzimuthOutput& gyro;
    InclinationOutput& inc;
    KfOutput& kf;
  };
  /// init()'s second step: the gyros, rest-bias estimators, KFs and dual-acc
  /// sources from s_; false if the acceleration correction adjusted its
  /// settings.
  bool init_sources();
  Vec3f carry_field(UnitState& st, const Vec3f& m, const Vec3f& w) const;
  /// The shock gate's bridge correction (ImuInput::turn_deg) on this unit's gyro-carried states.
  void apply_turn(UnitState& st, const Vec3f& turn_deg);
  bool usable(const ImuInput& in, uint32_t& flags) const;
  inline UnitOutputs outputs_of(std::size_t u);
  void update_unit(std::size_t u, const ImuInput& in, bool ok, uint32_t in_flags, AttitudeFix& fix,
                   const Vec3f* dyn_g);
  // The steps of update_unit, in order. Inline: each is called once, in
  // orientation.cpp (where it is defined), and folds back into its caller.
  /// No usable input: every source holds, the integrators mark the gap.
  inline void hold_absent_unit(UnitState& st, const UnitOutputs& o, uint32_t in_flags);
  /// The gravity gate: true when the accelerometer is trusted this tick.
  inline bool gate_gravity(UnitState& st, const AttitudeFix& raw) const;
  /// The carried gravity: propagated by the gyro, pulled to a trusted
  /// accelerometer; true while the gyro alone carries it (kSrcDynamic).
  /// The sample's field is the Earth's as the unit saw it at its start rest
  /// (Settings::reanchor_field_frac, reanchor_dip_deg).
  bool earth_field(const UnitState& st, const Vec3f& f, const Vec3f& m) const;
  /// Unit u's magnetometer azimuth (this tick's) agrees with the other
  /// unit's where that one is a witness (Settings::reanchor_mag_agree_deg).
  bool partner_agrees(std::size_t u, float mag_azimuth_deg) const;
  /// The field has been still for Settings::reanchor_still_s (see there).
  bool field_still(UnitState& st, const Vec3f& m, const Vec3f& w) const;
  inline bool track_gravity(UnitState& st, const AttitudeFix& raw, const Vec3f& w, bool accel_ok) const;
  /// Magnetometer and tool-axis azimuths, gravity inclination, toolfaces and
  /// the unit's field figures; true when the magnetometer azimuth is valid.
  inline bool report_attitude(UnitState& st, const UnitOutputs& o, const AttitudeFix& raw, const AttitudeFix& fix,
                              bool accel_ok, bool tracked, float gravity_g);
  /// The gyro source: the rest window, then integration and in-run bias.
  inline void step_gyro_source(std::size_t u, const UnitOutputs& o, const Vec3f& f, const Vec3f& m, const Vec3f& m_raw,
                               const Vec3f& w, bool accel_ok, bool mag_ok);
  static inline void report_kf(const UnitState& st, KfOutput& kf, bool ok, uint32_t in_flags);
  void update_correction(bool ok_a, bool ok_b, const ImuInput& a, const ImuInput& b);
  /// After both units: a unit that rested this tick takes its gyro heading
  /// from its magnetometer where both magnetometers agree.
  void anchor_rest_headings();
  void update_dual(bool ok_a, bool ok_b, const ImuInput& a, const ImuInput& b, const AttitudeFix& fa,
                   const AttitudeFix& fb);
  // The steps of update_dual, in order (inline, as above).
  inline bool dual_acc_corrected() const;  ///< acc_correction and acc_correction_dual_acc
         /// One unit absent: the three dual-acc sources hold, their integrators mark the gap.
         inline void hold_dual_sources(bool ok_a, bool ok_b, AzimuthOutput* const outs[3]);
  /// The tick's dual-acc rate (out_.dual_acc), corrected where the correction
  /// serves; `trusted`: the corrected values, trusted.
  inline DualAccSample dual_acc_of_tick(const ImuInput& a, const ImuInput& b, bool& trusted);
  /// The inclination that splits W into azimuth and inclination rates.
  inline float split_inclination(const DualAccSample& ds, const AttitudeFix& fa, const AttitudeFix& fb) const;
  /// The ratio sources' angles of this tick into each unit's AngleRate.
  inline void push_ratio_angles(const DualAccSample& ds, const ImuInput& a, const ImuInput& b);
  /// The tangential direction, then the three accelerometer azimuths.
  inline void step_acc_sources(const DualAccSample& ds, float incl, bool trusted, AzimuthOutput* const outs[3]);

  Settings s_;
  OrientationOutput out_;
  std::array<UnitState, kUnitCount> unit_{};
  TangentialRate tangential_;
  AccCorrection corr_;
  std::array<AccAzimuth, 3> acc_{};  // tangential, ratio_a, ratio_b
  bool acc_started_ = false;
  bool acc_gap_ = false;
};

}  // namespace fusion
