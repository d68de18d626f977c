#pragma once
// The board configuration file of `probe-fw --hal linux --config probe.toml`.
// The schema is documented key by key in hal/linux/probe.example.toml and in
// README.md. Loading checks everything before any device is touched: a
// missing key, a wrong type, an out-of-range value or an unknown key (a typo
// must not silently fall back to a default) gives ONE line naming the key:
//   "probe.toml: geometry.d_m: 12 is out of range (0, 10] m"
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "hal/linux/can.hpp"
#include "hal/linux/serial.hpp"

namespace hal::linux_io {

inline constexpr int kBoardUnits = 2;  ///< 0 = IMU A, 1 = IMU B

struct GpioLineConfig {
  bool present = false;
  std::string chip;     ///< "gpiochip0", a path, a label or a number (libgpiod lookup)
  unsigned offset = 0;
};

/// One tool-frame axis as a signed sensor axis: tool = sign · sensor[axis].
struct AxisMap {
  uint8_t axis = 0;  ///< 0 = x, 1 = y, 2 = z
  int8_t sign = 1;   ///< +1 or −1
};

/// Which constraints the fusion may use (fusion::Mounting, DESIGN.md §4):
/// the lab arm's no-roll kinematics, or none (a rolling, freely moving tool).
enum class FusionMounting : uint8_t { kRig, kTool };

enum class MountingConvention : uint8_t {
  kRig,       ///< inclination = encoder angle θy, 0 = arm up (thesis, DESIGN §4)
  kBorehole,  ///< inclination from vertical down, MWD convention (DESIGN §4)
};

struct UnitConfig {
  bool fitted = false;
  std::string spi;             ///< /dev/spidevB.C
  GpioLineConfig data_ready;   ///< required when fitted
  GpioLineConfig reset;        ///< optional (absent: software reset)
  std::array<AxisMap, 3> mounting{{{0, 1}, {1, 1}, {2, 1}}};  ///< tool x, y, z
};

struct GeomagneticConfig {
  float btotal_mgauss = 0.0f;    ///< [200, 700] (comms/commands.hpp ranges)
  float dip_deg = 0.0f;          ///< [−90, 90], positive down
  float declination_deg = 0.0f;  ///< [−180, 180], east positive
};

struct BoardConfig {
  std::string source;  ///< file name, for messages
  UnitConfig unit[kBoardUnits];
  uint32_t spi_max_speed_hz = 2'000'000;
  SerialConfig serial;
  GpioLineConfig serial_de;  ///< when serial.direction = "gpio"
  bool can_enabled = false;
  CanConfig can;
  /// [geometry]: IMU A and IMU B from the centre of rotation, and D, always
  /// consistent here (d_m = rho_b_m - rho_a_m, whichever keys were given).
  float rho_a_m = 0.4f;
  float rho_b_m = 1.0f;
  float d_m = 0.0f;
  /// [geometry] offset_*: each IMU's offset from the tool axis, [-0.5, 0.5] m
  /// (fusion::Geometry), 0 unless given.
  float offset_a_y_m = 0.0f, offset_a_z_m = 0.0f;
  float offset_b_y_m = 0.0f, offset_b_z_m = 0.0f;
  MountingConvention convention = MountingConvention::kBorehole;
  FusionMounting fusion = FusionMounting::kTool;  ///< [mounting] fusion, default tool
  GeomagneticConfig geomagnetic;
  uint16_t output_decimation = 8;  ///< telemetry every N ticks of 204.8 Hz, 1..1024
  /// [calibration] file: the calibration blob (fusion/calibration.hpp), a
  /// relative path taken from the config file's folder; empty: none
  /// configured (the probe runs uncalibrated, flagged).
  std::string calibration_file;
  /// [settings] (optional): the fusion and loop settings in the settings-file
  /// format (tools/common probe/settings_toml.hpp), kept here as TOML text
  /// (the table's content, its sub-tables at the top) for probe-fw to apply
  /// and check; empty without the table. This loader checks only that it is
  /// a table of tables.
  std::string settings_toml;
};

/// Parse TOML text; `source` names it in messages. nullopt with `err` set.
/// The file is read by host/io's probe::load_board_config
/// (probe/board_config_file.hpp: bounded, line by line, and checked to be
/// UTF-8 without control characters before it comes here).
std::optional<BoardConfig> parse_board_config(std::string_view text, const std::string& source, std::string& err);

}  // namespace hal::linux_io
