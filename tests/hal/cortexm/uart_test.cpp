// CmsdkUart on qemu's UART0: every byte value and a text line go out through
// write() (run with -serial file:, compared byte for byte with
// uart_test.serial.hex); read() times out on the clock, or at once without
// one; a stuck transmitter (TX disabled on UART1) makes write() accept
// nothing instead of blocking, and a DATA write while TXFULL is counted as a
// TX overrun.
#include <cstddef>
#include <cstdint>

#include "check.hpp"
#include "cortexm/cmsdk_uart.hpp"
#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"
#include "cortexm/systick_clock.hpp"

namespace {

using cortexm::CmsdkUart;
using cortexm::Text;
namespace semihost = cortexm::semihost;

using cortexm_test::check;
using cortexm_test::g_failures;

// Write all of `data`, retrying while the UART is busy (on qemu it never is).
size_t write_all(CmsdkUart& uart, const uint8_t* data, size_t len, uint32_t& calls) {
  size_t done = 0;
  calls = 0;
  while (done < len && calls < 100'000) {
    size_t n = 0;
    if (uart.write(data + done, len - done, n) != hal::Status::kOk) break;
    done += n;
    ++calls;
  }
  return done;
}

constexpr char kLine[] = "CmsdkUart: 256 byte values, then this line\r\n";

}  // namespace

int main() {
  cortexm::SysTickClock clock;
  clock.start();
  CmsdkUart uart(CmsdkUart::kUart0Base, 115'200, &clock);
  Text<96> t;
  t.str("uart0 bauddiv ").dec(uart.bauddiv()).str(" baud ").dec(uart.baud());
  semihost::write_line(t.c_str());
  check(uart.bauddiv() == 217, "bauddiv = round(25 MHz / 115200) = 217");
  check(CmsdkUart(CmsdkUart::kUart2Base, 10'000'000).bauddiv() == 16, "bauddiv clamped to 16");
  check(CmsdkUart(CmsdkUart::kUart2Base, 0).bauddiv() == CmsdkUart::kMaxBaudDiv,
        "baud 0: slowest divider");

  // Every byte value, through one write() call where the UART keeps up.
  uint8_t all[256];
  for (size_t i = 0; i < sizeof all; ++i) all[i] = static_cast<uint8_t>(i);
  uint32_t calls = 0;
  const uint64_t c0 = clock.counts();
  const size_t sent = write_all(uart, all, sizeof all, calls);
  const uint64_t c1 = clock.counts();
  const size_t line_sent =
      write_all(uart, reinterpret_cast<const uint8_t*>(kLine), sizeof kLine - 1, calls);
  check(sent == 256 && line_sent == sizeof kLine - 1, "all bytes accepted");
  // Under -icount shift=0 one ns is one instruction.
  t.clear();
  t.str("instructions per byte ").fixed(static_cast<float>((c1 - c0) * 40) / 256.0f, 1);
  semihost::write_line(t.c_str());
  check(uart.tx_overruns() == 0 && uart.rx_overruns() == 0, "no overruns on uart0");
  check(uart.set_direction(hal::SerialDirection::kTransmit) == hal::Status::kOk &&
            uart.set_direction(hal::SerialDirection::kReceive) == hal::Status::kOk,
        "set_direction: no-op, ok");

  // Nothing is sent to the UART (-serial file: has no input): read() waits
  // its timeout on the clock.
  uint8_t in[16];
  size_t got = 99;
  const int64_t r0 = clock.now_ns();
  const hal::Status rs = uart.read(in, sizeof in, got, 2000);
  const int64_t r1 = clock.now_ns();
  t.clear();
  t.str("read timeout 2000 us took ").dec((r1 - r0) / 1000).str(" us");
  semihost::write_line(t.c_str());
  check(rs == hal::Status::kTimeout && got == 0, "read: kTimeout, nothing read");
  check(r1 - r0 >= 2'000'000 && r1 - r0 < 2'100'000, "read: waited 2000 us");
  size_t got0 = 99;
  check(uart.read(in, 0, got0, 2000) == hal::Status::kOk && got0 == 0, "read: cap 0 is ok");
  check(uart.write(nullptr, 1, got0) == hal::Status::kInvalidArgument, "write: null data refused");

  // Without a clock read() is one look.
  CmsdkUart no_clock(CmsdkUart::kUart2Base, 115'200);
  const int64_t n0 = clock.now_ns();
  const hal::Status ns = no_clock.read(in, sizeof in, got, 1'000'000);
  const int64_t n1 = clock.now_ns();
  check(ns == hal::Status::kTimeout && got == 0 && n1 - n0 < 20'000, "read without clock: at once");

  // UART1 with TX disabled: the first byte sits in DATA (TXFULL stays set),
  // write() then accepts nothing and returns; a DATA write behind the
  // driver's back is a TX overrun, which the driver counts.
  CmsdkUart stuck(CmsdkUart::kUart1Base, 115'200);
  volatile uint32_t& ctrl1 = *reinterpret_cast<volatile uint32_t*>(CmsdkUart::kUart1Base + CmsdkUart::kCtrl);
  volatile uint32_t& data1 = *reinterpret_cast<volatile uint32_t*>(CmsdkUart::kUart1Base + CmsdkUart::kData);
  ctrl1 = CmsdkUart::kCtrlRxEn;
  size_t w1 = 0, w2 = 0;
  stuck.write(all, 4, w1);
  const int64_t s0 = clock.now_ns();
  stuck.write(all, 4, w2);
  const int64_t s1 = clock.now_ns();
  t.clear();
  t.str("stuck uart1: first write took ").dec(w1).str(", second ").dec(w2);
  semihost::write_line(t.c_str());
  check(w1 == 1 && w2 == 0 && s1 - s0 < 20'000, "write never blocks on a full TX buffer");
  data1 = 0x55;
  size_t w3 = 99;
  stuck.write(all, 1, w3);
  check(w3 == 0 && stuck.tx_overruns() == 1, "TX overrun counted once");
  stuck.write(all, 1, w3);
  check(stuck.tx_overruns() == 1, "overrun flag cleared after counting");

  semihost::write_line(g_failures == 0 ? "uart_test: PASS" : "uart_test: FAIL");
  return g_failures == 0 ? 0 : 1;
}
