#pragma once
// probe-calib's computations (host only: double, Eigen, the standard library).
// The probe applies the result through fusion/calibration.hpp.
//
// Magnetometer (raw = S B + h, eq 3.3.6 with a full S):
//  * kHorizontal2d: thesis §3.3.2 "2D calibration": samples at one tilt are
//    projected on the horizontal plane and an ellipse is fitted there. Eq 3.3.7
//    is printed with a matrix that is not a rotation (its rows are not
//    orthonormal), so the projection is built from the tilt computed from the
//    accelerometer instead: down d = −f/|f|, e1 = the tool axis x_s made
//    horizontal, e2 = d × e1; [e1; e2; d] is a rotation (README.md).
//  * kMinMax: eq 3.3.8 (hard iron = mid-range per axis), eq 3.3.15–3.3.17
//    (half-ranges), eq 3.3.11–3.3.14 (diagonal soft-iron correction), then
//    scaled so the mean half-range maps to the reference field.
//  * kEllipsoid: least-squares general quadric xᵀAx + 2bᵀx + c = 0 (smallest
//    eigenvector of the normal matrix of normalised data), centre h = −A⁻¹b,
//    W = B_ref·(A/k)^½ by eigen-decomposition (symmetric), refined by
//    Gauss-Newton on the residual |W(m − h)| − B_ref that is reported.
// Accelerometer: ellipsoid fit (radius 1 g) to the means of the rest
// segments (six-position or tumble rests), if there are enough of them.
// Gyro: bias from the rests with the Earth rate removed (attitude from the
// calibrated accelerometer and magnetometer); scale and misalignment from the
// rotations between rests (gyro-integrated against accel+mag attitudes).
#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "fusion/calibration.hpp"

namespace probe::calib {

using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;

enum class Method { kHorizontal2d, kMinMax, kEllipsoid };
const char* method_name(Method m);
fusion::calib::MagMethod to_blob_method(Method m);

struct Options {
  Method method = Method::kEllipsoid;
  double field_mgauss = 561.25;             ///< |B| reference (DESIGN.md §4: 56125 nT)
  double field_horizontal_mgauss = 161.15;  ///< B_h (16115 nT), 2D method
  double latitude_deg = 51.08;              ///< Earth rate removal (Calgary)
  double min_coverage = 0.75;               ///< 3D: fraction of the 26 direction bins; 2D: of 36 heading bins
  double dt_s = 1.0 / 204.8;
};

/// One unit's raw samples, in time order at dt_s.
struct UnitData {
  std::vector<V3> gyro_dps, accel_g, mag_mgauss;
};

struct MagResult {
  V3 hard_iron = V3::Zero();
  M3 soft_iron = M3::Identity();   ///< W (correction): B = W (m − h)
  double coverage = 0.0;           ///< of the method's bins (see Options::min_coverage)
  size_t samples_used = 0;
  double residual_rms_mgauss = 0.0;   ///< RMS(|B_cal| − B_ref) over the samples used
  double residual_max_mgauss = 0.0;   ///< max ||B_cal| − B_ref|
  double raw_residual_rms_mgauss = 0.0;  ///< the same before calibration
  double horizontal_residual_rms_mgauss = 0.0;  ///< 2D only: RMS(|B_h,cal| − B_h)
  double tilt_deg = 0.0;           ///< 2D only: inclination of x_s at the selected tilt, rig convention (0 = up, 90 = level)
  std::string note;
};

struct Rest {
  size_t begin = 0, end = 0;  ///< [begin, end) sample indices
  V3 gyro_dps, accel_g, mag_mgauss;  ///< means
};

struct AccelResult {
  bool calibrated = false;
  V3 bias = V3::Zero();
  M3 matrix = M3::Identity();
  size_t rests = 0;
  double rest_rms_g = 0.0;      ///< RMS(|f_cal| − 1 g) over the rest means
  double raw_rest_rms_g = 0.0;  ///< the same before calibration
  std::string note;
};

struct GyroResult {
  bool bias_calibrated = false;
  bool matrix_calibrated = false;
  V3 bias = V3::Zero();
  M3 matrix = M3::Identity();
  size_t rests = 0;
  double rest_s = 0.0;
  size_t moves = 0;                 ///< rotations between rests used for the matrix
  double move_rms_deg = 0.0;        ///< RMS rotation mismatch after the fit
  double raw_move_rms_deg = 0.0;    ///< with bias only
  std::string note;
};

struct UnitResult {
  MagResult mag;
  AccelResult accel;
  GyroResult gyro;
  std::vector<Rest> rests;
  fusion::calib::UnitCalibration cal;
};

/// Calibrates one unit. Returns an error (one line, no "probe-calib:" prefix)
/// when the data cannot give the method's calibration.
std::optional<std::string> calibrate_unit(const UnitData& d, const Options& o, UnitResult& out);

// ---- pieces (tests use them directly) --------------------------------------
struct Coverage {
  double fraction = 0.0;   ///< occupied bins / bins
  std::string missing;     ///< e.g. "+y, -y" (face bins with no samples)
};
/// 26 direction bins (cube faces, edges, corners) of m − centre; with
/// radius > 0 only points with 0.3 radius ≤ |m − centre| ≤ 3 radius count.
/// A bin is occupied when it holds 1/2000 of the points (and at least 3).
Coverage sphere_coverage(const std::vector<V3>& m, const V3& centre, double radius = 0.0);

std::optional<std::string> fit_ellipsoid(const std::vector<V3>& m, double radius, V3& centre, M3& W);
std::optional<std::string> fit_minmax(const std::vector<V3>& m, double radius, V3& centre, M3& W);
/// RMS and max of |W(m − h)| − radius.
double field_residual(const std::vector<V3>& m, const V3& h, const M3& W, double radius, double* max_abs = nullptr);
std::vector<Rest> find_rests(const UnitData& d, double dt_s);
/// Symmetric positive-definite square root.
M3 sqrtm_spd(const M3& A);

}  // namespace probe::calib
