// probe-m4-mps2: the Cortex-M4F image on real peripherals. firmware::ProbeLoop
// (both ADIS16448 drivers and the whole fusion, as mission.cpp runs it) is
// wired to the MPS2 board's PL022 SPI and CMSDK GPIO instead of the
// simulated chips; the surface link streams out of UART0 and the CMSDK
// watchdog is petted every step. The loop paces itself on the primary unit's
// data-ready edge (as on the probe), not on the SysTick scheduler.
//
// Board wiring (README.md "Real peripherals"): PL022 shield 0 SPI at
// 0x40026000; GPIO0 pin 0/1 = CS of IMU A/B, pin 2/3 = RST of IMU A/B
// (all active low), pin 4/5 = DIO1 data-ready of IMU A/B (rising edge).
//
// Semihosting command line: `--steps N` ends the run after N loop steps
// (the qemu test: qemu has no ADIS16448 behind the PL022 and no GPIO);
// without it the loop runs for as long as the board is powered.
#include <cstddef>
#include <cstdint>

#include "cortexm/cmsdk_gpio.hpp"
#include "cortexm/cmsdk_uart.hpp"
#include "cortexm/format.hpp"
#include "cortexm/memory_storage.hpp"
#include "cortexm/pl022_spi.hpp"
#include "cortexm/semihost.hpp"
#include "cortexm/stack.hpp"
#include "cortexm/systick_clock.hpp"
#include "cortexm/watchdog.hpp"
#include "firmware/calibration_store.hpp"
#include "firmware/probe_loop.hpp"
#include "firmware/surface_link.hpp"

namespace {

using cortexm::Text;
namespace semihost = cortexm::semihost;

constexpr uint8_t kCsPin[2] = {0, 1};
constexpr uint8_t kRstPin[2] = {2, 3};
constexpr uint8_t kDrdyPin[2] = {4, 5};
/// Ten loop periods without a pet is a hung loop (as mission.cpp).
constexpr uint32_t kWatchdogUs = 48'828;
// The calibration region: two 4 KiB sectors of the board's non-volatile
// memory above the image, one per slot (firmware::CalibrationSlots), so a
// calibration loaded over the link replaces the old one whole or not at all.
// SSRAM1 on qemu, which the linker script treats as flash and plain stores
// write. A port names its own two flash sectors here and programs them
// through its flash controller.
constexpr uintptr_t kCalibrationRegionAddr = 0x0010'0000;
constexpr size_t kCalibrationRegionBytes = 2 * 4096;

// Static storage: no heap, and the stack stays small.
cortexm::SysTickClock g_clock;
cortexm::CmsdkGpio g_gpio0(cortexm::CmsdkGpio::kGpio0Base);
cortexm::CmsdkOutputLine g_cs_a(g_gpio0, kCsPin[0], true);
cortexm::CmsdkOutputLine g_cs_b(g_gpio0, kCsPin[1], true);
cortexm::CmsdkOutputLine g_rst_a(g_gpio0, kRstPin[0], true);
cortexm::CmsdkOutputLine g_rst_b(g_gpio0, kRstPin[1], true);
cortexm::CmsdkDataReady g_drdy_a(g_gpio0, kDrdyPin[0], g_clock);
cortexm::CmsdkDataReady g_drdy_b(g_gpio0, kDrdyPin[1], g_clock);
cortexm::Pl022Bus g_spi(cortexm::Pl022Bus::kSpiShield0Base, g_clock);
cortexm::Pl022Device g_imu_a(g_spi, g_cs_a, 0);
cortexm::Pl022Device g_imu_b(g_spi, g_cs_b, 1);
cortexm::CmsdkUart g_uart(cortexm::CmsdkUart::kUart0Base, 115'200);
cortexm::MemoryNvStorage g_calibration_region(kCalibrationRegionAddr, kCalibrationRegionBytes,
                                              cortexm::MemoryNvStorage::Access::kStores);
firmware::CalibrationSlots g_calibration(g_calibration_region);
firmware::LinkSettings link_settings() {
  firmware::LinkSettings s;
  s.calibration_store = &g_calibration;  // calibration-commit writes the other slot
  return s;
}
firmware::SurfaceLink g_link(&g_uart, link_settings());

void line(const cortexm::Formatter& t) { semihost::write_line(t.c_str()); }

/// The value of `--steps N` on the semihosting command line; 0 = none.
uint32_t steps_from_cmdline() {
  static char buf[128];
  const int32_t n = semihost::get_cmdline(buf, sizeof buf);
  if (n <= 0) return 0;
  constexpr char kFlag[] = "--steps ";
  for (size_t i = 0; i + sizeof kFlag - 1 < sizeof buf && buf[i] != '\0'; ++i) {
    size_t k = 0;
    while (k < sizeof kFlag - 1 && buf[i + k] == kFlag[k]) ++k;
    if (k != sizeof kFlag - 1) continue;
    uint32_t v = 0;
    for (size_t j = i + k; j < sizeof buf && buf[j] >= '0' && buf[j] <= '9' && v < 100'000'000; ++j) {
      v = v * 10 + static_cast<uint32_t>(buf[j] - '0');
    }
    return v;
  }
  return 0;
}

void drain_events(firmware::ProbeLoop& loop) {
  for (firmware::LoopEvent e = loop.take_event(); e.event != adis16448::Event::kNone; e = loop.take_event()) {
    const bool good = e.event == adis16448::Event::kUp || e.event == adis16448::Event::kRecovered;
    g_link.on_loop_event(e, g_clock.now_ns(), good ? "" : loop.unit(e.unit).last_error());
  }
}

struct RunCounts {
  uint32_t steps = 0, valid_a = 0, valid_b = 0, drdy_timeouts = 0;
};

/// Loop steps until `max_steps` (0: for ever), each framed onto the link.
RunCounts run(firmware::ProbeLoop& loop, cortexm::Watchdog* wd, uint32_t max_steps) {
  RunCounts c;
  firmware::AppliedLinkSettings applied;
  firmware::Tick tick;
  uint32_t loads = 0;
  for (uint32_t n = 0; max_steps == 0 || n < max_steps; ++n) {
    if (wd != nullptr) wd->pet();
    if (loop.step(tick) != hal::Status::kOk) break;
    drain_events(loop);
    g_link.on_tick(tick, firmware::link_inputs(loop));
    firmware::apply_link_settings(g_link, loop, applied);
    if (g_link.calibration_loads() != loads) {  // a blob the link stored: in use from the next tick
      loads = g_link.calibration_loads();
      loop.load_calibration(&g_calibration);
    }
    ++c.steps;
    c.valid_a += tick.valid[0] ? 1u : 0u;
    c.valid_b += tick.valid[1] ? 1u : 0u;
    c.drdy_timeouts += tick.drdy_timeout ? 1u : 0u;
  }
  return c;
}

}  // namespace

int main() {
  g_clock.start();
  semihost::write_line("probe-m4-mps2: Cortex-M4F on mps2-an386, PL022 SPI + CMSDK GPIO");
  const uint32_t max_steps = steps_from_cmdline();
  firmware::ImuPorts a{&g_imu_a, &g_drdy_a, &g_rst_a};
  firmware::ImuPorts b{&g_imu_b, &g_drdy_b, &g_rst_b};
  firmware::LoopSettings settings;
  settings.work_clock = &g_clock;
  static firmware::ProbeLoop loop(g_clock, a, b, settings);
  // The calibration from its slot; missing or corrupt: identity, flagged
  // in every frame, and the probe runs on.
  const fusion::calib::BlobStatus cal = loop.load_calibration(&g_calibration);

  Text<160> t;
  t.str("mps2: calibration ").str(fusion::calib::to_string(cal));
  if (cal == fusion::calib::BlobStatus::kOk) {
    const uint8_t units = loop.calibration().set.calibrated_units;
    t.str(", units").str((units & 1u) != 0 ? " A" : "").str((units & 2u) != 0 ? " B" : "");
    t.str(", crc32 0x").hex(loop.calibration().crc32, 8);
    const firmware::CalibrationSlots::InUse slot = g_calibration.in_use();
    t.str(slot.plain ? ", plain blob in slot " : ", slot ").dec(slot.slot);
  }
  line(t);
  t.clear();
  const int up = loop.bring_up();
  drain_events(loop);
  line(t.str("mps2: units up ").dec(up));
  for (int u = 0; u < firmware::kUnits; ++u) {
    t.clear();
    t.str("mps2: unit ").chr(static_cast<char>('A' + u)).str(" state ").str(adis16448::to_string(loop.unit(u).state()));
    line(t.str(", last error: ").str(loop.unit(u).last_error()));
  }
  t.clear();
  t.str("mps2: spi sclk ").dec(g_spi.sclk_hz()).str(" Hz, bus timeouts ").dec(g_spi.timeouts());
  line(t);

  cortexm::Watchdog wd;
  const bool have_wd = wd.present() && wd.start(kWatchdogUs) == hal::Status::kOk;
  const RunCounts c = run(loop, have_wd ? &wd : nullptr, max_steps);
  for (int i = 0; i < 1000 && !g_link.tx_queue().empty(); ++i) g_link.service(g_clock.now_ns());
  if (have_wd) wd.stop();

  t.clear();
  t.str("mps2: steps ").dec(c.steps).str(" valid A ").dec(c.valid_a).str(" B ").dec(c.valid_b);
  t.str(" data-ready timeouts ").dec(c.drdy_timeouts);
  line(t);
  t.clear();
  t.str("stack: ").dec(cortexm::stack_high_water_bytes()).str(" of ").dec(cortexm::stack_size_bytes());
  line(t.str(" bytes used"));
  // The loop stopping before its steps are done is the firmware failing.
  const bool ran = max_steps == 0 || c.steps == max_steps;
  semihost::write_line(ran ? "probe-m4-mps2: ran every step" : "probe-m4-mps2: stopped before its last step");
  return ran ? 0 : 1;
}
