// Board configuration loader (schema: probe.example.toml, README.md). toml++
// throws on syntax errors; everything is caught here, so a bad file is one
// line in `err`, never an exception out of the loader.
#include "hal/linux/config.hpp"

#include <cerrno>
#include <cmath>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "hal/linux/sys.hpp"
#include "hal/linux/toml_text.hpp"

namespace hal::linux_io {

namespace {

/// First error wins: every check after it is a no-op, so the user sees the
/// one line that names the first bad key.
struct Ctx {
  std::string source;
  std::string err;
  bool ok = true;
  bool fail(const std::string& msg) {
    if (ok) {
      ok = false;
      err = source + ": " + msg;
    }
    return false;
  }
};

/// One TOML table with its dotted path; records the keys the schema knows so
/// that finish() can reject anything else.
class Section {
 public:
  Section(Ctx& ctx, const toml::table* t, std::string path) : ctx_(ctx), t_(t), path_(std::move(path)) {}

  bool present() const { return t_ != nullptr; }
  std::string key(std::string_view k) const {
    return path_.empty() ? toml_quote_text(k) : path_ + "." + toml_quote_text(k);
  }

  const toml::node* node(std::string_view k) {
    known_.insert(std::string(k));
    return t_ != nullptr ? t_->get(k) : nullptr;
  }
  bool has(std::string_view k) { return node(k) != nullptr; }

  bool missing(std::string_view k, const char* why = nullptr) {
    return ctx_.fail("missing key " + key(k) + (why != nullptr ? std::string(" (") + why + ")" : ""));
  }
  bool wrong_type(std::string_view k, const char* want, const toml::node& n) {
    return ctx_.fail(key(k) + ": expected " + want + ", got " + toml_type_name(n.type()));
  }

  bool str(std::string_view k, std::string& out, bool required) {
    const toml::node* n = node(k);
    if (n == nullptr) return required ? missing(k) : true;
    if (!n->is_string()) return wrong_type(k, "a string", *n);
    out = n->as_string()->get();
    if (out.empty()) return ctx_.fail(key(k) + ": must not be empty");
    return true;
  }
  bool integer(std::string_view k, int64_t lo, int64_t hi, int64_t& out, bool required, const char* unit = "") {
    const toml::node* n = node(k);
    if (n == nullptr) return required ? missing(k) : true;
    if (!n->is_integer()) return wrong_type(k, "an integer", *n);
    const int64_t v = n->as_integer()->get();
    if (v < lo || v > hi)
      return ctx_.fail(key(k) + ": " + std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]" + unit);
    out = v;
    return true;
  }
  /// A float or an integer (`d_m = 1` is fine). `lo_open` excludes lo.
  bool number(std::string_view k, double lo, double hi, bool lo_open, float& out, bool required,
              const char* unit = "") {
    const toml::node* n = node(k);
    if (n == nullptr) return required ? missing(k) : true;
    double v = 0.0;
    if (n->is_floating_point()) {
      v = n->as_floating_point()->get();
    } else if (n->is_integer()) {
      v = static_cast<double>(n->as_integer()->get());
    } else {
      return wrong_type(k, "a number", *n);
    }
    // Written so that NaN fails too (TOML allows nan and inf).
    const bool lo_ok = lo_open ? v > lo : v >= lo;
    if (!(lo_ok && v <= hi))
      return ctx_.fail(key(k) + ": " + toml_number_text(v) + " is out of range " + (lo_open ? "(" : "[") + toml_number_text(lo) +
                       ", " + toml_number_text(hi) + "]" + unit);
    out = static_cast<float>(v);
    return true;
  }
  bool boolean(std::string_view k, bool& out) {
    const toml::node* n = node(k);
    if (n == nullptr) return true;
    if (!n->is_boolean()) return wrong_type(k, "a boolean", *n);
    out = n->as_boolean()->get();
    return true;
  }
  Section sub(std::string_view k, bool required) {
    const toml::node* n = node(k);
    if (n == nullptr) {
      if (required) missing(k);
      return Section(ctx_, nullptr, key(k));
    }
    if (!n->is_table()) {
      wrong_type(k, "a table", *n);
      return Section(ctx_, nullptr, key(k));
    }
    return Section(ctx_, n->as_table(), key(k));
  }
  /// Reject keys the schema does not know (a misspelt optional key would
  /// otherwise be silently ignored and its default used).
  bool finish() {
    if (t_ == nullptr || !ctx_.ok) return ctx_.ok;
    for (const auto& [k, v] : *t_) {
      if (known_.count(std::string(k.str())) == 0) return ctx_.fail("unknown key " + key(k.str()));
    }
    return true;
  }

  Ctx& ctx() { return ctx_; }

 private:
  Ctx& ctx_;
  const toml::table* t_;
  std::string path_;
  std::set<std::string> known_;
};

constexpr const char* kUnitName[kBoardUnits] = {"a", "b"};

/// `key = 17` (on the section's default chip) or `key = { chip = "gpiochip1", line = 17 }`.
bool read_line(Section& s, std::string_view k, const std::string& default_chip, GpioLineConfig& out, bool required,
               const char* why = nullptr) {
  const toml::node* n = s.node(k);
  if (n == nullptr) return required ? s.missing(k, why) : true;
  int64_t line = 0;
  std::string chip = default_chip;
  if (n->is_integer()) {
    if (!s.integer(k, 0, 1023, line, true)) return false;
  } else if (n->is_table()) {
    Section t(s.ctx(), n->as_table(), s.key(k));
    if (!t.str("chip", chip, default_chip.empty())) return false;
    if (!t.integer("line", 0, 1023, line, true)) return false;
    if (!t.finish()) return false;
  } else {
    return s.wrong_type(k, "a line offset or { chip, line }", *n);
  }
  if (chip.empty()) return s.ctx().fail(s.key(k) + ": no chip (set gpio.chip or give { chip, line })");
  out.present = true;
  out.chip = chip;
  out.offset = static_cast<unsigned>(line);
  return true;
}

bool read_mounting(Section& s, std::string_view k, std::array<AxisMap, 3>& out) {
  const toml::node* n = s.node(k);
  if (n == nullptr) return true;  // identity
  const std::string key = s.key(k);
  const toml::array* a = n->as_array();
  if (a == nullptr) return s.wrong_type(k, "an array of 3 axes like [\"+x\", \"-y\", \"-z\"]", *n);
  if (a->size() != 3) return s.ctx().fail(key + ": expected 3 axes (tool x, y, z), got " + std::to_string(a->size()));
  bool used[3] = {false, false, false};
  int sign_product = 1;
  for (size_t i = 0; i < 3; ++i) {
    const toml::node& e = *a->get(i);
    const std::string* str = e.is_string() ? &e.as_string()->get() : nullptr;
    std::string v = str != nullptr ? *str : std::string();
    int8_t sign = 1;
    if (!v.empty() && (v[0] == '+' || v[0] == '-')) {
      sign = v[0] == '-' ? -1 : 1;
      v.erase(0, 1);
    }
    if (v.size() != 1 || v[0] < 'x' || v[0] > 'z')
      return s.ctx().fail(key + "[" + std::to_string(i) + "]: expected one of +x -x +y -y +z -z");
    const uint8_t axis = static_cast<uint8_t>(v[0] - 'x');
    if (used[axis]) return s.ctx().fail(key + ": sensor axis " + v + " used twice");
    used[axis] = true;
    out[i] = AxisMap{axis, sign};
    sign_product *= sign;
  }
  // Right-handed iff permutation parity × product of signs = +1.
  const bool even = (out[0].axis == 0 && out[1].axis == 1) || (out[0].axis == 1 && out[1].axis == 2) ||
                    (out[0].axis == 2 && out[1].axis == 0);
  if ((even ? 1 : -1) * sign_product != 1)
    return s.ctx().fail(key + ": the axes form a left-handed frame (mirror image): flip one sign");
  return true;
}

bool parse_root(const toml::table& root, Ctx& ctx, BoardConfig& cfg) {
  Section top(ctx, &root, "");

  // [spi]
  Section spi = top.sub("spi", true);
  for (int u = 0; u < kBoardUnits && ctx.ok; ++u) {
    UnitConfig& unit = cfg.unit[u];
    if (!spi.str(kUnitName[u], unit.spi, u == 0)) return false;
    unit.fitted = !unit.spi.empty();
  }
  int64_t speed = cfg.spi_max_speed_hz;
  if (!spi.integer("max_speed_hz", 10'000, 2'000'000, speed, false, " Hz (ADIS16448 ≤ 2 MHz)")) return false;
  cfg.spi_max_speed_hz = static_cast<uint32_t>(speed);
  if (!spi.finish()) return false;

  // [gpio]
  Section gpio = top.sub("gpio", true);
  std::string chip;
  if (!gpio.str("chip", chip, false)) return false;
  Section drdy = gpio.sub("data_ready", true);
  Section reset = gpio.sub("reset", false);
  for (int u = 0; u < kBoardUnits && ctx.ok; ++u) {
    UnitConfig& unit = cfg.unit[u];
    if (unit.fitted) {
      if (!read_line(drdy, kUnitName[u], chip, unit.data_ready, true)) return false;
      if (!read_line(reset, kUnitName[u], chip, unit.reset, false)) return false;
    } else {
      for (Section* s : {&drdy, &reset}) {
        if (s->has(kUnitName[u]))
          return ctx.fail(s->key(kUnitName[u]) + ": given, but spi." + kUnitName[u] + " is not (unit not fitted)");
      }
    }
  }
  if (!drdy.finish() || !reset.finish() || !gpio.finish()) return false;

  // [serial]
  Section ser = top.sub("serial", true);
  if (!ser.str("device", cfg.serial.path, true)) return false;
  int64_t baud = cfg.serial.baud;
  if (!ser.integer("baud", 1, 100'000'000, baud, false)) return false;
  speed_t sp;
  if (!baud_to_speed(static_cast<uint32_t>(baud), sp))
    return ctx.fail("serial.baud: " + std::to_string(baud) + " is not supported (" + supported_bauds_text() + ")");
  cfg.serial.baud = static_cast<uint32_t>(baud);
  std::string dir = "auto";
  if (!ser.str("direction", dir, false)) return false;
  if (!parse_direction_mode(dir, cfg.serial.direction))
    return ctx.fail("serial.direction: '" + dir + "' is not one of auto, kernel, rts, gpio, none");
  if (!ser.boolean("de_active_low", cfg.serial.de_active_low)) return false;
  int64_t d = 0;
  if (!ser.integer("rts_delay_before_send_ms", 0, 100, d, false, " ms")) return false;
  cfg.serial.rts_delay_before_send_ms = static_cast<uint32_t>(d);
  d = 0;
  if (!ser.integer("rts_delay_after_send_ms", 0, 100, d, false, " ms")) return false;
  cfg.serial.rts_delay_after_send_ms = static_cast<uint32_t>(d);
  if (cfg.serial.direction == DirectionMode::kGpio) {
    if (!read_line(ser, "de_line", chip, cfg.serial_de, true, "required when serial.direction = \"gpio\""))
      return false;
  } else if (ser.has("de_line")) {
    return ctx.fail("serial.de_line: given, but serial.direction is \"" + dir + "\", not \"gpio\"");
  }
  if (!ser.finish()) return false;

  // [can] (optional)
  Section can = top.sub("can", false);
  if (can.present()) {
    cfg.can_enabled = true;
    if (!can.str("interface", cfg.can.interface, true)) return false;
    if (cfg.can.interface.size() >= 16) return ctx.fail("can.interface: longer than 15 characters (IFNAMSIZ)");
    if (!can.boolean("bitrate_switch", cfg.can.fd_bitrate_switch)) return false;
    if (const toml::node* n = can.node("filter")) {
      const toml::array* a = n->as_array();
      if (a == nullptr || !a->is_array_of_tables()) return can.wrong_type("filter", "an array of tables ([[can.filter]])", *n);
      for (size_t i = 0; i < a->size(); ++i) {
        Section f(ctx, a->get(i)->as_table(), "can.filter[" + std::to_string(i) + "]");
        CanFilterSpec spec;
        if (!f.boolean("extended", spec.extended) || !f.boolean("invert", spec.invert)) return false;
        const int64_t max_id = spec.extended ? 0x1FFFFFFF : 0x7FF;
        int64_t id = 0;
        int64_t mask = max_id;
        if (!f.integer("id", 0, max_id, id, true) || !f.integer("mask", 0, max_id, mask, false)) return false;
        if (!f.finish()) return false;
        spec.id = static_cast<uint32_t>(id);
        spec.mask = static_cast<uint32_t>(mask);
        cfg.can.filters.push_back(spec);
      }
    }
    if (!can.finish()) return false;
  }

  // [geometry]: D alone (IMU A at the rig's rho_A, IMU B at rho_A + D), both
  // radii (D their difference), or either radius with D; all three must agree.
  Section geo = top.sub("geometry", true);
  const bool have_a = geo.has("rho_a_m"), have_b = geo.has("rho_b_m"), have_d = geo.has("d_m");
  if (!geo.number("rho_a_m", 0.0, 100.0, false, cfg.rho_a_m, false, " m") ||
      !geo.number("rho_b_m", 0.0, 100.0, true, cfg.rho_b_m, false, " m") ||
      !geo.number("d_m", 0.0, 10.0, true, cfg.d_m, !(have_a && have_b), " m") ||
      !geo.number("offset_a_y_m", -0.5, 0.5, false, cfg.offset_a_y_m, false, " m") ||
      !geo.number("offset_a_z_m", -0.5, 0.5, false, cfg.offset_a_z_m, false, " m") ||
      !geo.number("offset_b_y_m", -0.5, 0.5, false, cfg.offset_b_y_m, false, " m") ||
      !geo.number("offset_b_z_m", -0.5, 0.5, false, cfg.offset_b_z_m, false, " m") || !geo.finish()) {
    return false;
  }
  if (have_a && have_b) {
    const float diff_m = cfg.rho_b_m - cfg.rho_a_m;
    if (!(diff_m > 0.0f && diff_m <= 10.0f)) {
      return ctx.fail("geometry.rho_b_m: " + toml_number_text(cfg.rho_b_m) + " - rho_a_m " + toml_number_text(cfg.rho_a_m) +
                      " is a D out of range (0, 10] m");
    }
    if (have_d && std::fabs(diff_m - cfg.d_m) > 1.0e-6f * std::fmax(1.0f, cfg.d_m)) {
      return ctx.fail("geometry.d_m: " + toml_number_text(cfg.d_m) + " is not rho_b_m - rho_a_m = " + toml_number_text(diff_m) + " m");
    }
    cfg.d_m = diff_m;
  } else if (have_b) {
    cfg.rho_a_m = cfg.rho_b_m - cfg.d_m;
    if (!(cfg.rho_a_m >= 0.0f)) {
      return ctx.fail("geometry.d_m: " + toml_number_text(cfg.d_m) + " puts IMU A before the centre of rotation (rho_b_m " +
                      toml_number_text(cfg.rho_b_m) + " m)");
    }
  } else {
    cfg.rho_b_m = cfg.rho_a_m + cfg.d_m;
    if (!(cfg.rho_b_m <= 100.0f)) {
      return ctx.fail("geometry.d_m: " + toml_number_text(cfg.d_m) + " puts IMU B beyond 100 m");
    }
  }

  // [mounting]
  Section mnt = top.sub("mounting", true);
  std::string fusion_mounting = "tool";
  if (!mnt.str("fusion", fusion_mounting, false)) return false;
  if (fusion_mounting == "rig") {
    cfg.fusion = FusionMounting::kRig;
  } else if (fusion_mounting == "tool") {
    cfg.fusion = FusionMounting::kTool;
  } else {
    return ctx.fail("mounting.fusion: '" + fusion_mounting + "' is not one of rig, tool");
  }
  // The angles' convention follows the fusion: the rig's filters report the
  // arm's θy, the tool's the borehole inclination. The key names it; given,
  // it must agree, so a file never claims a convention the outputs lack.
  const char* implied = cfg.fusion == FusionMounting::kRig ? "rig" : "borehole";
  std::string conv = implied;
  if (!mnt.str("convention", conv, false)) return false;
  if (conv != "rig" && conv != "borehole") {
    return ctx.fail("mounting.convention: '" + conv + "' is not one of rig, borehole");
  }
  if (conv != implied) {
    return ctx.fail("mounting.convention: '" + conv + "' is not the convention of mounting.fusion = '" +
                    fusion_mounting + "' (" + implied + ")");
  }
  cfg.convention = cfg.fusion == FusionMounting::kRig ? MountingConvention::kRig : MountingConvention::kBorehole;
  for (int u = 0; u < kBoardUnits; ++u) {
    if (!cfg.unit[u].fitted && mnt.has(kUnitName[u]))
      return ctx.fail(std::string("mounting.") + kUnitName[u] + ": given, but spi." + kUnitName[u] +
                      " is not (unit not fitted)");
    if (!read_mounting(mnt, kUnitName[u], cfg.unit[u].mounting)) return false;
  }
  if (!mnt.finish()) return false;

  // [geomagnetic] (ranges as comms/commands.hpp's set-reference command)
  Section mag = top.sub("geomagnetic", true);
  if (!mag.number("btotal_mgauss", 200.0, 700.0, false, cfg.geomagnetic.btotal_mgauss, true, " mgauss") ||
      !mag.number("dip_deg", -90.0, 90.0, false, cfg.geomagnetic.dip_deg, true, " deg") ||
      !mag.number("declination_deg", -180.0, 180.0, false, cfg.geomagnetic.declination_deg, true, " deg") ||
      !mag.finish())
    return false;

  // [output] (optional)
  Section out = top.sub("output", false);
  int64_t dec = cfg.output_decimation;
  if (!out.integer("decimation", 1, 1024, dec, false) || !out.finish()) return false;
  cfg.output_decimation = static_cast<uint16_t>(dec);

  // [calibration] (optional): the blob's file, relative to the config's folder.
  Section cal = top.sub("calibration", false);
  if (!cal.str("file", cfg.calibration_file, false) || !cal.finish()) return false;
  if (!cfg.calibration_file.empty() && cfg.calibration_file[0] != '/') {
    const size_t slash = cfg.source.rfind('/');
    if (slash != std::string::npos) cfg.calibration_file = cfg.source.substr(0, slash + 1) + cfg.calibration_file;
  }

  // [settings] (optional): passed on as TOML text; its keys are probe-fw's to check.
  Section set = top.sub("settings", false);
  if (!ctx.ok) return false;
  if (set.present()) {
    const toml::table& t = *root.get("settings")->as_table();
    for (const auto& [k, v] : t) {
      if (!v.is_table()) return set.wrong_type(k.str(), "a table ([settings.<module>])", v);
    }
    std::ostringstream text;
    text << toml::toml_formatter(t);
    cfg.settings_toml = text.str();
  }

  return top.finish();
}

}  // namespace

std::optional<BoardConfig> parse_board_config(std::string_view text, const std::string& source, std::string& err) {
  Ctx ctx;
  ctx.source = source;
  BoardConfig cfg;
  cfg.source = source;
  try {
    toml::table root = toml::parse(text, source);
    if (!parse_root(root, ctx, cfg)) {
      err = ctx.err;
      return std::nullopt;
    }
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    err = source + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
          ": parse error: " + toml_quote_text(e.description(), 120);
    return std::nullopt;
  } catch (const std::exception& e) {
    err = source + ": " + e.what();
    return std::nullopt;
  }
  return cfg;
}

}  // namespace hal::linux_io
