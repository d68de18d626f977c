// The soak harness. What a run checks:
//  - every reported tick: no NaN/Inf anywhere in the samples, orientation
//    sources and baseline KFs, SLF, SL-KF, DAD-KF output and survey result;
//    both units valid (the input always has both), no watchdog, no
//    degradation, ticks one period apart, samples_ok up by one per unit;
//  - SL-KF: once started, valid with var_angle, var_bias > 0 on every tick;
//  - DAD-KF: no reset, valid every tick; every p_check_every ticks P finite,
//    exactly symmetric, and positive definite to float precision: smallest
//    eigenvalue and LDLT pivot > -18 FLT_EPSILON times the largest
//    eigenvalue. P is float: its entries carry rounding of FLT_EPSILON
//    times their size, so an eigenvalue 1e11 below the largest is zero to
//    it. (In the 24-hour run, during case1's hits the velocity-difference
//    variance spikes to ~550 (m/s)^2 for a few ticks while the best-known
//    direction stays at 3e-9, and rounding can take that one to -2.6e-9; a
//    real loss of definiteness is far below the bound.)
//  - every frame the link sends decodes, parses, carries finite values, is
//    in sequence (no gap, no step back); telemetry every 8 ticks with the
//    valid bits and none of single-IMU / non-finite-guarded / overrun / CRC;
//    status clean; only boot and unit-up events; a survey frame and two acks
//    for each survey request;
//  - at the end: driver counters (samples_ok = loop ticks, error counters 0),
//    no chip protocol violations, loop overruns / missed edges 0 on the
//    simulated clock, frames queued = frames the port decoded, nothing
//    dropped, link counters add up, one loop survey station per request;
//  - memory: RSS (all, and the anonymous part) after the warm-up and at the
//    end differ by less than SoakOptions::rss_bound_bytes.
#include "soak.hpp"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <unistd.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cfloat>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "comms/commands.hpp"
#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "firmware/probe_loop.hpp"
#include "firmware/surface_link.hpp"
#include "fw_host/run.hpp"
#include "fw_host/sim_board.hpp"
#include "hal/sim/adis16448_sim.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/lines.hpp"
#include "looping_source.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace soak {
namespace {

using firmware::kUnits;

// ---- What went wrong, with where (only the first few are kept) -----------

class Problems {
 public:
  void add(uint64_t tick, const std::string& what) {
    ++count_;
    if (first_.size() < 12) first_.push_back("tick " + std::to_string(tick) + ": " + what);
  }
  uint64_t count() const { return count_; }
  std::string text() const {
    std::string s;
    for (const auto& f : first_) s += "\n  " + f;
    return s;
  }

 private:
  uint64_t count_ = 0;
  std::vector<std::string> first_;
};

// ---- Finiteness of everything a tick reports ------------------------------

class Finite {
 public:
  void operator()(float v, const char* what) {
    if (bad_ == nullptr && !std::isfinite(v)) bad_ = what;
  }
  void operator()(double v, const char* what) {
    if (bad_ == nullptr && !std::isfinite(v)) bad_ = what;
  }
  void operator()(const float* v, size_t n, const char* what) {
    for (size_t i = 0; i < n; ++i) (*this)(v[i], what);
  }
  template <size_t N>
  void operator()(const std::array<float, N>& v, const char* what) {
    (*this)(v.data(), N, what);
  }
  const char* bad() const { return bad_; }

 private:
  const char* bad_ = nullptr;
};

void check_axis(Finite& f, const fusion::SlkfAxisOutput& a) {
  f(a.angle_deg, "slkf angle");
  f(a.bias_dps, "slkf bias");
  f(a.q_angle_deg2, "slkf q");
  f(a.r_deg2, "slkf r");
  f(a.var_angle_deg2, "slkf var_angle");
  f(a.var_bias_dps2, "slkf var_bias");
  f(a.innovation_deg, "slkf innovation");
  f(a.q_features, "slkf q_features");
  f(a.r_features, "slkf r_features");
}

void check_rate(Finite& f, const fusion::SlfAxisRate& r) {
  f(r.rate_dps, "slf rate");
  f(r.modelled_error_dps, "slf rate error");
  f(r.weight, "slf rate weight");
  f(r.error_dps, "slf rate source error");
  f(r.rate_source_dps, "slf rate source");
}

/// The first non-finite field of the tick's outputs (valid or not), or null.
const char* non_finite_in(const firmware::Tick& t) {
  Finite f;
  for (int u = 0; u < kUnits; ++u) {
    const adis16448::Sample& s = t.sample[u];
    f(s.gyro_dps, 3, "sample gyro");
    f(s.accel_g, 3, "sample accel");
    f(s.mag_mgauss, 3, "sample mag");
    f(s.temp_c, "sample temp");
  }
  const fusion::OrientationOutput& o = t.orientation;
  for (const auto& a : o.azimuth) f(a.azimuth_deg, "source azimuth");
  for (const auto& i : o.inclination) {
    f(i.inclination_deg, "source inclination");
    f(i.mwd_inclination_deg, "source mwd inclination");
  }
  for (const fusion::KfOutput* k : {&o.kf_a, &o.kf_b}) {
    f(k->azimuth_deg, "kf azimuth");
    f(k->inclination_deg, "kf inclination");
    f(k->var_azimuth_deg2, "kf var azimuth");
    f(k->var_inclination_deg2, "kf var inclination");
    f(k->q_azimuth_deg2, "kf q");
    f(k->q_inclination_deg2, "kf q");
    f(k->r_azimuth_deg2, "kf r");
    f(k->r_inclination_deg2, "kf r");
  }
  f(o.dual_acc.perp_rate_dps, "dual_acc rate");
  f(o.dual_acc.centripetal_radps2, "dual_acc centripetal");
  f(o.dual_acc.tangential_y_radps2, "dual_acc tangential y");
  f(o.dual_acc.tangential_z_radps2, "dual_acc tangential z");
  f(o.dual_acc.centre_inclination_deg, "dual_acc centre inclination");
  for (const auto& u : o.unit) {
    f(u.tool_azimuth_deg, "unit tool azimuth");
    f(u.gravity_toolface_deg, "unit gravity toolface");
    f(u.magnetic_toolface_deg, "unit magnetic toolface");
    f(u.gyro_inclination_deg, "unit gyro inclination");
    f(u.gyro_tool_azimuth_deg, "unit gyro tool azimuth");
    f(u.field_mgauss, "unit field");
    f(u.gravity_g, "unit gravity");
    f(u.dip_deg, "unit dip");
    f(u.gyro_bias_dps, 3, "unit gyro bias");
  }
  const fusion::SlfOutput& s = t.slf;
  f(s.azimuth_deg, "slf azimuth");
  f(s.inclination_deg, "slf inclination");
  f(s.azimuth_modelled_error_deg, "slf azimuth error");
  f(s.inclination_modelled_error_deg, "slf inclination error");
  f(s.azimuth_weight, "slf azimuth weight");
  f(s.azimuth_error_deg, "slf azimuth source error");
  f(s.inclination_weight, "slf inclination weight");
  f(s.inclination_error_deg, "slf inclination source error");
  check_rate(f, s.azimuth_rate);
  check_rate(f, s.inclination_rate);
  f(s.shock_g, "slf shock");
  check_axis(f, t.slkf.azimuth);
  check_axis(f, t.slkf.inclination);
  const fusion::DadKfOutput& d = t.dadkf;
  f(d.pos_a_ned_m, 3, "dadkf pos_a");
  f(d.vel_a_ned_mps, 3, "dadkf vel_a");
  f(d.pos_b_ned_m, 3, "dadkf pos_b");
  f(d.vel_b_ned_mps, 3, "dadkf vel_b");
  f(d.dpos_ned_m, 3, "dadkf dpos");
  f(d.dvel_ned_mps, 3, "dadkf dvel");
  f(d.polar_a_ned_m, 3, "dadkf polar_a");
  f(d.polar_b_ned_m, 3, "dadkf polar_b");
  f(d.rho_a_m, "dadkf rho_a");
  f(d.rho_b_m, "dadkf rho_b");
  f(d.e_proc_m, 3, "dadkf e_proc");
  f(d.e_meas_m, 3, "dadkf e_meas");
  f(d.p_diag, fusion::dad::kStates, "dadkf p_diag");
  f(d.q_accel_var_a, "dadkf q_a");
  f(d.q_accel_var_b, "dadkf q_b");
  f(d.r_diag, fusion::dad::kMeas, "dadkf r_diag");
  if (t.survey_made) {
    const fusion::SurveyResult& r = t.survey;
    f(r.station.md_m, "survey md");
    f(r.station.inc_deg, "survey inc");
    f(r.station.azi_deg, "survey azi");
    f(r.position.north_m, "survey north");
    f(r.position.east_m, "survey east");
    f(r.position.tvd_m, "survey tvd");
    f(r.dls_deg_30m, "survey dls");
    f(r.inc_std_deg, "survey inc std");
    f(r.azi_std_deg, "survey azi std");
  }
  return f.bad();
}

// ---- The surface's end: a port that takes everything and decodes it --------

struct FrameCounts {
  uint64_t telemetry = 0, survey = 0, status = 0, event = 0, ack = 0, nack = 0, other = 0;
  uint64_t stations = 0;  // survey frames of set-md stations (position valid), counted in survey too
  uint64_t total() const { return telemetry + survey + status + event + ack + nack + other; }
};

class CountingPort final : public hal::SerialPort {
 public:
  CountingPort(Problems& problems, const uint64_t& tick) : problems_(problems), tick_(tick) {}

  hal::Status write(const uint8_t* data, size_t len, size_t& written) override {
    written = len;
    bytes_written_ += len;
    rx_.feed(data, len, [this](const comms::FrameView& f) { on_frame(f); });
    return hal::Status::kOk;
  }
  hal::Status read(uint8_t* data, size_t cap, size_t& got, uint32_t) override {
    got = 0;
    while (got < cap && down_head_ < down_size_) data[got++] = down_[down_head_++];
    return hal::Status::kOk;
  }
  hal::Status set_direction(hal::SerialDirection) override { return hal::Status::kOk; }

  /// The surface sends set-md and take-survey (read by the link's next tick).
  void send_survey_request(float md_m) {
    if (down_head_ == down_size_) down_head_ = down_size_ = 0;
    comms::Command c;
    c.id = comms::MessageId::kSetMeasuredDepth;
    c.set_md.md_m = md_m;
    push_command(c);
    c = comms::Command{};
    c.id = comms::MessageId::kTakeSurvey;
    push_command(c);
  }

  const FrameCounts& frames() const { return frames_; }
  const comms::RxCounters& rx_counters() const { return rx_.counters(); }
  uint64_t bytes_written() const { return bytes_written_; }
  uint64_t commands_sent() const { return commands_sent_; }
  uint32_t telemetry_decimation = comms::kDefaultTelemetryDecimation;

 private:
  void push_command(const comms::Command& c) {
    const comms::EncodeResult r =
        comms::encode_command(surface_, c, down_ + down_size_, sizeof down_ - down_size_);
    if (!r.ok()) {
      problems_.add(tick_, "surface could not encode a command");
      return;
    }
    down_size_ += r.size;
    ++commands_sent_;
  }

  void bad(const char* what) { problems_.add(tick_, what); }

  void on_frame(const comms::FrameView& f) {
    switch (static_cast<comms::MessageId>(f.message_id)) {
      case comms::MessageId::kTelemetry: {
        ++frames_.telemetry;
        comms::Telemetry m;
        if (!comms::parse_message(f, m)) return bad("telemetry frame does not parse");
        Finite fin;
        for (float v : {m.azimuth_deg, m.inclination_deg, m.gravity_toolface_deg, m.magnetic_toolface_deg,
                        m.slf_azimuth_deg})
          fin(v, "telemetry angle");
        fin(m.rate_dps, 3, "telemetry rate");
        fin(m.weight, comms::kAzimuthSources, "telemetry weight");
        const bool in_step = !have_telemetry_ || (m.tick - last_telemetry_tick_ == telemetry_decimation &&
                                                  m.t_us > last_t_us_);
        const uint32_t previous = last_telemetry_tick_;
        have_telemetry_ = true;
        last_telemetry_tick_ = m.tick;
        last_t_us_ = m.t_us;
        if (!in_step) {
          return bad(("telemetry tick " + std::to_string(m.tick) + " after " + std::to_string(previous)).c_str());
        }
        if (fin.bad() != nullptr) return bad(fin.bad());
        namespace h = comms::health;
        const uint32_t want = h::kImuAValid | h::kImuBValid | h::kAzimuthValid | h::kInclinationValid;
        const uint32_t never = h::kSingleImu | h::kNonFiniteGuarded | h::kOverrun | h::kCrcErrors |
                               h::kCalibrationMissing | h::kCalibrating;
        // The first telemetry frame comes from the first reported tick,
        // before the SL-KF has an angle: only later frames must be valid.
        if (frames_.telemetry > 1 && (m.flags & want) != want) {
          return bad(("telemetry flags lack valid bits: 0x" + hex(m.flags)).c_str());
        }
        if ((m.flags & never) != 0) return bad(("telemetry flags 0x" + hex(m.flags)).c_str());
        return;
      }
      case comms::MessageId::kStatus: {
        ++frames_.status;
        comms::Status m;
        if (!comms::parse_message(f, m)) return bad("status frame does not parse");
        Finite fin;
        fin(m.temp_c, comms::kImuCount, "status temp");
        if (fin.bad() != nullptr) return bad(fin.bad());
        for (const comms::ImuCounters& c : m.imu) {
          if (c.state != comms::ImuState::kRunning || c.crc_errors || c.bus_errors || c.spi_failures ||
              c.diag_errors || c.drdy_timeouts || c.stuck_events || c.reinits || c.unit_failures) {
            return bad("status: an IMU not running or with error counts");
          }
        }
        if (m.overruns || m.missed_edges || m.rx_bad_frames || m.rx_seq_gaps || m.tx_frames_dropped ||
            m.commands_nacked) {
          return bad("status: loop or link error counts");
        }
        return;
      }
      case comms::MessageId::kSurvey: {
        ++frames_.survey;
        comms::Survey m;
        if (!comms::parse_message(f, m)) return bad("survey frame does not parse");
        Finite fin;
        for (float v : {m.md_m, m.inclination_deg, m.azimuth_deg, m.north_m, m.east_m, m.tvd_m, m.gtotal_g,
                        m.btotal_mgauss, m.dip_deg})
          fin(v, "survey value");
        if (fin.bad() != nullptr) return bad(fin.bad());
        if (m.station != frames_.survey) return bad("survey station out of order");
        // take-survey's frame says requested; a set-md station says where it is.
        const bool requested = (m.flags & comms::survey_flags::kRequested) != 0;
        const bool placed = (m.flags & comms::survey_flags::kPositionValid) != 0;
        if (requested == placed) return bad("survey neither a request nor a placed station");
        // The probe's DLS comes with every placed station after the first.
        const bool dls = (m.flags & comms::survey_flags::kDlsValid) != 0;
        if (dls && (!placed || !std::isfinite(m.dls_deg_30m) || m.dls_deg_30m < 0.0f))
          return bad("survey DLS flagged without a station, or not a dogleg severity");
        if (placed && dls != (frames_.stations > 0)) return bad("survey DLS flag: first station has none, later ones have one");
        if (placed) ++frames_.stations;
        return;
      }
      case comms::MessageId::kEvent: {
        ++frames_.event;
        comms::Event m;
        if (!comms::parse_message(f, m)) return bad("event frame does not parse");
        // A healthy run reports the boot and both units coming up, nothing else.
        if (m.kind == comms::EventKind::kBoot || m.kind == comms::EventKind::kUnitUp) return;
        return bad((std::string("unexpected event ") + comms::to_string(m.kind) + " \"" +
                    std::string(m.text, strnlen(m.text, sizeof m.text)) + "\"")
                       .c_str());
      }
      case comms::MessageId::kAck: {
        ++frames_.ack;
        comms::Ack m;
        if (!comms::parse_message(f, m) || !std::isfinite(m.value)) return bad("ack frame bad");
        return;
      }
      case comms::MessageId::kNack:
        ++frames_.nack;
        return bad("nack");
      default:
        ++frames_.other;
        return bad("frame with an unknown message id");
    }
  }

  static std::string hex(uint32_t v) {
    char b[16];
    std::snprintf(b, sizeof b, "%x", v);
    return b;
  }

  Problems& problems_;
  const uint64_t& tick_;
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

// ---- The simulated board, fed from the looped pass ------------------------

/// fw_host::SimBoard's assembly (clock, bus, chips, data-ready and reset
/// lines) with the looping source in place of the CSV source.
class SoakBoard {
 public:
  SoakBoard(const std::vector<probe::SampleRow>& pass, uint64_t total_rows) : bus_(clock_) {
    for (int u = 0; u < kUnits; ++u) {
      sources_[u] = std::make_unique<LoopingSampleSource>(pass, u, total_rows);
      hal::sim::Adis16448SimSettings s;
      s.power_on_ns = fw_host::kPowerOnNs;
      s.serial_num = static_cast<uint16_t>(0x0A00 + u);
      chips_[u] = std::make_unique<hal::sim::Adis16448Sim>(*sources_[u], s);
      bus_.attach(static_cast<uint8_t>(u), chips_[u].get());
      drdy_[u] = std::make_unique<hal::sim::SimDataReady>(clock_, *chips_[u]);
      reset_[u] = std::make_unique<hal::sim::SimResetLine>(clock_, *chips_[u]);
    }
    depth_ = std::make_unique<LoopingDepthInput>(*sources_[0]);
  }
  hal::sim::SimClock& clock() { return clock_; }
  firmware::ImuPorts ports(int u) { return {&bus_.device(static_cast<uint8_t>(u)), drdy_[u].get(), reset_[u].get()}; }
  const hal::sim::Adis16448Sim& chip(int u) const { return *chips_[u]; }
  const LoopingSampleSource& source() const { return *sources_[0]; }
  LoopingDepthInput& depth() { return *depth_; }

 private:
  hal::sim::SimClock clock_{fw_host::kPowerOnNs};
  hal::sim::SimSpiBus bus_;
  std::unique_ptr<LoopingSampleSource> sources_[kUnits];
  std::unique_ptr<hal::sim::Adis16448Sim> chips_[kUnits];
  std::unique_ptr<hal::sim::SimDataReady> drdy_[kUnits];
  std::unique_ptr<hal::sim::SimResetLine> reset_[kUnits];
  std::unique_ptr<LoopingDepthInput> depth_;
};

/// Resident set size from /proc/self/statm, bytes, without allocating:
/// all of it, and the anonymous part (heap, stack: resident − shared), which
/// leaves out code and data pages of the binary mapped on first use.
struct Rss {
  uint64_t total = 0, anon = 0;
};
Rss rss_now() {
  Rss r;
  const int fd = ::open("/proc/self/statm", O_RDONLY);
  if (fd < 0) return r;
  char buf[128];
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return r;
  buf[n] = '\0';
  unsigned long long size = 0, resident = 0, shared = 0;
  if (std::sscanf(buf, "%llu %llu %llu", &size, &resident, &shared) != 3) return r;
  const auto page = static_cast<uint64_t>(::sysconf(_SC_PAGESIZE));
  r.total = resident * page;
  r.anon = (resident - shared) * page;
  return r;
}

}  // namespace

void run_soak(const SoakOptions& opt) {
  using clock = std::chrono::steady_clock;
  const auto setup0 = clock::now();

  // One pass of case1 (59 s: rotations, the magnet on IMU B twice, three
  // hammer hits), seed 9011 (not trained on).
  const auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario("case1"));
  probe::sim::Simulator sim(sc, 9011);
  std::vector<probe::SampleRow> pass(sim.tick_count());
  {
    probe::TruthRow truth;
    for (auto& row : pass) sim.step(row, truth);
  }
  std::vector<uint8_t> blob;
  std::string err;
  ASSERT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;

  SoakBoard board(pass, opt.ticks);
  const LoopingSampleSource& src = board.source();
  ASSERT_TRUE(src.uniform()) << "case1 rows not evenly spaced";
  ASSERT_NEAR(src.dt_s(), 1.0 / 204.8, 1e-9);
  ASSERT_GT(board.depth().span_m(), 0.0) << "md must grow over a pass";
  const int64_t n = src.rows_per_pass();

  firmware::LoopSettings settings;
  settings.fusion_start_ns = static_cast<int64_t>(std::llround((src.t0_s() - 0.5 * src.dt_s()) * 1e9));
  settings.depth = &board.depth();
  firmware::ImuPorts ports[kUnits] = {board.ports(0), board.ports(1)};
  auto loop = std::make_unique<firmware::ProbeLoop>(board.clock(), ports[0], ports[1], settings);
  hal::sim::SimNvStorage<4096> storage;
  ASSERT_LE(blob.size(), storage.size());
  storage.write(0, blob.data(), blob.size());
  ASSERT_EQ(loop->load_calibration(&storage), fusion::calib::BlobStatus::kOk);

  Problems problems;
  uint64_t k = 0;  // reported tick index
  CountingPort port(problems, k);
  auto link = std::make_unique<firmware::SurfaceLink>(&port);
  firmware::AppliedLinkSettings applied{};

  // Survey stations: once a pass, 50 s in (the rig rests from 48 s to the
  // end of the pass), a measured-depth event for the loop's survey taker and
  // set-md + take-survey on the link. Only where the run still has time for
  // the station (the taker waits at most max_wait_ticks for a still window).
  const int64_t survey_at = std::min<int64_t>(std::llround(50.0 / src.dt_s()), n - 1);
  const uint64_t survey_room = settings.survey.max_wait_ticks + 16u;
  uint64_t surveys_requested = 0, surveys_made = 0, survey_flagged = 0, path_rejected = 0;
  uint64_t survey_pending_since = 0;
  bool survey_pending = false;

  const double period_ns = src.dt_s() * 1e9;
  int64_t last_t_ns = 0;
  uint32_t last_ok[kUnits] = {0, 0};
  bool slkf_started = false;
  uint64_t slkf_lapses = 0, dadkf_invalid = 0;
  float min_var_angle = INFINITY, min_var_bias = INFINITY;
  double max_asym = 0.0, min_eig = INFINITY, max_eig = 0.0, min_ldlt_pivot = INFINITY;
  // Smallest eigenvalue and LDLT pivot over the largest eigenvalue of the
  // same P (the float-precision test above: > -kPdTolerance).
  double min_rel_eig = INFINITY, min_rel_pivot = INFINITY;
  constexpr double kPdTolerance = static_cast<double>(fusion::dad::kStates) * static_cast<double>(FLT_EPSILON);
  uint64_t p_checks = 0, min_eig_tick = 0, max_eig_tick = 0;
  uint64_t max_eig_state = 0;  // the diagonal entry that is largest then
  uint32_t max_resets = 0;
  // Warm-up: three passes (every path taken at least once: the seam, the
  // first stations of the well path), or a quarter of a short run.
  const uint64_t warm_ticks = std::min<uint64_t>(3 * static_cast<uint64_t>(n), opt.ticks / 4);
  // Read once before the run: the first read maps libc's scanf pages,
  // which would otherwise count as growth.
  Rss rss_warm = rss_now(), rss_end;
  // RSS once a pass after the warm-up: where it last rose, if it did.
  uint64_t rss_max = 0;
  int64_t rss_last_growth_tick = -1;

  auto check_p = [&](const firmware::ProbeLoop& l) {
    const fusion::DadKf::StateMat& P = l.dadkf().P();
    ++p_checks;
    if (!P.allFinite() || !l.dadkf().x().allFinite()) {
      problems.add(k, "DAD-KF P or x not finite");
      return;
    }
    const double asym = static_cast<double>((P - P.transpose()).cwiseAbs().maxCoeff());
    max_asym = std::fmax(max_asym, asym);
    using Mat = Eigen::Matrix<double, fusion::dad::kStates, fusion::dad::kStates>;
    const Mat Pd = P.cast<double>();
    const Eigen::SelfAdjointEigenSolver<Mat> es(Pd, Eigen::EigenvaluesOnly);
    const double lo = es.eigenvalues()(0), hi = es.eigenvalues()(fusion::dad::kStates - 1);
    if (lo < min_eig) {
      min_eig = lo;
      min_eig_tick = k;
    }
    if (hi > max_eig) {
      max_eig = hi;
      max_eig_tick = k;
      Pd.diagonal().maxCoeff(&max_eig_state);
    }
    const Eigen::LDLT<Mat> ldlt(Pd);
    const double pivot = ldlt.vectorD().minCoeff();
    min_ldlt_pivot = std::fmin(min_ldlt_pivot, pivot);
    min_rel_eig = std::fmin(min_rel_eig, lo / hi);
    min_rel_pivot = std::fmin(min_rel_pivot, pivot / hi);
    if (!(hi > 0.0) || !(lo > -kPdTolerance * hi) || !(pivot > -kPdTolerance * hi) || ldlt.info() != Eigen::Success) {
      char b[128];
      std::snprintf(b, sizeof b, "DAD-KF P not positive definite: min eigenvalue %.3e, min LDLT pivot %.3e", lo, pivot);
      problems.add(k, b);
    }
  };

  fw_host::RunOptions ro;
  ro.loop = settings;
  ro.first_t_s = src.t0_s();
  ro.stop_after_t_s = src.t0_s() + static_cast<double>(opt.ticks) * src.dt_s() + 2.0;
  ro.hooks.event = [&](const firmware::LoopEvent& e, const firmware::ProbeLoop&, int64_t t_ns, const char* text) {
    link->on_loop_event(e, t_ns, text);
  };
  ro.hooks.tick = [&](const firmware::Tick& tick, firmware::ProbeLoop& l) {
    const int64_t g = src.index_at(tick.t_ns);
    if (g >= 0 && g % n == survey_at && static_cast<uint64_t>(g) + survey_room < opt.ticks) {
      double md = 0.0;
      if (board.depth().md_of(g, md)) {
        // set-md (a measured-depth event: the link hands it to the loop,
        // which takes a station) and take-survey (the tick's estimate).
        port.send_survey_request(static_cast<float>(md));
        ++surveys_requested;
        if (survey_pending) problems.add(k, "previous survey request still pending");
        survey_pending = true;
        survey_pending_since = k;
      }
    }
    link->on_tick(tick, firmware::link_inputs(l));
    firmware::apply_link_settings(*link, l, applied);
  };

  auto on_tick = [&](const firmware::Tick& t) {
    if (const char* bad = non_finite_in(t)) problems.add(k, std::string("non-finite ") + bad);
    if (!t.valid[0] || !t.valid[1] || t.single_imu || t.drdy_timeout || !t.fused || t.primary < 0 ||
        t.result[0] != adis16448::ReadResult::kOk || t.result[1] != adis16448::ReadResult::kOk) {
      problems.add(k, "a unit not valid / degraded / watchdog");
    }
    if (t.calibration_flags != 0) problems.add(k, "calibration flags set");
    if (k > 0 && std::fabs(static_cast<double>(t.t_ns - last_t_ns) - period_ns) > 2.0) {
      problems.add(k, "tick interval " + std::to_string(t.t_ns - last_t_ns) + " ns");
    }
    last_t_ns = t.t_ns;
    for (int u = 0; u < kUnits; ++u) {
      const uint32_t ok = loop->unit(u).counters().samples_ok;
      if (k > 0 && ok != last_ok[u] + 1) problems.add(k, "samples_ok did not grow by one");
      last_ok[u] = ok;
    }
    // SL-KF: once started, valid with positive variances on every tick.
    const bool slkf_valid = t.slkf.azimuth.valid && t.slkf.inclination.valid;
    if (slkf_valid) slkf_started = true;
    if (slkf_started) {
      if (!slkf_valid) ++slkf_lapses;
      for (const fusion::SlkfAxisOutput* a : {&t.slkf.azimuth, &t.slkf.inclination}) {
        min_var_angle = std::fmin(min_var_angle, a->var_angle_deg2);
        min_var_bias = std::fmin(min_var_bias, a->var_bias_dps2);
        if (!(a->var_angle_deg2 > 0.0f) || !(a->var_bias_dps2 > 0.0f)) {
          problems.add(k, "SL-KF variance not positive: " + std::to_string(a->var_angle_deg2) + ", " +
                              std::to_string(a->var_bias_dps2));
        }
      }
    }
    // DAD-KF: output every tick, the full covariance every N ticks.
    if (!t.dadkf.valid && k > 0) ++dadkf_invalid;
    if (t.dadkf.resets > max_resets) {
      max_resets = t.dadkf.resets;
      problems.add(k, "DAD-KF reset (" + std::to_string(max_resets) + ")");
    }
    if (k % opt.p_check_every == 0 || k + 1 == opt.ticks) check_p(*loop);
    if (t.survey_made) {
      ++surveys_made;
      if (!survey_pending) problems.add(k, "survey made without a request");
      if (k - survey_pending_since > 2u * settings.survey.window_ticks) problems.add(k, "survey took long");
      survey_pending = false;
      if (t.survey.flags != 0) ++survey_flagged;
      if (t.survey.path_status != fusion::wellpath::Status::kOk) ++path_rejected;
    }
    if (k + 1 == warm_ticks) {
      rss_warm = rss_now();
      rss_max = rss_warm.total;
    }
    if (k + 1 > warm_ticks && (k + 1) % static_cast<uint64_t>(n) == 0) {
      const uint64_t rss = rss_now().total;
      if (rss > rss_max) {
        rss_max = rss;
        rss_last_growth_tick = static_cast<int64_t>(k);
      }
    }
    if (k + 1 == opt.ticks) rss_end = rss_now();
    ++k;
  };

  const double setup_s = std::chrono::duration<double>(clock::now() - setup0).count();
  const auto wall0 = clock::now();
  const fw_host::RunReport r = fw_host::run_loop(*loop, board.clock(), ro, on_tick);
  const double wall_s = std::chrono::duration<double>(clock::now() - wall0).count();
  const double sim_s = static_cast<double>(r.ticks) * src.dt_s();

  // ---- The run -------------------------------------------------------------
  EXPECT_EQ(r.end, hal::Status::kEndOfStream) << hal::to_string(r.end);
  EXPECT_EQ(r.ticks, opt.ticks);
  EXPECT_EQ(r.units_up_at_start, 2);
  EXPECT_EQ(r.ticks_single_imu, 0u);
  EXPECT_EQ(problems.count(), 0u) << problems.text();
  EXPECT_EQ(slkf_lapses, 0u);
  EXPECT_EQ(dadkf_invalid, 0u);
  EXPECT_EQ(max_asym, 0.0);
  EXPECT_GT(min_rel_eig, -kPdTolerance) << "smallest eigenvalue " << min_eig << " at tick " << min_eig_tick;
  EXPECT_GT(min_rel_pivot, -kPdTolerance);
  EXPECT_GT(min_var_angle, 0.0f);
  EXPECT_GT(min_var_bias, 0.0f);

  // ---- Drivers and chips ---------------------------------------------------
  for (int u = 0; u < kUnits; ++u) {
    SCOPED_TRACE(u == 0 ? "IMU A" : "IMU B");
    const adis16448::Counters& c = r.unit[u].counters;
    EXPECT_EQ(r.unit[u].state, adis16448::State::kRunning);
    // Boot ticks (before the first row) read samples too.
    EXPECT_EQ(c.samples_ok, r.timing.ticks);
    EXPECT_EQ(c.crc_errors, 0u);
    EXPECT_EQ(c.bus_errors, 0u);
    EXPECT_EQ(c.spi_failures, 0u);
    EXPECT_EQ(c.diag_errors, 0u);
    EXPECT_EQ(c.drdy_timeouts, 0u);
    EXPECT_EQ(c.stuck_events, 0u);
    EXPECT_EQ(c.config_mismatches, 0u);
    EXPECT_EQ(c.reinits, 0u);
    EXPECT_EQ(c.unit_failures, 0u);
    EXPECT_EQ(board.chip(u).violations().total(), 0u);
  }
  // ---- Loop timing on the simulated clock ------------------------------------
  EXPECT_EQ(r.timing.overruns, 0u);
  EXPECT_EQ(r.timing.missed_edges, 0u);
  EXPECT_GE(r.timing.ticks, opt.ticks);
  EXPECT_LT(r.timing.max_work_ns, firmware::kPeriodNs);

  // ---- Surveys ---------------------------------------------------------------
  EXPECT_GT(surveys_requested, 0u);
  EXPECT_EQ(surveys_made, surveys_requested);
  EXPECT_EQ(survey_flagged, 0u) << "stations taken outside a still window";
  EXPECT_EQ(path_rejected, 0u);
  EXPECT_EQ(loop->survey().path().accepted(), surveys_requested);

  // ---- Link: every frame queued reached the port, decoded and in sequence ---
  const firmware::LinkCounters& lc = link->counters();
  const comms::TxCounters& tx = link->tx_counters();
  const FrameCounts& fc = port.frames();
  EXPECT_EQ(tx.frames_dropped, 0u);
  EXPECT_EQ(tx.bytes_dropped, 0u);
  EXPECT_TRUE(link->tx_queue().empty());
  EXPECT_EQ(static_cast<uint64_t>(tx.frames_queued), fc.total());
  EXPECT_EQ(static_cast<uint64_t>(tx.bytes_sent), port.bytes_written());
  EXPECT_EQ(static_cast<uint64_t>(lc.telemetry_queued) + lc.status_queued + lc.surveys_queued + lc.events_queued +
                lc.replies_queued,
            static_cast<uint64_t>(tx.frames_queued));
  EXPECT_EQ(lc.telemetry_queued, fc.telemetry);
  EXPECT_EQ(lc.status_queued, fc.status);
  EXPECT_EQ(lc.surveys_queued, fc.survey);
  EXPECT_EQ(lc.events_queued, fc.event);
  EXPECT_EQ(lc.replies_queued, fc.ack + fc.nack);
  EXPECT_EQ(fc.telemetry, (opt.ticks + comms::kDefaultTelemetryDecimation - 1) / comms::kDefaultTelemetryDecimation);
  EXPECT_NEAR(static_cast<double>(fc.status), sim_s, 1.0);  // one a second
  EXPECT_EQ(fc.event, 3u);                                   // boot, IMU A up, IMU B up
  EXPECT_EQ(fc.survey, 2 * surveys_requested);  // take-survey's frame and the station's
  EXPECT_EQ(fc.stations, surveys_requested);
  EXPECT_EQ(fc.ack, 2 * surveys_requested);
  EXPECT_EQ(lc.commands_acked, port.commands_sent());
  EXPECT_EQ(lc.commands_nacked, 0u);
  EXPECT_EQ(lc.rx_read_errors, 0u);
  EXPECT_EQ(lc.tx_write_errors, 0u);
  EXPECT_EQ(link->rx_counters().frames_ok, port.commands_sent());
  EXPECT_EQ(link->rx_counters().bad_frames(), 0u);
  const comms::RxCounters& up = port.rx_counters();
  EXPECT_EQ(static_cast<uint64_t>(up.frames_ok), fc.total());
  EXPECT_EQ(up.bad_frames(), 0u);
  EXPECT_EQ(up.seq_gaps, 0u);
  EXPECT_EQ(up.frames_missed, 0u);
  EXPECT_EQ(up.seq_backwards, 0u);

  // ---- Memory ---------------------------------------------------------------
  ASSERT_GT(rss_warm.total, 0u);
  ASSERT_GT(rss_end.total, 0u);
  const int64_t rss_growth = static_cast<int64_t>(rss_end.total) - static_cast<int64_t>(rss_warm.total);
  const int64_t anon_growth = static_cast<int64_t>(rss_end.anon) - static_cast<int64_t>(rss_warm.anon);
  EXPECT_LT(rss_growth, static_cast<int64_t>(opt.rss_bound_bytes));
  EXPECT_LT(anon_growth, static_cast<int64_t>(opt.rss_bound_bytes));

  std::printf(
      "%s: ticks %" PRIu64 " (%.0f s simulated, %" PRId64 "-row pass looped %.1f times), wall %.2f s (setup %.2f s), "
      "x%.0f real time | DAD-KF P: %" PRIu64 " checks, max |P-P^T| %.3g, eigenvalues min %.3e (tick %" PRIu64 ") max %.3e (tick %" PRIu64
      ", largest diagonal P[%" PRIu64 "]), min LDLT pivot %.3e, smallest / largest eigenvalue %.2e, "
      "resets %u | SL-KF min var angle %.3e deg^2, bias %.3e (deg/s)^2 | surveys %" PRIu64 "/%" PRIu64
      ", md %.1f m | RSS %.1f MiB, growth after tick %" PRIu64 ": %+" PRId64 " KiB (anonymous %+" PRId64
      " KiB, last rise at tick %" PRId64 ", -1 none) | frames %" PRIu64
      " (telemetry %" PRIu64 ", status %" PRIu64
      ", survey %" PRIu64 ", event %" PRIu64 ", ack %" PRIu64 "), %" PRIu64 " bytes, dropped %u | overruns %u, "
      "max work %.3f ms (sim clock) | problems %" PRIu64 "\n",
      opt.label, r.ticks, sim_s, n, static_cast<double>(r.ticks) / static_cast<double>(n), wall_s, setup_s,
      sim_s / wall_s, p_checks, max_asym, min_eig, min_eig_tick, max_eig, max_eig_tick,
      max_eig_state, min_ldlt_pivot, min_rel_eig, max_resets,
      static_cast<double>(min_var_angle), static_cast<double>(min_var_bias), surveys_made, surveys_requested,
      loop->survey().path().last_station().md_m, static_cast<double>(rss_end.total) / 1048576.0, warm_ticks, rss_growth / 1024,
      anon_growth / 1024, rss_last_growth_tick, fc.total(), fc.telemetry, fc.status, fc.survey, fc.event, fc.ack, port.bytes_written(),
      tx.frames_dropped,
      r.timing.overruns, static_cast<double>(r.timing.max_work_ns) * 1e-6, problems.count());
}

}  // namespace soak
