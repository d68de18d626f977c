// libFuzzer target: the settings files and --set assignments (tools/common/
// settings_toml.cpp) that probe-eval, probe-fw and the board's probe.toml
// [settings] apply onto firmware::LoopSettings.
// Input: byte 0 picks the mode (mod 3), the rest is
//   - 0: a settings file (TOML text) for apply_toml;
//   - 1: one `table.key=value` for apply_assignment (--set);
//   - 2: a recipe: byte 1 picks an entry of the schema, the next 8 bytes a
//        double (or, for a bool, string or enum, the rest as a word); the
//        entry is set through a file and through --set, and the verdict is
//        checked against the entry's own range.
// Seeds: tests/fuzz/seeds/settings.toml (every key at its default, as
// --list-settings writes it) and the board's probe.example.toml.
// Checks, and traps when one breaks:
//  1. a refusal is one line naming its source, quoting at most ~80
//     characters of the input, and sets nothing (the schema's list() is as
//     before);
//  2. after an accepted file or assignment every number is finite and
//     within its entry's range, every enum one of its names; the list()
//     text applied to fresh settings is accepted and reproduces itself;
//  3. recipe: a finite number within the range, also once rounded to the
//     float it is kept as, and not below the smallest normal float unless
//     zero, is accepted, through the file and --set alike; any other is
//     refused by both.
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "probe/settings_toml.hpp"

using namespace probe::settings;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

bool in_range(double v, const Range& r) {
  if (!std::isfinite(v)) return false;
  if (r.lo_open ? !(v > r.lo) : !(v >= r.lo)) return false;
  if (r.hi_open ? !(v < r.hi) : !(v <= r.hi)) return false;
  return true;
}

void check_refusal(const std::string& err, const std::string& source, const std::string& input) {
  check(err.rfind(source, 0) == 0);
  check(err.find('\n') == std::string::npos);
  check(err.size() < source.size() + 400);
  if (input.size() >= 100) {
    for (size_t at = 0; at + 100 <= input.size(); at += 50) check(err.find(input.substr(at, 100)) == std::string::npos);
  }
}

void check_values(const Schema& s) {
  for (const Entry& e : s.entries()) {
    switch (e.kind) {
      case Kind::kFloat: check(in_range(*static_cast<const float*>(e.value), e.range)); break;
      case Kind::kUint: check(in_range(*static_cast<const uint32_t*>(e.value), e.range)); break;
      case Kind::kEnum: {
        bool named = false;
        for (const EnumName& n : e.names) named = named || n.value == e.get_enum();
        check(named);
        break;
      }
      default: break;
    }
  }
}

// The list() of the settings `apply` leaves, and whether it accepted.
struct Outcome {
  bool ok;
  std::string err, list;
};

template <typename Apply>
Outcome run(Apply&& apply) {
  firmware::LoopSettings settings;
  Schema schema;
  add_loop_settings(schema, settings);
  const std::string before = schema.list();
  Outcome o;
  o.ok = apply(schema, o.err);
  o.list = schema.list();
  if (!o.ok) {
    check(o.list == before);
    return o;
  }
  check_values(schema);
  // The listing is itself a settings file that reproduces the state.
  firmware::LoopSettings fresh;
  Schema again;
  add_loop_settings(again, fresh);
  std::string err;
  check(again.apply_toml(o.list, "list.toml", err));
  check(again.list() == o.list);
  return o;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const uint8_t mode = data[0] % 3;
  const std::string body(reinterpret_cast<const char*>(data + 1), size - 1);
  if (mode == 0) {
    const Outcome o = run([&](Schema& s, std::string& err) { return s.apply_toml(body, "s.toml", err); });
    if (!o.ok) check_refusal(o.err, "s.toml", body);
    return 0;
  }
  if (mode == 1) {
    const Outcome o = run([&](Schema& s, std::string& err) { return s.apply_assignment(body, err); });
    if (!o.ok) check_refusal(o.err, "--set", body);
    return 0;
  }
  // Recipe.
  firmware::LoopSettings probe_settings;
  Schema probe_schema;
  add_loop_settings(probe_schema, probe_settings);
  const auto& entries = probe_schema.entries();
  const Entry& e = entries[data[1] % entries.size()];
  std::string value;
  double number = 0.0;
  const bool numeric = e.kind == Kind::kFloat || e.kind == Kind::kUint;
  if (numeric) {
    if (size < 10) return 0;
    int64_t raw;
    std::memcpy(&raw, data + 2, sizeof raw);
    // Mostly near the range: a scaled small integer; sometimes the raw bits.
    if ((data[2] & 3) != 0) {
      number = static_cast<double>(static_cast<int16_t>(raw >> 16)) / static_cast<double>(1 + (data[3] & 15));
      if (e.kind == Kind::kUint) number = std::floor(number);
    } else {
      std::memcpy(&number, &raw, sizeof number);
      if (!std::isfinite(number)) return 0;
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, e.kind == Kind::kUint ? "%.0f" : "%.9g", number);
    value = buf;
    number = std::strtod(buf, nullptr);
  } else {
    value = std::string(reinterpret_cast<const char*>(data + 2), size - 2);
    if (value.find_first_of("\n\r\"\\") != std::string::npos) return 0;
    if (e.kind != Kind::kBool) value = "\"" + value + "\"";
  }
  const std::string file = "[" + e.table + "]\n" + e.key + " = " + value + "\n";
  const std::string assignment = e.name() + "=" + value;
  const Outcome by_file = run([&](Schema& s, std::string& err) { return s.apply_toml(file, "s.toml", err); });
  const Outcome by_set = run([&](Schema& s, std::string& err) { return s.apply_assignment(assignment, err); });
  check(by_file.ok == by_set.ok);
  if (by_file.ok) check(by_file.list == by_set.list);
  if (numeric) {
    // A float entry holds the nearest float: judge its range on that.
    // A float entry is judged as it is kept (the nearest float) and as it
    // was written: both must lie in the range. ("-0" is left out.)
    const bool fits = std::fabs(number) <= static_cast<double>(FLT_MAX);
    const double held =
        e.kind != Kind::kFloat ? number : fits ? static_cast<double>(static_cast<float>(number)) : HUGE_VAL;
    // A non-zero value below the smallest normal float is refused, as
    // probe/number_text.hpp refuses it.
    const bool tiny = number != 0.0 && std::fabs(number) < static_cast<double>(FLT_MIN);
    if (value.rfind("-0", 0) != 0) {
      check(by_file.ok == (in_range(number, e.range) && in_range(held, e.range) && !tiny));
    }
  }
  return 0;
}
