#pragma once
// The board run of `probe-fw --hal linux --config probe.toml`: the devices
// from the configuration, its calibration loaded into the probe's storage,
// its mounting, geometry, geomagnetic reference and telemetry rate applied,
// the surface link on its serial port, the loop until the stop flag. The
// system-call, GPIO and clock seams can be injected, so tests run this whole
// path on a simulated board (tests/host/board/sim_kernel.hpp).
#include <cstdio>
#include <functional>
#include <string>

#include "firmware/probe_loop.hpp"
#include "firmware/surface_link.hpp"
#include "fw_host/run.hpp"
#include "hal/linux/config.hpp"
#include "hal/linux/gpio_chip.hpp"
#include "hal/linux/sys.hpp"

namespace fw_host {

/// The loop settings the configuration sets (before its [settings] table):
/// [mounting] fusion and a/b, [geometry] (both radii), [geomagnetic]
/// declination_deg.
firmware::LoopSettings board_loop_settings(const hal::linux_io::BoardConfig& cfg);

/// Which calibration a run uses, for its start-up line and report.
struct CalibrationIdentity {
  std::string path;       ///< empty: none configured
  uint32_t crc32 = 0;     ///< of the blob's bytes (0 without a file)
  std::string file_date;  ///< the file's modification time, UTC ("2026-12-20 10:31:07 UTC")
  fusion::calib::BlobStatus status = fusion::calib::BlobStatus::kMissing;
  std::string detail;     ///< describe_calibration(): "ok (ellipsoid, units A+B)", "corrupt (...)"
  std::string fit;        ///< describe_fit(): "fit A mag 2.250 mgauss accel 0.00021 g, B ..." (empty: no blob)
  /// "calibration: calib.bin crc32 0x1A2B3C4D written 2026-12-20 10:31:07 UTC ok (ellipsoid, units A+B); fit A ..."
  std::string line() const;
};

struct BoardRunOptions {
  /// --calib: empty takes the configuration's [calibration] file; "none"
  /// runs uncalibrated; else a blob file.
  std::string calib;
  std::string record_path;  ///< --record: the field trace (empty: none)
  bool realtime = false;
  volatile int* stop_flag = nullptr;
  std::string build_version = "0.1.0";
  /// Every tick, after the link (probe-fw's --out writer).
  std::function<void(const firmware::Tick&)> on_tick;
  FILE* log = stderr;  ///< start-up lines ("probe-fw: ...")
  /// Seams: null is the real system calls, libgpiod and CLOCK_MONOTONIC.
  hal::linux_io::Sys* sys = nullptr;
  hal::linux_io::GpioProvider* gpio = nullptr;
  hal::Clock* clock = nullptr;
};

struct BoardRunResult {
  bool ok = false;
  std::string error;  ///< one line when !ok (a device, a file)
  RunReport report;
  CalibrationIdentity calibration;
  firmware::LinkCounters link;
};

BoardRunResult run_board(const hal::linux_io::BoardConfig& cfg, const firmware::LoopSettings& settings,
                         const BoardRunOptions& opt);

}  // namespace fw_host
