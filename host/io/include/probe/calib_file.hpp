#pragma once
// A calibration blob file named on a command line (probe-fw, probe-eval,
// probe-calib show). Host-only. A file that cannot be used is an error, never
// a silent fallback to the identity calibration: `--calib none` is the way
// to run without one.
#include <cstdint>
#include <string>
#include <vector>

#include "fusion/calibration.hpp"

namespace probe {

/// Reads `path` as exactly one blob (fusion/calibration.hpp: 324 bytes, 308
/// for version 1) that
/// parses. False with `err` one line naming the file and why: cannot open,
/// a directory, erased (calibration_missing), a bad magic, version, length,
/// CRC or parameters (calibration_corrupt), or bytes after the blob. Reads at
/// most one byte past a blob, whatever the file's size.
bool read_calibration_file(const std::string& path, std::vector<uint8_t>& bytes,
                           fusion::calib::CalibrationSet& set, std::string& err);

}  // namespace probe
