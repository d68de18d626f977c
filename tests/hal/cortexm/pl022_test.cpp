// Pl022Bus / Pl022Device on qemu's PL022 (shield 0 SPI, 0x40026000) in
// loopback (SSPCR1.LBM): the ADIS16448's transfer sizes (a 16-bit frame,
// register-read frame sequences, bursts of 13 and 14 words) come back word
// for word; chip selects are asserted once for a burst and once per frame,
// with the stall between frames measured on SysTick (-icount shift=0: one
// ns per instruction); errors end in bounded time with the select released:
// a port disabled behind the driver's back (words stuck in the TX FIFO,
// SSPSR.BSY set, RX never filling), a RAM-backed register block whose BSY
// never clears, and one whose RX FIFO never fills, also on a stopped clock.
#include <cstddef>
#include <cstdint>

#include "check.hpp"
#include "cortexm/format.hpp"
#include "cortexm/pl022_spi.hpp"
#include "cortexm/semihost.hpp"
#include "cortexm/systick_clock.hpp"

namespace {

using cortexm::Pl022Bus;
using cortexm::Pl022Device;
using cortexm::Text;
using cortexm_test::check;
using cortexm_test::g_failures;
namespace semihost = cortexm::semihost;

/// A chip select that records every change with its time.
class RecordingCs final : public hal::OutputLine {
 public:
  explicit RecordingCs(hal::Clock& clock) : clock_(clock) {}
  hal::Status set(bool active) override {
    if (n < kMax) {
      t_ns[n] = clock_.now_ns();
      level[n] = active;
      ++n;
    }
    active_now = active;
    return hal::Status::kOk;
  }
  void clear() { n = 0; }
  /// Assertions recorded, and whether they alternate assert/release
  /// starting with an assert and ending released.
  size_t asserts() const {
    size_t a = 0;
    for (size_t i = 0; i < n; ++i) a += level[i] ? 1 : 0;
    return a;
  }
  bool paired() const {
    for (size_t i = 0; i < n; ++i) {
      if (level[i] != (i % 2 == 0)) return false;
    }
    return n % 2 == 0;
  }
  /// Shortest release-to-assert gap, ns (INT64_MAX with fewer than 2 frames).
  int64_t min_gap_ns() const {
    int64_t g = INT64_MAX;
    for (size_t i = 2; i < n; i += 2) {
      const int64_t d = t_ns[i] - t_ns[i - 1];
      if (d < g) g = d;
    }
    return g;
  }
  static constexpr size_t kMax = 64;
  int64_t t_ns[kMax] = {};
  bool level[kMax] = {};
  size_t n = 0;
  bool active_now = false;

 private:
  hal::Clock& clock_;
};

/// A clock that never moves: a wait must still end (the poll bound).
class StoppedClock final : public hal::Clock {
 public:
  int64_t now_ns() override { return 1000; }
  void delay_us(uint32_t) override {}
};

bool same(const uint16_t* a, const uint16_t* b, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (a[i] != b[i]) return false;
  }
  return true;
}

volatile uint32_t& ssp_reg(uintptr_t base, uintptr_t off) {
  return *reinterpret_cast<volatile uint32_t*>(base + off);
}

void check_divider() {
  uint32_t pre = 0, scr = 0;
  check(Pl022Bus::divider(25'000'000, 2'000'000, pre, scr) && pre == 2 && scr == 6,
        "divider 2 MHz: CPSDVSR 2, SCR 6 (1.786 MHz)");
  check(Pl022Bus::divider(25'000'000, 1'000'000, pre, scr) && pre == 2 && scr == 12,
        "divider 1 MHz: CPSDVSR 2, SCR 12 (961.5 kHz)");
  check(Pl022Bus::divider(25'000'000, 100'000, pre, scr) && pre == 2 && scr == 124,
        "divider 100 kHz: exact");
  check(Pl022Bus::divider(25'000'000, 1'000, pre, scr) && pre == 98 && scr == 255 &&
            25'000'000u / (pre * (scr + 1)) <= 1'000,
        "divider 1 kHz: CPSDVSR 98 (even), SCR 255, not above 1 kHz");
  check(Pl022Bus::divider(25'000'000, 50'000'000, pre, scr) && pre == 2 && scr == 0,
        "divider above SSPCLK/2: the fastest, SSPCLK/2");
  check(!Pl022Bus::divider(25'000'000, 0, pre, scr), "divider 0 Hz refused");
}

void check_frames(Pl022Bus& bus, Pl022Device& dev, RecordingCs& cs) {
  const uintptr_t base = Pl022Bus::kSpiShield0Base;
  // One 16-bit frame (a GLOB_CMD byte write), at the register clock.
  const uint16_t one[1] = {0xBE80};
  uint16_t got[14] = {};
  hal::SpiTransfer t;
  t.mosi = one;
  t.miso = got;
  t.words = 1;
  t.clock_hz = 2'000'000;
  t.stall_us = 40;
  cs.clear();
  check(dev.transfer(t) == hal::Status::kOk && got[0] == 0xBE80, "one frame: 0xBE80 back in loopback");
  check(cs.n == 2 && cs.paired() && !cs.active_now, "one frame: one assertion, released");
  check(bus.sclk_hz() == 1'785'714 && ssp_reg(base, Pl022Bus::kSspCpsr) == 2 &&
            ssp_reg(base, Pl022Bus::kSspCr0) == ((6u << 8) | 0xCFu),
        "2 MHz asked: SSPCR0 = 0x06CF (SCR 6, SPH, SPO, 16 bit), SSPCPSR = 2");

  // A register read twice (read_register): three frames, each its own
  // select, at least the stall apart.
  const uint16_t reg3[3] = {0x5600, 0x5600, 0x0000};
  t.mosi = reg3;
  t.words = 3;
  cs.clear();
  const hal::Status s3 = dev.transfer(t);
  check(s3 == hal::Status::kOk && same(reg3, got, 3), "three frames: every word back");
  check(cs.n == 6 && cs.paired() && cs.asserts() == 3, "three frames: three assertions, each released");
  check(cs.min_gap_ns() >= 40'000, "three frames: CS high >= 40 us between frames");
  Text<96> line;
  line.str("frames: shortest CS-high gap ").dec(cs.min_gap_ns()).str(" ns (stall 40 us)");
  semihost::write_line(line.c_str());

  // The stall is owed across transfers too: the next assertion waits.
  const int64_t last_release = cs.t_ns[cs.n - 1];
  t.words = 1;
  cs.clear();
  dev.transfer(t);
  check(cs.n == 2 && cs.t_ns[0] - last_release >= 40'000, "next transfer: waits out the stall");
}

void check_bursts(Pl022Bus& bus, Pl022Device& dev, Pl022Device& other, RecordingCs& cs, RecordingCs& cs_other) {
  // A burst: the command and 13 words (DIAG_STAT .. TEMP_OUT, CRC) under
  // one select, at the burst clock; and without the CRC word (13 words).
  uint16_t out[14];
  uint16_t in[14] = {};
  out[0] = 0x3E00;
  for (size_t i = 1; i < 14; ++i) out[i] = static_cast<uint16_t>(0x1111u * i ^ 0x8001u);
  hal::SpiTransfer t;
  t.mosi = out;
  t.miso = in;
  t.words = 14;
  t.clock_hz = 1'000'000;
  t.stall_us = 40;
  t.hold_cs = true;
  cs.clear();
  check(dev.transfer(t) == hal::Status::kOk && same(out, in, 14), "burst of 14 words: every word back");
  check(cs.n == 2 && cs.paired(), "burst of 14: CS asserted once for the whole burst");
  check(bus.sclk_hz() == 961'538, "burst at 1 MHz asked: 961538 Hz");
  // The driver's own cost of a burst (qemu shifts at once: no line time;
  // -icount shift=0: one ns is one instruction, SysTick reads included).
  // No stall for this one: the wait would be counted as well.
  cortexm::SysTickClock counter;
  t.stall_us = 0;
  const int64_t c0 = counter.now_ns();
  dev.transfer(t);
  const int64_t c1 = counter.now_ns();
  t.stall_us = 40;
  Text<96> cost;
  cost.str("burst of 14 words: ").dec(c1 - c0).str(" instructions");
  semihost::write_line(cost.c_str());
  t.words = 13;
  for (size_t i = 0; i < 14; ++i) in[i] = 0;
  cs.clear();
  check(dev.transfer(t) == hal::Status::kOk && same(out, in, 13) && in[13] == 0,
        "burst of 13 words (no CRC): 13 back, nothing beyond");
  check(cs.n == 2 && cs.paired(), "burst of 13: one assertion");

  // The stall belongs to a device: the other chip select does not wait.
  const int64_t released = cs.t_ns[cs.n - 1];
  cs_other.clear();
  t.words = 1;
  other.transfer(t);
  check(cs_other.n == 2 && cs_other.t_ns[0] - released < 40'000, "other device: no stall owed to it");
  check(other.chip_select() == 1 && dev.chip_select() == 0, "chip_select() indices");

  // No MISO buffer: words are shifted and dropped; no words: nothing at all.
  t.miso = nullptr;
  t.words = 14;
  check(dev.transfer(t) == hal::Status::kOk, "burst without a MISO buffer");
  cs.clear();
  t.words = 0;
  check(dev.transfer(t) == hal::Status::kOk && cs.n == 0, "zero words: ok, CS untouched");
  t.words = 1;
  t.mosi = nullptr;
  check(dev.transfer(t) == hal::Status::kInvalidArgument && cs.n == 0, "no MOSI: invalid argument");
  t.mosi = out;
  t.clock_hz = 0;
  check(dev.transfer(t) == hal::Status::kInvalidArgument && cs.n == 0, "0 Hz: invalid argument");
}

void check_stuck_port(Pl022Bus& bus, Pl022Device& dev, RecordingCs& cs, hal::Clock& clock) {
  const uintptr_t base = Pl022Bus::kSpiShield0Base;
  const uint16_t out[2] = {0x1234, 0x4321};
  uint16_t in[2] = {};
  hal::SpiTransfer t;
  t.mosi = out;
  t.miso = in;
  t.words = 2;
  t.clock_hz = 1'000'000;
  t.hold_cs = true;
  // SSE cleared behind the driver: the word waits in the TX FIFO forever.
  ssp_reg(base, Pl022Bus::kSspCr1) = Pl022Bus::kCr1Lbm;
  const uint32_t timeouts0 = bus.timeouts();
  cs.clear();
  const int64_t t0 = clock.now_ns();
  const hal::Status s = dev.transfer(t);
  const int64_t t1 = clock.now_ns();
  check(s == hal::Status::kTimeout && bus.timeouts() == timeouts0 + 1, "port disabled: RX never fills, kTimeout");
  check(cs.n == 2 && cs.paired() && !cs.active_now, "port disabled: CS released after the failure");
  check(t1 - t0 < 1'000'000, "port disabled: gives up within 1 ms");
  Text<96> line;
  line.str("stuck rx: gave up after ").dec((t1 - t0) / 1000).str(" us");
  semihost::write_line(line.c_str());
  check((ssp_reg(base, Pl022Bus::kSspSr) & Pl022Bus::kSrBsy) != 0, "port disabled: SSPSR.BSY stays set");

  // BSY stuck: the next transfer does not start (no select) and says so.
  cs.clear();
  const int64_t t2 = clock.now_ns();
  const hal::Status s2 = dev.transfer(t);
  const int64_t t3 = clock.now_ns();
  check(s2 == hal::Status::kTimeout && cs.n == 0 && t3 - t2 < 1'000'000,
        "BSY stuck: kTimeout before any select, within 1 ms");

  // Enabled again, the stale word shifts into RX; the driver drains it and
  // the next transfer pairs its own words.
  ssp_reg(base, Pl022Bus::kSspCr1) = Pl022Bus::kCr1Lbm | Pl022Bus::kCr1Sse;
  in[0] = in[1] = 0;
  check(dev.transfer(t) == hal::Status::kOk && same(out, in, 2), "recovered: stale RX drained, words match");
}

void check_ram_blocks() {
  // A RAM-backed register block: SSPSR is whatever the test stores.
  alignas(4) static uint32_t block[0x40] = {};
  const uintptr_t base = reinterpret_cast<uintptr_t>(block);
  StoppedClock stopped;

  const uint16_t out[1] = {0xAAAA};
  uint16_t in[1] = {};
  hal::SpiTransfer t;
  t.mosi = out;
  t.miso = in;
  t.words = 1;
  t.clock_hz = 2'000'000;

  Pl022Bus bus(base, stopped);
  RecordingCs cs(stopped);
  Pl022Device dev(bus, cs, 0);
  check(block[Pl022Bus::kSspCr1 / 4] == Pl022Bus::kCr1Sse && block[Pl022Bus::kSspImsc / 4] == 0,
        "ram block: SSPCR1 = SSE (master, no loopback), SSPIMSC = 0");
  block[Pl022Bus::kSspSr / 4] = Pl022Bus::kSrBsy | Pl022Bus::kSrTnf;
  check(dev.transfer(t) == hal::Status::kTimeout && cs.n == 0, "ram block, BSY stuck, stopped clock: kTimeout");
  block[Pl022Bus::kSspSr / 4] = Pl022Bus::kSrTnf | Pl022Bus::kSrTfe;
  check(dev.transfer(t) == hal::Status::kTimeout && cs.n == 2 && cs.paired(),
        "ram block, RX never fills, stopped clock: kTimeout, CS released");
  check(block[Pl022Bus::kSspDr / 4] == 0xAAAA, "ram block: the word was written to SSPDR");
}

}  // namespace

int main() {
  cortexm::SysTickClock clock;
  clock.start();
  check_divider();
  Pl022Bus bus(Pl022Bus::kSpiShield0Base, clock);
  bus.set_loopback(true);
  check(ssp_reg(Pl022Bus::kSpiShield0Base, Pl022Bus::kSspCr1) == (Pl022Bus::kCr1Sse | Pl022Bus::kCr1Lbm),
        "SSPCR1 = SSE | LBM (loopback)");
  RecordingCs cs_a(clock), cs_b(clock);
  Pl022Device dev_a(bus, cs_a, 0);
  Pl022Device dev_b(bus, cs_b, 1);
  check_frames(bus, dev_a, cs_a);
  check_bursts(bus, dev_a, dev_b, cs_a, cs_b);
  check_stuck_port(bus, dev_a, cs_a, clock);
  check_ram_blocks();
  semihost::write_line(g_failures == 0 ? "pl022_test: PASS" : "pl022_test: FAIL");
  return g_failures == 0 ? 0 : 1;
}
