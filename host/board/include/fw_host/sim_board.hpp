#pragma once
// Host-side assembly of the simulated board: a SimClock, two register-level
// ADIS16448s fed from a sample CSV (or the built-in source), the SPI bus,
// data-ready and reset lines, wired as firmware::ImuPorts. Used by probe-fw,
// probe-eval and the tests, so all of them run the same chain.
#include <memory>
#include <optional>
#include <vector>

#include "firmware/probe_loop.hpp"
#include "hal/sim/adis16448_sim.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/lines.hpp"
#include "hal/sim/sample.hpp"
#include "probe/csv.hpp"

namespace fw_host {

/// Feeds one unit of a sample CSV to a simulated chip. The chip asks for the
/// physics at each of its sample instants; the source answers with the row
/// nearest that instant (binary search, so any row spacing works), holds the
/// first row before the CSV starts (the probe boots while the rig is still),
/// and is exhausted half a tick after the last row.
class CsvSampleSource final : public hal::sim::SampleSource {
 public:
  /// `unit` 0 = A, 1 = B. The rows must outlive the source.
  CsvSampleSource(const std::vector<probe::SampleRow>& rows, int unit);
  bool sample_at(int64_t t_ns, hal::sim::PhysicalSample& out) override;
  /// Index of the row a time maps to (−1 past the end).
  long row_at(int64_t t_ns) const;

 private:
  const std::vector<probe::SampleRow>& rows_;
  int unit_;
  double half_tick_s_;
};

/// The sample CSV's md_m column as the loop's depth input (the surface's
/// part on the simulated board): the md of the row the tick's sample came from.
class CsvDepthInput final : public firmware::DepthInput {
 public:
  CsvDepthInput(const std::vector<probe::SampleRow>& rows) : rows_(rows), lookup_(rows, 0) {}
  bool md_at(int64_t t_ns, double& md_m) override {
    const long i = lookup_.row_at(t_ns);
    if (i < 0 || !rows_[static_cast<size_t>(i)].md_m) return false;
    md_m = *rows_[static_cast<size_t>(i)].md_m;
    return true;
  }

 private:
  const std::vector<probe::SampleRow>& rows_;
  CsvSampleSource lookup_;
};

/// The whole simulated board. Units absent from the CSV get no chip (their
/// chip select reads 0x0000, as an unpopulated board would).
class SimBoard {
 public:
  /// From sample rows; `present[i]` false leaves unit i unpopulated.
  explicit SimBoard(const std::vector<probe::SampleRow>& rows);
  /// From the built-in source (both units populated).
  explicit SimBoard(const hal::sim::BuiltinSource& builtin);

  hal::sim::SimClock& clock() { return clock_; }
  hal::sim::Adis16448Sim* chip(int unit) { return chips_[unit].get(); }
  hal::sim::SimSpiBus& bus() { return bus_; }
  /// Ports as the firmware sees them (data-ready/reset null when unpopulated).
  firmware::ImuPorts ports(int unit);
  hal::DataReadyInput* data_ready(int unit) { return drdy_[unit].get(); }
  hal::OutputLine* reset(int unit) { return reset_[unit].get(); }

 private:
  void populate(int unit, hal::sim::SampleSource& source, const hal::sim::Adis16448SimSettings& s);

  hal::sim::SimClock clock_;
  hal::sim::SimSpiBus bus_;
  std::unique_ptr<CsvSampleSource> csv_sources_[firmware::kUnits];
  std::unique_ptr<hal::sim::BuiltinSource> builtin_sources_[firmware::kUnits];
  std::unique_ptr<hal::sim::Adis16448Sim> chips_[firmware::kUnits];
  std::unique_ptr<hal::sim::SimDataReady> drdy_[firmware::kUnits];
  std::unique_ptr<hal::sim::SimResetLine> reset_[firmware::kUnits];
};

/// Power-on instant of the simulated chips and start of the simulated clock:
/// 1.25 s (1024 internal ticks) before t = 0, so that bring-up (≈ 0.4 s)
/// completes before the first CSV row and samples land on k/204.8 s.
inline constexpr int64_t kPowerOnNs = -1'250'000'000;

}  // namespace fw_host
