// Prints known values through cortexm::Formatter; format_test.expected holds
// the exact text. Inputs go through volatile so the M4F computes them at run
// time (with the FPU the reset handler enabled) rather than the compiler.
#include <cstdint>
#include <limits>

#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"

namespace {

void fixed(float v, unsigned decimals) {
  volatile float in = v;
  cortexm::Text<48> t;
  t.str("fixed ").dec(decimals).str(": ").fixed(in, decimals);
  cortexm::semihost::write_line(t.c_str());
}

template <typename T>
void dec(T v) {
  volatile T in = v;
  cortexm::Text<48> t;
  t.str("dec: ").dec(static_cast<T>(in));
  cortexm::semihost::write_line(t.c_str());
}

void hex(uint32_t v, unsigned digits) {
  cortexm::Text<48> t;
  t.str("hex ").dec(digits).str(": ").hex(v, digits);
  cortexm::semihost::write_line(t.c_str());
}

}  // namespace

int main() {
  fixed(3.14159f, 3);
  fixed(-0.5f, 1);
  fixed(0.0f, 3);
  fixed(-0.0f, 2);
  fixed(-0.0001f, 3);      // rounds to zero: no sign
  fixed(999.9996f, 3);     // carry into the integer part
  fixed(1234.5678f, 2);
  fixed(1.5f, 0);          // half away from zero
  fixed(-2.5f, 0);
  fixed(9.81f, 6);
  fixed(0.125f, 9);        // decimals clamp to 6
  fixed(123456789.0f, 1);  // float holds 123456792
  fixed(1e10f, 3);
  fixed(-3.4e38f, 2);
  fixed(std::numeric_limits<float>::quiet_NaN(), 3);
  fixed(std::numeric_limits<float>::infinity(), 3);
  fixed(-std::numeric_limits<float>::infinity(), 3);

  dec(0);
  dec(-1);
  dec(std::numeric_limits<int32_t>::min());
  dec(std::numeric_limits<uint32_t>::max());
  dec(std::numeric_limits<int64_t>::min());
  dec(std::numeric_limits<uint64_t>::max());
  dec(static_cast<int8_t>(-128));
  dec(static_cast<uint16_t>(65535));

  hex(0x9AF4, 4);
  hex(0, 1);
  hex(0xDEADBEEF, 1);
  hex(0xA, 4);

  cortexm::Text<8> small;
  small.str("abcdefghij");
  cortexm::Text<48> t;
  t.str("truncated: '").str(small.c_str()).str("' ").dec(small.truncated() ? 1 : 0);
  cortexm::semihost::write_line(t.c_str());

  cortexm::semihost::write_line("format_test: done");
  return 0;
}
