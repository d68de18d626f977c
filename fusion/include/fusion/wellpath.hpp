#pragma once
// Well path from survey stations (measured depth, inclination, azimuth):
// minimum curvature, balanced tangential, radius of curvature and the ASC
// cubic spline of Abughaban et al. 2016 (thesis §5.2.2, eq 5.2.1–5.2.6).
// Facts and formulas: ../shared/reference/wellpath.md §1 and §3.
//
// Probe path (DESIGN.md §3): no heap, no exceptions, caller-provided buffers
// (std::span), and no NaN/Inf from any input: every function validates what
// it is given and returns a Status; outputs stay finite on every path.
//
// More: fusion/README.md "Header notes", wellpath.hpp.
#include <cstddef>
#include <cstdint>
#include <span>

namespace fusion::wellpath {

/// One survey station. md_m is double (see the precision note above).
template <typename T>
struct BasicStation {
  double md_m = 0.0;
  T inc_deg = T(0);
  T azi_deg = T(0);
};
using Station = BasicStation<float>;     ///< the probe's station
using StationD = BasicStation<double>;   ///< host tools

/// Position of a station in the local earth frame, metres. Always double:
/// it is the running sum of the per-station steps.
struct Position {
  double north_m = 0.0;
  double east_m = 0.0;
  double tvd_m = 0.0;
};

enum class Method : uint8_t {
  kMinimumCurvature = 0,  ///< wellpath.md §1, circular arc between stations
  kBalancedTangential,    ///< wellpath.md §1, MCM with RF = 1
  kRadiusOfCurvature,     ///< wellpath.md §1, constant build; plan view a circular arc
  kAdvancedSplineCurve,   ///< wellpath.md §3, eq 5.2.1–5.2.6, global (not per step)
};

enum class Status : uint8_t {
  kOk = 0,
  kBadStation,          ///< non-finite value, inc outside [0, 180], |md| > kMaxDepth_m
  kDepthNotIncreasing,  ///< md not at least kMinInterval_m beyond the previous station
  kDoglegUndefined,     ///< MCM: tangents (anti)parallel within kAntiparallelCos: no arc plane
  kBadTieOn,            ///< tie-on position non-finite or beyond kMaxDepth_m
  kUnsupportedMethod,   ///< per-step call with kAdvancedSplineCurve (it is global)
  kBufferTooSmall,      ///< output or scratch span shorter than required
  kNoStations,          ///< empty station list
  kNumerical,           ///< internal guard: a non-finite intermediate (never expected)
};

/// Short fixed name for logs ("ok", "bad-station", ...).
const char* to_string(Status s);
const char* to_string(Method m);

/// Limits that keep every intermediate finite in float. Deepest wells are
/// ~15 km; 100 km leaves room for any datum offset.
inline constexpr double kMaxDepth_m = 1.0e5;
/// Stations closer than this count as duplicates: keeps ΔMD well away from
/// zero (no division blow-up in the spline) and resolvable at kMaxDepth_m.
inline constexpr double kMinInterval_m = 1.0e-4;
/// MCM is undefined when the two tangents are antiparallel (β = 180°): the
/// arc's plane is free. Rejected when cos(β/2) < this (β > ~179.89°); there
/// the float step error would exceed ~1 mm per 30 m.
inline constexpr double kAntiparallelCos = 1.0e-3;
/// Dogleg severity reference length (wellpath.md §1: DLS = β·30 m/ΔMD).
inline constexpr double kDlsLength_m = 30.0;

// ---- angles ---------------------------------------------------------------

/// Wrap any finite azimuth into [0, 360). Non-finite input returns 0.
template <typename T>
T wrap_azimuth_deg(T azi_deg);

/// Circular difference to − from, in (−180, 180]: 359° → 1° is +2°.
template <typename T>
T azimuth_difference_deg(T from_deg, T to_deg);

/// Dogleg angle β between two stations' tangents, radians, in [0, π].
/// Computed as 2·atan2(√S, √C) with S = sin²(ΔI/2) + sin I1 sin I2 sin²(ΔA/2)
/// (the haversine form of wellpath.md §1) and its complement
/// C = cos²((I1+I2)/2) + sin I1 sin I2 cos²(ΔA/2) = 1 − S: both are sums of
/// non-negative terms, so β is accurate to a few ulp from 0 to 180° in float
/// (the acos form cannot resolve β < ~0.02° in float: wellpath.md §1).
template <typename T>
T dogleg_rad(const BasicStation<T>& a, const BasicStation<T>& b);

/// Ratio factor RF = (2/β)·tan(β/2) (wellpath.md §1). For β < 1e-3 rad the
/// series 1 + β²/12 + β⁴/120 (truncation < 1e-21) replaces the quotient;
/// RF(0) = 1. β ≥ π − 2e-3 returns the value at that bound (finite).
template <typename T>
T ratio_factor(T dogleg_rad);

// ---- one step (station to station) ----------------------------------------

/// Displacement from station a to station b, and the dogleg between them.
/// The displacement is (direction per metre of MD, computed in T) × ΔMD in
/// double, so rounding ΔMD to float cannot bias every step the same way.
template <typename T>
struct Step {
  double d_north_m = 0.0;
  double d_east_m = 0.0;
  double d_tvd_m = 0.0;
  T dogleg_deg = T(0);
  T dls_deg_30m = T(0);  ///< β·30 m/ΔMD (same for every method)
};

/// One step by MCM, balanced tangential or radius of curvature. On any
/// status other than kOk `out` is all zeros. The ASC is global: use
/// compute_path (this returns kUnsupportedMethod for it).
template <typename T>
Status step(Method method, const BasicStation<T>& a, const BasicStation<T>& b, Step<T>& out);

/// Check one station alone (finite, inc in [0, 180], |md| ≤ kMaxDepth_m).
template <typename T>
bool station_valid(const BasicStation<T>& s);

// ---- whole path -----------------------------------------------------------

template <typename T>
struct PathPoint {
  Position position{};
  T dls_deg_30m = T(0);  ///< interval ending here (first station: 0); ASC: spline curvature here
};

struct PathResult {
  Status status = Status::kOk;
  std::size_t station = 0;  ///< index of the offending station when status != kOk
};

/// Scratch needed by compute_path for the ASC with n stations (the other
/// methods need none): the three tangent components, their spline second
/// derivatives, and the tridiagonal solver's workspace.
inline constexpr std::size_t asc_scratch_size(std::size_t n_stations) { return 7 * n_stations; }

/// Positions of every station, the first at `tie_on`. out.size() must be at
/// least stations.size(); for kAdvancedSplineCurve scratch.size() at least
/// asc_scratch_size(stations.size()). On an error the result names the
/// offending station; `out` then holds finite values up to it (MCM,
/// tangential, radius) and nothing else is meaningful.
///
/// ASC (eq 5.2.1–5.2.6): each component of the unit tangent is a cubic spline
/// in MD with not-a-knot ends (wellpath.md §3); the positions integrate it.
/// It is global: adding a station moves earlier positions slightly. O(n)
/// time, 7n scalars of caller scratch, so it can run on the probe too.
template <typename T>
PathResult compute_path(Method method, std::span<const BasicStation<T>> stations,
                        const Position& tie_on, std::span<PathPoint<T>> out,
                        std::span<T> scratch = {});

// ---- incremental path for the firmware ------------------------------------

/// Running well path, one station at a time (MCM, tangential or radius of
/// curvature; not the global ASC). Fusion-style: reset / add / get.
/// A rejected station leaves the path unchanged and is counted; the next
/// station is taken from the last accepted one.
template <typename T>
class BasicSurveyPath {
 public:
  explicit BasicSurveyPath(Method method = Method::kMinimumCurvature) : method_(method) {}

  /// Start at a tie-on station with a known position.
  Status reset(const BasicStation<T>& tie_station, const Position& tie_position);
  /// Append a station (must be deeper than the last accepted one).
  Status add(const BasicStation<T>& station);

  bool started() const { return started_; }
  const Position& position() const { return position_; }
  const BasicStation<T>& last_station() const { return last_; }
  T dls_deg_30m() const { return dls_deg_30m_; }
  uint32_t accepted() const { return accepted_; }
  uint32_t rejected() const { return rejected_; }
  Status last_status() const { return last_status_; }

 private:
  Method method_;
  bool started_ = false;
  BasicStation<T> last_{};
  Position position_{};
  T dls_deg_30m_ = T(0);
  uint32_t accepted_ = 0;
  uint32_t rejected_ = 0;
  Status last_status_ = Status::kOk;
};
using SurveyPath = BasicSurveyPath<float>;

}  // namespace fusion::wellpath
