// probe.toml's [settings] table: the board loader keeps it as TOML text
// (hal/linux BoardConfig::settings_toml) and the settings module applies it
// as probe-fw --hal linux does, its keys named with the "settings." prefix.
#include <gtest/gtest.h>

#include <string>

#include "hal/linux/config.hpp"
#include "probe/board_config_file.hpp"
#include "probe/settings_toml.hpp"
#include "test_common/run_tool.hpp"

namespace {

/// The example configuration without its [settings] table, plus `settings`.
std::string example_with(const std::string& settings) {
  std::string text = test_common::slurp(PROBE_EXAMPLE_CONFIG);
  const size_t at = text.find("\n[settings]");
  if (at != std::string::npos) text.resize(at + 1);
  return text + settings;
}

/// Loads `text` as probe.toml and applies its [settings] to `s`; the first error in `err`.
bool load_and_apply(const std::string& text, firmware::LoopSettings& s, std::string& err) {
  const auto cfg = hal::linux_io::parse_board_config(text, "probe.toml", err);
  if (!cfg) return false;
  probe::settings::Schema schema;
  probe::settings::add_loop_settings(schema, s);
  return schema.apply_toml(cfg->settings_toml, "probe.toml", err, "settings.");
}

TEST(BoardSettings, TheExampleConfigsSettingsApply) {
  std::string err;
  const auto cfg = probe::load_board_config(PROBE_EXAMPLE_CONFIG, err);
  ASSERT_TRUE(cfg) << err;
  EXPECT_FALSE(cfg->settings_toml.empty());
  firmware::LoopSettings s;
  s.slkf.q_release_s = 5.0f;
  s.shock_gate.enabled = false;
  probe::settings::Schema schema;
  probe::settings::add_loop_settings(schema, s);
  ASSERT_TRUE(schema.apply_toml(cfg->settings_toml, PROBE_EXAMPLE_CONFIG, err, "settings.")) << err;
  EXPECT_EQ(s.slkf.q_release_s, 0.0f);
  EXPECT_TRUE(s.shock_gate.enabled);
}

TEST(BoardSettings, TablesAndDottedKeysBothSetTheirFields) {
  firmware::LoopSettings s;
  std::string err;
  ASSERT_TRUE(load_and_apply(example_with("[settings]\nahrs.mag_tau_s = 5\n\n[settings.slf]\npeer_floor = false\n"
                                          "[settings.survey]\nmethod = \"radius\"\n"),
                             s, err))
      << err;
  EXPECT_EQ(s.ahrs.mag_tau_s, 5.0f);
  EXPECT_FALSE(s.slf.peer_floor);
  EXPECT_EQ(s.survey.method, fusion::wellpath::Method::kRadiusOfCurvature);
}

TEST(BoardSettings, WithoutTheTableNothingChanges) {
  std::string err;
  const auto cfg = hal::linux_io::parse_board_config(example_with(""), "probe.toml", err);
  ASSERT_TRUE(cfg) << err;
  EXPECT_TRUE(cfg->settings_toml.empty());
  firmware::LoopSettings s;
  ASSERT_TRUE(load_and_apply(example_with(""), s, err)) << err;
  probe::settings::Schema a, b;
  firmware::LoopSettings d;
  probe::settings::add_loop_settings(a, s);
  probe::settings::add_loop_settings(b, d);
  EXPECT_EQ(a.list(), b.list());
}

TEST(BoardSettings, ErrorsNameTheConfigAndTheSettingsKey) {
  firmware::LoopSettings s;
  std::string err;
  EXPECT_FALSE(load_and_apply(example_with("[settings.slf]\npeer_flor = false\n"), s, err));
  EXPECT_EQ(err, "probe.toml: unknown key settings.slf.peer_flor");
  EXPECT_FALSE(load_and_apply(example_with("[settings]\nslkf.q_release_s = 200\n"), s, err));
  EXPECT_EQ(err, "probe.toml: settings.slkf.q_release_s: 200 is out of range [0, 100] s");
  EXPECT_FALSE(load_and_apply(example_with("[settings.shockgate]\nenabled = false\n"), s, err));
  EXPECT_EQ(err, "probe.toml: unknown table [settings.shockgate]");
  EXPECT_FALSE(load_and_apply(example_with("[settings.shock_gate]\nenabled = \"no\"\n"), s, err));
  EXPECT_EQ(err, "probe.toml: settings.shock_gate.enabled: expected a boolean, got a string");
  // Not a table of tables: the board loader's own line.
  EXPECT_FALSE(load_and_apply(example_with("[settings]\nslf = 1\n"), s, err));
  EXPECT_EQ(err, "probe.toml: settings.slf: expected a table ([settings.<module>]), got an integer");
  EXPECT_FALSE(load_and_apply("settings = 3\n" + example_with(""), s, err));  // a top-level key
  EXPECT_EQ(err, "probe.toml: settings: expected a table, got an integer");
}

}  // namespace
