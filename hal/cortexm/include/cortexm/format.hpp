#pragma once
// Allocation-free text formatting for the MCU console: integers (decimal,
// hex) and floats in fixed notation. Replaces printf, whose newlib
// implementation pulls in malloc (and, for floats, double arithmetic).
// Output that does not fit is cut off and the text is marked truncated.
//
//   cortexm::Text<64> t;
//   t.str("gyro_x ").fixed(rate_dps, 3).str(" dps");
//   cortexm::semihost::write_line(t.c_str());
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace cortexm {

/// Appends to a caller-owned buffer; always NUL-terminated.
class Formatter {
 public:
  /// `buf` must hold at least 1 char (the terminator); `cap` counts it.
  Formatter(char* buf, size_t cap);
  Formatter(const Formatter&) = delete;
  Formatter& operator=(const Formatter&) = delete;

  Formatter& str(const char* s);
  Formatter& chr(char c);
  /// Decimal, any integer type (int32_t is `long` on arm-none-eabi, so one
  /// template instead of overloads that would be ambiguous for `int`).
  template <std::integral T>
  Formatter& dec(T v) {
    if constexpr (std::is_signed_v<T>) {
      return dec_signed(static_cast<int64_t>(v));
    } else {
      return dec_unsigned(static_cast<uint64_t>(v));
    }
  }
  /// Uppercase hex without prefix, zero-padded to at least `min_digits`.
  Formatter& hex(uint32_t v, unsigned min_digits = 1);
  /// Fixed notation with `decimals` (0..6) digits, rounded half away from
  /// zero. |v| >= 1e9 switches to d.ddde+NN; NaN and infinities print as
  /// "nan", "inf", "-inf". A value that rounds to zero prints unsigned.
  Formatter& fixed(float v, unsigned decimals = 3);

  const char* c_str() const { return buf_; }
  size_t size() const { return len_; }
  bool truncated() const { return truncated_; }
  void clear();

 private:
  Formatter& dec_signed(int64_t v);
  Formatter& dec_unsigned(uint64_t v);
  void digits(uint64_t v, unsigned min_digits);
  void fixed_magnitude(float a, unsigned decimals);

  char* buf_;
  size_t cap_;
  size_t len_ = 0;
  bool truncated_ = false;
};

/// A Formatter with its own storage of N chars (N-1 of text).
template <size_t N = 96>
class Text : public Formatter {
  static_assert(N >= 2);

 public:
  Text() : Formatter(storage_, N) {}

 private:
  char storage_[N];
};

}  // namespace cortexm
