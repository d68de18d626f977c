// bench_probe: host cost per stage of the probe's pipeline and whole-chain
// replay throughput. Not a test: built, not registered with ctest.
//
// Input: probe-sim's case1, seed 1001 (59 s, both units, a magnetic
// disturbance and shocks), simulated once in-process and run through the
// whole chain once (probe_eval::evaluate with the simulated probe's
// calibration). Every fused tick's stage inputs are kept; each stage
// benchmark warms its filter up on the whole sequence (not timed), then
// cycles through the same real per-tick inputs in the timed loop.
//
// Two whole-chain replays: BM_ReplayCase1 is probe-eval's (simulated chips fed
// from the samples, the firmware, and probe-eval's scoring, which runs two
// more DAD-KFs); BM_ReplayTraceCase1 is probe-fw --trace's (the firmware alone
// on the SPI trace the firmware recorded reading the simulated chips): what a
// recorded field trace costs on a laptop.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "firmware/probe_loop.hpp"
#include "fusion/calibration.hpp"
#include "fusion/dadkf.hpp"
#include "fusion/orientation.hpp"
#include "fusion/slf.hpp"
#include "fusion/slkf.hpp"
#include "fw_host/run.hpp"
#include "hal/sim/lines.hpp"
#include "hal/trace/replay.hpp"
#include "probe_eval/eval.hpp"
#include "probe_eval/position_eval.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"
#include "slf_mag.hpp"

namespace {

constexpr const char* kScenario = "case1";
constexpr uint64_t kSeed = 1001;

/// One fused tick's inputs to every stage.
struct StageInputs {
  std::array<fusion::calib::ImuVectors, 2> raw{};
  std::array<fusion::ImuInput, 2> imu{};  ///< calibrated, as ProbeLoop::fuse builds them
  fusion::OrientationOutput orientation{};
  fusion::SlfOutput slf{};
  fusion::DadKfInput dad{};
  comms::Telemetry telemetry{};
};

struct Recording {
  std::vector<probe::SampleRow> samples;
  std::vector<probe::TruthRow> truth;
  std::vector<uint8_t> blob;
  fusion::calib::CalibrationSet calibration{};
  std::vector<StageInputs> ticks;
  std::vector<fusion::MagFeatures> mag_features;  ///< IMU A's slf_mag inputs on ticks it was valid
  std::vector<uint8_t> trace;  ///< the SPI trace of the firmware reading the simulated chips (probe-fw --record)
  uint64_t trace_ticks = 0;    ///< ticks that run reported
  double duration_s = 0.0;
};

[[noreturn]] void die(const std::string& msg) {
  std::fprintf(stderr, "bench_probe: %s\n", msg.c_str());
  std::exit(2);
}

void fill(StageInputs& s, const firmware::Tick& t, const fusion::calib::CalibrationSet& cal) {
  for (std::size_t u = 0; u < 2; ++u) {
    if (!t.valid[u]) continue;
    const adis16448::Sample& x = t.sample[u];
    fusion::calib::ImuVectors c;
    for (std::size_t k = 0; k < 3; ++k) {
      s.raw[u].gyro_dps[k] = x.gyro_dps[k];
      s.raw[u].accel_g[k] = x.accel_g[k];
      s.raw[u].mag_mgauss[k] = x.mag_mgauss[k];
    }
    const uint8_t bad = fusion::calib::apply(cal.unit[u], s.raw[u], c);
    for (std::size_t k = 0; k < 3; ++k) {
      s.imu[u].gyro_dps[k] = c.gyro_dps[k];
      s.imu[u].accel_g[k] = c.accel_g[k];
      s.imu[u].mag_mgauss[k] = c.mag_mgauss[k];
    }
    s.imu[u].temp_c = x.temp_c;
    s.imu[u].valid = bad == 0;
  }
  s.orientation = t.orientation;
  s.slf = t.slf;

  // DAD-KF in accelerometer mode (no measured depth in this benchmark).
  fusion::DadKfInput& d = s.dad;
  for (std::size_t k = 0; k < 3; ++k) {
    d.accel_a_g[k] = s.imu[0].accel_g[k];
    d.accel_b_g[k] = s.imu[1].accel_g[k];
    d.gyro_a_dps[k] = s.imu[0].gyro_dps[k];
    d.gyro_b_dps[k] = s.imu[1].gyro_dps[k];
  }
  d.a_valid = s.imu[0].valid;
  d.b_valid = s.imu[1].valid;
  const probe_eval::PositionAngles ang =
      probe_eval::position_angles(t, d.a_valid || !d.b_valid ? d.gyro_a_dps : d.gyro_b_dps);
  d.azimuth_deg = ang.azimuth_deg;
  d.inclination_deg = ang.inclination_deg;
  d.azimuth_rate_dps = ang.azimuth_rate_dps;
  d.inclination_rate_dps = ang.inclination_rate_dps;
  d.angles_valid = ang.valid;

  // A telemetry message with this tick's values (what the surface link carries).
  comms::Telemetry& m = s.telemetry;
  m.t_us = static_cast<uint64_t>(t.t_ns / 1000);
  m.tick = t.orientation.tick;
  m.azimuth_deg = t.slkf.azimuth.angle_deg;
  m.inclination_deg = t.slkf.inclination.angle_deg;
  for (std::size_t k = 0; k < 3; ++k) m.rate_dps[k] = s.imu[0].gyro_dps[k];
  for (std::size_t k = 0; k < static_cast<std::size_t>(comms::kAzimuthSources); ++k) {
    m.weight[k] = t.slf.azimuth_weight[k];
  }
  m.slf_azimuth_deg = t.slf.azimuth_deg;
  m.flags = (t.valid[0] ? comms::health::kImuAValid : 0u) | (t.valid[1] ? comms::health::kImuBValid : 0u);
}

Recording make_recording() {
  Recording r;
  const auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario(kScenario));
  probe::sim::Simulator sim(sc, kSeed);
  r.samples.resize(sim.tick_count());
  r.truth.resize(sim.tick_count());
  for (std::size_t k = 0; k < r.samples.size(); ++k) sim.step(r.samples[k], r.truth[k]);
  std::string err;
  if (!fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), r.blob, err)) die(err);
  r.calibration = fusion::calib::load(r.blob).set;

  std::vector<firmware::Tick> ticks;
  ticks.reserve(r.samples.size());
  probe_eval::EvalResult result;
  const probe_eval::TickObserver keep = [&ticks](const firmware::Tick& t, const probe::TruthRow*) {
    if (t.fused) ticks.push_back(t);
  };
  if (!probe_eval::evaluate(r.samples, r.truth, result, err, nullptr, &r.blob, keep)) die(err);
  r.duration_s = result.duration_s;
  r.ticks.resize(ticks.size());
  for (std::size_t k = 0; k < ticks.size(); ++k) fill(r.ticks[k], ticks[k], r.calibration);

  // The SLF's real model inputs: replay it and keep IMU A's magnetometer features.
  fusion::Slf slf;
  slf.init(fusion::Slf::Settings{});
  for (const StageInputs& s : r.ticks) {
    slf.update(s.orientation);
    if (slf.features().mag_valid[0]) r.mag_features.push_back(slf.features().mag[0]);
  }
  if (r.ticks.empty() || r.mag_features.empty()) die("the case1 run gave no fused ticks or no mag features");
  return r;
}

/// The firmware on the simulated chips, recorded into an SPI trace (as
/// probe-fw --samples --record does), read back into memory.
void record_trace(Recording& r) {
  const std::string path = "/tmp/bench_probe_" + std::to_string(getpid()) + ".trc";
  fw_host::RunReport report;
  std::string err;
  if (!fw_host::run_sim(r.samples, path, "bench_probe case1 seed 1001", [](const firmware::Tick&) {}, report, err, {}, &r.blob)) die(err);
  std::ifstream in(path, std::ios::binary);
  r.trace.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  std::remove(path.c_str());
  if (r.trace.empty()) die("the recorded trace " + path + " is empty");
  r.trace_ticks = report.ticks;
}

const Recording& recording() {
  static const Recording r = [] {
    Recording rec = make_recording();
    record_trace(rec);
    return rec;
  }();
  return r;
}

void counters(benchmark::State& state, std::size_t inputs) {
  state.counters["inputs"] = static_cast<double>(inputs);
}

void BM_CalibrationApply(benchmark::State& state) {
  const Recording& r = recording();
  const std::size_t n = r.ticks.size();
  std::size_t k = 0;
  for (auto _ : state) {
    fusion::calib::ImuVectors out;
    const StageInputs& s = r.ticks[k];
    benchmark::DoNotOptimize(fusion::calib::apply(r.calibration.unit[0], s.raw[0], out));
    benchmark::DoNotOptimize(fusion::calib::apply(r.calibration.unit[1], s.raw[1], out));
    benchmark::ClobberMemory();
    if (++k == n) k = 0;
  }
  counters(state, n);
}
BENCHMARK(BM_CalibrationApply);

void BM_OrientationCore(benchmark::State& state) {
  const Recording& r = recording();
  fusion::OrientationCore core;
  core.init(firmware::LoopSettings{}.orientation);
  for (const StageInputs& s : r.ticks) core.update(s.imu[0], s.imu[1]);  // warm-up, not timed
  const std::size_t n = r.ticks.size();
  std::size_t k = 0;
  for (auto _ : state) {
    core.update(r.ticks[k].imu[0], r.ticks[k].imu[1]);
    benchmark::DoNotOptimize(core.output());
    if (++k == n) k = 0;
  }
  counters(state, n);
}
BENCHMARK(BM_OrientationCore);

void BM_Slf(benchmark::State& state) {
  const Recording& r = recording();
  fusion::Slf slf;
  slf.init(fusion::Slf::Settings{});
  for (const StageInputs& s : r.ticks) slf.update(s.orientation);
  const std::size_t n = r.ticks.size();
  std::size_t k = 0;
  for (auto _ : state) {
    slf.update(r.ticks[k].orientation);
    benchmark::DoNotOptimize(slf.output());
    if (++k == n) k = 0;
  }
  counters(state, n);
}
BENCHMARK(BM_Slf);

void BM_SlKf(benchmark::State& state) {
  const Recording& r = recording();
  fusion::SlKf slkf;
  slkf.init(fusion::SlKf::Settings{});
  for (const StageInputs& s : r.ticks) slkf.update(s.slf);
  const std::size_t n = r.ticks.size();
  std::size_t k = 0;
  for (auto _ : state) {
    slkf.update(r.ticks[k].slf);
    benchmark::DoNotOptimize(slkf.output());
    if (++k == n) k = 0;
  }
  counters(state, n);
}
BENCHMARK(BM_SlKf);

void BM_AnfisSlfMag(benchmark::State& state) {
  const Recording& r = recording();
  const std::size_t n = r.mag_features.size();
  std::size_t k = 0;
  for (auto _ : state) {
    const anfis::Output o = anfis::models::slf_mag.evaluate(r.mag_features[k]);
    benchmark::DoNotOptimize(o);
    if (++k == n) k = 0;
  }
  counters(state, n);
}
BENCHMARK(BM_AnfisSlfMag);

void BM_DadKfAccel(benchmark::State& state) {
  const Recording& r = recording();
  fusion::DadKf::Settings ds;
  ds.mode = fusion::DadKf::Mode::kAccelerometers;
  fusion::DadKf dad;
  dad.init(ds);
  for (const StageInputs& s : r.ticks) dad.update(s.dad);
  const std::size_t n = r.ticks.size();
  std::size_t k = 0;
  for (auto _ : state) {
    dad.update(r.ticks[k].dad);
    benchmark::DoNotOptimize(dad.output());
    if (++k == n) k = 0;
  }
  counters(state, n);
}
BENCHMARK(BM_DadKfAccel);

void BM_TelemetryFrameEncode(benchmark::State& state) {
  const Recording& r = recording();
  comms::FrameSender sender;
  std::array<uint8_t, comms::kMaxWireFrame> out{};
  const std::size_t n = r.ticks.size();
  std::size_t k = 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const comms::EncodeResult e = comms::encode_message(sender, r.ticks[k].telemetry, out.data(), out.size());
    benchmark::DoNotOptimize(e);
    benchmark::ClobberMemory();
    bytes = e.size;
    if (++k == n) k = 0;
  }
  counters(state, n);
  state.counters["wire_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_TelemetryFrameEncode);

/// The whole chain on the recorded case1 samples: simulated chips fed from the
/// samples, the drivers, the firmware loop and probe-eval's scoring (the
/// simulator's own sample generation is not in the timed loop).
void BM_ReplayCase1(benchmark::State& state) {
  const Recording& r = recording();
  for (auto _ : state) {
    probe_eval::EvalResult result;
    std::string err;
    if (!probe_eval::evaluate(r.samples, r.truth, result, err, nullptr, &r.blob)) {
      state.SkipWithError(err.c_str());
      break;
    }
    benchmark::DoNotOptimize(result);
  }
  state.counters["sim_s"] = r.duration_s;
  // Simulated seconds per wall second (the rate uses real time: UseRealTime).
  state.counters["x_realtime"] =
      benchmark::Counter(r.duration_s, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ReplayCase1)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The firmware alone replaying the recorded SPI trace, as probe-fw --trace
/// runs it (the recorded calibration from the trace; no output file, no link). The
/// timed loop includes opening the in-memory trace (a copy of its bytes).
void BM_ReplayTraceCase1(benchmark::State& state) {
  const Recording& r = recording();
  for (auto _ : state) {
    hal::trace::ReplayBus bus;
    hal::trace::TraceError terr;
    if (!bus.open_memory(r.trace, terr)) {
      state.SkipWithError(terr.message.c_str());
      break;
    }
    const fw_host::TraceRunInfo info = fw_host::parse_trace_description(bus.header().description);
    firmware::ImuPorts ports[firmware::kUnits];
    fw_host::trace_ports(bus, info, ports);
    fw_host::TraceDepthInput depth(bus);
    firmware::ProbeLoop loop(bus.clock(), ports[0], ports[1], fw_host::trace_loop_settings(info, bus, depth));
    loop.load_calibration(&bus.storage());  // the recorded run's blob, from its storage read
    fw_host::RunOptions opt;
    opt.first_t_s = info.first_t_s;
    uint64_t fused = 0;
    const fw_host::RunReport report =
        fw_host::run_loop(loop, bus.clock(), opt, [&fused](const firmware::Tick& t) { fused += t.fused ? 1 : 0; });
    if (bus.diverged() || bus.read_error() || !bus.finished() || report.ticks != r.trace_ticks) {
      state.SkipWithError("the replay did not follow the recorded trace to its end");
      break;
    }
    benchmark::DoNotOptimize(fused);
  }
  state.counters["sim_s"] = r.duration_s;
  state.counters["x_realtime"] =
      benchmark::Counter(r.duration_s, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ReplayTraceCase1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
