// The settings module (tools/common probe/settings_toml.hpp): every key sets
// its own LoopSettings field, through a file and through --set; the error
// lines word for word; --set after the file; --list-settings as a file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "probe/settings_toml.hpp"
#include "test_common/run_tool.hpp"

namespace {

using firmware::LoopSettings;
using probe::settings::Entry;
using probe::settings::Kind;
using probe::settings::Schema;

std::vector<std::string> texts(const Schema& s) {
  std::vector<std::string> out;
  for (const Entry& e : s.entries()) out.push_back(Schema::value_text(e));
  return out;
}

bool in_range(double v, const probe::settings::Range& r) {
  return (r.lo_open ? v > r.lo : v >= r.lo) && (r.hi_open ? v < r.hi : v <= r.hi);
}

/// A valid value other than the entry's current one, in --set syntax.
std::string other_value(const Entry& e) {
  switch (e.kind) {
    case Kind::kBool: return *static_cast<const bool*>(e.value) ? "false" : "true";
    case Kind::kFloat: {
      const double d = *static_cast<const float*>(e.value);
      const auto& r = e.range;
      for (double c : {d * 0.5, d + 1.0, (r.lo + r.hi) / 2.0, r.lo, r.hi}) {
        if (in_range(c, r) && static_cast<float>(c) != static_cast<float>(d)) {
          char buf[64];
          std::snprintf(buf, sizeof buf, "%.9g", c);
          return buf;
        }
      }
      break;
    }
    case Kind::kUint: {
      const uint32_t d = *static_cast<const uint32_t*>(e.value);
      return std::to_string(in_range(d + 1.0, e.range) ? d + 1 : d - 1);
    }
    case Kind::kString: return "elsewhere";
    case Kind::kEnum:
      for (const auto& n : e.names) {
        if (n.value != e.get_enum()) return n.name;
      }
      break;
  }
  ADD_FAILURE() << e.name() << ": no other value";
  return "";
}

TEST(Settings, EveryKeyFamilyIsThere) {
  LoopSettings s;
  Schema schema;
  probe::settings::add_loop_settings(schema, s);
  std::set<std::string> tables;
  for (const Entry& e : schema.entries()) tables.insert(e.table);
  EXPECT_EQ(tables, (std::set<std::string>{"loop", "geometry", "orientation", "rest_bias", "acc_correction",
                                           "shock_gate", "slf", "slkf", "ahrs", "dadkf", "survey"}));
  // The ablations of probe-eval's command line, each a key.
  for (const char* k : {"shock_gate.enabled", "shock_gate.correct_bridge", "orientation.acc_correction",
                        "orientation.acc_correction_dual_acc", "orientation.field_tc_s",
                        "orientation.field_jump_mgauss", "slkf.q_release_s", "orientation.gyro_rest_bias",
                        "orientation.rest_bias_undo", "slf.peer_floor", "loop.mounting", "ahrs.mag_tau_s",
                        "geometry.rho_a_m", "geometry.rho_b_m", "geometry.offset_a_y_m", "geometry.offset_a_z_m",
                        "geometry.offset_b_y_m", "geometry.offset_b_z_m"}) {
    const std::string name(k);
    const size_t dot = name.find('.');
    EXPECT_NE(schema.find(name.substr(0, dot), name.substr(dot + 1)), nullptr) << k;
  }
}

// Each key through --set changes its own value and nothing else; every
// default lies in its key's range (so --list-settings reads back).
TEST(Settings, EveryKeySetsItsOwnValueAndNothingElse) {
  LoopSettings defaults;
  Schema ref;
  probe::settings::add_loop_settings(ref, defaults);
  const std::vector<std::string> before = texts(ref);
  std::set<const void*> storage;
  for (size_t i = 0; i < ref.entries().size(); ++i) {
    const Entry& e = ref.entries()[i];
    if (e.kind == Kind::kFloat) {
      EXPECT_TRUE(in_range(*static_cast<const float*>(e.value), e.range)) << e.name() << " default out of range";
    }
    if (e.kind == Kind::kUint) {
      EXPECT_TRUE(in_range(*static_cast<const uint32_t*>(e.value), e.range)) << e.name() << " default out of range";
    }
    if (e.value != nullptr) {
      EXPECT_TRUE(storage.insert(e.value).second) << e.name() << " shares its field";
    }
    LoopSettings s;
    Schema schema;
    probe::settings::add_loop_settings(schema, s);
    std::string err;
    const std::string assignment = e.name() + "=" + other_value(e);
    ASSERT_TRUE(schema.apply_assignment(assignment, err)) << assignment << ": " << err;
    const std::vector<std::string> after = texts(schema);
    for (size_t j = 0; j < after.size(); ++j) {
      if (j == i) {
        EXPECT_NE(after[j], before[j]) << assignment;
      } else {
        EXPECT_EQ(after[j], before[j]) << assignment << " changed " << ref.entries()[j].name();
      }
    }
  }
}

struct FieldCase {
  const char* assignment;
  std::function<bool(const LoopSettings&)> holds;
};

const std::vector<FieldCase>& field_cases() {
  static const std::vector<FieldCase> cases = {
      {"loop.mounting=tool", [](const LoopSettings& s) { return s.mounting == fusion::Mounting::kTool; }},
      {"loop.run_dadkf=false", [](const LoopSettings& s) { return !s.run_dadkf; }},
      {"loop.drdy_timeout_us=20000", [](const LoopSettings& s) { return s.drdy_timeout_us == 20000u; }},
      {"orientation.field_tc_s=0", [](const LoopSettings& s) { return s.orientation.field_tc_s == 0.0f; }},
      {"orientation.field_jump_mgauss=30",
       [](const LoopSettings& s) { return s.orientation.field_jump_mgauss == 30.0f; }},
      {"orientation.acc_correction=false", [](const LoopSettings& s) { return !s.orientation.acc_correction; }},
      {"orientation.acc_correction_dual_acc=true",
       [](const LoopSettings& s) { return s.orientation.acc_correction_dual_acc; }},
      {"orientation.gyro_rest_bias=false", [](const LoopSettings& s) { return !s.orientation.gyro_rest_bias; }},
      {"orientation.rest_bias_undo=false", [](const LoopSettings& s) { return !s.orientation.rest_bias_undo; }},
      {"orientation.kf_init_samples=500", [](const LoopSettings& s) { return s.orientation.kf_init_samples == 500u; }},
      {"rest_bias.block_s=3.5", [](const LoopSettings& s) { return s.orientation.rest_bias.block_s == 3.5f; }},
      {"acc_correction.use_models=false",
       [](const LoopSettings& s) { return !s.orientation.acc_correction_settings.use_models; }},
      {"shock_gate.enabled=false", [](const LoopSettings& s) { return !s.shock_gate.enabled; }},
      {"shock_gate.correct_bridge=false", [](const LoopSettings& s) { return !s.shock_gate.correct_bridge; }},
      {"shock_gate.pre_ticks=8", [](const LoopSettings& s) { return s.shock_gate.pre_ticks == 8u; }},
      {"slf.peer_floor=false", [](const LoopSettings& s) { return !s.slf.peer_floor; }},
      {"slf.error_floor_deg=0.1", [](const LoopSettings& s) { return s.slf.error_floor_deg == 0.1f; }},
      {"slkf.q_release_s=1", [](const LoopSettings& s) { return s.slkf.q_release_s == 1.0f; }},
      {"slkf.r_release_s=0.5", [](const LoopSettings& s) { return s.slkf.r_release_s == 0.5f; }},
      {"ahrs.mag_tau_s=5", [](const LoopSettings& s) { return s.ahrs.mag_tau_s == 5.0f; }},
      {"ahrs.vertical_limit_deg=10", [](const LoopSettings& s) { return s.ahrs.vertical_limit_deg == 10.0f; }},
      {"dadkf.mode=accelerometers",
       [](const LoopSettings& s) { return s.dadkf.mode == fusion::DadKf::Mode::kAccelerometers; }},
      {"dadkf.acc_radius=single_acc_each",
       [](const LoopSettings& s) { return s.dadkf.acc_radius == fusion::DadKf::AccRadius::kSingleAccEach; }},
      {"survey.method=tangential",
       [](const LoopSettings& s) { return s.survey.method == fusion::wellpath::Method::kBalancedTangential; }},
      {"survey.window_ticks=100", [](const LoopSettings& s) { return s.survey.window_ticks == 100u; }},
  };
  return cases;
}

TEST(Settings, EachKeyFamilyThroughSetChangesItsField) {
  for (const FieldCase& c : field_cases()) {
    LoopSettings s;
    ASSERT_FALSE(c.holds(s)) << c.assignment << " holds already";
    std::string err;
    ASSERT_TRUE(probe::settings::apply_loop_settings(s, "", {c.assignment}, err)) << c.assignment << ": " << err;
    EXPECT_TRUE(c.holds(s)) << c.assignment;
  }
}

TEST(Settings, EachKeyFamilyThroughAFileChangesItsField) {
  // The same assignments as one file: [table] key = value.
  std::string text;
  std::string last_table;
  std::vector<std::pair<std::string, std::string>> rows;
  for (const FieldCase& c : field_cases()) {
    const std::string a = c.assignment;
    const size_t dot = a.find('.'), eq = a.find('=');
    rows.emplace_back(a.substr(0, dot), a.substr(dot + 1, eq - dot - 1) + " = " + a.substr(eq + 1));
  }
  for (const auto& [table, line] : rows) {
    if (table != last_table) text += "[" + table + "]\n";
    last_table = table;
    // Strings and enums need their quotes in a file.
    const size_t eq = line.find(" = ");
    const std::string v = line.substr(eq + 3);
    const bool word = !v.empty() && std::isalpha(static_cast<unsigned char>(v[0])) && v != "true" && v != "false";
    text += word ? line.substr(0, eq + 3) + "\"" + v + "\"\n" : line + "\n";
  }
  LoopSettings s;
  Schema schema;
  probe::settings::add_loop_settings(schema, s);
  std::string err;
  ASSERT_TRUE(schema.apply_toml(text, "s.toml", err)) << err << "\n" << text;
  for (const FieldCase& c : field_cases()) EXPECT_TRUE(c.holds(s)) << c.assignment;
}

TEST(Settings, QuotedAndBareStringsAreTheSame) {
  for (const char* a : {"loop.mounting=tool", "loop.mounting=\"tool\"", "loop.mounting='tool'", "loop.mounting = tool"}) {
    LoopSettings s;
    std::string err;
    ASSERT_TRUE(probe::settings::apply_loop_settings(s, "", {a}, err)) << a << ": " << err;
    EXPECT_EQ(s.mounting, fusion::Mounting::kTool) << a;
  }
}

std::string file_error(const std::string& text, const std::string& prefix = "") {
  LoopSettings s;
  Schema schema;
  probe::settings::add_loop_settings(schema, s);
  std::string err;
  EXPECT_FALSE(schema.apply_toml(text, "s.toml", err, prefix)) << text;
  return err;
}

std::string set_error(const std::string& assignment) {
  LoopSettings s;
  std::string err;
  EXPECT_FALSE(probe::settings::apply_loop_settings(s, "", {assignment}, err)) << assignment;
  return err;
}

TEST(Settings, FileErrorsNameTheFileTheKeyAndWhatIsWrong) {
  EXPECT_EQ(file_error("[orientation]\nfield_tcs = 1\n"), "s.toml: unknown key orientation.field_tcs");
  EXPECT_EQ(file_error("[orientaton]\nfield_tc_s = 1\n"), "s.toml: unknown table [orientaton]");
  EXPECT_EQ(file_error("field_tc_s = 1\n"), "s.toml: unknown key field_tc_s");
  EXPECT_EQ(file_error("orientation = 1\n"), "s.toml: orientation: expected a table, got an integer");
  EXPECT_EQ(file_error("[orientation.sub]\nx = 1\n"), "s.toml: unknown key orientation.sub");
  EXPECT_EQ(file_error("[shock_gate]\nenabled = 0\n"), "s.toml: shock_gate.enabled: expected a boolean, got an integer");
  EXPECT_EQ(file_error("[orientation]\nfield_tc_s = \"x\"\n"),
            "s.toml: orientation.field_tc_s: expected a number, got a string");
  EXPECT_EQ(file_error("[orientation]\nfield_tc_s = 99\n"), "s.toml: orientation.field_tc_s: 99 is out of range [0, 60] s");
  EXPECT_EQ(file_error("[orientation]\nfield_tc_s = nan\n"),
            "s.toml: orientation.field_tc_s: nan is out of range [0, 60] s");
  EXPECT_EQ(file_error("[slkf]\nq_release_s = -0.5\n"), "s.toml: slkf.q_release_s: -0.5 is out of range [0, 100] s");
  EXPECT_EQ(file_error("[ahrs]\nmag_tau_s = 0\n"), "s.toml: ahrs.mag_tau_s: 0 is out of range (0, 600] s");
  EXPECT_EQ(file_error("[ahrs]\nvertical_limit_deg = 90\n"),
            "s.toml: ahrs.vertical_limit_deg: 90 is out of range [0, 90) deg");
  EXPECT_EQ(file_error("[shock_gate]\npre_ticks = 1\n"), "s.toml: shock_gate.pre_ticks: 1 is out of range [2, 16] ticks");
  EXPECT_EQ(file_error("[shock_gate]\npre_ticks = 4.0\n"),
            "s.toml: shock_gate.pre_ticks: expected an integer, got a float");
  EXPECT_EQ(file_error("[loop]\nmounting = \"pipe\"\n"), "s.toml: loop.mounting: 'pipe' is not one of rig, tool");
  EXPECT_EQ(file_error("[loop]\nmounting = 1\n"), "s.toml: loop.mounting: expected a string, got an integer");
  EXPECT_EQ(file_error("[survey]\nmethod = \"asc\"\n"), "s.toml: survey.method: 'asc' is not one of mcm, tangential, radius");
  EXPECT_EQ(file_error("[slf]\npeer_flor = false\n", "settings."), "s.toml: unknown key settings.slf.peer_flor");
  const std::string parse = file_error("[orientation]\nfield_tc_s = \n");
  EXPECT_EQ(parse.rfind("s.toml:2:", 0), 0u) << parse;
  EXPECT_NE(parse.find("parse error"), std::string::npos) << parse;
  EXPECT_EQ(parse.find('\n'), std::string::npos) << parse;

  LoopSettings s;
  Schema schema;
  probe::settings::add_loop_settings(schema, s);
  std::string err;
  EXPECT_FALSE(schema.apply_file(::testing::TempDir() + "no_such_settings.toml", err));
  EXPECT_EQ(err, ::testing::TempDir() + "no_such_settings.toml: No such file or directory");
}

TEST(Settings, SetErrorsNameSetTheKeyAndWhatIsWrong) {
  EXPECT_EQ(set_error("slf.peer_flor=false"), "--set: unknown key slf.peer_flor");
  EXPECT_EQ(set_error("slff.peer_floor=false"), "--set: unknown table [slff]");
  EXPECT_EQ(set_error("peer_floor=false"), "--set: 'peer_floor=false' is not table.key=value");
  EXPECT_EQ(set_error("slf.peer_floor"), "--set: 'slf.peer_floor' is not table.key=value");
  EXPECT_EQ(set_error("=1"), "--set: '=1' is not table.key=value");
  EXPECT_EQ(set_error("slf.peer_floor=yes"), "--set: slf.peer_floor: expected a boolean, got 'yes'");
  EXPECT_EQ(set_error("slf.peer_floor=1"), "--set: slf.peer_floor: expected a boolean, got an integer");
  EXPECT_EQ(set_error("orientation.field_tc_s=99"), "--set: orientation.field_tc_s: 99 is out of range [0, 60] s");
  EXPECT_EQ(set_error("orientation.field_tc_s="), "--set: orientation.field_tc_s: expected a number, got ''");
  EXPECT_EQ(set_error("orientation.field_tc_s=1\nslf.peer_floor=false"),
            "--set: orientation.field_tc_s: expected a number, got '1\\nslf.peer_floor=false'");
  EXPECT_EQ(set_error("shock_gate.pre_ticks=1e3"), "--set: shock_gate.pre_ticks: expected an integer, got a float");
  EXPECT_EQ(set_error("loop.mounting=pipe"), "--set: loop.mounting: 'pipe' is not one of rig, tool");
  // A number on the command line is a plain decimal (TOML would take these).
  for (const char* v : {"0x10", "0o17", "0b11", "1_0", "nan", "inf", "+inf", "1e-45"}) {
    EXPECT_EQ(set_error(std::string("orientation.field_tc_s=") + v),
              std::string("--set: orientation.field_tc_s: expected a plain decimal number, got '") + v + "'");
  }
  EXPECT_EQ(set_error("shock_gate.pre_ticks=0x10"),
            "--set: shock_gate.pre_ticks: expected a plain decimal number, got '0x10'");
}

TEST(Settings, ABadSourceSetsNothing) {
  LoopSettings s;
  Schema schema;
  probe::settings::add_loop_settings(schema, s);
  const std::vector<std::string> before = texts(schema);
  std::string err;
  // Good keys before and after the bad one: none of them is set.
  EXPECT_FALSE(schema.apply_toml("[ahrs]\nmag_tau_s = 5\n[slf]\npeer_floor = 3\n[slkf]\nq_release_s = 1\n", "s.toml", err));
  EXPECT_EQ(texts(schema), before);
}

TEST(Settings, SetIsAppliedAfterTheFileAndInOrder) {
  const std::string path = test_common::temp_path("settings.toml");
  std::ofstream(path) << "[orientation]\nfield_tc_s = 0.5\n[slf]\npeer_floor = false\n";
  LoopSettings s;
  std::string err;
  ASSERT_TRUE(probe::settings::apply_loop_settings(
      s, path, {"orientation.field_tc_s=1", "slkf.q_release_s=2", "slkf.q_release_s=3"}, err))
      << err;
  EXPECT_EQ(s.orientation.field_tc_s, 1.0f);  // --set over the file
  EXPECT_FALSE(s.slf.peer_floor);              // the file's, untouched by --set
  EXPECT_EQ(s.slkf.q_release_s, 3.0f);         // the last --set
  // An error in the file stops before any --set.
  std::ofstream(path) << "[orientation]\nfield_tc_s = 61\n";
  LoopSettings t;
  EXPECT_FALSE(probe::settings::apply_loop_settings(t, path, {"slkf.q_release_s=2"}, err));
  EXPECT_EQ(err, path + ": orientation.field_tc_s: 61 is out of range [0, 60] s");
  EXPECT_EQ(t.slkf.q_release_s, LoopSettings{}.slkf.q_release_s);
}

// --list-settings: one line per key with its type, default, range and doc;
// read back as a settings file it changes nothing.
TEST(Settings, ListIsASettingsFileAtTheDefaults) {
  LoopSettings s;
  Schema schema;
  probe::settings::add_loop_settings(schema, s);
  const std::string list = schema.list();
  for (const Entry& e : schema.entries()) {
    const std::string line_start = "\n" + std::string(e.key) + " = " + Schema::value_text(e);
    const size_t table_at = list.find("\n[" + e.table + "]  # ");
    ASSERT_NE(table_at, std::string::npos) << e.table;
    const size_t at = list.find(line_start, table_at);
    ASSERT_NE(at, std::string::npos) << e.name();
    const std::string line = list.substr(at + 1, list.find('\n', at + 1) - at - 1);
    EXPECT_NE(line.find(std::string("# ") + probe::settings::kind_name(e.kind)), std::string::npos) << line;
    EXPECT_NE(line.find(e.doc), std::string::npos) << line;
    EXPECT_GT(std::string(e.doc).size(), 5u) << e.name();
  }
  EXPECT_NE(list.find("field_tc_s = 0.25"), std::string::npos);
  EXPECT_NE(list.find("# float [0, 60] s: "), std::string::npos);
  EXPECT_NE(list.find("mounting = \"rig\""), std::string::npos);
  EXPECT_NE(list.find("# enum rig|tool: "), std::string::npos);
  EXPECT_NE(list.find("\n[shock_gate]  # fusion::ShockGate::Settings"), std::string::npos);
  const std::vector<std::string> before = texts(schema);
  // Every value away from its default first, then the list puts them back.
  LoopSettings other;
  Schema changed;
  probe::settings::add_loop_settings(changed, other);
  std::string err;
  for (const Entry& e : changed.entries()) ASSERT_TRUE(changed.apply_assignment(e.name() + "=" + other_value(e), err)) << err;
  ASSERT_TRUE(changed.apply_toml(list, "list.toml", err)) << err;
  EXPECT_EQ(texts(changed), before);
}

}  // namespace
