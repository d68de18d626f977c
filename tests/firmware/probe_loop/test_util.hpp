#pragma once
// Helpers for firmware tests: make sample rows, run the loop in-process.
#include <random>
#include <vector>

#include "fw_host/run.hpp"
#include "fw_host/sim_board.hpp"
#include "probe/csv.hpp"

namespace test_util {

/// `n` rows at 204.8 Hz from t = 0, values uniformly random in the given
/// half-ranges (so they can exceed the chip's ranges), deterministic per seed.
inline std::vector<probe::SampleRow> random_rows(size_t n, unsigned seed, double gyro_dps,
                                                 double accel_g, double mag_mgauss, bool with_b = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<probe::SampleRow> rows(n);
  for (size_t i = 0; i < n; ++i) {
    rows[i].t_s = static_cast<double>(i) / 204.8;
    for (int unit = 0; unit < 2; ++unit) {
      if (unit == 1 && !with_b) continue;
      probe::UnitSample s;
      for (size_t k = 0; k < 3; ++k) {
        s.gyro_dps[k] = gyro_dps * u(rng);
        s.accel_g[k] = accel_g * u(rng);
        s.mag_mgauss[k] = mag_mgauss * u(rng);
      }
      s.temp_c = 31.0 + 100.0 * u(rng);
      (unit == 0 ? rows[i].a : rows[i].b) = s;
    }
    rows[i].md_m = 0.01 * static_cast<double>(i);
  }
  return rows;
}

struct InProcessRun {
  std::vector<firmware::Tick> ticks;
  fw_host::RunReport report;
};

/// Run the firmware loop on a simulated board fed from `rows`; `hook` may
/// inject faults per tick.
template <typename Hook>
InProcessRun run_rows(const std::vector<probe::SampleRow>& rows, Hook hook) {
  fw_host::SimBoard board(rows);
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1));
  fw_host::RunOptions opt;
  opt.first_t_s = rows.front().t_s;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  InProcessRun r;
  r.report = fw_host::run_loop(loop, board.clock(), opt, [&](const firmware::Tick& t) {
    r.ticks.push_back(t);
    hook(board, t);
  });
  for (int u = 0; u < 2; ++u) {
    if (board.chip(u)) r.report.unit[u].violations = board.chip(u)->violations().total();
  }
  return r;
}

inline InProcessRun run_rows(const std::vector<probe::SampleRow>& rows) {
  return run_rows(rows, [](fw_host::SimBoard&, const firmware::Tick&) {});
}

}  // namespace test_util
