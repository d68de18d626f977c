#pragma once
// Shared helpers for the well-path tests: run probe-wellpath, read CSVs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "test_common/run_tool.hpp"
#include "test_common/temp_dir.hpp"

namespace wptest {

namespace fs = std::filesystem;

inline fs::path wells_dir() { return fs::path(PROBE_WELLS_DIR); }

using TempDir = test_common::TempDir;
using RunResult = test_common::ToolResult;
using test_common::slurp;

/// Runs the real binary with the given arguments (each one word).
inline RunResult run_tool(const std::vector<std::string>& args) { return test_common::run_tool(PROBE_WELLPATH_BIN, args); }

/// A numeric CSV: header names and rows (empty cells read as NaN).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
};

inline Csv parse_csv(const std::string& text) {
  Csv c;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream ls(line);
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    if (c.header.empty()) {
      c.header = cells;
      continue;
    }
    std::vector<double> row;
    for (const auto& s : cells) row.push_back(s.empty() ? std::nan("") : std::strtod(s.c_str(), nullptr));
    c.rows.push_back(row);
  }
  return c;
}

inline Csv read_csv(const fs::path& p) { return parse_csv(slurp(p)); }

}  // namespace wptest
