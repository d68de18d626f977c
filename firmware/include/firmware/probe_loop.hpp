#pragma once
// The 204.8 Hz loop: brings up both IMUs, waits for the primary unit's
// data-ready edge, reads both, keeps timing and health statistics, and
// degrades to one IMU (with a flag) when a unit fails. Backend-agnostic: it
// sees only hal:: interfaces. Probe path: no heap, no exceptions.
#include <cstdint>
#include <climits>

#include "adis16448/adis16448.hpp"
#include "fusion/ahrs.hpp"
#include "fusion/calibration.hpp"
#include "fusion/dadkf.hpp"
#include "fusion/orientation.hpp"
#include "fusion/shock_gate.hpp"
#include "fusion/slf.hpp"
#include "fusion/slkf.hpp"
#include "fusion/survey.hpp"
#include "fusion/tool_attitude.hpp"
#include "hal/clock.hpp"
#include "hal/gpio.hpp"
#include "hal/spi.hpp"
#include "hal/storage.hpp"

namespace firmware {

inline constexpr int kUnits = 2;  ///< 0 = IMU A (CS0), 1 = IMU B (CS1)
inline constexpr int64_t kPeriodNs = 4'882'813;  ///< 1/204.8 Hz, rounded (4.8828125 ms)
/// Most fusion steps one tick runs (Tick::fusion_steps): a tick standing for
/// more periods than this is a stall the fusion takes as one step.
inline constexpr int kMaxFusionSteps = 4;
/// Most data-ready edges one tick waits for while no unit runs (edges of a
/// chip at its reset rate, four a period, are passed over: ProbeLoop::step).
inline constexpr int kMaxPacingEdges = 8;

/// The hardware of one IMU. `reset` may be null (software reset is used).
struct ImuPorts {
  hal::SpiDevice* spi = nullptr;
  hal::DataReadyInput* data_ready = nullptr;
  hal::OutputLine* reset = nullptr;
};

/// Where the loop gets a measured-depth reading for a tick (DAD-KF, thesis
/// eq 5.1.7). On a probe the depth comes from the surface (set-md, see
/// ProbeLoop::set_measured_depth); on the host's simulated board and on the
/// qemu image it comes from the sample rows' md_m column, through this.
class DepthInput {
 protected:
  ~DepthInput() = default;  // not owned through this interface (no deleting destructor on the MCU)

 public:
  /// The depth belonging to the sample at `t_ns` (the tick's data-ready
  /// edge); false when there is no reading for it.
  virtual bool md_at(int64_t t_ns, double& md_m) = 0;
};

struct LoopSettings {
  /// Which constraints the fusion may use (DESIGN.md §4): kRig runs the
  /// thesis's 2-DOF sources, SLF and SL-KF; kTool the full-attitude filters
  /// (fusion/ahrs.hpp), whose fused angles then fill the SLF and SL-KF
  /// outputs that telemetry, positions and surveys read.
  fusion::Mounting mounting = fusion::Mounting::kRig;
  /// Each unit's mounting map, sensor axes to the tool frame (DESIGN.md §4),
  /// applied with the calibration before any fusion; identity by default.
  /// A map that is not a proper rotation is replaced by the identity
  /// (kAdjustedAxes).
  fusion::calib::AxisMap unit_axes[kUnits] = {};
  adis16448::Settings driver{};
  /// Data-ready watchdog: two sample periods (PX4).
  uint32_t drdy_timeout_us = 9'766;
  /// Bring-up gives up waiting (and runs with whatever is up) after this.
  uint32_t bringup_timeout_us = 2'000'000;
  /// How long power has been applied when the loop starts.
  uint32_t powered_for_us = 0;
  /// Orientation sources and the baseline KF (fusion/orientation.hpp).
  fusion::OrientationCore::Settings orientation{};
  /// Bridges both gyros' rates across a shock, before every source
  /// (fusion/shock_gate.hpp; enabled = false: the raw rates, as the thesis's
  /// baseline sources see them).
  fusion::ShockGate::Settings shock_gate{};
  /// The supervised learning filter and the SL-KF on top of the sources
  /// (fusion/slf.hpp, fusion/slkf.hpp; default: the compiled-in models).
  fusion::Slf::Settings slf{};
  fusion::SlKf::Settings slkf{};
  /// Each unit's full-attitude filter (fusion/ahrs.hpp; dt, declination and
  /// latitude are taken from `orientation`).
  fusion::Ahrs::Settings ahrs{};
  /// One rigid body has one rate: a unit in a hit twice as hard as the
  /// other's, or whose gyro clips while the other's does not, integrates
  /// the other's bias-corrected rate that tick (kAhrsRateShared).
  bool ahrs_share_rate = true;
  /// Ticks before this time do not feed the fusion (default: every tick).
  /// The simulated board sets it to the first sample row: before it the
  /// simulated chips repeat that row while the probe boots, which is not
  /// data (identical samples would teach the KF a zero noise level).
  int64_t fusion_start_ns = INT64_MIN;
  /// The DAD-KF on the reported angles (thesis §5.1.2; default: measured-depth
  /// mode, which holds its geometry prior until depth readings arrive).
  fusion::DadKf::Settings dadkf{};
  bool run_dadkf = true;
  /// Survey stations on measured-depth events (fusion/survey.hpp).
  fusion::SurveyTaker::Settings survey{};
  /// Depth readings per tick (null: only ProbeLoop::set_measured_depth).
  DepthInput* depth = nullptr;
  /// The clock the loop's own work is measured on (LoopTiming::max_work_ns,
  /// Tick::costs). Null: the HAL clock, which on a simulated or replayed
  /// backend is bus time, not CPU time. The qemu image passes its SysTick
  /// clock (under -icount shift=0 one ns is one instruction); the host may
  /// pass a steady clock.
  hal::Clock* work_clock = nullptr;
};

/// What each stage of one tick cost on LoopSettings::work_clock, ns (0
/// without a work clock). `read_ns` includes whatever the SPI device does
/// inside its transfers (on the simulated board: the simulated chips).
struct StageCosts {
  int64_t read_ns = 0;          ///< driver service + burst reads of both units
  int64_t calibration_ns = 0;   ///< calib::apply for both units
  int64_t orientation_ns = 0;   ///< every azimuth/inclination source and both baseline KFs
  int64_t slf_ns = 0;
  int64_t slkf_ns = 0;
  int64_t dadkf_ns = 0;
  int64_t survey_ns = 0;
  int64_t total_ns = 0;         ///< from the start of the read to the end of the survey stage
};

/// Loop timing statistics against the 4.8828 ms period.
struct LoopTiming {
  uint32_t ticks = 0;
  uint32_t overruns = 0;          ///< tick work longer than the period
  int64_t max_work_ns = 0;        ///< longest tick work (read + process)
  int64_t last_work_ns = 0;
  int64_t max_edge_jitter_ns = 0; ///< |edge interval − period|, worst
  uint32_t missed_edges = 0;      ///< edge intervals ≥ 1.5 periods
};

/// One tick's result.
struct Tick {
  int64_t t_ns = 0;               ///< primary data-ready edge (or watchdog time)
  bool valid[kUnits] = {false, false};
  adis16448::Sample sample[kUnits]{};
  adis16448::ReadResult result[kUnits]{adis16448::ReadResult::kNotRunning,
                                       adis16448::ReadResult::kNotRunning};
  int8_t primary = -1;            ///< unit whose data-ready paced this tick, −1 none
  bool single_imu = false;        ///< only one unit running (degraded mode)
  bool drdy_timeout = false;      ///< watchdog fired this tick
  bool fused = false;             ///< the fusion ran this tick (see LoopSettings::fusion_start_ns)
  /// Sample periods this tick's sample stands for, each one fusion step
  /// (1 on an edge-paced tick, 2-3 on a watchdog-paced one; 0: not fused).
  uint8_t fusion_steps = 0;
  /// Every azimuth/inclination source and the baseline KFs after this tick.
  fusion::OrientationOutput orientation{};
  fusion::ShockGateOutput shock_gate{};  ///< what the shock gate did to this tick's gyro rates
  /// SLF (fused azimuth, inclination, rates, weights) and SL-KF after this tick.
  fusion::SlfOutput slf{};
  fusion::SlkfOutput slkf{};
  /// Full attitude of each unit and of the tool (fusion/ahrs.hpp), tool
  /// convention (fusion/tool_attitude.hpp); filled on both mountings.
  fusion::ToolAngles unit_attitude[kUnits]{};
  uint32_t unit_attitude_flags[kUnits] = {0, 0};  ///< fusion::kAhrs* bits (kAhrsHit: a hit on that unit)
  fusion::ToolAngles tool_attitude{};
  fusion::Mounting mounting = fusion::Mounting::kRig;
  uint8_t calibration_flags = 0;  ///< fusion::calib::CalibrationFlag bits of the calibration in use
  /// DAD-KF positions of both IMUs after this tick (thesis §5.1.2).
  fusion::DadKfOutput dadkf{};
  /// A survey station was completed this tick (`survey` holds it).
  bool survey_made = false;
  fusion::SurveyResult survey{};
  StageCosts costs{};
};

/// Something the firmware reports upward (status/event messages later).
struct LoopEvent {
  int unit = -1;
  adis16448::Event event = adis16448::Event::kNone;
};

/// ProbeLoop::settings_adjusted() bits: a filter whose init() found settings
/// out of range and used its defaults for them.
enum SettingsAdjusted : uint16_t {
  kAdjustedOrientation = 1u << 0,
  kAdjustedShockGate = 1u << 1,
  kAdjustedSlf = 1u << 2,
  kAdjustedSlkf = 1u << 3,
  kAdjustedDadkf = 1u << 4,
  kAdjustedSurvey = 1u << 5,
  kAdjustedAhrs = 1u << 6,
  kAdjustedAxes = 1u << 7,  ///< LoopSettings::unit_axes
};

class ProbeLoop {
 public:
  ProbeLoop(hal::Clock& clock, const ImuPorts& a, const ImuPorts& b, const LoopSettings& settings = {});

  /// Load both units' calibration from its CRC-protected blob at offset 0 of
  /// `storage` (null: no storage). A missing or corrupt blob leaves identity
  /// calibration in use, flagged (Tick::calibration_flags) and reported.
  fusion::calib::BlobStatus load_calibration(hal::NvStorage* storage);
  const fusion::calib::LoadedCalibration& calibration() const { return calibration_; }

  /// Start both drivers and service them until both are running or have
  /// failed, or until bringup_timeout_us. Returns how many units run.
  int bring_up();
  /// One tick. Returns kOk (tick filled), kEndOfStream when the backend's
  /// data source is exhausted (simulation or replay finished), or kDiverged
  /// when a replayed trace no longer matches what the loop does.
  hal::Status step(Tick& out);

  const adis16448::Adis16448& unit(int i) const { return *drivers_[i]; }
  const LoopTiming& timing() const { return timing_; }
  /// Apply what the surface set (set-d, the rho keys, set-reference): the
  /// geometry and the declination, from the next tick on
  /// (fusion::OrientationCore::set_runtime); the SLF's and SL-KF's azimuths
  /// turn with the declination, and a new geometry restarts the DAD-KF on
  /// it. False (nothing changed) for values out of range.
  bool set_runtime(const fusion::Geometry& geometry, float declination_deg);
  /// Switch the fusion's mounting (LoopSettings::mounting; the surface's
  /// set-mounting), from the next tick on. A switch restarts the orientation
  /// core (its init window and baseline KFs start again) and the shock gate,
  /// with the mounting's settings as the constructor sets them: on the tool
  /// no no-roll constraint and no shock gate, on the rig the configured ones;
  /// the geometry and the declination set through set_runtime() are kept.
  /// Switching to the rig also restarts the SLF and the SL-KF from their
  /// init state (they did not run on the tool). The full-attitude filters run on both
  /// mountings and go on. The mounting in effect: true, nothing restarted.
  /// False (nothing changed) for a value that is not a mounting.
  bool set_mounting(fusion::Mounting m);
  fusion::Mounting mounting() const { return settings_.mounting; }
  /// A depth reading from the surface (set-md): used by the DAD-KF on the
  /// next tick (when LoopSettings::depth gives none for it), and, when
  /// `take_survey`, a measured-depth event that starts a survey station.
  /// False for a non-finite or negative depth (nothing changed).
  bool set_measured_depth(double md_m, bool take_survey);
  const fusion::DadKf& dadkf() const { return dadkf_; }
  const fusion::SurveyTaker& survey() const { return survey_; }
  const fusion::OrientationCore::Settings& orientation_settings() const { return core_.settings(); }
  /// Unit u's full-attitude filter settings in use (its lever arm: the geometry's offsets).
  const fusion::Ahrs::Settings& ahrs_settings(int u) const { return ahrs_[u].settings(); }
  /// SettingsAdjusted bits of every filter whose init() replaced settings
  /// out of range by its defaults (since construction; 0: none).
  uint16_t settings_adjusted() const { return settings_adjusted_; }
  /// Pop one pending event (unit failed, recovered...), kNone if none.
  LoopEvent take_event();

 private:
  int choose_primary();
  void fuse(Tick& out);
  /// One step of both units' full attitudes, the tool fusion and the shock gate (which bridges `in`).
  void fuse_attitude(fusion::ImuInput (&in)[kUnits]);
  /// The fusion steps the sample at `t_ns` stands for (see fuse()).
  int fusion_steps(int64_t t_ns);
  /// The unit that takes the other's rate this tick (LoopSettings::ahrs_share_rate), or -1.
  int rate_donee(const fusion::ImuInput (&in)[kUnits]) const;
  void position(Tick& out, const fusion::ImuInput in[kUnits]);
  int64_t work_now() const { return settings_.work_clock != nullptr ? settings_.work_clock->now_ns() : clock_.now_ns(); }

  hal::Clock& clock_;
  ImuPorts ports_[kUnits];
  LoopSettings settings_;
  uint16_t settings_adjusted_ = 0;
  adis16448::Adis16448 driver_a_;
  adis16448::Adis16448 driver_b_;
  adis16448::Adis16448* drivers_[kUnits];
  LoopTiming timing_{};
  fusion::ShockGate shock_{};
  fusion::OrientationCore core_{};
  fusion::Slf slf_{};
  fusion::SlKf slkf_{};
  fusion::Ahrs ahrs_[kUnits]{};
  fusion::MagConsistency mag_check_{};
  fusion::ToolFusionOutput tool_{};
  // What the loop reports as the fused attitude: the SLF and SL-KF on the
  // rig, the units' full attitudes in their places on the tool.
  fusion::SlfOutput reported_slf_{};
  fusion::SlkfOutput reported_slkf_{};
  bool tool_mounting() const { return settings_.mounting == fusion::Mounting::kTool; }
  void report_tool_attitude();
  /// The orientation core and shock gate for the mounting in effect (and,
  /// with restart_slf, the SLF and SL-KF): the constructor's and set_mounting's.
  void start_mounting(const fusion::OrientationCore::Settings& orientation, bool restart_slf);
  fusion::DadKf dadkf_{};
  fusion::SurveyTaker survey_{};
  double pending_md_m_ = 0.0;
  bool pending_md_ = false;
  int64_t last_position_ns_ = 0;
  bool have_position_tick_ = false;
  fusion::calib::LoadedCalibration calibration_{};
  /// calibration_'s units in the tool frame (unit_axes folded in): what apply() runs.
  fusion::calib::UnitCalibration applied_[kUnits] = {};
  void fold_unit_axes();
  int64_t last_edge_ns_ = 0;
  bool have_edge_ = false;
  int64_t last_tick_ns_ = 0;  ///< the last tick's time (pacing with no unit running)
  bool have_tick_ = false;
  int64_t fusion_clock_hns_ = 0;  ///< the fusion's time in half ns: the periods its steps stood for
  bool have_fusion_clock_ = false;
  fusion::ImuInput held_in_[kUnits]{};  ///< a tick's calibrated sample, for its further fusion steps
  int next_event_unit_ = 0;
  bool drdy_suspect_[kUnits] = {false, false};
  bool was_running_[kUnits] = {false, false};
};

}  // namespace firmware
