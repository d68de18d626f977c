#include "fw_host/sim_board.hpp"

#include <algorithm>
#include <cmath>

namespace fw_host {

CsvSampleSource::CsvSampleSource(const std::vector<probe::SampleRow>& rows, int unit)
    : rows_(rows), unit_(unit), half_tick_s_(0.5 / 204.8) {}

long CsvSampleSource::row_at(int64_t t_ns) const {
  if (rows_.empty()) return -1;
  const double t_s = static_cast<double>(t_ns) * 1e-9;
  if (t_s <= rows_.front().t_s) return 0;
  if (t_s > rows_.back().t_s + half_tick_s_) return -1;
  // First row after t, then pick the nearer of it and its predecessor.
  auto it = std::upper_bound(rows_.begin(), rows_.end(), t_s,
                             [](double t, const probe::SampleRow& r) { return t < r.t_s; });
  long i = static_cast<long>(it - rows_.begin());
  if (i >= static_cast<long>(rows_.size())) return static_cast<long>(rows_.size()) - 1;
  if (i > 0 && (t_s - rows_[static_cast<size_t>(i - 1)].t_s) <= (rows_[static_cast<size_t>(i)].t_s - t_s)) --i;
  return i;
}

bool CsvSampleSource::sample_at(int64_t t_ns, hal::sim::PhysicalSample& out) {
  const long i = row_at(t_ns);
  if (i < 0) return false;
  const auto& row = rows_[static_cast<size_t>(i)];
  const auto& unit = unit_ == 0 ? row.a : row.b;
  if (!unit) return true;  // a gap in one unit's data: the chip keeps its last values
  for (int k = 0; k < 3; ++k) {
    out.gyro_dps[k] = static_cast<float>(unit->gyro_dps[static_cast<size_t>(k)]);
    out.accel_g[k] = static_cast<float>(unit->accel_g[static_cast<size_t>(k)]);
    out.mag_mgauss[k] = static_cast<float>(unit->mag_mgauss[static_cast<size_t>(k)]);
  }
  out.temp_c = static_cast<float>(unit->temp_c);
  return true;
}

namespace {
bool unit_present(const std::vector<probe::SampleRow>& rows, int unit) {
  return std::any_of(rows.begin(), rows.end(), [unit](const probe::SampleRow& r) {
    return unit == 0 ? r.a.has_value() : r.b.has_value();
  });
}
}  // namespace

SimBoard::SimBoard(const std::vector<probe::SampleRow>& rows) : clock_(kPowerOnNs), bus_(clock_) {
  for (int u = 0; u < firmware::kUnits; ++u) {
    if (!unit_present(rows, u)) continue;
    csv_sources_[u] = std::make_unique<CsvSampleSource>(rows, u);
    hal::sim::Adis16448SimSettings s;
    s.power_on_ns = kPowerOnNs;
    s.serial_num = static_cast<uint16_t>(0x0A00 + u);
    populate(u, *csv_sources_[u], s);
  }
}

SimBoard::SimBoard(const hal::sim::BuiltinSource& builtin) : clock_(kPowerOnNs), bus_(clock_) {
  for (int u = 0; u < firmware::kUnits; ++u) {
    builtin_sources_[u] = std::make_unique<hal::sim::BuiltinSource>(builtin);
    hal::sim::Adis16448SimSettings s;
    s.power_on_ns = kPowerOnNs;
    s.serial_num = static_cast<uint16_t>(0x0A00 + u);
    populate(u, *builtin_sources_[u], s);
  }
}

void SimBoard::populate(int unit, hal::sim::SampleSource& source,
                        const hal::sim::Adis16448SimSettings& s) {
  chips_[unit] = std::make_unique<hal::sim::Adis16448Sim>(source, s);
  bus_.attach(static_cast<uint8_t>(unit), chips_[unit].get());
  drdy_[unit] = std::make_unique<hal::sim::SimDataReady>(clock_, *chips_[unit]);
  reset_[unit] = std::make_unique<hal::sim::SimResetLine>(clock_, *chips_[unit]);
}

firmware::ImuPorts SimBoard::ports(int unit) {
  firmware::ImuPorts p;
  p.spi = &bus_.device(static_cast<uint8_t>(unit));
  p.data_ready = drdy_[unit].get();
  p.reset = reset_[unit].get();
  return p;
}

}  // namespace fw_host
