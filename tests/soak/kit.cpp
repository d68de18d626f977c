// The soaks' shared parts (kit.hpp).
#include "kit.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "probe_eval/eval.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace soak {

using firmware::kUnits;

void Problems::add(uint64_t tick, const std::string& what) {
  ++count_;
  if (first_.size() < 12) first_.push_back("tick " + std::to_string(tick) + ": " + what);
}

std::string Problems::text() const {
  std::string s;
  for (const auto& f : first_) s += "\n  " + f;
  return s;
}

void Finite::operator()(float v, const char* what) {
  if (bad_ == nullptr && !std::isfinite(v)) bad_ = what;
}
void Finite::operator()(double v, const char* what) {
  if (bad_ == nullptr && !std::isfinite(v)) bad_ = what;
}
void Finite::operator()(const float* v, size_t n, const char* what) {
  for (size_t i = 0; i < n; ++i) (*this)(v[i], what);
}

namespace {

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

}  // namespace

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

const Pass& case1_pass() {
  static const Pass p = [] {
    Pass r;
    probe::sim::Scenario sc = probe::sim::load_scenario_file(probe::sim::find_scenario("case1"));
    sc.shock_model.bias_shift_recovery_s = kPassBiasShiftRecoveryS;
    probe::sim::Simulator sim(sc, 9011);
    r.rows.resize(sim.tick_count());
    r.truth.resize(sim.tick_count());
    for (size_t i = 0; i < r.rows.size(); ++i) sim.step(r.rows[i], r.truth[i]);
    return r;
  }();
  return p;
}

std::string hex(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "%x", v);
  return b;
}

hal::Status CountingPort::write(const uint8_t* data, size_t len, size_t& written) {
  written = len;
  bytes_written_ += len;
  rx_.feed(data, len, [this](const comms::FrameView& f) { on_frame(f); });
  return hal::Status::kOk;
}

hal::Status CountingPort::read(uint8_t* data, size_t cap, size_t& got, uint32_t) {
  got = 0;
  while (got < cap && down_head_ < down_size_) data[got++] = down_[down_head_++];
  return hal::Status::kOk;
}

void CountingPort::send_survey_request(float md_m) {
  if (down_head_ == down_size_) down_head_ = down_size_ = 0;
  comms::Command c;
  c.id = comms::MessageId::kSetMeasuredDepth;
  c.set_md.md_m = md_m;
  push_command(c);
  c = comms::Command{};
  c.id = comms::MessageId::kTakeSurvey;
  push_command(c);
}

void CountingPort::push_command(const comms::Command& c) {
  const comms::EncodeResult r = comms::encode_command(surface_, c, down_ + down_size_, sizeof down_ - down_size_);
  if (!r.ok()) {
    bad("surface could not encode a command");
    return;
  }
  down_size_ += r.size;
  ++commands_sent_;
}

void CountingPort::on_frame(const comms::FrameView& f) {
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
      if (!in_step) return bad("telemetry tick " + std::to_string(m.tick) + " after " + std::to_string(previous));
      if (fin.bad() != nullptr) return bad(fin.bad());
      return report(rules_.telemetry(m, frames_.telemetry));
    }
    case comms::MessageId::kStatus: {
      ++frames_.status;
      comms::Status m;
      if (!comms::parse_message(f, m)) return bad("status frame does not parse");
      Finite fin;
      fin(m.temp_c, comms::kImuCount, "status temp");
      if (fin.bad() != nullptr) return bad(fin.bad());
      return report(rules_.status(m));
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
      return report(rules_.event(m));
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

SoakBoard::SoakBoard(const std::vector<probe::SampleRow>& pass, uint64_t total_rows) : bus_(clock_) {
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

firmware::LoopSettings SoakBoard::loop_settings() const {
  const LoopingSampleSource& src = source();
  firmware::LoopSettings settings;
  settings.fusion_start_ns = static_cast<int64_t>(std::llround((src.t0_s() - 0.5 * src.dt_s()) * 1e9));
  return settings;
}

fw_host::RunOptions SoakBoard::run_options(const firmware::LoopSettings& settings) const {
  const LoopingSampleSource& src = source();
  fw_host::RunOptions ro;
  ro.loop = settings;
  ro.first_t_s = src.t0_s();
  ro.stop_after_t_s = src.t0_s() + static_cast<double>(src.total_rows()) * src.dt_s() + 2.0;
  return ro;
}

bool SoakBoard::load_calibration(firmware::ProbeLoop& loop, std::string& err) {
  std::vector<uint8_t> blob;
  if (!fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) return false;
  if (blob.size() > storage_.size() || storage_.write(0, blob.data(), blob.size()) != hal::Status::kOk) {
    err = "calibration blob does not fit the simulated storage";
    return false;
  }
  if (loop.load_calibration(&storage_) != fusion::calib::BlobStatus::kOk) {
    err = "the loop did not load the simulated probe's calibration";
    return false;
  }
  return true;
}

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

// Read once at construction: the first read maps libc's scanf pages, which
// would otherwise count as growth.
RssWatch::RssWatch(uint64_t warm_ticks, uint64_t pass_ticks)
    : warm_ticks_(warm_ticks), pass_ticks_(pass_ticks > 0 ? pass_ticks : 1), warm_(rss_now()) {}

void RssWatch::on_tick(uint64_t k, uint64_t ticks) {
  if (k + 1 == warm_ticks_) {
    warm_ = rss_now();
    max_ = warm_.total;
  }
  if (k + 1 > warm_ticks_ && (k + 1) % pass_ticks_ == 0) {
    const uint64_t rss = rss_now().total;
    if (rss > max_) {
      max_ = rss;
      last_growth_tick_ = static_cast<int64_t>(k);
    }
  }
  if (k + 1 == ticks) end_ = rss_now();
}

void expect_rss_flat(const RssWatch& rss, uint64_t bound_bytes) {
  ASSERT_GT(rss.warm().total, 0u);
  ASSERT_GT(rss.end().total, 0u);
  EXPECT_LT(rss.growth(), static_cast<int64_t>(bound_bytes));
  EXPECT_LT(rss.anon_growth(), static_cast<int64_t>(bound_bytes));
}

void AngleErrors::add(double e_deg, double sigma_deg) {
  worst_deg = std::max(worst_deg, e_deg);
  over_bound += e_deg > kValidErrorBoundDeg;
  if (sigma_deg > 0.0) worst_sigmas = std::max(worst_sigmas, e_deg / sigma_deg);
  over_5_sigma += !(e_deg <= 5.0 * sigma_deg);
}

std::string AngleErrors::text() const {
  char b[160];
  std::snprintf(b, sizeof b, "worst %.2f deg, over %.0f deg %" PRIu64 ", over 5 sigma %" PRIu64 " (worst %.0f sigma)",
                worst_deg, kValidErrorBoundDeg, over_bound, over_5_sigma, worst_sigmas);
  return b;
}

double AngleScore::valid_angle(int64_t t_ns, double azimuth_deg, double inclination_deg, double sigma_azimuth_deg,
                               double sigma_inclination_deg) {
  const int64_t g = src_.index_at(t_ns);
  if (g < 0) return 0.0;
  const probe::TruthRow& truth = pass_.truth[static_cast<size_t>(g % src_.rows_per_pass())];
  if (!probe_eval::scored_tick(truth, pass_.rows.front().t_s)) return 0.0;
  ++scored_;
  const double az = std::fabs(probe_eval::circ_diff_deg(azimuth_deg, truth.azimuth_deg));
  const double inc = std::fabs(inclination_deg - truth.inclination_deg);
  azimuth_.add(az, sigma_azimuth_deg);
  inclination_.add(inc, sigma_inclination_deg);
  const double e = std::max(az, inc);
  if (e > kValidErrorBoundDeg) ++over_;
  return e;
}

}  // namespace soak
