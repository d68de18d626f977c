#pragma once
// What the surface-link tests on the simulated board share: a serial port
// whose receive side is a byte queue the test fills with encoded commands
// (writes are taken whole, and kept where asked), and rows of a probe at rest at a known heading.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "hal/serial.hpp"
#include "probe/csv.hpp"

namespace test_common {

class QueuedSerialPort final : public hal::SerialPort {
 public:
  std::deque<uint8_t> rx;    ///< what the surface sent, read in order
  bool keep_tx = false;      ///< keep what the probe writes in `tx`
  std::vector<uint8_t> tx;   ///< what the probe sent, with keep_tx
  hal::Status write(const uint8_t* data, size_t len, size_t& written) override {
    if (keep_tx) tx.insert(tx.end(), data, data + len);
    written = len;
    return hal::Status::kOk;
  }
  hal::Status read(uint8_t* data, size_t cap, size_t& got, uint32_t) override {
    got = 0;
    while (got < cap && !rx.empty()) {
      data[got++] = rx.front();
      rx.pop_front();
    }
    return hal::Status::kOk;
  }
  hal::Status set_direction(hal::SerialDirection) override { return hal::Status::kOk; }
};

/// `seconds` at 204.8 Hz at rest, arm horizontal, heading `heading_deg`
/// (field and gravity only; rig axes: x_s along the arm, z_s up, field north
/// and down). With `depth_every` > 0 every depth_every-th row (from row
/// depth_every/2) carries an md_m reading, 100 m and 0.5 m more each time.
inline std::vector<probe::SampleRow> rest_rows(double seconds, double heading_deg, size_t depth_every = 0) {
  std::vector<probe::SampleRow> rows(static_cast<size_t>(seconds * 205.0));
  const double hz = 161.15, vz = 537.6, az = heading_deg * 3.14159265358979 / 180.0;
  for (size_t i = 0; i < rows.size(); ++i) {
    probe::UnitSample s;
    s.accel_g = {0.0, 0.0, 1.0};
    s.mag_mgauss = {hz * std::cos(az), -hz * std::sin(az), -vz};
    s.temp_c = 25.0;
    rows[i].t_s = static_cast<double>(i) / 204.8;
    rows[i].a = s;
    rows[i].b = s;
    if (depth_every > 0 && i % depth_every == depth_every / 2) {
      rows[i].md_m = 100.0 + 0.5 * static_cast<double>(i / depth_every);
    }
  }
  return rows;
}

}  // namespace test_common
