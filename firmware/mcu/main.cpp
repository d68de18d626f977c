// probe-m4: the Cortex-M4F image (qemu mps2-an386).
//
// Checks the probe path on the real target: startup (FPU, .data, .bss,
// constructors), the ADIS16448 burst CRC on ADI's example frame, float
// output, the SysTick clock, and then the firmware loop itself: the driver
// bringing up two register-level simulated ADIS16448s compiled into the image
// (fed by the built-in source) and reading them at 204.8 Hz on simulated time.
// It prints samples in the same format the host test prints, so the two
// builds can be compared line by line.
// Exit status 0 = every check passed (semihosting; see README.md).
#include <array>
#include <cstddef>
#include <cstdint>

#include "adis16448/registers.hpp"
#include "cortexm/format.hpp"
#include "firmware/probe_loop.hpp"
#include "hal/sim/adis16448_sim.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/lines.hpp"
#include "hal/sim/sample.hpp"
#include "cortexm/semihost.hpp"
#include "cortexm/stack.hpp"
#include "cortexm/systick_clock.hpp"
#include "hal/clock.hpp"

namespace {

using cortexm::Text;
namespace semihost = cortexm::semihost;

// Startup evidence: a .data word with a known initial value, a .bss word,
// and a static constructor. volatile: the compiler must not fold them.
volatile uint32_t g_data_word = 0xC0FFEE42u;
volatile uint32_t g_bss_word;
struct ConstructorProbe {
  ConstructorProbe() { ran = 1; }
  volatile uint32_t ran = 0;
};
ConstructorProbe g_ctor_probe;

struct Report {
  int failures = 0;
  void check(bool ok, const char* what) {
    Text<96> t;
    t.str(ok ? "ok   " : "FAIL ").str(what);
    semihost::write_line(t.c_str());
    if (!ok) ++failures;
  }
};

void check_startup(Report& r) {
  r.check(g_data_word == 0xC0FFEE42u, "startup: .data initialised");
  r.check(g_bss_word == 0, "startup: .bss zeroed");
  r.check(g_ctor_probe.ran == 1, "startup: static constructors ran");
  // Float arithmetic at run time: faults (NOCP) unless the FPU is on.
  volatile float a = 1.5f;
  volatile float b = 2.25f;
  r.check(a * b == 3.375f, "startup: FPU enabled");
}

// ADI's example burst (XGYRO_OUT..TEMP_OUT) read through volatile, so the CRC
// runs on the M4 instead of in the compiler.
std::array<uint16_t, adis16448::burst::kDataWords> example_burst() {
  static_assert(adis16448::detail::kAdiExample.size() == adis16448::burst::kDataWords);
  std::array<uint16_t, adis16448::burst::kDataWords> words{};
  for (size_t i = 0; i < words.size(); ++i) {
    const volatile uint16_t* src = &adis16448::detail::kAdiExample[i];
    words[i] = *src;
  }
  return words;
}

void check_burst_crc(Report& r, hal::Clock& clock) {
  const auto words = example_burst();
  const uint16_t crc = adis16448::burst_crc(words.data(), words.size());
  Text<64> t;
  t.str("adis16448 burst_crc(ADI example) = 0x").hex(crc, 4);
  semihost::write_line(t.c_str());
  r.check(crc == 0x9AF4, "burst_crc matches ADI's 0x9AF4");

  // Cost on the M4 (under -icount shift=0 a nanosecond is an instruction).
  constexpr int kRuns = 100;
  volatile uint16_t sink = 0;
  const int64_t t0 = clock.now_ns();
  for (int i = 0; i < kRuns; ++i) sink = adis16448::burst_crc(words.data(), words.size());
  const int64_t t1 = clock.now_ns();
  static_cast<void>(sink);
  t.clear();
  t.str("burst_crc: ").dec((t1 - t0) / kRuns).str(" ns per frame");
  semihost::write_line(t.c_str());
}

// The example frame in physical units (register scale factors), printed
// with the formatter: plain int16 * LSB weight, as a display check only --
// decoding is the driver's job.
void print_example_values() {
  const auto w = example_burst();
  auto s16 = [&](size_t i) { return static_cast<float>(static_cast<int16_t>(w[i])); };
  Text<96> t;
  t.str("gyro_dps");
  for (size_t i = 0; i < 3; ++i) t.chr(' ').fixed(s16(i) * adis16448::scale::kGyroDpsPerLsb, 2);
  semihost::write_line(t.c_str());
  t.clear();
  t.str("accl_g");
  for (size_t i = 3; i < 6; ++i) t.chr(' ').fixed(s16(i) * adis16448::scale::kAcclGPerLsb, 4);
  semihost::write_line(t.c_str());
  t.clear();
  t.str("magn_mgauss");
  for (size_t i = 6; i < 9; ++i) {
    t.chr(' ').fixed(s16(i) * adis16448::scale::kMagnMgaussPerLsb, 3);
  }
  semihost::write_line(t.c_str());
}

void check_clock(Report& r, hal::Clock& clock) {
  const int64_t t0 = clock.now_ns();
  clock.delay_us(1000);
  const int64_t t1 = clock.now_ns();
  r.check(t1 > t0, "clock: time advances");
  r.check(t1 - t0 >= 1'000'000 && t1 - t0 < 1'000'000'000, "clock: delay_us(1000) waits >= 1 ms");
  bool monotonic = true;
  int64_t prev = clock.now_ns();
  for (int i = 0; i < 1000; ++i) {
    const int64_t now = clock.now_ns();
    monotonic = monotonic && now >= prev;
    prev = now;
  }
  r.check(monotonic, "clock: 1000 reads never go back");
  Text<64> t;
  t.str("clock: delay_us(1000) took ").dec(t1 - t0).str(" ns");
  semihost::write_line(t.c_str());
}

// The simulated board lives in static storage: no heap, and the stack stays
// small. One second of a 10 deg/s turn about sensor z.
hal::sim::BuiltinSource g_source(10.0f, 1.0f, 25.0f);
hal::sim::SimClock g_sim_clock(-1'250'000'000);
hal::sim::Adis16448Sim g_chip_a(g_source);
hal::sim::Adis16448Sim g_chip_b(g_source);
hal::sim::SimSpiBus g_bus(g_sim_clock);
hal::sim::SimDataReady g_drdy_a(g_sim_clock, g_chip_a);
hal::sim::SimDataReady g_drdy_b(g_sim_clock, g_chip_b);
hal::sim::SimResetLine g_reset_a(g_sim_clock, g_chip_a);
hal::sim::SimResetLine g_reset_b(g_sim_clock, g_chip_b);

void print_sample(char unit, const adis16448::Sample& s) {
  Text<160> t;
  t.chr(unit).str(" t_ms=").dec(s.t_ns / 1'000'000);
  t.str(" gyro");
  for (float v : s.gyro_dps) t.chr(' ').fixed(v, 2);
  t.str(" accel");
  for (float v : s.accel_g) t.chr(' ').fixed(v, 4);
  t.str(" mag");
  for (float v : s.mag_mgauss) t.chr(' ').fixed(v, 2);
  t.str(" temp ").fixed(s.temp_c, 2);
  semihost::write_line(t.c_str());
}

void check_firmware_loop(Report& r, hal::Clock& wall) {
  g_bus.attach(0, &g_chip_a);
  g_bus.attach(1, &g_chip_b);
  firmware::ImuPorts a{&g_bus.device(0), &g_drdy_a, &g_reset_a};
  firmware::ImuPorts b{&g_bus.device(1), &g_drdy_b, &g_reset_b};
  // The built-in source holds its t = 0 values while the probe boots: the
  // fusion starts at t = 0, as on the host's simulated board.
  firmware::LoopSettings settings;
  settings.fusion_start_ns = 0;
  static firmware::ProbeLoop loop(g_sim_clock, a, b, settings);

  const int64_t w0 = wall.now_ns();
  r.check(loop.bring_up() == 2, "firmware: both IMUs up on the simulated bus");
  firmware::Tick tick;
  uint32_t ticks = 0, both_valid = 0;
  while (loop.step(tick) == hal::Status::kOk) {
    if (tick.t_ns < 0) continue;  // boot ticks before the source's t = 0
    ++ticks;
    both_valid += (tick.valid[0] && tick.valid[1]) ? 1u : 0u;
    if (ticks <= 2 || ticks == 205) {
      print_sample('A', tick.sample[0]);
      print_sample('B', tick.sample[1]);
    }
  }
  const int64_t w1 = wall.now_ns();
  Text<96> t;
  t.str("firmware: ticks ").dec(ticks).str(" both valid ").dec(both_valid);
  semihost::write_line(t.c_str());
  r.check(ticks == 205 && both_valid == 205, "firmware: 205 ticks in 1 s, every one with both IMUs");
  const auto& ca = loop.unit(0).counters();
  const auto& cb = loop.unit(1).counters();
  r.check(ca.crc_errors + cb.crc_errors + ca.bus_errors + cb.bus_errors == 0,
          "firmware: no CRC or bus errors");
  r.check(g_chip_a.violations().total() + g_chip_b.violations().total() == 0,
          "firmware: no SPI protocol violations seen by the chips");
  r.check(loop.timing().overruns == 0, "firmware: no loop overruns");
  t.clear();
  t.str("firmware: ").dec(w1 - w0).str(" ns on the M4 clock for bring-up and the run");
  semihost::write_line(t.c_str());
}

}  // namespace

int main() {
  cortexm::SysTickClock clock;
  clock.start();
  semihost::write_line("probe-m4: Cortex-M4F on qemu mps2-an386");

  Report r;
  check_startup(r);
  check_burst_crc(r, clock);
  print_example_values();
  check_clock(r, clock);
  check_firmware_loop(r, clock);

  Text<96> t;
  t.str("stack: ").dec(cortexm::stack_high_water_bytes()).str(" of ").dec(cortexm::stack_size_bytes());
  t.str(" bytes used");
  semihost::write_line(t.c_str());
  semihost::write_line(r.failures == 0 ? "probe-m4: PASS" : "probe-m4: FAIL");
  return r.failures == 0 ? 0 : 1;
}
