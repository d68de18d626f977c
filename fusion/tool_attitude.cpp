#include "fusion/tool_attitude.hpp"

namespace fusion {

const char* name(Mounting m) {
  switch (m) {
    case Mounting::kRig: return "rig";
    case Mounting::kTool: return "tool";
  }
  return "?";
}

bool parse_mounting(const char* text, Mounting& m) {
  if (text == nullptr) return false;
  auto same = [text](const char* want) {
    const char* p = text;
    while (*want != '\0' && *p == *want) { ++p; ++want; }
    return *want == '\0' && *p == '\0';
  };
  if (same("rig")) { m = Mounting::kRig; return true; }
  if (same("tool")) { m = Mounting::kTool; return true; }
  return false;
}

}  // namespace fusion
