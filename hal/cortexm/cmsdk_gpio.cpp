// CMSDK AHB GPIO, polled (see cmsdk_gpio.hpp). Register behaviour as in the
// CMSDK TRM "AHB GPIO": the SET/CLR pairs change only the bits written as 1,
// so configuring one pin never touches another; INTSTATUS latches an edge
// only while the pin's INTEN bit is set, and INTCLEAR is write-1-to-clear.
// ALTFUNC is cleared for every pin used, so the port (not a peripheral's
// alternate function) drives it.
#include "cortexm/cmsdk_gpio.hpp"

namespace cortexm {
namespace {

/// Polls per wait even if the clock were stopped (a broken clock must not
/// turn a wait into a hang): a poll is a register read and a clock read,
/// a few tens of instructions, so this is far more than any data-ready
/// timeout the loop asks for (9.8 ms) at 25 MHz.
constexpr uint32_t kMaxPolls = 2'000'000;

}  // namespace

void CmsdkGpio::make_output(uint8_t pin, bool level) {
  write(pin, level);
  reg(kAltFuncClr) = bit(pin);
  reg(kIntEnClr) = bit(pin);
  reg(kOutEnSet) = bit(pin);
}

void CmsdkGpio::write(uint8_t pin, bool level) {
  const uint32_t out = reg(kDataOut);
  reg(kDataOut) = level ? (out | bit(pin)) : (out & ~bit(pin));
}

void CmsdkGpio::make_rising_edge_input(uint8_t pin) {
  reg(kOutEnClr) = bit(pin);
  reg(kAltFuncClr) = bit(pin);
  reg(kIntTypeSet) = bit(pin);
  reg(kIntPolSet) = bit(pin);
  reg(kIntEnSet) = bit(pin);
  reg(kIntClear) = bit(pin);
}

CmsdkOutputLine::CmsdkOutputLine(CmsdkGpio& port, uint8_t pin, bool active_low)
    : port_(port), pin_(pin), active_low_(active_low) {
  if (pin_ < CmsdkGpio::kPins) port_.make_output(pin_, active_low_);
}

hal::Status CmsdkOutputLine::set(bool active) {
  if (pin_ >= CmsdkGpio::kPins) return hal::Status::kInvalidArgument;
  port_.write(pin_, active != active_low_);
  return hal::Status::kOk;
}

CmsdkDataReady::CmsdkDataReady(CmsdkGpio& port, uint8_t pin, hal::Clock& clock)
    : port_(port), pin_(pin), clock_(clock) {
  if (pin_ < CmsdkGpio::kPins) port_.make_rising_edge_input(pin_);
}

hal::Status CmsdkDataReady::wait_edge(uint32_t timeout_us, int64_t& edge_ns) {
  if (pin_ >= CmsdkGpio::kPins) return hal::Status::kInvalidArgument;
  port_.clear_edge(pin_);
  const int64_t deadline = clock_.now_ns() + static_cast<int64_t>(timeout_us) * 1000;
  // The time is read before the latch, so a deadline that has passed still
  // gets one look at the latch after it.
  for (uint32_t polls = 0; polls < kMaxPolls; ++polls) {
    const int64_t now = clock_.now_ns();
    if (port_.edge_latched(pin_)) {
      port_.clear_edge(pin_);
      edge_ns = now;
      return hal::Status::kOk;
    }
    if (now >= deadline) break;
  }
  return hal::Status::kTimeout;
}

}  // namespace cortexm
