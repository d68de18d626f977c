// The probe.toml loader and LinuxBoard::open's one-line device errors.
#include <gtest/gtest.h>

#include "fake_gpio.hpp"
#include "fake_sys.hpp"
#include "hal/linux/board.hpp"
#include "hal/linux/config.hpp"
#include "probe/board_config_file.hpp"

using hal::linux_io::BoardConfig;
using hal::linux_io::parse_board_config;

namespace {

const char* kGood = R"(
[spi]
a = "/dev/spidev0.0"
b = "/dev/spidev0.1"
[gpio]
chip = "gpiochip0"
data_ready = { a = 17, b = 22 }
reset = { a = 27 }
[serial]
device = "/dev/ttyS1"
[geometry]
d_m = 0.6
[mounting]
convention = "borehole"
[geomagnetic]
btotal_mgauss = 561.25
dip_deg = 73.3139
declination_deg = -4.5
)";

/// Replace the first occurrence of `from` in the good file.
std::string with(const std::string& from, const std::string& to) {
  std::string s = kGood;
  const size_t at = s.find(from);
  if (at == std::string::npos) ADD_FAILURE() << "no '" << from << "' in the good file";
  else s.replace(at, from.size(), to);
  return s;
}

std::string error_of(const std::string& text) {
  std::string err;
  auto cfg = parse_board_config(text, "t.toml", err);
  EXPECT_FALSE(cfg.has_value());
  EXPECT_EQ(err.find('\n'), std::string::npos) << "not one line: " << err;
  return err;
}

}  // namespace

TEST(BoardConfig, TheExampleFileLoads) {
  std::string err;
  auto cfg = probe::load_board_config(HAL_LINUX_EXAMPLE_TOML, err);
  ASSERT_TRUE(cfg) << err;
  EXPECT_EQ(cfg->unit[0].spi, "/dev/spidev0.0");
  EXPECT_EQ(cfg->unit[1].spi, "/dev/spidev0.1");
  EXPECT_EQ(cfg->unit[1].reset.chip, "gpiochip0");
  EXPECT_EQ(cfg->unit[1].reset.offset, 23u);
  EXPECT_EQ(cfg->serial.baud, 115200u);
  EXPECT_TRUE(cfg->can_enabled);
  ASSERT_EQ(cfg->can.filters.size(), 1u);
  EXPECT_EQ(cfg->can.filters[0].id, 0x600u);
  EXPECT_EQ(cfg->can.filters[0].mask, 0x700u);
  EXPECT_EQ(cfg->convention, hal::linux_io::MountingConvention::kBorehole);
  EXPECT_EQ(cfg->calibration_file, std::string(HAL_LINUX_EXAMPLE_DIR) + "/calib.bin");
  EXPECT_FLOAT_EQ(cfg->d_m, 0.6f);
  EXPECT_EQ(cfg->output_decimation, 8);
}

TEST(BoardConfig, AGoodFileGivesEveryValueAndTheDefaults) {
  std::string err;
  auto cfg = parse_board_config(kGood, "t.toml", err);
  ASSERT_TRUE(cfg) << err;
  const BoardConfig& c = *cfg;
  EXPECT_TRUE(c.unit[0].fitted);
  EXPECT_TRUE(c.unit[1].fitted);
  EXPECT_EQ(c.unit[0].data_ready.chip, "gpiochip0");
  EXPECT_EQ(c.unit[0].data_ready.offset, 17u);
  EXPECT_EQ(c.unit[1].data_ready.offset, 22u);
  EXPECT_TRUE(c.unit[0].reset.present);
  EXPECT_FALSE(c.unit[1].reset.present);
  EXPECT_EQ(c.spi_max_speed_hz, 2'000'000u);
  EXPECT_EQ(c.serial.path, "/dev/ttyS1");
  EXPECT_EQ(c.serial.baud, 115200u);
  EXPECT_EQ(c.serial.direction, hal::linux_io::DirectionMode::kAuto);
  EXPECT_FALSE(c.can_enabled);
  EXPECT_FLOAT_EQ(c.geomagnetic.btotal_mgauss, 561.25f);
  EXPECT_FLOAT_EQ(c.geomagnetic.declination_deg, -4.5f);
  EXPECT_EQ(c.output_decimation, 8);
  EXPECT_EQ(c.unit[0].mounting[2].axis, 2);
}

TEST(BoardConfig, SingleImuWithoutSpiB) {
  std::string err;
  auto cfg = parse_board_config(with("b = \"/dev/spidev0.1\"\n", ""), "t.toml", err);
  // data_ready.b is still given: that is an error naming it.
  EXPECT_FALSE(cfg);
  EXPECT_EQ(err, "t.toml: gpio.data_ready.b: given, but spi.b is not (unit not fitted)");
  std::string s = with("b = \"/dev/spidev0.1\"\n", "");
  s.replace(s.find("a = 17, b = 22"), 14, "a = 17");
  cfg = parse_board_config(s, "t.toml", err);
  ASSERT_TRUE(cfg) << err;
  EXPECT_FALSE(cfg->unit[1].fitted);
}

TEST(BoardConfig, MissingKeysAreNamed) {
  EXPECT_EQ(error_of(with("device = \"/dev/ttyS1\"", "")), "t.toml: missing key serial.device");
  EXPECT_EQ(error_of(with("a = \"/dev/spidev0.0\"", "")), "t.toml: missing key spi.a");
  EXPECT_EQ(error_of(with("d_m = 0.6", "")), "t.toml: missing key geometry.d_m");
  EXPECT_EQ(error_of(with("[geometry]\nd_m = 0.6\n", "")), "t.toml: missing key geometry");
  EXPECT_EQ(error_of(with("dip_deg = 73.3139", "")), "t.toml: missing key geomagnetic.dip_deg");
  EXPECT_EQ(error_of(with("a = 17, b = 22", "a = 17")), "t.toml: missing key gpio.data_ready.b");
  EXPECT_EQ(error_of(with("[serial]\n", "[serial]\ndirection = \"gpio\"\n")),
            "t.toml: missing key serial.de_line (required when serial.direction = \"gpio\")");
}

TEST(BoardConfig, WrongTypesAreNamed) {
  EXPECT_EQ(error_of(with("[serial]\n", "[serial]\nbaud = \"fast\"\n")),
            "t.toml: serial.baud: expected an integer, got a string");
  EXPECT_EQ(error_of(with("d_m = 0.6", "d_m = \"0.6\"")), "t.toml: geometry.d_m: expected a number, got a string");
  EXPECT_EQ(error_of(with("a = 17, b = 22", "a = 17, b = 2.5")),
            "t.toml: gpio.data_ready.b: expected a line offset or { chip, line }, got a float");
  EXPECT_EQ(error_of(with("[serial]\n", "[serial]\nde_active_low = 1\n")),
            "t.toml: serial.de_active_low: expected a boolean, got an integer");
  EXPECT_EQ(error_of("geometry = 3\n" + with("[geometry]\nd_m = 0.6\n", "")),
            "t.toml: geometry: expected a table, got an integer");
}

TEST(BoardConfig, OutOfRangeValuesAreNamed) {
  EXPECT_EQ(error_of(with("d_m = 0.6", "d_m = 12")), "t.toml: geometry.d_m: 12 is out of range (0, 10] m");
  EXPECT_EQ(error_of(with("d_m = 0.6", "d_m = 0")), "t.toml: geometry.d_m: 0 is out of range (0, 10] m");
  EXPECT_EQ(error_of(with("d_m = 0.6", "d_m = nan")), "t.toml: geometry.d_m: nan is out of range (0, 10] m");
  EXPECT_EQ(error_of(with("dip_deg = 73.3139", "dip_deg = 95")),
            "t.toml: geomagnetic.dip_deg: 95 is out of range [-90, 90] deg");
  EXPECT_EQ(error_of(with("btotal_mgauss = 561.25", "btotal_mgauss = 56125")),
            "t.toml: geomagnetic.btotal_mgauss: 56125 is out of range [200, 700] mgauss");
  EXPECT_EQ(error_of(with("[serial]\n", "[serial]\nbaud = 12345\n")),
            "t.toml: serial.baud: 12345 is not supported (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)");
  EXPECT_EQ(error_of(with("[mounting]", "[output]\ndecimation = 0\n[mounting]")),
            "t.toml: output.decimation: 0 is out of range [1, 1024]");
  EXPECT_EQ(error_of(with("[spi]\n", "[spi]\nmax_speed_hz = 4000000\n")),
            "t.toml: spi.max_speed_hz: 4000000 is out of range [10000, 2000000] Hz (ADIS16448 ≤ 2 MHz)");
  EXPECT_EQ(error_of(with("[serial]\n", "[serial]\ndirection = \"magic\"\n")),
            "t.toml: serial.direction: 'magic' is not one of auto, kernel, rts, gpio, none");
  EXPECT_EQ(error_of(with("convention = \"borehole\"", "convention = \"sideways\"")),
            "t.toml: mounting.convention: 'sideways' is not one of rig, borehole");
  EXPECT_EQ(error_of(with("convention = \"borehole\"", "convention = \"borehole\"\nfusion = \"free\"")),
            "t.toml: mounting.fusion: 'free' is not one of rig, tool");
  EXPECT_EQ(error_of(with("[mounting]", "[calibration]\nfile = \"\"\n[mounting]")),
            "t.toml: calibration.file: must not be empty");
  EXPECT_EQ(error_of(with("[mounting]", "[calibration]\nblob = \"c.bin\"\n[mounting]")),
            "t.toml: unknown key calibration.blob");
}

TEST(BoardConfig, GeometryTakesTheRadiiAndChecksD) {
  std::string err;
  auto cfg = parse_board_config(with("d_m = 0.6", "d_m = 0.75"), "t.toml", err);
  ASSERT_TRUE(cfg) << err;  // D alone: IMU A at the rig's 0.4 m, IMU B at 0.4 + D
  EXPECT_EQ(cfg->rho_a_m, 0.4f);
  EXPECT_EQ(cfg->rho_b_m, 0.4f + 0.75f);
  cfg = parse_board_config(with("d_m = 0.6", "rho_a_m = 0.25\nrho_b_m = 1.45"), "t.toml", err);
  ASSERT_TRUE(cfg) << err;
  EXPECT_EQ(cfg->rho_a_m, 0.25f);
  EXPECT_EQ(cfg->rho_b_m, 1.45f);
  EXPECT_EQ(cfg->d_m, 1.45f - 0.25f);
  cfg = parse_board_config(with("d_m = 0.6", "rho_a_m = 0.25\nrho_b_m = 1.45\nd_m = 1.2"), "t.toml", err);
  ASSERT_TRUE(cfg) << err;
  cfg = parse_board_config(with("d_m = 0.6", "rho_b_m = 1.45\nd_m = 1.2"), "t.toml", err);
  ASSERT_TRUE(cfg) << err;
  EXPECT_NEAR(cfg->rho_a_m, 0.25f, 1e-6f);
  EXPECT_EQ(error_of(with("d_m = 0.6", "rho_a_m = 0.25\nrho_b_m = 1.45\nd_m = 0.6")),
            "t.toml: geometry.d_m: 0.6 is not rho_b_m - rho_a_m = 1.2 m");
  EXPECT_EQ(error_of(with("d_m = 0.6", "rho_a_m = 0.25")),
            "t.toml: missing key geometry.d_m");
  EXPECT_EQ(error_of(with("d_m = 0.6", "rho_a_m = 0.5\nrho_b_m = 0.4")),
            "t.toml: geometry.rho_b_m: 0.4 - rho_a_m 0.5 is a D out of range (0, 10] m");
  EXPECT_EQ(error_of(with("d_m = 0.6", "rho_b_m = 0.5\nd_m = 0.6")),
            "t.toml: geometry.d_m: 0.6 puts IMU A before the centre of rotation (rho_b_m 0.5 m)");
}

// The IMUs' offsets from the tool axis: 0 unless given, each within +-0.5 m.
TEST(BoardConfig, GeometryTakesTheOffsetsFromTheToolAxis) {
  std::string err;
  auto cfg = parse_board_config(with("d_m = 0.6", "d_m = 0.6"), "t.toml", err);
  ASSERT_TRUE(cfg) << err;
  EXPECT_EQ(cfg->offset_a_y_m, 0.0f);
  EXPECT_EQ(cfg->offset_b_z_m, 0.0f);
  cfg = parse_board_config(with("d_m = 0.6", "d_m = 0.6\noffset_a_y_m = 0.03\noffset_b_z_m = -0.02"), "t.toml", err);
  ASSERT_TRUE(cfg) << err;
  EXPECT_EQ(cfg->offset_a_y_m, 0.03f);
  EXPECT_EQ(cfg->offset_a_z_m, 0.0f);
  EXPECT_EQ(cfg->offset_b_y_m, 0.0f);
  EXPECT_EQ(cfg->offset_b_z_m, -0.02f);
  EXPECT_EQ(error_of(with("d_m = 0.6", "d_m = 0.6\noffset_b_y_m = 0.6")),
            "t.toml: geometry.offset_b_y_m: 0.6 is out of range [-0.5, 0.5] m");
}

TEST(BoardConfig, FusionMountingDefaultsToTheTool) {
  std::string err;
  auto plain = parse_board_config(with("convention = \"borehole\"", "convention = \"borehole\""), "t.toml", err);
  ASSERT_TRUE(plain) << err;
  EXPECT_EQ(plain->fusion, hal::linux_io::FusionMounting::kTool);
  EXPECT_EQ(plain->convention, hal::linux_io::MountingConvention::kBorehole);
  auto rig = parse_board_config(with("convention = \"borehole\"", "fusion = \"rig\""), "t.toml", err);
  ASSERT_TRUE(rig) << err;
  EXPECT_EQ(rig->fusion, hal::linux_io::FusionMounting::kRig);
  EXPECT_EQ(rig->convention, hal::linux_io::MountingConvention::kRig);
  // The convention follows the fusion: a file that names the other is refused.
  EXPECT_EQ(error_of(with("convention = \"borehole\"", "convention = \"borehole\"\nfusion = \"rig\"")),
            "t.toml: mounting.convention: 'borehole' is not the convention of mounting.fusion = 'rig' (rig)");
}

TEST(BoardConfig, MountingMustBeARightHandedAxisPermutation) {
  std::string err;
  auto ok = parse_board_config(with("convention = \"borehole\"", "convention = \"borehole\"\na = [\"-z\", \"+y\", \"+x\"]"),
                               "t.toml", err);
  ASSERT_TRUE(ok) << err;
  EXPECT_EQ(ok->unit[0].mounting[0].axis, 2);
  EXPECT_EQ(ok->unit[0].mounting[0].sign, -1);
  EXPECT_EQ(error_of(with("convention = \"borehole\"", "convention = \"borehole\"\na = [\"+z\", \"+y\", \"+x\"]")),
            "t.toml: mounting.a: the axes form a left-handed frame (mirror image): flip one sign");
  EXPECT_EQ(error_of(with("convention = \"borehole\"", "convention = \"borehole\"\nb = [\"+x\", \"+x\", \"+z\"]")),
            "t.toml: mounting.b: sensor axis x used twice");
  EXPECT_EQ(error_of(with("convention = \"borehole\"", "convention = \"borehole\"\na = [\"+x\", \"+w\", \"+z\"]")),
            "t.toml: mounting.a[1]: expected one of +x -x +y -y +z -z");
}

TEST(BoardConfig, UnknownKeysAndSyntaxErrorsAreOneLine) {
  EXPECT_EQ(error_of(with("[serial]\n", "[serial]\nbaudrate = 9600\n")), "t.toml: unknown key serial.baudrate");
  EXPECT_EQ(error_of(std::string(kGood) + "[extra]\nx = 1\n"), "t.toml: unknown key extra");
  const std::string e = error_of(with("d_m = 0.6", "d_m = = 0.6"));
  EXPECT_EQ(e.rfind("t.toml:", 0), 0u);
  EXPECT_NE(e.find("parse error"), std::string::npos) << e;
  // An unknown key is the file's text: a long or unprintable one is named
  // by its first 80 characters, escaped.
  const std::string long_key(300, 'f');
  const std::string el = error_of(with("[serial]\n", "[serial]\n" + long_key + " = 1\n"));
  EXPECT_EQ(el, "t.toml: unknown key serial." + long_key.substr(0, 80) + "...");
  EXPECT_EQ(error_of(with("[serial]\n", "[serial]\n\"a\\u0001b\" = 1\n")), "t.toml: unknown key serial.a\\x01b");
  std::string err;
  EXPECT_FALSE(probe::load_board_config("/nonexistent/probe.toml", err));
  EXPECT_EQ(err, "/nonexistent/probe.toml: No such file or directory");
}

// ---- LinuxBoard::open: every device, one line naming the failing one ---------

namespace {

BoardConfig good_config() {
  std::string err;
  auto cfg = parse_board_config(std::string(kGood) + "[can]\ninterface = \"can0\"\n", "t.toml", err);
  EXPECT_TRUE(cfg) << err;
  return *cfg;
}

}  // namespace

TEST(LinuxBoard, OpensEverythingThroughTheSeamsAndDescribesIt) {
  fake::Clock clock;
  fake::Sys sys;
  sys.ifindex["can0"] = 2;
  fake::Gpio gpio(clock);
  std::string err;
  auto board = hal::linux_io::LinuxBoard::open(good_config(), sys, gpio, err);
  ASSERT_TRUE(board) << err;
  auto a = board->ports(0);
  auto b = board->ports(1);
  EXPECT_NE(a.spi, nullptr);
  EXPECT_NE(a.data_ready, nullptr);
  EXPECT_NE(a.reset, nullptr);
  EXPECT_NE(b.spi, nullptr);
  EXPECT_EQ(b.reset, nullptr);  // no reset.b in the file
  EXPECT_EQ(a.spi->chip_select(), 0);
  EXPECT_EQ(b.spi->chip_select(), 1);
  EXPECT_NE(board->serial(), nullptr);
  EXPECT_NE(board->can(), nullptr);
  EXPECT_EQ(gpio.opened, std::vector<std::string>{"gpiochip0"});  // one chip, opened once
  EXPECT_EQ(gpio.outputs[27]->values, std::vector<int>{1});       // RST requested released (high)
  const auto lines = board->describe();
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0],
            "imu A: /dev/spidev0.0 mode 3, max 2000000 Hz, bufsiz 4096; data-ready gpiochip0 line 17; reset gpiochip0 "
            "line 27 (active low)");
  EXPECT_EQ(lines[1], "imu B: /dev/spidev0.1 mode 3, max 2000000 Hz, bufsiz 4096; data-ready gpiochip0 line 22; "
                      "reset none (software reset)");
  EXPECT_EQ(lines[2], "serial: /dev/ttyS1 115200 8N1 raw, direction: kernel RS485 (RTS high while sending, delays "
                      "0/0 ms)");
  EXPECT_EQ(lines[3], "can: can0 (classic CAN, no filters)");
}

TEST(LinuxBoard, AMissingDeviceIsOneLineNamingItsKey) {
  // With the real system calls: this machine has no spidev.
  BoardConfig cfg = good_config();
  cfg.unit[0].spi = "/dev/spidev-does-not-exist";
  std::string err;
  EXPECT_FALSE(hal::linux_io::LinuxBoard::open(cfg, err));
  EXPECT_EQ(err, "spi.a: /dev/spidev-does-not-exist: No such file or directory");
}

TEST(LinuxBoard, EachDeviceClassNamesItsKey) {
  struct Case {
    const char* what;
    std::function<void(fake::Sys&, fake::Gpio&)> break_it;
    std::string want;
  };
  const std::vector<Case> cases = {
      {"spi b permission", [](fake::Sys& s, fake::Gpio&) { s.open_errno["/dev/spidev0.1"] = EACCES; },
       "spi.b: /dev/spidev0.1: Permission denied"},
      {"gpio chip missing", [](fake::Sys&, fake::Gpio& g) { g.missing["gpiochip0"] = 1; },
       "gpio.data_ready.a: gpiochip0: No such file or directory"},
      {"drdy busy", [](fake::Sys&, fake::Gpio& g) { g.busy[22] = EBUSY; },
       "gpio.data_ready.b: gpiochip0 line 22: Device or resource busy"},
      {"reset busy", [](fake::Sys&, fake::Gpio& g) { g.busy[27] = EBUSY; },
       "gpio.reset.a: gpiochip0 line 27: Device or resource busy"},
      {"serial permission", [](fake::Sys& s, fake::Gpio&) { s.open_errno["/dev/ttyS1"] = EACCES; },
       "serial.device: /dev/ttyS1: Permission denied"},
      {"no socketcan", [](fake::Sys& s, fake::Gpio&) { s.socket_errno = EAFNOSUPPORT; },
       "can.interface: can0: socket(PF_CAN, SOCK_RAW, CAN_RAW): Address family not supported by protocol (this "
       "kernel has no SocketCAN: CONFIG_CAN / can-raw module missing)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    fake::Clock clock;
    fake::Sys sys;
    sys.ifindex["can0"] = 2;
    fake::Gpio gpio(clock);
    c.break_it(sys, gpio);
    std::string err;
    EXPECT_FALSE(hal::linux_io::LinuxBoard::open(good_config(), sys, gpio, err));
    EXPECT_EQ(err, c.want);
  }
}

TEST(LinuxBoard, RealLibgpiodPathReportsTheChipKey) {
  // Fake spidev, real libgpiod v1: there is no such chip on this machine.
  BoardConfig cfg = good_config();
  cfg.unit[0].data_ready.chip = "gpiochip-none";
  fake::Sys sys;
  std::string err;
  EXPECT_FALSE(hal::linux_io::LinuxBoard::open(cfg, sys, hal::linux_io::gpiod_v1_provider(), err));
  EXPECT_EQ(err.rfind("gpio.data_ready.a: gpiochip-none: ", 0), 0u) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos);
}
