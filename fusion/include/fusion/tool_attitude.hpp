#pragma once
// The tool's attitude in the borehole convention (DESIGN.md §4): what one
// full-attitude estimate (a sensor -> NED rotation) reports, per IMU and for
// the tool. The estimator that fills it is fusion/ahrs.hpp; the fusion of
// both units is ToolFusion (fusion/ahrs.hpp). Probe path: no heap.
#include <array>
#include <cstdint>

namespace fusion {

/// Which constraints the fusion may use (DESIGN.md §4): `kRig` the lab arm's
/// no-roll 2-DOF kinematics (the thesis's sources and SLF), `kTool` none (a
/// rolling, rotating, freely moving tool: the full-attitude filters).
enum class Mounting : uint8_t { kRig, kTool };
/// "rig" / "tool"; "?" out of range.
const char* name(Mounting m);
/// Parses "rig" or "tool"; false (m unchanged) otherwise.
bool parse_mounting(const char* text, Mounting& m);

/// One attitude estimate's angles. Inclination is the angle of x_s from Up
/// (0 = x_s up, 90 = horizontal, as in files; the MWD value is 180 minus it).
/// Azimuth is the tool-axis heading atan2(x_E, x_N) plus the declination.
/// Gravity toolface is atan2(x_s . (h x z_s), h . z_s) with h the high side;
/// azimuth and gravity toolface are not valid within 5 deg of vertical, where
/// the magnetic toolface serves instead.
struct ToolAngles {
  float inclination_deg = 0.0f;
  float azimuth_deg = 0.0f;
  float toolface_deg = 0.0f;
  float magnetic_toolface_deg = 0.0f;
  bool inclination_valid = false;
  bool azimuth_valid = false;
  bool toolface_valid = false;
  bool magnetic_toolface_valid = false;
  /// 1-sigma uncertainty of each angle, deg (the filter's own estimate).
  float sigma_inclination_deg = 0.0f;
  float sigma_azimuth_deg = 0.0f;
  float sigma_toolface_deg = 0.0f;
};

}  // namespace fusion
