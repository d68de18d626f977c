#pragma once
// The board's probe.toml read from its file (hal/linux parses the text).
// Host-only; header-only: whoever includes it links hal_linux and probe_io.
#include <optional>
#include <string>

#include "hal/linux/config.hpp"
#include "probe/line_source.hpp"
#include "probe/number_text.hpp"

namespace probe {

/// probe.toml is a few kilobytes: 1 MiB in all, 64 KiB a line.
inline constexpr TextFileLimits kBoardConfigLimits{1u << 20, 65536, "a probe.toml board configuration"};

/// Read (line by line, within kBoardConfigLimits), check that it can be TOML
/// (toml_text_problem) and parse a board configuration file. nullopt with `err` one line: "probe.toml: No such
/// file or directory", "probe.toml:1: a line longer than 65536 bytes (...)",
/// or the parser's.
inline std::optional<hal::linux_io::BoardConfig> load_board_config(const std::string& path, std::string& err) {
  std::string text;
  if (!read_text_file(path, kBoardConfigLimits, text, err)) return std::nullopt;
  if (const std::string why = toml_text_problem(text); !why.empty()) {
    err = path + ": " + why + " (not TOML)";
    return std::nullopt;
  }
  auto cfg = hal::linux_io::parse_board_config(text, path, err);
  // The parser's messages may carry toml++'s view of the text: one line.
  if (!cfg) err = quote_text(err, 400);
  return cfg;
}

}  // namespace probe
