// probe-m4-target: what the probe path takes from the Cortex-M4F target,
// checked on it (qemu mps2-an386) with probe-m4.elf's startup, linker script
// and stack: startup (.data, .bss, static constructors, the FPU), the
// ADIS16448 burst CRC on ADI's example frame (and its cost), the formatter's
// display of that frame in physical units, and the SysTick clock. One
// `ok`/`FAIL` line per check, then `probe-m4-target: PASS` or `FAIL`; exit
// status 0 = every check passed (ctest probe-m4.target compares the output
// with target_expected_output.txt).
#include <array>
#include <cstddef>
#include <cstdint>

#include "adis16448/registers.hpp"
#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"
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
// with the formatter: plain int16 * LSB weight, a display check only
// (decoding is the driver's job). target_expected_output.txt holds the text.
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

}  // namespace

int main() {
  cortexm::SysTickClock clock;
  clock.start();
  semihost::write_line("probe-m4-target: Cortex-M4F on qemu mps2-an386");
  Report r;
  check_startup(r);
  check_burst_crc(r, clock);
  print_example_values();
  check_clock(r, clock);
  semihost::write_line(r.failures == 0 ? "probe-m4-target: PASS" : "probe-m4-target: FAIL");
  return r.failures == 0 ? 0 : 1;
}
