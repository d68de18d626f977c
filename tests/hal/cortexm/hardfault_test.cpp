// Executes a permanently undefined instruction: UsageFault (UNDEFINSTR),
// escalated to HardFault because the configurable faults are not enabled.
#include "cortexm/semihost.hpp"

int main() {
  cortexm::semihost::write_line("hardfault_test: executing udf");
  asm volatile("udf #0");
  cortexm::semihost::write_line("hardfault_test: still running (wrong)");
  return 0;
}
