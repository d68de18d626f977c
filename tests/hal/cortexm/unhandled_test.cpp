// Pends PendSV, which this image installs no handler for.
#include <cstdint>

#include "cortexm/scs.hpp"
#include "cortexm/semihost.hpp"

int main() {
  cortexm::semihost::write_line("unhandled_test: pending PendSV");
  constexpr uint32_t kIcsrPendSvSet = 1u << 28;
  cortexm::scs::reg(cortexm::scs::kIcsr) = kIcsrPendSvSet;
  asm volatile("dsb\n\tisb" ::: "memory");
  cortexm::semihost::write_line("unhandled_test: still running (wrong)");
  return 0;
}
