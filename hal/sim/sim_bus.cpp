// Simulated SPI bus: routes each transfer to the chip at its chip select and
// charges its bus time to the SimClock (hal/spi.hpp: the bus leaves stall_us
// with CS high after every assertion).
#include "hal/sim/adis16448_sim.hpp"

namespace hal::sim {

namespace {
// Longest transfer accepted (a burst is 14 words); keeps the time math far
// from overflow.
constexpr size_t kMaxWords = 65'535;
}  // namespace

SimSpiBus::SimSpiBus(SimClock& clock) : clock_(clock) {
  for (size_t i = 0; i < kMaxDevices; ++i) {
    devices_[i].bus_ = this;
    devices_[i].cs_ = static_cast<uint8_t>(i);
  }
  invalid_.bus_ = this;
  invalid_.cs_ = 0xFF;
}

void SimSpiBus::attach(uint8_t cs, Adis16448Sim* chip) {
  if (cs < kMaxDevices) chips_[cs] = chip;
}

hal::SpiDevice& SimSpiBus::device(uint8_t cs) {
  if (cs < kMaxDevices) return devices_[cs];
  return invalid_;
}

Status SimSpiBus::Device::transfer(const hal::SpiTransfer& t) {
  if (bus_ == nullptr) return Status::kInvalidArgument;
  return bus_->run(cs_, t);
}

Status SimSpiBus::run(uint8_t cs, const hal::SpiTransfer& t) {
  if (cs >= kMaxDevices || t.mosi == nullptr || t.miso == nullptr || t.words == 0 ||
      t.words > kMaxWords || t.clock_hz == 0) {
    return Status::kInvalidArgument;
  }
  const int64_t start_ns = clock_.now_ns();
  if (Adis16448Sim* chip = chips_[cs]) {
    chip->on_transfer(t, start_ns);
  } else {
    // Nothing on this chip select: MISO reads 0x0000 (hal/sim/README.md).
    for (size_t i = 0; i < t.words; ++i) t.miso[i] = 0;
  }
  clock_.advance_ns(spi_transfer_ns(t));
  return Status::kOk;
}

}  // namespace hal::sim
