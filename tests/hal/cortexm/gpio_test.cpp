// CmsdkGpio, CmsdkOutputLine and CmsdkDataReady. qemu 7.2 does not model
// the mps2 GPIO (an unimplemented device: reads 0, writes ignored), so the
// classes run on a RAM-backed register block and a model of the port
// (GpioModel below) plays the hardware: it applies the SET/CLR and
// write-1-to-clear registers, drives scripted input pulses and latches
// edges as the CMSDK TRM describes. The model runs whenever the test's
// clock is read, so wait_edge() polls a port that changes under it.
// On qemu's real GPIO0 address only the timeout can be seen.
#include <cstddef>
#include <cstdint>

#include "check.hpp"
#include "cortexm/cmsdk_gpio.hpp"
#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"
#include "cortexm/systick_clock.hpp"

namespace {

using cortexm::CmsdkDataReady;
using cortexm::CmsdkGpio;
using cortexm::CmsdkOutputLine;
using cortexm::Text;
using cortexm_test::check;
using cortexm_test::g_failures;
namespace semihost = cortexm::semihost;

/// The port's registers in RAM plus the behaviour a RAM word lacks. A
/// driver write to a SET/CLR or INTCLEAR register is seen because the
/// model leaves bit 31 (reserved, reads 0 on the part) set in each of them
/// and the driver's write of pin bits clears it.
class GpioModel {
 public:
  static constexpr uint32_t kMark = 1u << 31;
  struct Pulse {
    uint8_t pin;
    int64_t from_ns, to_ns;  ///< input high in [from, to)
  };

  GpioModel() { publish(); }
  uintptr_t base() const { return reinterpret_cast<uintptr_t>(regs_); }
  void set_pulses(const Pulse* p, size_t n) {
    pulses_ = p;
    n_pulses_ = n;
  }

  void step(int64_t t_ns) {
    take(CmsdkGpio::kOutEnSet, outen_, true);
    take(CmsdkGpio::kOutEnClr, outen_, false);
    take(0x018, altfunc_, true);
    take(CmsdkGpio::kAltFuncClr, altfunc_, false);
    take(CmsdkGpio::kIntEnSet, inten_, true);
    take(CmsdkGpio::kIntEnClr, inten_, false);
    take(CmsdkGpio::kIntTypeSet, inttype_, true);
    take(CmsdkGpio::kIntTypeClr, inttype_, false);
    take(CmsdkGpio::kIntPolSet, intpol_, true);
    take(CmsdkGpio::kIntPolClr, intpol_, false);
    take(CmsdkGpio::kIntClear, status_, false);
    uint32_t in = 0;
    for (size_t i = 0; i < n_pulses_; ++i) {
      if (t_ns >= pulses_[i].from_ns && t_ns < pulses_[i].to_ns) in |= 1u << pulses_[i].pin;
    }
    const uint32_t out = word(CmsdkGpio::kDataOut) & 0xFFFF;
    const uint32_t pins = (in & ~outen_) | (out & outen_);
    const uint32_t rising = pins & ~prev_;
    const uint32_t falling = prev_ & ~pins;
    const uint32_t edge = inten_ & inttype_ & ((rising & intpol_) | (falling & ~intpol_));
    const uint32_t level = inten_ & ~inttype_ & ((pins & intpol_) | (~pins & ~intpol_));
    status_ |= (edge | level) & 0xFFFF;
    prev_ = pins;
    publish();
  }

  bool pin(uint8_t p) const { return (prev_ >> p & 1u) != 0; }
  bool output_enabled(uint8_t p) const { return (outen_ >> p & 1u) != 0; }
  uint32_t inten() const { return inten_; }
  uint32_t altfunc() const { return altfunc_; }

 private:
  uint32_t& word(uintptr_t off) { return regs_[off / 4]; }
  void take(uintptr_t off, uint32_t& state, bool set) {
    const uint32_t w = word(off);
    if ((w & kMark) != 0) return;  // not written since the last step
    state = set ? (state | (w & 0xFFFF)) : (state & ~(w & 0xFFFF));
  }
  void publish() {
    word(CmsdkGpio::kData) = prev_;
    word(CmsdkGpio::kOutEnSet) = word(CmsdkGpio::kOutEnClr) = outen_ | kMark;
    word(0x018) = word(CmsdkGpio::kAltFuncClr) = altfunc_ | kMark;
    word(CmsdkGpio::kIntEnSet) = word(CmsdkGpio::kIntEnClr) = inten_ | kMark;
    word(CmsdkGpio::kIntTypeSet) = word(CmsdkGpio::kIntTypeClr) = inttype_ | kMark;
    word(CmsdkGpio::kIntPolSet) = word(CmsdkGpio::kIntPolClr) = intpol_ | kMark;
    word(CmsdkGpio::kIntStatus) = status_ | kMark;
  }

  alignas(4) uint32_t regs_[0x40 / 4] = {};
  uint32_t outen_ = 0, altfunc_ = 0xFFFF, inten_ = 0, inttype_ = 0, intpol_ = 0, status_ = 0, prev_ = 0;
  const Pulse* pulses_ = nullptr;
  size_t n_pulses_ = 0;
};

/// Test time: every read advances 1 us and runs the model.
class ModelClock final : public hal::Clock {
 public:
  explicit ModelClock(GpioModel& m) : m_(m) {}
  int64_t now_ns() override {
    t_ns += 1000;
    m_.step(t_ns);
    return t_ns;
  }
  void delay_us(uint32_t us) override {
    t_ns += static_cast<int64_t>(us) * 1000;
    m_.step(t_ns);
  }
  int64_t t_ns = 0;

 private:
  GpioModel& m_;
};

constexpr uint8_t kRstPin = 3;
constexpr uint8_t kCsPin = 7;
constexpr uint8_t kDrdyPin = 4;
constexpr uint8_t kOtherPin = 5;

void check_outputs(GpioModel& m, CmsdkGpio& port) {
  // The model steps after each configuration: a RAM word holds one write.
  CmsdkOutputLine rst(port, kRstPin, true);
  m.step(0);
  CmsdkOutputLine cs(port, kCsPin, true);
  m.step(0);
  CmsdkOutputLine plain(port, 9, false);
  m.step(0);
  check(m.output_enabled(kRstPin) && m.pin(kRstPin) && m.pin(kCsPin) && !m.pin(9),
        "outputs start inactive: RST and CS high (active low), plain line low");
  check((m.altfunc() & (1u << kRstPin)) == 0, "output pin: ALTFUNC cleared");
  check(rst.set(true) == hal::Status::kOk, "reset asserted: ok");
  m.step(0);
  check(!m.pin(kRstPin) && m.pin(kCsPin), "reset asserted: RST low, CS untouched");
  rst.set(false);
  cs.set(true);
  plain.set(true);
  m.step(0);
  check(m.pin(kRstPin) && !m.pin(kCsPin) && m.pin(9), "reset released high, CS low, plain line high");
  CmsdkOutputLine bad(port, 16, true);
  check(bad.set(true) == hal::Status::kInvalidArgument, "pin 16: invalid argument");
}

void check_data_ready(GpioModel& m, CmsdkGpio& port, ModelClock& clock) {
  // Input pulses (times in ns): an early one that ends before the first
  // wait, one at 500 us, a long one from 900 us to 3000 us, and pin 5
  // (not ours) at 3200 us; then nothing.
  static constexpr GpioModel::Pulse kPulses[] = {{kDrdyPin, 50'000, 80'000},
                                                 {kDrdyPin, 500'000, 520'000},
                                                 {kDrdyPin, 900'000, 3'000'000},
                                                 {kOtherPin, 3'200'000, 3'300'000}};
  m.set_pulses(kPulses, sizeof kPulses / sizeof kPulses[0]);
  CmsdkDataReady drdy(port, kDrdyPin, clock);
  m.step(clock.t_ns);
  check((m.inten() & (1u << kDrdyPin)) != 0 && !m.output_enabled(kDrdyPin), "data-ready: input, INTEN set");
  // Let the early pulse come and go before anyone waits: it is latched.
  for (int i = 0; i < 150; ++i) clock.now_ns();
  check(port.edge_latched(kDrdyPin) && !port.read(kDrdyPin), "early pulse: latched, line low again");
  int64_t edge = 0;
  const hal::Status s1 = drdy.wait_edge(1000, edge);
  check(s1 == hal::Status::kOk && edge >= 500'000 && edge <= 502'000,
        "an edge before the call is not queued: the 500 us edge is returned");
  Text<96> t;
  t.str("edge at ").dec(edge).str(" ns (pulse at 500000)");
  semihost::write_line(t.c_str());
  const hal::Status s2 = drdy.wait_edge(1000, edge);
  check(s2 == hal::Status::kOk && edge >= 900'000 && edge <= 902'000, "next edge: 900 us");
  // The line stays high until 3000 us: high is not an edge.
  const int64_t w0 = clock.t_ns;
  const hal::Status s3 = drdy.wait_edge(1000, edge);
  check(s3 == hal::Status::kTimeout && clock.t_ns - w0 >= 1'000'000 && clock.t_ns - w0 < 1'010'000,
        "line held high: no edge, kTimeout after 1000 us");
  // The falling edge at 3000 us and pin 5's pulse are not ours either.
  clock.t_ns = 2'900'000;
  const hal::Status s4 = drdy.wait_edge(1000, edge);
  check(s4 == hal::Status::kTimeout, "falling edge and another pin's edge: kTimeout");
  check(drdy.wait_edge(0, edge) == hal::Status::kTimeout, "timeout 0: one look");
  CmsdkDataReady bad(port, 20, clock);
  check(bad.wait_edge(10, edge) == hal::Status::kInvalidArgument, "pin 20: invalid argument");
}

void check_qemu_gpio(hal::Clock& clock) {
  // qemu's GPIO0: an unimplemented device. No edge ever comes; the wait
  // still ends on time.
  CmsdkGpio port(CmsdkGpio::kGpio0Base);
  CmsdkDataReady drdy(port, kDrdyPin, clock);
  CmsdkOutputLine rst(port, kRstPin, true);
  int64_t edge = 0;
  const int64_t t0 = clock.now_ns();
  const hal::Status s = drdy.wait_edge(2000, edge);
  const int64_t t1 = clock.now_ns();
  check(s == hal::Status::kTimeout && t1 - t0 >= 2'000'000 && t1 - t0 < 2'100'000,
        "qemu GPIO0 (unimplemented): kTimeout after 2000 us");
  check(rst.set(true) == hal::Status::kOk && !port.read(kRstPin), "qemu GPIO0: writes ignored, DATA reads 0");
}

}  // namespace

int main() {
  cortexm::SysTickClock sys;
  sys.start();
  static GpioModel model;
  ModelClock clock(model);
  CmsdkGpio port(model.base());
  check_outputs(model, port);
  check_data_ready(model, port, clock);
  check_qemu_gpio(sys);
  semihost::write_line(g_failures == 0 ? "gpio_test: PASS" : "gpio_test: FAIL");
  return g_failures == 0 ? 0 : 1;
}
