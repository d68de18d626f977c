#pragma once
// Little-endian field writer and reader for message payloads. Every field is
// written and read byte by byte (never a memcpy of a struct), so the layout is
// the same on the host and on the Cortex-M4 whatever the compiler's padding.
//
// Each message declares its fields once, in `layout(Io&, Message&)`; Writer
// and Reader both walk that list, so serialise and parse cannot disagree, and
// `wire_size<M>()` (a constexpr walk with a counting Io) pins each size in a
// static_assert.
//
// Messages grow only at their end. A field added after a message's first
// release is listed behind `if (!io.extension()) return;` in its layout:
// the writer always writes it; the reader reads it when the payload goes
// on, and when the payload ends exactly there (a sender built before the
// field existed) it stops and leaves the rest at their defaults. So a new
// surface reads an old probe, and the frame version stays 1. A payload
// that ends inside a field is still kShort.
//
// Floats travel as IEEE-754 binary32 bit patterns. Non-finite values are
// refused in both directions: the probe never sends NaN/Inf, and a NaN that
// arrives is a malformed message.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace comms {

/// Why a payload could not be written or read.
enum class WireError : uint8_t {
  kNone = 0,
  kShort,      ///< buffer ended before the field (or payload longer than the layout)
  kNotFinite,  ///< a float field is NaN or ±Inf
  kBadEnum,    ///< an enumerated field holds an unknown value
  kBadText,    ///< a fixed text field is not NUL-terminated
};

/// True when the binary32 pattern is neither NaN nor ±Inf. Bit test, so it
/// holds under any floating-point compiler flags and in constexpr.
constexpr bool is_finite(float v) {
  return (std::bit_cast<uint32_t>(v) & 0x7F800000u) != 0x7F800000u;
}

/// `layout()` overloads take the message as `M&` where M is T or const T, so
/// one field list serves the writer (const) and the reader.
template <class M, class T>
concept LayoutOf = std::is_same_v<std::remove_const_t<M>, T>;

/// Enumerations on the wire declare their highest valid value through
/// `max_wire_value(E)` (found by argument-dependent lookup) and `min_wire_value(E)`.
class Writer {
 public:
  static constexpr bool kReading = false;
  constexpr Writer(uint8_t* out, size_t cap) : out_(out), cap_(cap) {}

  constexpr void u8(uint8_t v) { byte(v); }
  constexpr void u16(uint16_t v) {
    byte(static_cast<uint8_t>(v));
    byte(static_cast<uint8_t>(v >> 8));
  }
  constexpr void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) byte(static_cast<uint8_t>(v >> (8 * i)));
  }
  constexpr void u64(uint64_t v) {
    for (int i = 0; i < 8; ++i) byte(static_cast<uint8_t>(v >> (8 * i)));
  }
  constexpr void f32(float v) {
    if (!is_finite(v)) fail(WireError::kNotFinite);
    u32(std::bit_cast<uint32_t>(v));
  }
  template <class E>
  constexpr void e8(E v) {
    const auto raw = static_cast<uint8_t>(v);
    if (raw < static_cast<uint8_t>(min_wire_value(v)) || raw > static_cast<uint8_t>(max_wire_value(v)))
      fail(WireError::kBadEnum);
    byte(raw);
  }
  /// A fixed text field of N bytes: up to N-1 characters, NUL padded. The
  /// last byte is always written as 0.
  template <size_t N>
  constexpr void text(const char (&s)[N]) {
    bool ended = false;
    for (size_t i = 0; i < N; ++i) {
      if (i == N - 1 || s[i] == '\0') ended = true;
      byte(ended ? uint8_t{0} : static_cast<uint8_t>(s[i]));
    }
  }

  /// A later extension starts here (see the header comment): always written.
  constexpr bool extension() { return true; }

  constexpr size_t size() const { return n_; }
  constexpr bool ok() const { return error_ == WireError::kNone; }
  constexpr WireError error() const { return error_; }

 private:
  constexpr void byte(uint8_t b) {
    if (n_ >= cap_) {
      fail(WireError::kShort);
      ++n_;  // keep counting so wire_size() works with a null buffer
      return;
    }
    out_[n_++] = b;
  }
  constexpr void fail(WireError e) {
    if (error_ == WireError::kNone) error_ = e;
  }
  uint8_t* out_;
  size_t cap_;
  size_t n_ = 0;
  WireError error_ = WireError::kNone;
};

class Reader {
 public:
  static constexpr bool kReading = true;
  constexpr Reader(const uint8_t* in, size_t len) : in_(in), len_(len) {}

  constexpr void u8(uint8_t& v) {
    field_start_ = n_;
    v = byte();
  }
  constexpr void u16(uint16_t& v) {
    field_start_ = n_;
    const uint8_t lo = byte();
    const uint8_t hi = byte();
    v = static_cast<uint16_t>(lo | (hi << 8));
  }
  constexpr void u32(uint32_t& v) {
    field_start_ = n_;
    v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(byte()) << (8 * i);
  }
  constexpr void u64(uint64_t& v) {
    field_start_ = n_;
    v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(byte()) << (8 * i);
  }
  constexpr void f32(float& v) {
    uint32_t raw = 0;
    u32(raw);  // sets field_start_
    const float f = std::bit_cast<float>(raw);
    if (!is_finite(f)) {
      fail(WireError::kNotFinite);
      v = 0.0f;  // never hand a NaN to the caller, even in a failed parse
      return;
    }
    v = f;
  }
  template <class E>
  constexpr void e8(E& v) {
    field_start_ = n_;
    const uint8_t raw = byte();
    if (raw < static_cast<uint8_t>(min_wire_value(v)) || raw > static_cast<uint8_t>(max_wire_value(v))) {
      fail(WireError::kBadEnum);
      return;
    }
    v = static_cast<E>(raw);
  }
  template <size_t N>
  constexpr void text(char (&s)[N]) {
    field_start_ = n_;
    for (size_t i = 0; i < N; ++i) s[i] = static_cast<char>(byte());
    if (s[N - 1] != '\0') {
      fail(WireError::kBadText);
      s[N - 1] = '\0';
    }
  }

  /// A later extension starts here: false (stop, the rest keep their
  /// defaults) when the payload ends exactly at this point.
  constexpr bool extension() { return !(ok() && n_ == len_); }

  /// After the layout: the payload must have been consumed exactly.
  constexpr bool finish() {
    if (n_ != len_) fail(WireError::kShort);
    return ok();
  }
  constexpr size_t consumed() const { return n_; }
  constexpr bool ok() const { return error_ == WireError::kNone; }
  constexpr WireError error() const { return error_; }
  /// Byte offset in the payload of the field where the first error was
  /// found (nack detail).
  constexpr size_t error_offset() const { return error_offset_; }

 private:
  constexpr uint8_t byte() {
    if (n_ >= len_) {
      fail(WireError::kShort);
      return 0;
    }
    return in_[n_++];
  }
  constexpr void fail(WireError e) {
    if (error_ == WireError::kNone) {
      error_ = e;
      error_offset_ = field_start_;
    }
  }
  const uint8_t* in_;
  size_t len_;
  size_t n_ = 0;
  WireError error_ = WireError::kNone;
  size_t error_offset_ = 0;
  size_t field_start_ = 0;
};

namespace detail {
/// Counts the bytes a layout reads before its first extension point.
class BaseCounter {
 public:
  static constexpr bool kReading = false;
  constexpr void u8(uint8_t) { add(1); }
  constexpr void u16(uint16_t) { add(2); }
  constexpr void u32(uint32_t) { add(4); }
  constexpr void u64(uint64_t) { add(8); }
  constexpr void f32(float) { add(4); }
  template <class E>
  constexpr void e8(E) { add(1); }
  template <size_t N>
  constexpr void text(const char (&)[N]) { add(N); }
  constexpr bool extension() {
    stopped_ = true;
    return false;
  }
  constexpr size_t size() const { return n_; }

 private:
  constexpr void add(size_t n) {
    if (!stopped_) n_ += n;
  }
  size_t n_ = 0;
  bool stopped_ = false;
};
}  // namespace detail

/// Size of message M as first released: the fields before its first
/// extension point (= wire_size<M>() for a message never extended).
template <class M>
constexpr size_t base_wire_size() {
  detail::BaseCounter c;
  const M m{};
  layout(c, m);
  return c.size();
}

/// Serialised size of message M, from its layout (use in static_assert).
template <class M>
constexpr size_t wire_size() {
  Writer w(nullptr, 0);
  const M m{};
  layout(w, m);
  return w.size();
}

/// Serialise `m` into `out`. Returns the payload size, or 0 (and sets
/// `*error` when given) if `cap` is too small or a field is invalid (NaN...).
template <class M>
size_t serialise(const M& m, uint8_t* out, size_t cap, WireError* error = nullptr) {
  Writer w(out, cap);
  layout(w, m);
  if (error != nullptr) *error = w.error();
  return w.ok() ? w.size() : 0;
}

/// Parse exactly `len` bytes into `m`. On failure `m` is left unchanged.
template <class M>
WireError parse(const uint8_t* in, size_t len, M& m) {
  Reader r(in, len);
  M tmp{};
  layout(r, tmp);
  if (!r.finish()) return r.error();
  m = tmp;
  return WireError::kNone;
}

}  // namespace comms
