#pragma once
// probe-train's command line (DESIGN.md §6), callable from tests.
//
//   probe-train fit --data D.csv|synthetic:NAME[:seed=N][:n=N] --inputs x1,x2 --target y
//                   [--method cluster|grid] [--rules R] [--mfs M] [--radius r] [--seed N]
//                   [--epochs N] [--patience N] [...] --name NAME --out-dir DIR [--quiet]
//   probe-train --verify     [--manifest F] [--models-dir D] [--repo R]
//   probe-train --regenerate [--manifest F] [--models-dir D] [--repo R]
//
// Exit status: 0 ok; 1 data the trainer cannot use, I/O failure, or --verify
// found a difference; 2 bad arguments. Every failure is one line on stderr.
#include <string>
#include <vector>

#include "probe_train/export.hpp"

namespace probe_train {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

int run(int argc, char** argv);

/// One manifest line ("fit --data ... --name N", '#' comments) parsed into a
/// spec; throws Error on a bad line.
FitSpec parse_fit_line(const std::string& line);

/// Reads a manifest: one FitSpec per non-comment line.
std::vector<FitSpec> read_manifest(const std::string& path);

/// Writes DIR/NAME.hpp and DIR/NAME.fis for a fitted spec.
void write_outputs(const FitSpec& spec, const FitOutcome& out, const std::string& dir);

}  // namespace probe_train
