#pragma once
// Scenario families: recipes that draw one complete Scenario from a seed
// (README.md "Scenario families"). A family randomises the motion, the
// magnetic disturbances, the hits, the temperature and the residual unit
// constants within physical ranges; the draw is an ordinary Scenario, so the
// simulator, the params file and probe-eval take it unchanged.
//
// Determinism: every number comes from RandomStream (rng.hpp: mt19937_64,
// whose sequence the C++ standard fixes, and our own uniform mapping), never
// from a std distribution, so one (family, seed) gives one scenario on every
// machine whose libm sin/cos/sqrt agree.
//
// Splits: a family is for training (and any tuning) or held out (only
// measured). Seeds below kHeldOutSeedBase are training seeds of any family;
// the held-out measurements use seeds from kHeldOutSeedBase up.
#include <cstdint>
#include <string>
#include <vector>

#include "probe_sim/scenario.hpp"

namespace probe::sim {

enum class FamilySplit { kTraining, kHeldOut };

struct FamilyInfo {
  const char* name;
  ScenarioKind kind;   ///< kTool or kRig
  FamilySplit split;
  const char* description;
};

/// Seeds >= this are never used for training or tuning (held-out seeds).
constexpr uint64_t kHeldOutSeedBase = 1000000;

/// Every family, training ones first.
const std::vector<FamilyInfo>& scenario_families();
/// The family called `name`, or nullptr.
const FamilyInfo* find_family(const std::string& name);

/// Draws the family's scenario for `seed`. The result is what reading its
/// scenario_to_toml() text gives (it passes every check of parse_scenario),
/// named after the family, with `source` "family NAME seed N". Throws
/// ScenarioError for an unknown family (one line listing the known ones).
Scenario draw_family(const std::string& name, uint64_t seed);

}  // namespace probe::sim
