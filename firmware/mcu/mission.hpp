#pragma once
// The probe's mission on the Cortex-M4F image: the whole firmware (drivers,
// calibration, every azimuth source, SLF, SL-KF, DAD-KF, survey, framing,
// command handling) on a sample pack read through semihosting, paced by the
// 204.8 Hz SysTick scheduler, petting the watchdog, streaming the surface
// link out of UART0, and counting the instructions each stage costs.
#include <cstdint>

#include "cortexm/tick_scheduler.hpp"

namespace mcu {

/// Run the mission on the sample pack at `pack_path` (a host path, relative
/// to qemu's working directory; null: the built-in source, 1 s), with the
/// calibration blob at `calib_path` in the board's storage (null: none, as
/// `probe-fw --calib none`). Prints what happened through semihosting
/// (README.md lists the lines: facts and counters, no judgements) and
/// returns 0 when the loop ran to the end of the samples with every unit
/// present up; 1 when the pack or blob cannot be used, a unit did not come
/// up or the loop stopped early (each said on the console).
int run_mission(const char* pack_path, const char* calib_path, cortexm::TickScheduler& scheduler);

}  // namespace mcu
