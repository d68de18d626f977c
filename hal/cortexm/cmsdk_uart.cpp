// CMSDK APB UART, polled (see cmsdk_uart.hpp). Register behaviour as in the
// CMSDK TRM and qemu's hw/char/cmsdk-apb-uart.c:
//  - writing DATA while TXFULL is set overwrites the byte and sets
//    TXOVERRUN, so write() checks TXFULL before every byte;
//  - reading DATA clears RXFULL; a byte arriving while RXFULL is set sets
//    RXOVERRUN (qemu never does this: it only offers a byte to the model
//    when RXFULL is clear, so on qemu RX overruns stay 0);
//  - STATE's overrun bits are write-1-to-clear;
//  - qemu ignores BAUDDIV < 16 (treats the UART as unprogrammed) and
//    transmits nothing while CTRL.TX_EN is clear.
#include "cortexm/cmsdk_uart.hpp"

namespace cortexm {

CmsdkUart::CmsdkUart(uintptr_t base, uint32_t baud, hal::Clock* clock)
    : base_(base), clock_(clock), bauddiv_(kMaxBaudDiv) {
  if (baud != 0) {
    const uint32_t div = (kPclkHz + baud / 2) / baud;
    bauddiv_ = div < kMinBaudDiv ? kMinBaudDiv : (div > kMaxBaudDiv ? kMaxBaudDiv : div);
  }
  reg(kCtrl) = 0;  // disabled while the divider changes
  reg(kBaudDiv) = bauddiv_;
  reg(kState) = kStateTxOverrun | kStateRxOverrun;  // stale flags are not ours
  reg(kIntStatus) = 0xF;                            // all W1C
  reg(kCtrl) = kCtrlTxEn | kCtrlRxEn;
}

void CmsdkUart::count_overruns() {
  const uint32_t state = reg(kState);
  const uint32_t over = state & (kStateTxOverrun | kStateRxOverrun);
  if (over == 0) return;
  if ((over & kStateTxOverrun) != 0) ++tx_overruns_;
  if ((over & kStateRxOverrun) != 0) ++rx_overruns_;
  reg(kState) = over;
}

hal::Status CmsdkUart::write(const uint8_t* data, size_t len, size_t& written) {
  written = 0;
  if (len == 0) return hal::Status::kOk;
  if (data == nullptr) return hal::Status::kInvalidArgument;
  while (written < len && (reg(kState) & kStateTxFull) == 0) reg(kData) = data[written++];
  count_overruns();
  return hal::Status::kOk;
}

hal::Status CmsdkUart::read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) {
  got = 0;
  if (cap == 0) return hal::Status::kOk;
  if (data == nullptr) return hal::Status::kInvalidArgument;
  int64_t deadline = 0;
  const bool wait = clock_ != nullptr && timeout_us != 0;
  if (wait) deadline = clock_->now_ns() + static_cast<int64_t>(timeout_us) * 1000;
  for (;;) {
    while (got < cap && (reg(kState) & kStateRxFull) != 0) data[got++] = static_cast<uint8_t>(reg(kData));
    if (got > 0 || !wait || clock_->now_ns() >= deadline) break;
  }
  count_overruns();
  return got > 0 ? hal::Status::kOk : hal::Status::kTimeout;
}

hal::Status CmsdkUart::set_direction(hal::SerialDirection) { return hal::Status::kOk; }

}  // namespace cortexm
