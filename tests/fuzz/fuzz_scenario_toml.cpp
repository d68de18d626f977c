// libFuzzer target: probe-sim's scenario loader (tools/probe-sim/src/
// scenario.cpp), what probe-sim, probe-eval --scenario and the plots read.
// Seeded with every scenario file of the repository (run.sh).
// Input: byte 0 is the mode (only 0: the rest is the scenario text).
// Checks, and traps when one breaks:
//  1. parse_scenario throws ScenarioError and nothing else on a bad file,
//     and its message is one line naming the file, of bounded length;
//  2. an accepted scenario has a finite, positive duration; written back
//     (scenario_to_toml) it parses again, and writing that gives the same
//     text (the writer and the reader agree on every key).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "probe_sim/scenario.hpp"

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

void check_error(const std::string& m, const std::string& origin) {
  check(m.rfind(origin, 0) == 0);
  check(m.find('\n') == std::string::npos);
  check(m.size() < origin.size() + 400);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0 || data[0] != 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  const std::string origin = "fuzz.toml";
  probe::sim::Scenario sc;
  try {
    sc = probe::sim::parse_scenario(text, origin);
  } catch (const probe::sim::ScenarioError& e) {
    check_error(e.what(), origin);
    return 0;
  } catch (...) {
    check(false);
  }
  check(std::isfinite(sc.duration_s) && sc.duration_s > 0.0);
  const std::string once = probe::sim::scenario_to_toml(sc, 7);
  try {
    const probe::sim::Scenario again = probe::sim::parse_scenario(once, origin);  // the writer names its source in a comment
    check(probe::sim::scenario_to_toml(again, 7) == once);
  } catch (...) {
    check(false);
  }
  return 0;
}
