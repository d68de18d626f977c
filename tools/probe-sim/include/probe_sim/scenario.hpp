#pragma once
// Scenario description: motion, disturbances, sensor parameters. Read from a
// TOML file (schema in README.md); the built-in scenarios are such files in
// tools/probe-sim/scenarios/. Host-only (exceptions are fine here).
#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "probe/line_source.hpp"
#include "probe_sim/imu_model.hpp"
#include "probe_sim/kinematics.hpp"
#include "probe_sim/magnet.hpp"
#include "probe_sim/profile.hpp"
#include "probe_sim/shock.hpp"
#include "probe_sim/tool_motion.hpp"

namespace probe::sim {

/// A scenario file problem: what() is one line "FILE: key 'K': problem".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ScenarioKind { kRig, kField, kTool };

/// Which constraints the fusion may use on the run (DESIGN.md §4): `rig` (the
/// arm's no-roll 2-DOF kinematics) or `tool` (none). The evaluator reads it;
/// the simulator itself does not depend on it.
enum class ScenarioMounting { kRig, kTool };

struct AxisSpec {
  double initial = 0.0;
  std::vector<AxisSegment> segments;
};

struct RigSpec {
  double rho_a_m = 0.4;   ///< IMU A from the centre of rotation (§4.1.3)
  double rho_b_m = 1.0;   ///< IMU B
  Vec3 stage_dir_ned{1, 0, 0};
  AxisSpec inclination_deg, azimuth_deg, stage_m;
  /// Hand tumble: roll of the probe about its own axis x_s (kinematics.hpp).
  AxisSpec roll_deg;
};

struct FieldSpec {
  int stations = 65;
  double spacing_m = 1.0;
  double separation_m = 0.6;     ///< D between IMU A and IMU B on the cart
  double first_rest_s = 20.0;    ///< at station 0 before the first move
  double move_s = 4.0;           ///< each 1 m move (quintic in arc length)
  double rest_s = 5.0;           ///< stop at each station
  CartPath path;
  double gnss_horizontal_sigma_m = 0.008;  ///< Trimble R10 (§5.2.4)
  double gnss_vertical_sigma_m = 0.015;
  double gnss_correlation_s = 5.0;         ///< Gauss-Markov correlation time
  double roll_measure_sigma_m = 0.003;     ///< per station reading
};

/// A number of a tool scenario that may be drawn per seed: the file gives a
/// number (lo = hi) or a range [lo, hi]; the simulator draws it uniformly from
/// the run seed (stream "tool.<key>") and the parameter file holds the draw.
struct Draw {
  double lo = 0.0, hi = 0.0;
  static Draw fixed(double v) { return {v, v}; }
  bool ranged() const { return hi != lo; }
  double value() const { return lo; }  ///< once resolved
};

enum class ToolChannel { kInclination, kAzimuth, kToolface, kNorth, kEast, kDown, kX0, kY0, kZ0 };
enum class ToolMotionKind { kMove, kRate, kOscillate };
/// How an oscillation's size is given: amplitude, peak rate or peak acceleration
/// (channel units, per s, per s^2); resolved to the amplitude.
enum class AmplitudeKind { kAmplitude, kRate, kAccel };

/// One [[tool.motion]] entry (README.md "Scenario files").
struct ToolMotionSpec {
  ToolChannel channel = ToolChannel::kToolface;
  ToolMotionKind kind = ToolMotionKind::kMove;
  double start_s = 0.0, end_s = 0.0;
  double ramp_s = 0.0;           ///< rate: rise and fall of the rate; oscillate: of the window
  Draw to;                       ///< move
  bool wrap = false;             ///< move (angles): the short way to `to` modulo 360
  Blend blend = Blend::kQuintic; ///< move
  Draw rate;                     ///< rate: deg/s or m/s (rate_rpm in the file: x 6)
  Draw stick_slip, stick_slip_hz, stick_slip_phase_deg;
  Draw freq_hz, phase_deg, amplitude;  ///< oscillate
  AmplitudeKind amplitude_kind = AmplitudeKind::kAmplitude;
};

/// kind = "tool": the general rigid body (tool_motion.hpp).
struct ToolSpec {
  Vec3 lever_a_m{-0.3, 0.0, 0.0};  ///< IMU A from the reference point, sensor axes
  Vec3 lever_b_m{0.3, 0.0, 0.0};   ///< IMU B
  Draw initial_inclination_deg = Draw::fixed(90.0);  ///< x_s from Up (file convention)
  Draw initial_azimuth_deg = Draw::fixed(0.0);
  Draw initial_toolface_deg = Draw::fixed(0.0);
  /// md_m: "none" (empty) or "axial" (initial_md_m + the reference point's
  /// travel along x_s of t = 0, times the stretch).
  bool md_axial = false;
  double initial_md_m = 0.0;
  std::vector<ToolMotionSpec> motion;
};

/// Draws every range of the tool spec from the run seed and turns oscillation
/// sizes into amplitudes; the result has no ranges left.
ToolSpec resolve_tool_spec(const ToolSpec& spec, uint64_t seed);
/// The kinematics of a resolved tool spec.
ToolMotion tool_motion_of(const ToolSpec& resolved);

struct Scenario {
  std::string name;
  std::string description;
  std::string source;            ///< file it was read from
  ScenarioKind kind = ScenarioKind::kRig;
  ScenarioMounting mounting = ScenarioMounting::kRig;  ///< default: tool for kind = "tool"
  double duration_s = 59.0;      ///< rig: as given; field: derived from the stations
  bool earth_rate = true;
  double latitude_deg = 51.08;   ///< Calgary
  double md_stretch_m_per_km = 0.0;  ///< drill-string stretch error (|x| <= 2.5)
  // Earth field (DESIGN.md §4, Calgary): total and horizontal, pointing down.
  double field_total_nT = 56125.0;
  double field_horizontal_nT = 16115.0;
  RigSpec rig;
  FieldSpec field;
  ToolSpec tool;
  std::vector<MagnetSpec> magnets;
  std::vector<FieldOffsetSpec> field_offsets;
  ShockModelSpec shock_model;
  std::vector<ShockHit> shocks;
  std::array<UnitSpec, 2> units{default_unit_spec(0), default_unit_spec(1)};
};

/// Read a scenario file. Throws ScenarioError. The file is read line by
/// line (probe/line_source.hpp) and refused past kScenarioFileLimits: one
/// line naming the file and the line, quoting none of it.
Scenario load_scenario_file(const std::string& path);
/// A scenario is a few kilobytes of TOML: 1 MiB in all, 64 KiB a line.
inline constexpr probe::TextFileLimits kScenarioFileLimits{1u << 20, 65536, "a scenario file"};
/// Parse TOML text (`origin` names it in errors). Throws ScenarioError.
Scenario parse_scenario(const std::string& text, const std::string& origin);
/// The complete parameter set as a scenario file that reproduces the run
/// (sigma-drawn per-unit constants already folded in by the caller).
std::string scenario_to_toml(const Scenario& s, uint64_t seed);

/// Where the built-in scenario files are: $PROBE_SIM_SCENARIOS, then
/// <exe>/../share/probe-sim/scenarios, then the source tree.
std::vector<std::string> scenario_search_dirs();
/// NAME (built-in) or a path to a .toml file. Throws ScenarioError.
std::string find_scenario(const std::string& name_or_path);
/// Names of the built-in scenarios (NAME.toml in the first dir that has any).
std::vector<std::string> list_scenarios();

}  // namespace probe::sim
