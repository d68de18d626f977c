// Stack high-water mark: the reset handler fills the stack below its own frame
// with kStackPaint (cortexm_paint_stack); the lowest overwritten word marks the
// deepest use.
#include "cortexm/stack.hpp"

#include <cstdint>

#include "startup.hpp"

namespace cortexm {

size_t stack_size_bytes() {
  return static_cast<size_t>(reinterpret_cast<uintptr_t>(&__stack_top__) -
                             reinterpret_cast<uintptr_t>(&__stack_limit__));
}

size_t stack_high_water_bytes() {
  const uint32_t* p = &__stack_limit__;
  while (p < &__stack_top__ && *p == kStackPaint) ++p;
  return static_cast<size_t>(reinterpret_cast<uintptr_t>(&__stack_top__) -
                             reinterpret_cast<uintptr_t>(p));
}

}  // namespace cortexm
