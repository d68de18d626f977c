#pragma once
// "wellpath" of DESIGN.md §6 (thesis §5.2.4, Fig 5.2.9-5.2.10):
// horizontal (north/east) position error at the survey stations of a field
// run against the GNSS positions of the truth CSV.
//
// Stations. A station is a run of sample rows that carry md_m (the roll
// measure is read while the cart stands; empty while it moves). Its survey is
// the mean over that still window, skipping the first settle_s (the cart's
// last jolt), of, per IMU: the magnetometer azimuth (mag_a / mag_b, the
// tilt-compensated field heading, which is what a magnet disturbs), the
// accelerometer inclination as MWD inclination (180 - theta_y: the tool axis
// of a horizontal well is at ~90), |B| and the tilt-compensated |B_h| =
// |B| cos(dip) (fusion::WellpathStationAverager); and the SL-KF's fused
// angles. The whole stop is averaged, as a survey taken over the stop; a
// magnet placed during the stop (field65: it ramps in and out over 1 s of the
// 5 s stop) disturbs most of that window. The station's GNSS position is the
// truth CSV's IMU A position averaged over the same ticks (it carries the
// simulated receiver noise, 8 mm), its reference azimuth the truth azimuth.
//
// eq 5.2.7-5.2.8 references: each unit's |B| and |B_h| at the first station
// (the 20 s tie-on rest, no magnet there): a unit's residual calibration
// scale cancels in DDTGFS/DDGFHI. The probe can do the same at its tie-on.
//
// Keys (horizontal_rms_m / horizontal_max_m), all tied on at station 0's GNSS
// position and scored at every station after it:
//   mcm                 minimum curvature on IMU A's stations (the disturbed one, Fig 5.2.9)
//   spline              ASC spline (eq 5.2.1-5.2.6) on IMU A's stations
//   spline_undisturbed  ASC spline on IMU B's stations: the thesis's red dashed
//                       line of Fig 5.2.10 is the spline "without the azimuth
//                       angle deviation", and Fig 5.2.8's undisturbed azimuth is
//                       IMU B's. Both units share one attitude (rigid body), so
//                       B's angles are the same stations' angles without the
//                       magnet (B is 0.69 m from it: a few mgauss remain).
//   spline_slkf         ASC spline on the SL-KF's fused station angles
//   anfis               the two-level filter (fusion/wellpath_anfis.hpp)
//   anfis_no_local      its global level alone (zero local correction)
// and "anfis_local_outside": {"a": N, "b": N}, the stations at which each
// unit's local level stood down (its (azimuth, inclination) outside the
// cells its training data covered: fusion::kWpLocalOutsideA/B).
// Null unless the run has at least 3 stations and its truth is a field
// frame (origin at the first station: IMU A within 5 cm of it there).
//
// Training rows (probe-eval --set training.wellpath_out_dir=DIR; scripts/train-models.sh):
//   DIR/wellpath_global.csv   one row per station with both units:
//     d_ddtgfs_mgauss,d_ddgfhi_mgauss,azi_diff_deg (the global features),
//     weight_a (WellpathAnfis::teaching_weight_a of each unit's azimuth error
//     against the reference azimuth, Fig 5.2.3), err_a_deg,err_b_deg,md_m
//   DIR/wellpath_local_a.csv, DIR/wellpath_local_b.csv   one row per step
//     between stations k and k+1 at which that unit is clean (DDTGFS and
//     DDGFHI below kCleanField_mgauss and the two units' azimuths within
//     kCleanAzimuthDiff_deg at both ends: the local level models sensor
//     error, the global one the disturbances):
//     azi_deg,inc_deg (circular / linear mean of the two stations),
//     correction_deg = heading of the GNSS displacement - azi_deg, md_m
#include <optional>
#include <string>
#include <vector>

#include "firmware/probe_loop.hpp"
#include "fusion/wellpath_anfis.hpp"
#include "probe/csv.hpp"

namespace probe_eval {

/// One station as probe-eval saw it.
struct WellpathStation {
  fusion::WellpathStationInput survey;  ///< per-IMU averaged survey (md = the roll measure)
  float slkf_inc_deg = 90.0f, slkf_azi_deg = 0.0f;
  bool slkf_valid = false;
  double gnss_n_m = 0.0, gnss_e_m = 0.0, gnss_d_m = 0.0;  ///< IMU A's truth/GNSS position, window mean
  double ref_azi_deg = 0.0;                               ///< truth azimuth, window mean
  double t_start_s = 0.0, t_end_s = 0.0;
  uint32_t ticks = 0;
};

struct HorizontalScore {
  std::optional<double> rms_m, max_m;
};

struct WellpathResult {
  HorizontalScore mcm, spline, spline_undisturbed, spline_slkf, anfis, anfis_no_local;
  std::vector<WellpathStation> stations;
  /// Per station of the two-level filter (for the table and the tests).
  std::vector<float> anfis_weight_a;
  std::vector<uint32_t> anfis_flags;  ///< fusion::kWp* bits per station
  uint64_t nan_outputs = 0;
  bool applies = false;
};

/// The "wellpath" object as JSON text (contract keys first, then the extensions).
std::string wellpath_json(const WellpathResult& r);
/// Lines for the human-readable table ("" when it does not apply).
std::string wellpath_table(const WellpathResult& r);

class WellpathEval {
 public:
  struct Settings {
    double settle_s = 0.5;       ///< skipped at the start of each stop
    uint32_t min_ticks = 50;     ///< a station needs this many averaged ticks
  };
  WellpathEval() : WellpathEval(Settings{}) {}
  explicit WellpathEval(const Settings& s) : s_(s) {}
  /// Every tick with its sample row (md_m) and truth row.
  void add(const firmware::Tick& tick, const probe::SampleRow& sample, const probe::TruthRow& truth);
  /// Close the last station and compute every path and score.
  WellpathResult finish();

  static constexpr float kCleanField_mgauss = 5.0f;
  static constexpr double kCleanAzimuthDiff_deg = 1.0;

 private:
  void close_station();
  Settings s_;
  bool in_station_ = false;
  double station_t0_s_ = 0.0;
  fusion::WellpathStationAverager avg_;
  WellpathStation cur_{};
  fusion::CircularStats slkf_azi_, ref_azi_;
  fusion::LinearStats slkf_inc_;
  double sum_n_ = 0.0, sum_e_ = 0.0, sum_d_ = 0.0;
  uint32_t n_truth_ = 0;
  std::vector<WellpathStation> stations_;
};

/// Run the two-level filter over the stations (references from station 0).
/// `positions` receives IMU A's position per station; weights and flags per
/// station. local_coverage false: the local models also outside their
/// training coverage (WellpathAnfis::Settings::local_coverage).
bool run_two_level(const std::vector<WellpathStation>& st, bool local_models,
                   std::vector<fusion::wellpath::Position>& positions, std::vector<float>* weights_a,
                   std::vector<uint32_t>* flags = nullptr, bool local_coverage = true);
/// Horizontal error of positions (one per station) against the stations'
/// GNSS positions, stations 1..n-1.
HorizontalScore horizontal_score(const std::vector<fusion::wellpath::Position>& p,
                                 const std::vector<WellpathStation>& st);

/// Append this run's training rows to DIR/wellpath_*.csv (a header when new).
bool write_wellpath_training(const std::string& dir, const WellpathResult& r, std::string& err);

}  // namespace probe_eval
