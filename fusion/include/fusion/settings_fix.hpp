#pragma once
// The settings check of the filters' init(): a value that fails its test
// takes its default, and the check remembers that it replaced one (the
// caller reports kSettingsAdjusted).
#include <cstdint>

#include "fusion/angles.hpp"

namespace fusion {

struct SettingsFix {
  bool adjusted = false;
  /// v becomes def unless ok.
  void operator()(float& v, float def, bool ok) {
    if (!ok) {
      v = def;
      adjusted = true;
    }
  }
  void operator()(uint32_t& v, uint32_t def, bool ok) {
    if (!ok) {
      v = def;
      adjusted = true;
    }
  }
};

/// Finite, above zero and at most max.
inline bool positive_finite(float v, float max) { return finite(v) && v > 0.0f && v <= max; }

}  // namespace fusion
