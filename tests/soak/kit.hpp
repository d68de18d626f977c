#pragma once
// What the soaks share (soak.cpp: the healthy run; fault_soak.cpp: every
// chip fault at random): the looped case1 pass with its truth, the simulated
// board it feeds, a surface port that decodes and counts every frame the
// link sends, the finiteness check of a tick, the problem list and the RSS
// reading.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "comms/bandwidth.hpp"
#include "comms/commands.hpp"
#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "firmware/probe_loop.hpp"
#include "fw_host/run.hpp"
#include "hal/serial.hpp"
#include "hal/sim/adis16448_sim.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/lines.hpp"
#include "fw_host/sim_board.hpp"
#include "looping_source.hpp"
#include "probe/csv.hpp"

namespace soak {

// ---- What went wrong, with where (only the first few are kept) -----------

class Problems {
 public:
  void add(uint64_t tick, const std::string& what);
  uint64_t count() const { return count_; }
  std::string text() const;

 private:
  uint64_t count_ = 0;
  std::vector<std::string> first_;
};

// ---- Finiteness -----------------------------------------------------------

class Finite {
 public:
  void operator()(float v, const char* what);
  void operator()(double v, const char* what);
  void operator()(const float* v, size_t n, const char* what);
  template <size_t N>
  void operator()(const std::array<float, N>& v, const char* what) {
    (*this)(v.data(), N, what);
  }
  const char* bad() const { return bad_; }

 private:
  const char* bad_ = nullptr;
};

/// The first non-finite field of the tick's outputs (valid or not), or null.
const char* non_finite_in(const firmware::Tick& t);

// ---- The pass -------------------------------------------------------------

/// One pass of case1 (59 s: rotations, the magnet on IMU B twice, three
/// hammer hits), seed 9011 (not trained on), with the truth of every row.
/// The hits' gyro bias shift recovers over kPassBiasShiftRecoveryS instead of
/// persisting (probe-sim's shock model, bias_shift_recovery_s): the pass then
/// ends with the biases it starts with, so the seam where it loops back is
/// no step. With the shift persisting, each seam would take ~0.1 deg/s off
/// both gyros in one sample at rest, a change no sensor makes without a hit.
inline constexpr double kPassBiasShiftRecoveryS = 8.0;
struct Pass {
  std::vector<probe::SampleRow> rows;
  std::vector<probe::TruthRow> truth;
};
const Pass& case1_pass();

// ---- Fused angles against the truth of the looped pass ---------------------
/// A fused angle flagged valid may be this far from the truth, degrees, in
/// the runs that check it (the 30-minute soaks; the 24-hour fault soak
/// scores it: FaultSoakOptions::check_valid_angles).
inline constexpr double kValidErrorBoundDeg = 5.0;
/// The bound asked for is five times the 1 sigma the probe states with the
/// angle (firmware::ReportedAttitude, telemetry's sigma_azimuth_deg and
/// sigma_inclination_deg). At most this fraction of the valid ticks, per
/// angle, may lie beyond it, not none: a Gaussian error leaves 5.7e-7 of its
/// ticks beyond five sigmas (~10 in a 24-hour run), and the fusion's errors
/// are correlated over seconds, so those few come as bursts of ticks. What
/// the runs leave beyond it is mostly the three hammer hits of the pass: the
/// SLF's gyro model rates a gyro source at ~0 error while a hit's rectified
/// turn has moved it 0.3-0.45 deg.
inline constexpr double kMaxOver5SigmaFraction = 1e-3;

/// One angle's errors where the probe flags it valid: against
/// kValidErrorBoundDeg and against five times the 1 sigma the probe states
/// with it (kMaxOver5SigmaFraction).
struct AngleErrors {
  double worst_deg = 0.0;     ///< largest |error|
  double worst_sigmas = 0.0;  ///< largest |error| / stated sigma
  uint64_t over_bound = 0;    ///< |error| > kValidErrorBoundDeg
  uint64_t over_5_sigma = 0;  ///< |error| > 5 stated sigma (or no sigma stated)
  void add(double e_deg, double sigma_deg);
  /// "worst 2.94 deg, over 5 deg 0, over 5 sigma 109755 (worst 106 sigma)".
  std::string text() const;
};

class AngleScore {
 public:
  AngleScore(const LoopingSampleSource& src, const Pass& pass) : src_(src), pass_(pass) {}
  /// Scores an angle the probe flags valid at `t_ns` with its stated 1 sigma;
  /// returns the larger of the azimuth and inclination errors (0 where the
  /// scoring mask of DESIGN.md §6, probe_eval::scored_tick, leaves it out;
  /// azimuth a circular difference).
  double valid_angle(int64_t t_ns, double azimuth_deg, double inclination_deg, double sigma_azimuth_deg,
                     double sigma_inclination_deg);
  uint64_t scored() const { return scored_; }
  uint64_t over() const { return over_; }  ///< either angle over kValidErrorBoundDeg
  /// Fraction of the scored ticks whose azimuth (or inclination) lies
  /// beyond five stated sigmas (0 with none scored).
  double azimuth_over_5_sigma_fraction() const { return fraction(azimuth_.over_5_sigma); }
  double inclination_over_5_sigma_fraction() const { return fraction(inclination_.over_5_sigma); }
  const AngleErrors& azimuth() const { return azimuth_; }
  const AngleErrors& inclination() const { return inclination_; }

 private:
  const LoopingSampleSource& src_;
  const Pass& pass_;
  double fraction(uint64_t n) const { return scored_ > 0 ? static_cast<double>(n) / static_cast<double>(scored_) : 0.0; }
  uint64_t scored_ = 0, over_ = 0;
  AngleErrors azimuth_, inclination_;
};

// ---- The surface's end: a port that takes everything and decodes it --------

struct FrameCounts {
  uint64_t telemetry = 0, survey = 0, status = 0, event = 0, ack = 0, nack = 0, other = 0;
  uint64_t stations = 0;  // survey frames of set-md stations (position valid), counted in survey too
  uint64_t total() const { return telemetry + survey + status + event + ack + nack + other; }
};

/// What a run expects of the frames beyond what every run does (decode,
/// parse, finite values, telemetry in step, surveys in order): each returns
/// what is wrong, empty when the frame is fine.
class FrameRules {
 public:
  virtual ~FrameRules() = default;
  /// `nth`: 1 for the run's first telemetry frame.
  virtual std::string telemetry(const comms::Telemetry& m, uint64_t nth) = 0;
  virtual std::string status(const comms::Status& m) = 0;
  virtual std::string event(const comms::Event& m) = 0;
};

class CountingPort final : public hal::SerialPort {
 public:
  /// `tick`: the run's reported tick index, named in problems.
  CountingPort(Problems& problems, const uint64_t& tick, FrameRules& rules)
      : problems_(problems), tick_(tick), rules_(rules) {}

  hal::Status write(const uint8_t* data, size_t len, size_t& written) override;
  hal::Status read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) override;
  hal::Status set_direction(hal::SerialDirection) override { return hal::Status::kOk; }

  /// The surface sends set-md and take-survey (read by the link's next tick).
  void send_survey_request(float md_m);

  const FrameCounts& frames() const { return frames_; }
  const comms::RxCounters& rx_counters() const { return rx_.counters(); }
  uint64_t bytes_written() const { return bytes_written_; }
  uint64_t commands_sent() const { return commands_sent_; }
  uint32_t telemetry_decimation = comms::kDefaultTelemetryDecimation;

 private:
  void push_command(const comms::Command& c);
  void bad(const std::string& what) { problems_.add(tick_, what); }
  /// What a rule found wrong, if anything.
  void report(const std::string& wrong) {
    if (!wrong.empty()) bad(wrong);
  }
  void on_frame(const comms::FrameView& f);

  Problems& problems_;
  const uint64_t& tick_;
  FrameRules& rules_;
  comms::FrameReceiver rx_{};
  FrameCounts frames_{};
  uint64_t bytes_written_ = 0;
  bool have_telemetry_ = false;
  uint32_t last_telemetry_tick_ = 0;
  uint64_t last_t_us_ = 0;
  comms::FrameSender surface_{};
  uint8_t down_[2 * comms::kMaxWireFrame] = {};
  size_t down_size_ = 0, down_head_ = 0;
  uint64_t commands_sent_ = 0;
};

std::string hex(uint32_t v);

// ---- The simulated board, fed from the looped pass ------------------------

/// fw_host::SimBoard's assembly (clock, bus, chips, data-ready and reset
/// lines, non-volatile storage) with the looping source in place of the CSV
/// source.
class SoakBoard {
 public:
  SoakBoard(const std::vector<probe::SampleRow>& pass, uint64_t total_rows);
  hal::sim::SimClock& clock() { return clock_; }
  firmware::ImuPorts ports(int u) { return {&bus_.device(static_cast<uint8_t>(u)), drdy_[u].get(), reset_[u].get()}; }
  const hal::sim::Adis16448Sim& chip(int u) const { return *chips_[u]; }
  /// What the fault soak injects into unit `u`'s chip.
  hal::sim::Adis16448Faults& faults(int u) { return chips_[u]->faults(); }
  const LoopingSampleSource& source() const { return *sources_[0]; }
  LoopingDepthInput& depth() { return *depth_; }

  /// The loop's settings for this board: the fusion starts at the first row.
  firmware::LoopSettings loop_settings() const;
  /// Run options reporting from the first row on, ending 2 s after the last.
  fw_host::RunOptions run_options(const firmware::LoopSettings& settings) const;
  /// Puts the simulated probe's calibration blob into the board's storage
  /// and loads it into `loop`. False with `err` when either fails.
  bool load_calibration(firmware::ProbeLoop& loop, std::string& err);

 private:
  hal::sim::SimClock clock_{fw_host::kPowerOnNs};
  hal::sim::SimSpiBus bus_;
  std::unique_ptr<LoopingSampleSource> sources_[firmware::kUnits];
  std::unique_ptr<hal::sim::Adis16448Sim> chips_[firmware::kUnits];
  std::unique_ptr<hal::sim::SimDataReady> drdy_[firmware::kUnits];
  std::unique_ptr<hal::sim::SimResetLine> reset_[firmware::kUnits];
  std::unique_ptr<LoopingDepthInput> depth_;
  hal::sim::SimNvStorage<4096> storage_;
};

// ---- Memory ---------------------------------------------------------------

/// Resident set size from /proc/self/statm, bytes, without allocating:
/// all of it, and the anonymous part (heap, stack: resident − shared), which
/// leaves out code and data pages of the binary mapped on first use.
struct Rss {
  uint64_t total = 0, anon = 0;
};
Rss rss_now();

/// RSS after a warm-up against later readings: the largest reading and
/// where it last rose (once a pass), the growth to the end.
class RssWatch {
 public:
  /// `warm_ticks`: the reported tick after which growth counts;
  /// `pass_ticks`: ticks between readings after it.
  RssWatch(uint64_t warm_ticks, uint64_t pass_ticks);
  /// Call with every reported tick index `k` of a run of `ticks` ticks (the
  /// last one takes the end reading).
  void on_tick(uint64_t k, uint64_t ticks);
  /// The end reading, for a run whose length is known only once it is over.
  void finish() { end_ = rss_now(); }
  const Rss& warm() const { return warm_; }
  const Rss& end() const { return end_; }
  int64_t growth() const { return static_cast<int64_t>(end_.total) - static_cast<int64_t>(warm_.total); }
  int64_t anon_growth() const { return static_cast<int64_t>(end_.anon) - static_cast<int64_t>(warm_.anon); }
  int64_t last_growth_tick() const { return last_growth_tick_; }
  uint64_t warm_ticks() const { return warm_ticks_; }

 private:
  uint64_t warm_ticks_, pass_ticks_;
  Rss warm_, end_;
  uint64_t max_ = 0;
  int64_t last_growth_tick_ = -1;
};

/// gtest checks: both readings taken, the growth of all of RSS and of its
/// anonymous part below `bound_bytes`.
void expect_rss_flat(const RssWatch& rss, uint64_t bound_bytes);

}  // namespace soak
