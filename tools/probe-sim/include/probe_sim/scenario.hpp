#pragma once
// Scenario description: motion, disturbances, sensor parameters. Read from a
// TOML file (schema in README.md); the built-in scenarios are such files in
// tools/probe-sim/scenarios/. Host-only (exceptions are fine here).
#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "probe_sim/imu_model.hpp"
#include "probe_sim/kinematics.hpp"
#include "probe_sim/magnet.hpp"
#include "probe_sim/profile.hpp"
#include "probe_sim/shock.hpp"

namespace probe::sim {

/// A scenario file problem: what() is one line "FILE: key 'K': problem".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ScenarioKind { kRig, kField };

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

struct Scenario {
  std::string name;
  std::string description;
  std::string source;            ///< file it was read from
  ScenarioKind kind = ScenarioKind::kRig;
  double duration_s = 59.0;      ///< rig: as given; field: derived from the stations
  bool earth_rate = true;
  double latitude_deg = 51.08;   ///< Calgary
  double md_stretch_m_per_km = 0.0;  ///< drill-string stretch error (|x| <= 2.5)
  // Earth field (DESIGN.md §4, Calgary): total and horizontal, pointing down.
  double field_total_nT = 56125.0;
  double field_horizontal_nT = 16115.0;
  RigSpec rig;
  FieldSpec field;
  std::vector<MagnetSpec> magnets;
  ShockModelSpec shock_model;
  std::vector<ShockHit> shocks;
  std::array<UnitSpec, 2> units{default_unit_spec(0), default_unit_spec(1)};
};

/// Read a scenario file. Throws ScenarioError.
Scenario load_scenario_file(const std::string& path);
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
