// Explicit instantiations of the inference for typical model sizes, so that
// every build of the anfis library (host and Cortex-M4F, -Werror in CI)
// compiles the templates of sugeno.hpp, and the M4 object shows their code
// size and instruction count (anfis/README.md). Unused ones are dropped at
// link time (--gc-sections).
#include "anfis/sugeno.hpp"

namespace anfis {

template class Model<1, 5, 5>;    // one input, 5 clustered rules
template class Model<3, 15, 5>;   // three inputs, 5 clustered rules (thesis: ~5 rules per model)
template class Model<6, 30, 5>;   // six inputs (an SLF error model's relative differences), 5 rules
template class Model<2, 8, 16>;   // 2 inputs, 4 x 4 grid

}  // namespace anfis
