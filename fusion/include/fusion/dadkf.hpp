#pragma once
// DAD-KF: the dual-acceleration-difference Kalman filter for lab-scale
// positions of both IMUs (thesis §5.1.2, eq 5.1.16-5.1.28). The Fusion shape
// (STYLE §9): Settings -> init -> update -> output(), with flags.
//
// State (18, NED, m and m/s; named indices in `dad::`): p_A, v_A, p_B, v_B
// and their differences dp, dv (A - B). Input per tick (DadKfInput): the
// fused attitude and both IMUs' specific force, which update() rotates to
// NED with gravity removed (position.hpp), and md. Measurements: the polar
// positions p_A, p_B, with the radius from measured depth (Mode
// kMeasuredDepth, "dadkf_md") or from the accelerometers (kAccelerometers,
// "dadkf_acc"), and the dual-acceleration-difference reference dp_ref = -D u.
// Q and R come every tick from the DAD reference's disagreements: a hit hands
// that tick to the measurement (kDadShock).
//
// update() runs the exact per-axis form (three 6-state filters,
// dad::AxisKf); tests/fusion/position/dadkf_reference.hpp holds the 18-state forms
// (dense and block) the tests compare it with. No heap. A non-finite or
// absurd state resets the filter to the measurement (kDadReset). Equations,
// the discretisation of eq 5.1.18, Q and R, numerics: fusion/README.md
// "DAD-KF (dadkf.hpp)".
#include <cstdint>

#include <Eigen/Core>

#include "fusion/geometry.hpp"
#include "fusion/position.hpp"

namespace fusion {

namespace dad {
/// State indices (NED components n, e, d).
enum State : int {
  kPaN = 0, kPaE, kPaD, kVaN, kVaE, kVaD,
  kPbN, kPbE, kPbD, kVbN, kVbE, kVbD,
  kDpN, kDpE, kDpD, kDvN, kDvE, kDvD,
  kStates
};
inline constexpr int kBlockA = kPaN, kBlockB = kPbN, kBlockD = kDpN, kBlock = 6;
/// Measurement indices: polar p_A, polar p_B, the DAD reference for dp.
enum Meas : int { kZaN = 0, kZaE, kZaD, kZbN, kZbE, kZbD, kZdN, kZdE, kZdD, kMeas };
static_assert(kStates == 18 && kMeas == 9, "eq 5.1.17: 18 states");
static_assert(kBlockB == kBlockA + kBlock && kBlockD == kBlockB + kBlock, "block layout");
/// The state each measurement observes (H is this selection).
inline constexpr int kMeasState[kMeas] = {kPaN, kPaE, kPaD, kPbN, kPbE, kPbD, kDpN, kDpE, kDpD};

/// The sub-state of one NED axis in the per-axis form (fusion/README.md, DAD-KF).
enum AxisState : int { kAxPa = 0, kAxVa, kAxPb, kAxVb, kAxDp, kAxDv, kAxisStates };
inline constexpr int kAxes = 3;
static_assert(kAxisStates * kAxes == kStates, "three per-axis filters make the 18 states");
/// The 18-state index of axis j's sub-state k: kPaN + j, kVaN + j, ... kDvN + j.
constexpr int full_index(int axis, int k) { return 3 * k + axis; }
static_assert(full_index(1, kAxVb) == kVbE && full_index(2, kAxDp) == kDpD, "axis layout");
/// The axis sub-states the three measurements of one axis observe (z_A, z_B, dp_ref).
inline constexpr int kAxisMeasState[3] = {kAxPa, kAxPb, kAxDp};

/// One axis's filter: state and covariance (P exactly symmetric, row-major).
struct AxisKf {
  float x[kAxisStates] = {};
  float P[kAxisStates][kAxisStates] = {};
};
/// x <- F x + G u and P <- F P F^T + Q for one axis (u_a, u_b the NED
/// accelerations of A and B on this axis, var_* their variances (m/s^2)^2,
/// rigid_var the independent dp variance (m^2); Q as fusion/README.md
/// "DAD-KF (dadkf.hpp)").
void axis_predict(AxisKf& kf, float accel_a, float accel_b, float dt_s, float var_a, float var_b,
                  float rigid_var_m2);
/// The axis's three scalar measurements in turn (z, r in kAxisMeasState
/// order). False if an innovation variance is not positive (the update stops
/// there; a first failure leaves the filter unchanged).
bool axis_update(AxisKf& kf, const float z[3], const float r[3]);
/// After the updates: the velocity-difference state's row and column
/// re-derived from IMU A's and B's, x[Dv] = x[Va] - x[Vb], var(Dv) =
/// var(Va - Vb) + ev_var. Exact, not an approximation: Dv = Va - Vb + e_v
/// where e_v, this tick's rigid noise (variance ev_var = axis_predict's
/// rigid_var / dt^2), is fresh at every predict and in no measurement, so
/// no update correlates it with anything. Why: the direction Va - Vb - Dv
/// has variance ev_var (~4e-4 (m/s)^2) while a hit takes the velocity
/// variances to ~300; the three scalar updates' float rounding can take that
/// direction to -8.6e-4 (seen in the 24-hour whole-firmware soak). Re-derived, its
/// error is the few roundings of this sum, not of the updates.
void axis_rederive_dv(AxisKf& kf, float ev_var);
}  // namespace dad

/// One tick of input, independent of who produced the angles.
struct DadKfInput {
  float azimuth_deg = 0.0f;          ///< fused rig azimuth theta_z, deg
  float inclination_deg = 0.0f;      ///< fused rig inclination theta_y, deg (0 = arm up)
  float azimuth_rate_dps = 0.0f;     ///< theta_z', deg/s (eq 5.1.8)
  float inclination_rate_dps = 0.0f; ///< theta_y', deg/s
  bool angles_valid = false;
  float accel_a_g[3] = {0.0f, 0.0f, 0.0f};  ///< IMU A specific force, sensor axes, g
  float accel_b_g[3] = {0.0f, 0.0f, 0.0f};
  float gyro_a_dps[3] = {0.0f, 0.0f, 0.0f}; ///< calibrated body rates (diagnostic)
  float gyro_b_dps[3] = {0.0f, 0.0f, 0.0f};
  bool a_valid = false, b_valid = false;
  /// Measured depth (on the rig: arc length of IMU A). double, as in
  /// wellpath.hpp: float resolves only ~0.5 mm at 5 km; only md differences
  /// are used, computed in double and then taken to float.
  double md_m = 0.0;
  bool md_valid = false;             ///< false on ticks without a depth reading
  float dt_s = kTickDt_s_f;
};

// DadKf flag bits.
inline constexpr uint32_t kDadNotStarted = 1u << 0;     ///< no valid angles yet
inline constexpr uint32_t kDadNoAngles = 1u << 1;       ///< this tick's angles invalid: prediction only
inline constexpr uint32_t kDadAccelMissingA = 1u << 2;  ///< IMU A accel invalid/saturated: zero input, Q inflated
inline constexpr uint32_t kDadAccelMissingB = 1u << 3;
inline constexpr uint32_t kDadNoDepth = 1u << 4;        ///< md mode: no md on this tick (radius held)
inline constexpr uint32_t kDadRadiusPrior = 1u << 5;    ///< radius not yet estimated: the geometry prior is used
inline constexpr uint32_t kDadShock = 1u << 6;          ///< info: |e_proc| above shock_threshold_m (Q inflated)
inline constexpr uint32_t kDadReset = 1u << 7;          ///< sticky: a non-finite result forced a reset
inline constexpr uint32_t kDadBadInput = 1u << 8;       ///< non-finite / absurd input values this tick
inline constexpr uint32_t kDadSolveFailed = 1u << 9;    ///< S not positive definite: update skipped
inline constexpr uint32_t kDadInformational = kDadShock | kDadRadiusPrior | kDadNoDepth;

struct DadKfOutput {
  uint32_t tick = 0;
  bool valid = false;               ///< started and this tick updated without error
  uint32_t flags = kDadNotStarted;
  float pos_a_ned_m[3] = {}, vel_a_ned_mps[3] = {};
  float pos_b_ned_m[3] = {}, vel_b_ned_mps[3] = {};
  float dpos_ned_m[3] = {}, dvel_ned_mps[3] = {};
  float polar_a_ned_m[3] = {}, polar_b_ned_m[3] = {};  ///< the measurements (eq 5.1.13-5.1.15)
  float rho_a_m = 0.0f, rho_b_m = 0.0f;                ///< radii in use
  float e_proc_m[3] = {}, e_meas_m[3] = {};            ///< DAD disagreements (eq 5.1.22-5.1.24)
  float p_diag[dad::kStates] = {};                     ///< P diagonal after the update
  float q_accel_var_a = 0.0f, q_accel_var_b = 0.0f;    ///< this tick's acceleration variance (max axis), (m/s^2)^2
  float r_diag[dad::kMeas] = {};                       ///< this tick's R
  uint32_t resets = 0;
};

class DadKf {
 public:
  using StateVec = Eigen::Matrix<float, dad::kStates, 1>;
  using StateMat = Eigen::Matrix<float, dad::kStates, dad::kStates>;
  static_assert(sizeof(StateMat) == dad::kStates * dad::kStates * sizeof(float), "fixed-size, no heap");

  enum class Mode : uint8_t { kMeasuredDepth, kAccelerometers };
  enum class AccRadius : uint8_t {
    kDualAcc,        ///< eq 5.1.9 for A, B at rho_A + D
    kSingleAccA,     ///< eq 5.1.8 with IMU A, B at rho_A + D
    kSingleAccEach,  ///< eq 5.1.8 for each IMU with its own accelerometer
  };

  struct Settings {
    Mode mode = Mode::kMeasuredDepth;
    AccRadius acc_radius = AccRadius::kDualAcc;
    /// Geometry (§4.1.3, geometry.hpp): rho_A, rho_B give the initial
    /// positions (eq 5.1.13 x_c = rho u(ty0, tz0)) and the radius prior until
    /// the radius has been estimated; D is the DAD reference (eq 5.1.22).
    /// The loop sets it to the orientation core's.
    Geometry geometry{};
    float dt_s = kTickDt_s_f;      ///< used when the input's dt_s is unusable
    // Noise model.
    float accel_sigma_mps2 = 0.1f;   ///< base acceleration error (gravity removal with ~0.5 deg of attitude error)
    float angle_sigma_deg = 0.5f;    ///< fused angle error: R floor (rho sigma)^2
    float rigid_sigma_m = 1.0e-4f;   ///< independent dp process noise per tick (arm flex)
    float q_gain = 1.0f;             ///< scales the e_proc part of Q
    /// Tick-to-tick noise of the DAD reference and of the predicted
    /// separation in quiet running (case1 through the chain: median |e_proc|
    /// 40 um, 95th percentile 90 um): only |e_proc| beyond this inflates Q.
    float ref_noise_m = 2.0e-4f;
    float r_gain = 1.0f;             ///< scales the e_meas part of R
    float shock_threshold_m = 0.002f;///< |e_proc| above: kDadShock
    float max_accel_g = 17.5f;       ///< beyond (ADIS16448 range 18 g): saturated, input dropped
    // Radius estimation (position.hpp RadiusEstimator).
    /// md mode: eq 5.1.7 is taken over windows of at least this many ticks
    /// (dS = md difference, arc = chord angle of the arm direction), so the
    /// per-tick angle noise does not inflate the arc (and sparse md works).
    uint32_t md_window_ticks = 20;
    float min_arc_rad = 1.0e-3f;     ///< md mode: a window sweeping less carries no radius information
    float md_memory_rad2 = 0.0f;     ///< md LS forgetting (0: none)
    float md_min_info_rad2 = 2.0e-3f;///< md LS: sum arc^2 before the estimate replaces the prior
    float md_gate_fraction = 0.2f;   ///< md LS outlier gate (a shock's spurious rotation)
    float acc_gate_fraction = 1.0f;  ///< acc LS outlier gate
    /// acc mode, eq 5.1.9: the dual-accelerometer w^2 must agree with the
    /// fused rates' w_perp^2 within this fraction (plus the noise of one
    /// tick), else the tick is a shock or saturation and is not used.
    float acc_rate_consistency = 0.5f;
    float acc_shock_g = 0.1f;        ///< acc radius: | |f| - 1 g | above this is a hit ...
    float acc_shock_holdoff_s = 0.5f;///< ... and the radius takes no samples for this long after it
    float acc_dual_min_info = 2.0f;  ///< eq 5.1.9 regression: sum a_B^2 (m/s^2)^2 before it replaces the prior
    float acc_memory = 0.0f;         ///< acc LS forgetting (0: none)
    float acc_min_info = 0.5f;       ///< acc LS: sum x^2 (rad/s)^4 before the estimate replaces the prior
    float acc_min_rate_dps = 5.0f;   ///< acc radius samples need w_perp above this
    float rho_max_m = 1000.0f;
  };

  enum class Status : uint8_t { kOk, kSettingsAdjusted };

  Status init(const Settings& settings);
  void update(const DadKfInput& in);
  const DadKfOutput& output() const { return out_; }
  const Settings& settings() const { return s_; }
  /// The 18-state vector and covariance, assembled from the three axis
  /// filters (cross-axis covariances are exactly zero).
  StateVec x() const;
  StateMat P() const;

 private:
  void start(const DadKfInput& in);
  void update_radius(const DadKfInput& in, const Vec3f& fa, const Vec3f& fb, bool acc_a_ok, bool acc_b_ok,
                     const Vec3f& u);
  // The steps of update(), in order. Inline: each is called once, in
  // dadkf.cpp (where it is defined), and folds back into update().
  /// The radii in use (estimated, else the geometry prior: kDadRadiusPrior).
  inline void radii(float& rho_a, float& rho_b);
  /// The polar positions of both IMUs (eq 5.1.13-5.1.15) for arm direction u.
  inline void update_polar(float rho_a, float rho_b, const Vec3f& u);
  /// The separation A - B the states predict for the next tick.
  inline Vec3f predicted_separation(const Vec3f& acc_a, const Vec3f& acc_b, float dt) const;
  /// Q's acceleration variance per axis from the process disagreement e_proc.
  inline Vec3f process_accel_var(const float e_proc[3], float base_var, float dt) const;
  /// Predict and update the three axis filters; r: this tick's R. False if an update failed.
  inline bool filter_axes(const Vec3f& acc_a, const Vec3f& acc_b, const Vec3f& var_a, const Vec3f& var_b,
                          const Vec3f& za, const Vec3f& zb, const Vec3f& dref, const Vec3f& e_meas, float rho_a,
                          float rho_b, float dt, float (&r)[dad::kMeas]);
  /// An absurd state: start again at the polar positions za, zb (kDadReset).
  inline void restart_at(const DadKfInput& in, const Vec3f& za, const Vec3f& zb);
  void publish(bool updated);

  Settings s_;
  DadKfOutput out_;
  void reset_axes();
  bool axes_finite() const;
  dad::AxisKf axis_[dad::kAxes];
  bool started_ = false;
  float prev_inc_deg_ = 0.0f, prev_azi_deg_ = 0.0f;
  Vec3f u_prev_;
  KahanVec3 polar_a_, polar_b_;
  Vec3f xc_a_, xc_b_, u0_;     // eq 5.1.13 x_c and the arm direction at x_c
  bool constant_radius_ = true;  // the radius model has no forgetting: x_c + rho (u - u0)
  RadiusEstimator rho_a_est_, rho_b_est_;
  DualAccRadius dual_;
  float quiet_s_ = 1.0e9f;  // time since the last hit (acc radius)
  double md_ref_m_ = 0.0;           // md window start (eq 5.1.7)
  Vec3f u_md_ref_;
  uint32_t md_ref_age_ = 0;
  bool have_md_ref_ = false;
  uint32_t resets_ = 0;
};

namespace dad {
/// Axis `axis`'s filter from the blocks of an 18-state x and P, and the
/// 18-state x and P of three axis filters (cross-axis terms zero).
AxisKf axis_of(const DadKf::StateVec& x, const DadKf::StateMat& P, int axis);
void put_axes(const AxisKf (&axes)[kAxes], DadKf::StateVec& x, DadKf::StateMat& P);
}  // namespace dad

}  // namespace fusion
