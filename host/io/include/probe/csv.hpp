#pragma once
// Sample and truth CSV files (DESIGN.md §5, contract). Host-only.
// Readers never throw: they return an error with the file, line and reason.
#include <array>
#include <cstdio>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "probe/output_file.hpp"

namespace probe {

/// One IMU's values in one row, in its own sensor axes.
struct UnitSample {
  std::array<double, 3> gyro_dps{};
  std::array<double, 3> accel_g{};
  std::array<double, 3> mag_mgauss{};
  double temp_c = 0.0;
};

/// One 204.8 Hz tick of the sample CSV. A unit that is absent has no value.
struct SampleRow {
  double t_s = 0.0;
  std::optional<UnitSample> a;
  std::optional<UnitSample> b;
  std::optional<double> md_m;
};

/// One row of the truth CSV.
struct TruthRow {
  double t_s = 0.0;
  double azimuth_deg = 0.0;
  double inclination_deg = 0.0;
  std::array<double, 3> a_ned_m{};
  std::array<double, 3> b_ned_m{};
  /// Dynamic (gravity-free) acceleration of each IMU in its own sensor axes,
  /// g: the extension columns a_dyn_x_g..b_dyn_z_g after b_d_m (the
  /// acceleration-correction teaching signal, thesis §3.3.2). False when the
  /// file has no such columns.
  bool have_dyn = false;
  std::array<double, 3> a_dyn_g{};
  std::array<double, 3> b_dyn_g{};
  /// Tool file (DESIGN.md §5): the row carries toolface_deg and valid, and
  /// azimuth_deg is the tool-axis azimuth (a rig file's is the rig theta_z).
  bool tool_form = false;
  double toolface_deg = 0.0;  ///< gravity toolface, [0, 360) (tool files)
  bool valid = true;          ///< tool file's valid column: false = no reference, not scored
  /// Per unit: false where the file's position cells are empty (unknown, not scored).
  std::array<bool, 2> have_position{true, true};
};

/// The exact headers of the contract.
extern const char* const kSampleHeader;
extern const char* const kTruthHeader;
/// The truth CSV's extension columns (written after kTruthHeader, read when present).
extern const char* const kTruthDynHeader;
/// The tool file's two columns after kTruthHeader ("toolface_deg,valid").
extern const char* const kTruthToolHeader;

struct CsvError {
  std::string message;  ///< one line: "FILE:LINE: reason"
};

/// Both readers take a plain or a gzip-compressed file (told by its first
/// two bytes, 1f 8b, not by its name); a truncated or corrupt gzip is an
/// error like any other. Errors name the file, the line and, for a bad cell,
/// the column by its header name ("T.csv:17: column toolface_deg is not a
/// finite number: 'x'").
///
/// Read a whole sample CSV. Checks the header, column count, numbers, that
/// time increases strictly, and that a unit's ten columns are all present or
/// all empty on each row. Extra columns after md_m are allowed and ignored (so
/// a probe-fw --out file reads back as samples).
bool read_sample_csv(const std::string& path, std::vector<SampleRow>& rows, CsvError& err);

/// Bounds on a sample file's times. A 204.8 Hz file steps 1/204.8 s; a step
/// of minutes or years is a broken file, and a tool that runs the firmware
/// over it would tick through every moment of the gap.
struct SampleTimeLimits {
  /// Longest step allowed between consecutive rows, s (probe-fw and
  /// probe-eval --max-gap). A longer one is refused naming its line.
  double max_gap_s = 1.0;
  /// The simulated board powers on just before t = 0 and ticks up to the
  /// first row: set, the first row's t_s must lie in [0, max_gap_s] (the
  /// tools that run the firmware over the file); unset, anywhere.
  bool first_row_from_zero = false;
};
/// Every row's t_s must also lie within +-kMaxSampleTimeS (the firmware's
/// clock counts int64 nanoseconds).
inline constexpr double kMaxSampleTimeS = 1.0e9;
bool read_sample_csv(const std::string& path, std::vector<SampleRow>& rows, CsvError& err,
                     const SampleTimeLimits& limits);
/// Read a whole truth CSV, rig or tool form (DESIGN.md §5). The header starts
/// with kTruthHeader; "toolface_deg,valid" right after it makes a tool file
/// (TruthRow::tool_form; valid must be 0 or 1), and kTruthDynHeader after
/// that (or after kTruthHeader in a rig file) is read as the extension
/// columns (all six empty on a row: have_dyn false). Other extra columns are
/// ignored. A unit's three position cells all empty: have_position false
/// (either form); some empty: an error. Time must increase strictly.
bool read_truth_csv(const std::string& path, std::vector<TruthRow>& rows, CsvError& err);

/// Writers: shortest round-trip formatting ("%.9g"); empty cells for absent
/// values. `extra_header` (e.g. ",azimuth_deg,...") is appended to the header
/// and `extra` cells to each row by the caller via write_sample_row's suffix.
/// Rows go to a temporary file beside the target (probe/output_file.hpp):
/// close() puts it under its name; a writer destroyed without close() (a
/// failed run) leaves the target as it was.
class SampleCsvWriter {
 public:
  bool open(const std::string& path, const std::string& extra_header, CsvError& err);
  void write(const SampleRow& row, const std::string& extra_cells = {});
  bool close(CsvError& err);
  /// Drop the rows written: the target keeps what it had.
  void discard() { out_.discard(); }

 private:
  OutputFile out_;
};

class TruthCsvWriter {
 public:
  /// with_dyn: also the extension columns kTruthDynHeader (probe-sim
  /// --truth-dyn); without, the header is exactly DESIGN.md §5's.
  /// tool_form: the tool-file columns toolface_deg,valid after the position
  /// columns (before the extension columns). Either form writes empty
  /// position cells where a row's have_position is false.
  bool open(const std::string& path, CsvError& err, bool with_dyn = false, bool tool_form = false);
  void write(const TruthRow& row);
  bool close(CsvError& err);
  void discard() { out_.discard(); }

 private:
  OutputFile out_;
  bool with_dyn_ = false;
  bool tool_form_ = false;
};

}  // namespace probe
