#pragma once
// Survey stations on measured-depth events: on an md event the probe takes
// a survey - the fused inclination and azimuth averaged over a still window
// where there is one - and appends the station to the running well path
// (wellpath.hpp SurveyPath: minimum curvature by default), which gives the
// station's position and dogleg severity to send up. The Fusion shape:
// Settings -> init -> request(md) / update(tick) -> result(). Probe path:
// float angles, double md and positions, no heap.
//
// Still window: `window_ticks` consecutive ticks in which the primary IMU
// turns slower than still_rate_dps and | |f| - 1 g | < still_accel_g.
// The azimuth mean is circular (a window dithering across 0/360 averages to
// ~0, not 180); the inclination mean is linear. If no still window comes
// within max_wait_ticks of the request, the station is taken from the last
// window_ticks ticks anyway and flagged kSurveyNotStill (a station is never
// silently dropped). Without valid angles the request times out as
// kSurveyNoAngles and no station is made.
//
// Angles are whatever convention the caller's path uses (MWD inclination
// 0 = down and the tool azimuth in a borehole; probe-wellpath's columns).
#include <cstdint>

#include "fusion/angles.hpp"
#include "mathf/vec3f.hpp"
#include "fusion/wellpath.hpp"

namespace fusion {

using mathf::Vec3f;

struct SurveyInput {
  float inc_deg = 0.0f;  ///< fused inclination for the path, [0, 180]
  float azi_deg = 0.0f;  ///< fused azimuth for the path
  bool angles_valid = false;
  float gyro_dps[3] = {0.0f, 0.0f, 0.0f};  ///< primary IMU, calibrated (still test)
  float accel_g[3] = {0.0f, 0.0f, 0.0f};
  bool imu_valid = false;
};

// Survey flag bits.
inline constexpr uint32_t kSurveyNotStill = 1u << 0;    ///< no still window in time: last window used
inline constexpr uint32_t kSurveyNoAngles = 1u << 1;    ///< no valid angles before the timeout: no station
inline constexpr uint32_t kSurveyRejected = 1u << 2;    ///< the well path refused the station (path_status says why)
inline constexpr uint32_t kSurveySuperseded = 1u << 3;  ///< a newer md event replaced a pending request
inline constexpr uint32_t kSurveyBadDepth = 1u << 4;    ///< the md of the request was not finite / out of range

struct SurveyResult {
  uint32_t sequence = 0;               ///< stations made so far (accepted or not)
  wellpath::Station station{};         ///< md, averaged inc and azi
  wellpath::Position position{};       ///< of the path after this station (unchanged if rejected)
  float dls_deg_30m = 0.0f;            ///< of the interval ending at this station
  bool dls_valid = false;              ///< a previous station exists and this one was accepted
  float inc_std_deg = 0.0f, azi_std_deg = 0.0f;  ///< spread over the window
  uint32_t samples = 0;                ///< ticks averaged
  wellpath::Status path_status = wellpath::Status::kOk;
  uint32_t flags = 0;
};

class SurveyTaker {
 public:
  struct Settings {
    uint32_t window_ticks = 205;          ///< ~1 s at 204.8 Hz
    uint32_t max_wait_ticks = 12288;      ///< 60 s
    float still_rate_dps = 2.0f;          ///< |w| per tick below this (ADIS16448: 0.27 deg/s noise)
    float still_accel_g = 0.02f;          ///< | |f| - 1 g | per tick below this (5 mg noise)
    wellpath::Method method = wellpath::Method::kMinimumCurvature;
    /// Tie-on: the first station sits at (tie_north_m, tie_east_m, tvd), tvd
    /// = tie_tvd_m, or the first station's md when tie_tvd_from_md (as
    /// probe-wellpath's default).
    double tie_north_m = 0.0, tie_east_m = 0.0, tie_tvd_m = 0.0;
    bool tie_tvd_from_md = true;
  };
  enum class Status : uint8_t { kOk, kSettingsAdjusted };

  Status init(const Settings& settings);
  /// A measured-depth event: take a survey at md_m. A pending request is
  /// replaced (kSurveySuperseded on the new one). False for a bad md.
  bool request(double md_m);
  /// Every tick. Returns true on the tick a station was made (result()).
  bool update(const SurveyInput& in);
  bool pending() const { return pending_; }
  const SurveyResult& result() const { return result_; }
  const wellpath::SurveyPath& path() const { return path_; }

 private:
  void finish(const CircularStats& az, const LinearStats& inc, uint32_t flags);
  Settings s_;
  wellpath::SurveyPath path_;
  SurveyResult result_;
  bool pending_ = false;
  double md_m_ = 0.0;
  uint32_t waited_ = 0, flags_ = 0;
  CircularStats still_az_, block_az_, last_block_az_;
  LinearStats still_inc_, block_inc_, last_block_inc_;
};

}  // namespace fusion
