#pragma once
// Settings files: TOML keys onto the fields of the modules' settings structs
// (firmware::LoopSettings and what it aggregates), read the same way by
// probe-eval and probe-fw (--settings FILE.toml, --set table.key=value) and
// by the board (probe.toml's [settings] table). Host only.
//
// One table per module, named after it ([orientation], [shock_gate], [slf],
// [slkf], [ahrs], [loop] ...), each a list of Field rows: the key, the member
// it sets, its range and its documentation. The rows are the documentation:
// Schema::list() prints them (--list-settings) with each key's type, default
// and range, as a settings file that sets every key to its default.
//
// Checking is strict: an unknown key, a wrong type or an out-of-range value
// gives one line naming the source (the file, "--set", or "probe.toml"), the
// key and what is wrong, and applies nothing from that source:
//   "s.toml: orientation.field_tc_s: 99 is out of range [0, 60] s"
//   "--set: unknown key slf.peer_flor"
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "firmware/probe_loop.hpp"
#include "probe/line_source.hpp"

namespace probe::settings {

/// Where a number may lie: [lo, hi], with either end open; `unit` is
/// printed after it ("[0, 60] s").
struct Range {
  double lo = 0.0, hi = 0.0;
  bool lo_open = false, hi_open = false;
  const char* unit = "";
};
constexpr Range closed(double lo, double hi, const char* unit = "") { return {lo, hi, false, false, unit}; }
/// (lo, hi]: e.g. a strictly positive gain.
constexpr Range above(double lo, double hi, const char* unit = "") { return {lo, hi, true, false, unit}; }
/// [lo, hi).
constexpr Range below(double lo, double hi, const char* unit = "") { return {lo, hi, false, true, unit}; }

/// One spelling of an enumerated setting and the value it stands for.
struct EnumName {
  const char* name;
  int value;
};

/// One key of a module's table. Booleans, floats, unsigned integers and
/// strings name their member directly; enums go through enum_field().
template <class S>
struct Field {
  using Member = std::variant<bool S::*, float S::*, uint32_t S::*, std::string S::*>;
  const char* key = "";
  Member member{};
  Range range{};  ///< floats and unsigned integers
  const char* doc = "";
  // Enums (enum_field): the spellings and the member's access as an int.
  std::span<const EnumName> names{};
  int (*get_enum)(const S&) = nullptr;
  void (*set_enum)(S&, int) = nullptr;
};

namespace detail {
template <class T>
struct member_of;
template <class S, class T>
struct member_of<T S::*> {
  using owner = S;
  using type = T;
};
}  // namespace detail

/// A Field for an enum member `M` spelt by `names`.
template <auto M>
Field<typename detail::member_of<decltype(M)>::owner> enum_field(const char* key, std::span<const EnumName> names,
                                                               const char* doc) {
  using S = typename detail::member_of<decltype(M)>::owner;
  using E = typename detail::member_of<decltype(M)>::type;
  static_assert(std::is_enum_v<E>);
  Field<S> f;
  f.key = key;
  f.doc = doc;
  f.names = names;
  f.get_enum = [](const S& s) { return static_cast<int>(s.*M); };
  f.set_enum = [](S& s, int v) { s.*M = static_cast<E>(v); };
  return f;
}

enum class Kind : uint8_t { kBool, kFloat, kUint, kString, kEnum };
const char* kind_name(Kind k);  ///< "bool", "float", "uint", "string", "enum"

/// One key bound to the value it sets (Schema::add builds them).
struct Entry {
  std::string table;
  const char* key = "";
  Kind kind = Kind::kBool;
  Range range{};
  const char* doc = "";
  void* value = nullptr;  ///< bool*, float*, uint32_t*, std::string* (not kEnum)
  std::span<const EnumName> names{};
  std::function<int()> get_enum;
  std::function<void(int)> set_enum;
  std::string name() const { return table + "." + key; }
};

/// A settings file is a few kilobytes: 1 MiB in all, 64 KiB a line.
inline constexpr TextFileLimits kSettingsFileLimits{1u << 20, 65536, "a settings file"};

/// The tables of one program, bound to the structs they set.
class Schema {
 public:
  /// The table [name] of `fields`, setting the members of `target`; `doc`
  /// heads it in list().
  template <class S>
  void add(const char* name, const char* doc, S& target, std::span<const Field<std::type_identity_t<S>>> fields) {
    tables_.push_back({name, doc});
    for (const Field<S>& f : fields) {
      Entry e;
      e.table = name;
      e.key = f.key;
      e.range = f.range;
      e.doc = f.doc;
      if (f.get_enum != nullptr) {
        e.kind = Kind::kEnum;
        e.names = f.names;
        S* t = &target;
        e.get_enum = [t, get = f.get_enum]() { return get(*t); };
        e.set_enum = [t, set = f.set_enum](int v) { set(*t, v); };
      } else {
        std::visit(
            [&](auto m) {
              using T = std::remove_reference_t<decltype(target.*m)>;
              e.value = &(target.*m);
              if constexpr (std::is_same_v<T, bool>) e.kind = Kind::kBool;
              if constexpr (std::is_same_v<T, float>) e.kind = Kind::kFloat;
              if constexpr (std::is_same_v<T, uint32_t>) e.kind = Kind::kUint;
              if constexpr (std::is_same_v<T, std::string>) e.kind = Kind::kString;
            },
            f.member);
      }
      entries_.push_back(std::move(e));
    }
  }

  /// Apply a settings document (TOML text; `source` names it in messages).
  /// `prefix` goes before every key in messages ("settings." for the
  /// board's [settings] table). False with `err` (one line): nothing set.
  bool apply_toml(std::string_view text, const std::string& source, std::string& err,
                  const std::string& prefix = "");
  /// Read and apply a settings file ("s.toml: No such file or directory"),
  /// read line by line within kSettingsFileLimits (probe/line_source.hpp).
  bool apply_file(const std::string& path, std::string& err);
  /// Apply one `table.key=value` (--set): the value in TOML syntax, or a
  /// bare word for strings and enums (`--set loop.mounting=tool`).
  bool apply_assignment(std::string_view assignment, std::string& err);
  /// The file, then each assignment in order (--settings, then every --set).
  bool apply(const std::string& file, const std::vector<std::string>& assignments, std::string& err);

  /// Every table and key with its type, current value, range and doc, as a
  /// settings file (TOML, the rest in comments): --list-settings.
  std::string list() const;

  const std::vector<Entry>& entries() const { return entries_; }
  /// The entry of "table.key", or null.
  const Entry* find(std::string_view table, std::string_view key) const;
  /// The current value of an entry in TOML syntax ("0.25", "true", "\"tool\"").
  static std::string value_text(const Entry& e);

 private:
  struct TableInfo {
    std::string name;
    const char* doc;
  };
  std::vector<TableInfo> tables_;
  std::vector<Entry> entries_;
};

/// Every table of firmware::LoopSettings ([loop], [orientation],
/// [rest_bias], [acc_correction], [shock_gate], [slf], [slkf], [ahrs],
/// [dadkf], [survey]), bound to `s`.
void add_loop_settings(Schema& schema, firmware::LoopSettings& s);

/// The geometry's pair check, after every radius passed its own range: IMU B
/// at least fusion::kGeometryMinDM beyond IMU A (fusion::geometry_valid; the
/// filters would otherwise put the rig's geometry back). False with `err`
/// one line naming both keys.
bool check_geometry(const firmware::LoopSettings& s, std::string& err);

/// Shorthand for probe-fw and the board: the LoopSettings tables applied to
/// `s` from `file` (empty: none) and then `assignments`, then
/// check_geometry().
bool apply_loop_settings(firmware::LoopSettings& s, const std::string& file,
                         const std::vector<std::string>& assignments, std::string& err);

}  // namespace probe::settings
