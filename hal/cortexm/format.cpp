// Allocation-free formatting. Everything is float/integer arithmetic the M4F
// does in hardware (or libgcc's 64-bit division); no double, no libm.
#include "cortexm/format.hpp"

namespace cortexm {
namespace {

constexpr uint32_t kPow10[] = {1, 10, 100, 1'000, 10'000, 100'000, 1'000'000};
constexpr unsigned kMaxDecimals = 6;  // float carries ~7 significant digits
// Fixed notation up to here; beyond, the integer part no longer fits the
// digits a float can hold and d.ddde+NN is clearer.
constexpr float kFixedLimit = 1e9f;

}  // namespace

Formatter::Formatter(char* buf, size_t cap) : buf_(buf), cap_(cap) {
  if (cap_ > 0) buf_[0] = '\0';
}

void Formatter::clear() {
  len_ = 0;
  truncated_ = false;
  if (cap_ > 0) buf_[0] = '\0';
}

Formatter& Formatter::chr(char c) {
  if (len_ + 1 < cap_) {
    buf_[len_++] = c;
    buf_[len_] = '\0';
  } else {
    truncated_ = true;
  }
  return *this;
}

Formatter& Formatter::str(const char* s) {
  if (s == nullptr) return str("(null)");
  while (*s != '\0') chr(*s++);
  return *this;
}

void Formatter::digits(uint64_t v, unsigned min_digits) {
  char tmp[20];  // UINT64_MAX has 20 digits
  unsigned n = 0;
  // 32-bit division where it suffices: 64-bit division is a libgcc call.
  while (v > UINT32_MAX) {
    tmp[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  }
  auto v32 = static_cast<uint32_t>(v);
  do {
    tmp[n++] = static_cast<char>('0' + v32 % 10);
    v32 /= 10;
  } while (v32 != 0);
  for (unsigned i = n; i < min_digits; ++i) chr('0');
  while (n > 0) chr(tmp[--n]);
}

Formatter& Formatter::dec_unsigned(uint64_t v) {
  digits(v, 1);
  return *this;
}

Formatter& Formatter::dec_signed(int64_t v) {
  // Magnitude through unsigned arithmetic: -INT64_MIN overflows int64_t.
  uint64_t m = static_cast<uint64_t>(v);
  if (v < 0) {
    chr('-');
    m = 0 - m;
  }
  digits(m, 1);
  return *this;
}

Formatter& Formatter::hex(uint32_t v, unsigned min_digits) {
  char tmp[8];
  unsigned n = 0;
  do {
    const uint32_t d = v & 0xFu;
    tmp[n++] = static_cast<char>(d < 10 ? '0' + d : 'A' + (d - 10));
    v >>= 4;
  } while (v != 0);
  for (unsigned i = n; i < min_digits; ++i) chr('0');
  while (n > 0) chr(tmp[--n]);
  return *this;
}

// Integer and scaled fractional part of a >= 0 (finite, a < kFixedLimit),
// rounded half up at `decimals` digits.
namespace {

struct Fixed {
  uint32_t ip;
  uint32_t frac;
};

Fixed split(float a, unsigned decimals) {
  const uint32_t scale = kPow10[decimals];
  auto ip = static_cast<uint32_t>(a);
  // a - ip is exact in float (ip is a's own integer part), so the only
  // rounding is the scaled fraction's, well below one unit of the last digit.
  const float frac = a - static_cast<float>(ip);
  auto f = static_cast<uint32_t>(frac * static_cast<float>(scale) + 0.5f);
  if (f >= scale) {  // 0.9996 at 3 decimals: carry into the integer part
    f -= scale;
    ++ip;
  }
  return {ip, f};
}

}  // namespace

void Formatter::fixed_magnitude(float a, unsigned decimals) {
  const Fixed x = split(a, decimals);
  digits(x.ip, 1);
  if (decimals > 0) {
    chr('.');
    digits(x.frac, decimals);
  }
}

Formatter& Formatter::fixed(float v, unsigned decimals) {
  if (decimals > kMaxDecimals) decimals = kMaxDecimals;
  if (__builtin_isnan(v)) return str("nan");
  if (__builtin_isinf(v)) return str(v < 0.0f ? "-inf" : "inf");
  const bool neg = v < 0.0f;
  float a = neg ? -v : v;
  if (a < kFixedLimit) {
    // Sign only if something non-zero is printed: no "-0.000".
    const Fixed x = split(a, decimals);
    if (neg && (x.ip != 0 || x.frac != 0)) chr('-');
    fixed_magnitude(a, decimals);
    return *this;
  }
  // Scientific: bring the mantissa into [1, 10). Each division rounds, so the
  // mantissa's last digit can be off by one for huge values; display only.
  int exp10 = 0;
  while (a >= 10.0f) {
    a /= 10.0f;
    ++exp10;
  }
  // Rounding to `decimals` can carry to 10.000: renormalise.
  if (split(a, decimals).ip >= 10) {
    a /= 10.0f;
    ++exp10;
  }
  if (neg) chr('-');
  fixed_magnitude(a, decimals);
  chr('e').chr('+');
  digits(static_cast<uint64_t>(exp10), 2);
  return *this;
}

}  // namespace cortexm
