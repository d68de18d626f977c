#pragma once
// What probe-train writes: the generated C++ table (anfis::Table, consumed by
// anfis/include/anfis/sugeno.hpp) and the MATLAB-style .fis file (read by
// MATLAB's readfis and fuzzylite's FisImporter), and the fit that makes them.
#include <cstdint>
#include <string>
#include <vector>

#include "probe_train/dataset.hpp"
#include "probe_train/fis.hpp"
#include "probe_train/train.hpp"

namespace probe_train {

/// The coverage description written beside a model (fit --coverage-cells):
/// an occupancy grid over the inputs of every data row (anfis/coverage.hpp).
struct CoverageSpec {
  std::vector<int> cells;             ///< per input; empty: no coverage file
  std::vector<std::string> circular;  ///< inputs that are angles in degrees (period 360, cells from 0)
  int min_rows = 5;                   ///< rows a cell needs to count as covered
  bool enabled() const { return !cells.empty(); }
};

/// Everything that determines one model (one manifest line).
struct FitSpec {
  std::string data;  ///< CSV path (relative to the repo in the manifest) or synthetic:...
  std::vector<std::string> inputs;
  std::string target;
  StructureOptions structure;
  TrainOptions train;
  std::uint64_t seed = 1;  ///< split and clustering subset
  std::string name;        ///< C++ identifier: file name and symbol
  CoverageSpec coverage;
};

struct FitOutcome {
  Dataset data;
  Eigen::Index train_rows = 0, validation_rows = 0;
  StructureInfo structure;
  TrainResult result;
};

/// The canonical command that reproduces `spec` (every option spelled out,
/// no --out-dir): recorded in the generated files and used by --verify.
std::string canonical_command(const FitSpec& spec);

/// Loads the data (relative CSV paths against base_dir), splits 5:1, builds
/// the initial structure and trains. Throws Error for data it cannot use.
FitOutcome fit(const FitSpec& spec, const std::string& base_dir, const Progress& progress = {});

/// Float printed so it round-trips (%.9g), as a C++ float literal ("2.0f").
std::string float_literal(double v);

/// Estimated float operations per call of anfis::Model (anfis/README.md).
struct CallCost {
  long flops = 0, divisions = 0;
};
/// slope2: every b == 2, layer 1 without log2/exp2 (anfis::Model::slope2()).
CallCost call_cost(int inputs, int mfs, int rules, bool slope2 = false);

std::string header_text(const FitSpec& spec, const FitOutcome& out);
/// NAME_coverage.hpp (an anfis::Coverage, anfis/include/anfis/coverage.hpp);
/// only for a spec with coverage.enabled(). Throws Error for a bad spec.
std::string coverage_text(const FitSpec& spec, const FitOutcome& out);
/// The files one spec writes: NAME.hpp, NAME.fis and, with coverage, NAME_coverage.hpp.
std::vector<std::string> output_files(const FitSpec& spec);
std::string fis_text(const Fis& f);

/// True if `name` is a C identifier (letters, digits, '_', not starting with a digit).
bool valid_name(const std::string& name);

}  // namespace probe_train
