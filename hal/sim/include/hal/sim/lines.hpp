#pragma once
// Data-ready and reset lines of a simulated ADIS16448, and in-memory storage.
#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/gpio.hpp"
#include "hal/sim/adis16448_sim.hpp"
#include "hal/sim/clock.hpp"
#include "hal/storage.hpp"

namespace hal::sim {

/// Data-ready input wired to one chip's DIO1. wait_edge advances the SimClock
/// to the chip's next edge (kOk), or by the timeout (kTimeout), or reports
/// kEndOfStream when the chip's sample source is exhausted.
class SimDataReady final : public hal::DataReadyInput {
 public:
  SimDataReady(SimClock& clock, Adis16448Sim& chip) : clock_(clock), chip_(chip) {}
  Status wait_edge(uint32_t timeout_us, int64_t& edge_ns) override;

 private:
  SimClock& clock_;
  Adis16448Sim& chip_;
};

/// Reset output wired to one chip's RST pin.
class SimResetLine final : public hal::OutputLine {
 public:
  SimResetLine(SimClock& clock, Adis16448Sim& chip) : clock_(clock), chip_(chip) {}
  Status set(bool active) override {
    chip_.set_reset(active, clock_.now_ns());
    return Status::kOk;
  }

 private:
  SimClock& clock_;
  Adis16448Sim& chip_;
};

/// Non-volatile storage in RAM, erased to 0xFF, of fixed size.
template <size_t N>
class SimNvStorage final : public hal::NvStorage {
 public:
  SimNvStorage() { bytes_.fill(0xFF); }
  size_t size() const override { return N; }
  Status read(size_t offset, uint8_t* data, size_t len) override {
    if (offset > N || len > N - offset || (len && !data)) return Status::kInvalidArgument;
    for (size_t i = 0; i < len; ++i) data[i] = bytes_[offset + i];
    return Status::kOk;
  }
  Status write(size_t offset, const uint8_t* data, size_t len) override {
    if (offset > N || len > N - offset || (len && !data)) return Status::kInvalidArgument;
    for (size_t i = 0; i < len; ++i) bytes_[offset + i] = data[i];
    return Status::kOk;
  }

 private:
  std::array<uint8_t, N> bytes_{};
};

}  // namespace hal::sim
