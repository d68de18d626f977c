#pragma once
// The qemu self-tests' checks: one "ok   <what>" or "FAIL <what>" line on the
// semihosting console each, counted; the image ends with its verdict.
#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"

namespace cortexm_test {

inline int g_failures = 0;

inline void check(bool ok, const char* what) {
  cortexm::Text<96> t;
  t.str(ok ? "ok   " : "FAIL ").str(what);
  cortexm::semihost::write_line(t.c_str());
  if (!ok) ++g_failures;
}

}  // namespace cortexm_test
