// PL022 SSP master, polled (see pl022_spi.hpp). Register use as in the
// PL022 TRM (DDI0194):
//  - SSPCR0 and SSPCPSR are written with SSPCR1.SSE clear: the TRM programs
//    the format and rate before enabling the port;
//  - one word in flight at a time: write SSPDR, wait for SSPSR.RNE, read
//    SSPDR. Every received word pairs with the word sent, the FIFOs never
//    overflow, and a missing word is seen at once (a bounded wait, not a
//    FIFO that silently holds the next transfer's data);
//  - before a chip select is released SSPSR.BSY must be clear: the last
//    frame's final SCLK edge is past (TRM "BSY ... set when the SSP is
//    currently transmitting and/or receiving a frame or the TX FIFO is not
//    empty");
//  - mode 3 (SPO = SPH = 1) as the ADIS16448 wants (adis16448.md §4). With
//    SPH = 1 the PL022 would also hold its own SSPFSSOUT low across
//    back-to-back words, but chip selects here are GPIO lines.
#include "cortexm/pl022_spi.hpp"

namespace cortexm {
namespace {

/// Polls per wait even if the clock were stopped: a broken clock must not
/// turn a wait into a hang. One poll is a register read and a clock read.
constexpr uint32_t kMaxPolls = 200'000;
/// Waiting for the port to drain before a transfer starts.
constexpr uint32_t kIdleTimeoutUs = 100;

}  // namespace

Pl022Bus::Pl022Bus(uintptr_t base, hal::Clock& clock, uint32_t sspclk_hz)
    : base_(base), clock_(clock), sspclk_hz_(sspclk_hz), cr1_(kCr1Sse) {
  reg(kSspCr1) = 0;     // disabled while configured; master (MS = 0)
  reg(kSspImsc) = 0;    // polled: every interrupt masked
  set_clock(1'000'000);
}

void Pl022Bus::set_loopback(bool on) {
  cr1_ = on ? (kCr1Sse | kCr1Lbm) : kCr1Sse;
  reg(kSspCr1) = cr1_;
}

bool Pl022Bus::divider(uint32_t sspclk_hz, uint32_t max_hz, uint32_t& cpsdvsr, uint32_t& scr) {
  if (max_hz == 0 || sspclk_hz == 0) return false;
  // The smallest total divisor that keeps SCLK <= max_hz.
  const uint32_t need = (sspclk_hz + max_hz - 1) / max_hz;
  uint32_t pre = 2;
  if (need > 2 * 256) {
    pre = (need + 255) / 256;
    pre += pre & 1u;  // CPSDVSR must be even (TRM)
    if (pre > 254) pre = 254;
  }
  uint32_t post = (need + pre - 1) / pre;
  if (post < 1) post = 1;
  if (post > 256) post = 256;
  cpsdvsr = pre;
  scr = post - 1;
  return true;
}

bool Pl022Bus::set_clock(uint32_t max_hz) {
  if (max_hz == max_hz_ && sclk_hz_ != 0) return true;
  uint32_t pre = 0, scr = 0;
  if (!divider(sspclk_hz_, max_hz, pre, scr)) return false;
  reg(kSspCr1) = cr1_ & ~kCr1Sse;
  reg(kSspCr0) = (scr << 8) | kCr0Sph | kCr0Spo | kCr0Dss16;
  reg(kSspCpsr) = pre;
  reg(kSspCr1) = cr1_;
  max_hz_ = max_hz;
  sclk_hz_ = sspclk_hz_ / (pre * (scr + 1));
  return true;
}

bool Pl022Bus::wait_sr(uint32_t mask, uint32_t want, uint32_t timeout_us) {
  // The common case costs no clock read: the flag is already there.
  if ((reg(kSspSr) & mask) == want) return true;
  const int64_t deadline = clock_.now_ns() + static_cast<int64_t>(timeout_us) * 1000;
  for (uint32_t polls = 0; polls < kMaxPolls; ++polls) {
    if ((reg(kSspSr) & mask) == want) return true;
    if (clock_.now_ns() >= deadline) break;
  }
  // One last look: the deadline may have passed while the flag changed.
  if ((reg(kSspSr) & mask) == want) return true;
  ++timeouts_;
  return false;
}

hal::Status Pl022Bus::make_idle() {
  // A failed transfer can leave words behind (a stuck port that later
  // shifted them): the port must be quiet and the RX FIFO empty before this
  // transfer's words are paired with what comes back.
  if (!wait_sr(kSrBsy, 0, kIdleTimeoutUs)) return hal::Status::kTimeout;
  for (size_t i = 0; i < kFifoWords && (reg(kSspSr) & kSrRne) != 0; ++i) {
    const uint32_t stale = reg(kSspDr);  // a read pops the RX FIFO
    static_cast<void>(stale);
  }
  return (reg(kSspSr) & (kSrRne | kSrTnf)) == kSrTnf ? hal::Status::kOk : hal::Status::kBusError;
}

hal::Status Pl022Bus::shift(const hal::SpiTransfer& t, size_t from, size_t count, uint32_t word_timeout_us) {
  for (size_t i = from; i < from + count; ++i) {
    reg(kSspDr) = t.mosi[i];
    if (!wait_sr(kSrRne, kSrRne, word_timeout_us)) return hal::Status::kTimeout;
    const uint16_t in = static_cast<uint16_t>(reg(kSspDr));
    if (t.miso != nullptr) t.miso[i] = in;
  }
  return wait_sr(kSrBsy, 0, word_timeout_us) ? hal::Status::kOk : hal::Status::kTimeout;
}

void Pl022Bus::wait_stall(int64_t released_ns, uint32_t stall_us) {
  if (released_ns == INT64_MIN || stall_us == 0) return;
  const int64_t ready_ns = released_ns + static_cast<int64_t>(stall_us) * 1000;
  const int64_t left_ns = ready_ns - clock_.now_ns();
  if (left_ns > 0) clock_.delay_us(static_cast<uint32_t>((left_ns + 999) / 1000));
}

hal::Status Pl022Bus::transfer(const hal::SpiTransfer& t, hal::OutputLine& cs, int64_t& released_ns) {
  if (t.words == 0) return hal::Status::kOk;
  if (t.mosi == nullptr || t.clock_hz == 0) return hal::Status::kInvalidArgument;
  if (!set_clock(t.clock_hz)) return hal::Status::kInvalidArgument;
  const hal::Status idle = make_idle();
  if (idle != hal::Status::kOk) return idle;
  // A 16-bit frame takes 16 SCLK periods: allow four frame times plus
  // 20 us for the bus and the polling, so only a dead port times out.
  const uint32_t word_timeout_us = 20 + static_cast<uint32_t>(64'000'000u / sclk_hz_);
  const size_t per_select = t.hold_cs ? t.words : 1;
  hal::Status status = hal::Status::kOk;
  for (size_t at = 0; at < t.words && status == hal::Status::kOk; at += per_select) {
    wait_stall(released_ns, t.stall_us);
    if (cs.set(true) != hal::Status::kOk) return hal::Status::kBusError;
    status = shift(t, at, per_select, word_timeout_us);
    // Released even after a failure: a select left asserted would swallow
    // the next transfer's command.
    const hal::Status up = cs.set(false);
    released_ns = clock_.now_ns();
    if (status == hal::Status::kOk && up != hal::Status::kOk) status = hal::Status::kBusError;
  }
  return status;
}

}  // namespace cortexm
