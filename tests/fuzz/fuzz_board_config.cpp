// libFuzzer target: the board's probe.toml parser (hal/linux/src/config.cpp),
// what probe-fw --hal linux --config reads before it opens any device.
// Seeded with hal/linux/probe.example.toml (run.sh).
// Input: byte 0 is the mode (only 0: the rest is the file's text, written
// to a file and read as probe-fw reads it, probe::load_board_config).
// Checks, and traps when one breaks:
//  1. a refusal is one line naming the file, quoting at most ~80 characters
//     of it, and no exception escapes;
//  2. an accepted file names the SPI device of every fitted unit, keeps the
//     SPI clock within (0, 2 MHz], has finite geometry with d_m = rho_b_m -
//     rho_a_m, a decimation in 1..1024, and its [settings] text is TOML (a
//     table of tables); parsing the same text twice gives the same result.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstddef>
#include <cstdint>
#include <string>

#include <toml++/toml.h>

#include "hal/linux/config.hpp"
#include "probe/board_config_file.hpp"

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

void check_refusal(const std::string& err, const std::string& source, const std::string& input) {
  check(err.rfind(source, 0) == 0);
  check(err.find('\n') == std::string::npos);
  check(err.size() < source.size() + 400);
  if (input.size() >= 100) {
    for (size_t at = 0; at + 100 <= input.size(); at += 50) check(err.find(input.substr(at, 100)) == std::string::npos);
  }
}

const std::string& path() {
  // In run.sh's work folder (FUZZ_WORK), one file per process.
  const char* dir = std::getenv("FUZZ_WORK");
  static const std::string p = std::string(dir ? dir : ".") + "/fuzz_board_config_" + std::to_string(getpid()) + ".toml";
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0 || data[0] != 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  {
    std::FILE* f = std::fopen(path().c_str(), "wb");
    check(f != nullptr);
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
  }
  std::string err;
  std::optional<hal::linux_io::BoardConfig> cfg;
  try {
    cfg = probe::load_board_config(path(), err);
  } catch (...) {
    check(false);
  }
  if (!cfg) {
    check_refusal(err, path(), text);
    return 0;
  }
  for (const auto& u : cfg->unit) check(!u.fitted || !u.spi.empty());
  check(cfg->spi_max_speed_hz > 0 && cfg->spi_max_speed_hz <= 2'000'000);
  check(std::isfinite(cfg->rho_a_m) && std::isfinite(cfg->rho_b_m) && cfg->d_m == cfg->rho_b_m - cfg->rho_a_m);
  check(cfg->output_decimation >= 1 && cfg->output_decimation <= 1024);
  std::string err2;
  const auto again = hal::linux_io::parse_board_config(text, path(), err2);
  check(again.has_value() && again->settings_toml == cfg->settings_toml && again->unit[0].spi == cfg->unit[0].spi &&
        again->unit[1].spi == cfg->unit[1].spi && again->calibration_file == cfg->calibration_file);
  if (!cfg->settings_toml.empty()) {
    // The kept [settings] text is TOML: a table of tables.
    try {
      const toml::table t = toml::parse(cfg->settings_toml);
      for (const auto& [k, v] : t) check(v.is_table());
    } catch (...) {
      check(false);
    }
  }
  return 0;
}
