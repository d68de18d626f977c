// firmware::SurfaceLink against a fake serial port: what goes up (telemetry
// decimation, status period, events, surveys), what the TX queue does on a
// stalled line, every command acked or nacked (and a nack changes nothing),
// and garbage on the receive side counted and resynced.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <random>
#include <vector>

#include "comms/bandwidth.hpp"
#include "comms/commands.hpp"
#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "firmware/surface_link.hpp"

namespace {

using Bytes = std::vector<uint8_t>;
using comms::MessageId;
using comms::NackReason;

/// A serial port the test drives: what the "surface" sends is queued in
/// `rx`; writes are accepted up to `accept_per_write` bytes per call
/// (0 = a stalled line) and land in `tx`.
class FakePort final : public hal::SerialPort {
 public:
  std::deque<uint8_t> rx;
  Bytes tx;
  size_t accept_per_write = SIZE_MAX;
  hal::Status write_status = hal::Status::kOk;
  hal::Status read_status = hal::Status::kOk;
  size_t reads = 0, writes = 0;
  uint32_t max_read_timeout_us = 0;

  hal::Status write(const uint8_t* data, size_t len, size_t& written) override {
    ++writes;
    written = 0;
    if (write_status != hal::Status::kOk) return write_status;
    written = len < accept_per_write ? len : accept_per_write;
    tx.insert(tx.end(), data, data + written);
    return hal::Status::kOk;
  }
  hal::Status read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) override {
    ++reads;
    if (timeout_us > max_read_timeout_us) max_read_timeout_us = timeout_us;
    got = 0;
    if (read_status != hal::Status::kOk) return read_status;
    while (got < cap && !rx.empty()) {
      data[got++] = rx.front();
      rx.pop_front();
    }
    return hal::Status::kOk;
  }
  hal::Status set_direction(hal::SerialDirection) override { return hal::Status::kOk; }
  void send(const Bytes& b) { rx.insert(rx.end(), b.begin(), b.end()); }
};

/// The surface's view of what the probe sent.
struct Frame {
  uint8_t id;
  uint16_t seq;
  Bytes payload;
  comms::FrameView view() const { return {comms::kFrameVersion, id, seq, payload.data(), payload.size()}; }
};

class Surface {
 public:
  /// Decode everything the port has received since the last call.
  std::vector<Frame> take(FakePort& port) {
    std::vector<Frame> out;
    rx_.feed(port.tx.data() + consumed_, port.tx.size() - consumed_, [&](const comms::FrameView& f) {
      out.push_back({f.message_id, f.seq, Bytes(f.payload, f.payload + f.length)});
    });
    consumed_ = port.tx.size();
    return out;
  }
  const comms::RxCounters& counters() const { return rx_.counters(); }

  /// Encode a command frame from the surface's sender.
  Bytes command(const comms::Command& c) {
    uint8_t out[comms::kMaxWireFrame];
    const comms::EncodeResult r = comms::encode_command(tx_, c, out, sizeof out);
    EXPECT_TRUE(r.ok());
    return Bytes(out, out + r.size);
  }
  /// A raw command frame with any id and payload (malformed ones too).
  Bytes raw(uint8_t id, const Bytes& payload) {
    uint8_t out[comms::kMaxWireFrame];
    const uint16_t seq = tx_.next_seq();
    const comms::EncodeResult r = tx_.encode(id, payload.data(), payload.size(), out, sizeof out);
    EXPECT_TRUE(r.ok()) << "seq " << seq;
    return Bytes(out, out + r.size);
  }
  uint16_t next_seq() const { return tx_.next_seq(); }

 private:
  comms::FrameReceiver rx_;
  comms::FrameSender tx_{1000};
  size_t consumed_ = 0;
};

template <class M>
std::vector<M> only(const std::vector<Frame>& frames) {
  std::vector<M> out;
  for (const Frame& f : frames) {
    M m;
    if (comms::parse_message(f.view(), m)) out.push_back(m);
  }
  return out;
}

firmware::Tick make_tick(int i) {
  firmware::Tick t;
  t.t_ns = static_cast<int64_t>(i) * firmware::kPeriodNs;
  t.valid[0] = t.valid[1] = true;
  t.primary = 0;
  t.fused = true;
  for (int u = 0; u < firmware::kUnits; ++u) {
    t.sample[u].gyro_dps[0] = 0.5f;
    t.sample[u].gyro_dps[1] = -1.25f;
    t.sample[u].gyro_dps[2] = 2.0f + static_cast<float>(i) * 0.001f;
    t.sample[u].temp_c = 31.5f + static_cast<float>(u);
    fusion::UnitOutput& uo = t.orientation.unit[static_cast<size_t>(u)];
    uo.present = true;
    uo.gravity_toolface_deg = 45.0f;
    uo.gravity_toolface_valid = true;
    uo.magnetic_toolface_deg = 300.0f;
    uo.magnetic_toolface_valid = true;
    uo.gravity_g = 1.001f;
    uo.field_mgauss = 561.0f;
    uo.dip_deg = 73.0f;  // 0.31° off the default reference: inside 0.45
  }
  // The reported attitude is the SL-KF's; IMU A's baseline KF a different
  // value, so a wrong source shows.
  t.slkf.azimuth.valid = true;
  t.slkf.inclination.valid = true;
  t.slkf.azimuth.angle_deg = 10.0f + 0.01f * static_cast<float>(i);
  t.slkf.inclination.angle_deg = 85.0f - 0.001f * static_cast<float>(i);
  t.orientation.kf_a.valid = true;
  t.orientation.kf_a.azimuth_deg = 30.0f;
  t.orientation.kf_a.inclination_deg = 60.0f;
  // A different value in KF B, so a wrong source shows.
  t.orientation.kf_b.valid = true;
  t.orientation.kf_b.azimuth_deg = 200.0f;
  t.orientation.kf_b.inclination_deg = 5.0f;
  return t;
}

firmware::LinkInputs inputs(int ticks) {
  firmware::LinkInputs in;
  in.timing.ticks = static_cast<uint32_t>(ticks);
  for (auto& u : in.imu) u.state = comms::ImuState::kRunning;
  return in;
}

struct Rig {
  FakePort port;
  Surface surface;
  firmware::SurfaceLink link{&port};
  int next_tick = 0;
  std::vector<Frame> frames;  ///< everything decoded so far

  /// Run n ticks; returns the frames decoded during them.
  std::vector<Frame> run(int n, firmware::LinkInputs* in = nullptr) {
    std::vector<Frame> got;
    for (int k = 0; k < n; ++k, ++next_tick) {
      const firmware::LinkInputs li = in != nullptr ? *in : inputs(next_tick);
      link.on_tick(make_tick(next_tick), li);
      for (Frame& f : surface.take(port)) got.push_back(f);
    }
    frames.insert(frames.end(), got.begin(), got.end());
    return got;
  }
  /// Send a command and run one tick; the reply (ack or nack) to it.
  std::vector<Frame> command(const Bytes& frame) {
    port.send(frame);
    return run(1);
  }
};

std::vector<comms::Ack> acks(const std::vector<Frame>& f) { return only<comms::Ack>(f); }
std::vector<comms::Nack> nacks(const std::vector<Frame>& f) { return only<comms::Nack>(f); }

comms::Command cmd(MessageId id) {
  comms::Command c;
  c.id = id;
  return c;
}

Bytes f32_bytes(float v) {
  uint32_t u = 0;
  std::memcpy(&u, &v, 4);
  return {static_cast<uint8_t>(u), static_cast<uint8_t>(u >> 8), static_cast<uint8_t>(u >> 16),
          static_cast<uint8_t>(u >> 24)};
}

// ---- Up-link schedule -------------------------------------------------------

TEST(SurfaceLink, DefaultDecimationSendsEveryEighthTickFromTheSlkf) {
  Rig r;
  const auto frames = r.run(80);
  const auto tel = only<comms::Telemetry>(frames);
  ASSERT_EQ(tel.size(), 10u);  // ticks 0, 8, ..., 72
  for (size_t k = 0; k < tel.size(); ++k) {
    const int i = static_cast<int>(8 * k);
    const firmware::Tick t = make_tick(i);
    EXPECT_EQ(tel[k].tick, static_cast<uint32_t>(i));
    EXPECT_EQ(tel[k].t_us, static_cast<uint64_t>(t.t_ns / 1000));
    EXPECT_EQ(tel[k].azimuth_deg, t.slkf.azimuth.angle_deg);
    EXPECT_EQ(tel[k].inclination_deg, t.slkf.inclination.angle_deg);
    EXPECT_EQ(tel[k].gravity_toolface_deg, 45.0f);
    EXPECT_EQ(tel[k].rate_dps[2], t.sample[0].gyro_dps[2]);
    const uint32_t want = comms::health::kImuAValid | comms::health::kImuBValid |
                          comms::health::kAzimuthValid | comms::health::kInclinationValid;
    EXPECT_EQ(tel[k].flags, want);
  }
  // Boot event first, then status and telemetry; one sequence without gaps.
  ASSERT_GE(frames.size(), 3u);
  EXPECT_EQ(frames[0].id, static_cast<uint8_t>(MessageId::kEvent));
  EXPECT_EQ(only<comms::Event>(frames).at(0).kind, comms::EventKind::kBoot);
  for (size_t k = 0; k < frames.size(); ++k) EXPECT_EQ(frames[k].seq, k);
  EXPECT_EQ(r.surface.counters().seq_gaps, 0u);
  EXPECT_EQ(r.surface.counters().bad_frames(), 0u);
  EXPECT_EQ(r.link.counters().telemetry_queued, 10u);
  // The read never waits: the loop must not block on the line.
  EXPECT_EQ(r.port.max_read_timeout_us, 0u);
}

TEST(SurfaceLink, DefaultStreamFitsTheLineBudget) {
  // What the link really sends in 10 s at the defaults, against comms'
  // budget for 115200 baud 8N1 (which also reserves room for surveys,
  // events and replies).
  Rig r;
  EXPECT_EQ(r.link.settings().telemetry_decimation, comms::kDefaultTelemetryDecimation);
  r.run(2048);  // 10 s
  const double bytes_per_s = static_cast<double>(r.port.tx.size()) / 10.0;
  const double load = bytes_per_s * comms::kBitsPerByte8N1 / comms::kDefaultBaud;
  const comms::TrafficPlan plan;
  EXPECT_LE(bytes_per_s, static_cast<double>(comms::line_bytes_per_s(plan)));
  EXPECT_LT(load, static_cast<double>(comms::kMaxLineLoad));
  EXPECT_GT(load, 0.17);  // 25.6 telemetry frames of at most 97 B a second: ~21 %
  std::printf("default stream: %.0f B/s, %.1f %% of 115200 baud\n", bytes_per_s, 100.0 * load);
  EXPECT_EQ(r.link.tx_counters().frames_dropped, 0u);
}

TEST(SurfaceLink, StatusOncePerSecondWithLoopAndLinkCounters) {
  Rig r;
  firmware::LinkInputs in = inputs(0);
  in.timing.overruns = 3;
  in.timing.max_work_ns = 1'234'567;
  in.imu[1].crc_errors = 7;
  in.imu[1].state = comms::ImuState::kFailed;
  const auto frames = r.run(420, &in);  // 2.05 s: status at 0, 1 s, 2 s
  const auto st = only<comms::Status>(frames);
  ASSERT_EQ(st.size(), 3u);
  EXPECT_EQ(st[0].t_us, 0u);
  EXPECT_NEAR(static_cast<double>(st[1].t_us), 1e6, 5000.0);
  EXPECT_EQ(st[1].overruns, 3u);
  EXPECT_EQ(st[1].max_work_us, 1234u);
  EXPECT_EQ(st[1].imu[1].crc_errors, 7u);
  EXPECT_EQ(st[1].imu[1].state, comms::ImuState::kFailed);
  EXPECT_EQ(st[1].temp_c[0], 31.5f);
  EXPECT_EQ(st[1].temp_c[1], 32.5f);
  EXPECT_STREQ(st[1].build_version, "0.1.0");
}

TEST(SurfaceLink, SetDecimationChangesTheRateAndIsAcked) {
  Rig r;
  r.run(8);
  comms::Command c = cmd(MessageId::kSetDecimation);
  c.set_decimation.decimation = 4;
  const uint16_t seq = r.surface.next_seq();
  const uint32_t gen = r.link.generation();
  const auto reply = r.command(r.surface.command(c));
  const auto a = acks(reply);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].command_seq, seq);
  EXPECT_EQ(a[0].command_id, static_cast<uint8_t>(MessageId::kSetDecimation));
  EXPECT_EQ(a[0].key, static_cast<uint8_t>(comms::ConfigKey::kTelemetryDecimation));
  EXPECT_EQ(a[0].value, 4.0f);
  EXPECT_EQ(r.link.settings().telemetry_decimation, 4);
  EXPECT_EQ(r.link.generation(), gen + 1);
  const auto ev = only<comms::Event>(reply);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, comms::EventKind::kConfigChanged);
  EXPECT_EQ(ev[0].code, static_cast<uint16_t>(comms::ConfigKey::kTelemetryDecimation));
  const auto tel = only<comms::Telemetry>(r.run(40));
  ASSERT_EQ(tel.size(), 10u);
  for (size_t k = 1; k < tel.size(); ++k) EXPECT_EQ(tel[k].tick - tel[k - 1].tick, 4u);
}

TEST(SurfaceLink, StopStreamingStopsTelemetryButNotStatus) {
  Rig r;
  r.run(1);
  ASSERT_EQ(acks(r.command(r.surface.command(cmd(MessageId::kStopStreaming)))).size(), 1u);
  EXPECT_FALSE(r.link.settings().streaming);
  const auto quiet = r.run(410);
  EXPECT_TRUE(only<comms::Telemetry>(quiet).empty());
  EXPECT_EQ(only<comms::Status>(quiet).size(), 2u);
  ASSERT_EQ(acks(r.command(r.surface.command(cmd(MessageId::kStartStreaming)))).size(), 1u);
  EXPECT_EQ(only<comms::Telemetry>(r.run(16)).size(), 2u);
}

// ---- TX queue on a slow or stalled line -------------------------------------

TEST(SurfaceLink, StalledLineDropsAndCountsAndTheLossShowsAsTheSameGap) {
  Rig r;
  r.run(16);
  r.port.accept_per_write = 0;  // the line takes nothing
  const size_t writes_before = r.port.writes;
  r.run(400);
  EXPECT_GT(r.port.writes, writes_before);  // it kept trying without blocking
  const comms::TxCounters& tx = r.link.tx_counters();
  ASSERT_GT(tx.frames_dropped, 0u);
  EXPECT_LE(r.link.tx_queue().size(), r.link.tx_queue().capacity());
  // The line comes back, slowly (7 B a tick: still too slow, so it keeps
  // dropping), then at full speed: whole frames leave in order.
  r.port.accept_per_write = 7;
  r.run(400);
  r.port.accept_per_write = SIZE_MAX;
  r.run(250);
  const comms::RxCounters& rx = r.surface.counters();
  EXPECT_EQ(rx.bad_frames(), 0u);   // never a torn frame
  EXPECT_EQ(rx.frames_missed, tx.frames_dropped);  // every drop is one skipped sequence number
  EXPECT_GE(rx.seq_gaps, 1u);
  // The overflow is reported once the line takes frames again.
  bool overflow_event = false;
  for (const auto& e : only<comms::Event>(r.frames))
    overflow_event = overflow_event || e.kind == comms::EventKind::kTxOverflow;
  EXPECT_TRUE(overflow_event);
  const auto st = only<comms::Status>(r.frames);
  ASSERT_FALSE(st.empty());
  EXPECT_GT(st.back().tx_frames_dropped, 0u);
}

TEST(SurfaceLink, WriteErrorsAreCountedNotFatal) {
  Rig r;
  r.port.write_status = hal::Status::kIoError;
  r.run(100);
  EXPECT_GT(r.link.counters().tx_write_errors, 0u);
  EXPECT_GT(r.link.tx_counters().frames_dropped, 0u);
  r.port.write_status = hal::Status::kOk;
  // What was queued before the errors goes out first, whole; then the stream.
  EXPECT_GE(only<comms::Telemetry>(r.run(16)).size(), 2u);
  EXPECT_EQ(r.surface.counters().bad_frames(), 0u);
  EXPECT_EQ(r.surface.counters().seq_backwards, 0u);
}

TEST(SurfaceLink, NoPortDiscardsWithoutBackingUp) {
  firmware::SurfaceLink link(nullptr);
  for (int i = 0; i < 500; ++i) link.on_tick(make_tick(i), inputs(i));
  EXPECT_EQ(link.tx_counters().frames_dropped, 0u);
  EXPECT_TRUE(link.tx_queue().empty());
  EXPECT_EQ(link.counters().telemetry_queued, 63u);  // ticks 0, 8, ..., 496
}

// ---- Commands ---------------------------------------------------------------

struct Expect {
  comms::Command command;
  uint8_t key;
  float value;
};

TEST(SurfaceLink, EveryCommandIsAckedAndApplied) {
  Rig r;
  r.run(1);
  auto with = [](MessageId id, auto set) {
    comms::Command c = cmd(id);
    set(c);
    return c;
  };
  using K = comms::ConfigKey;
  const Expect cases[] = {
      {with(MessageId::kSetMeasuredDepth, [](auto& c) { c.set_md.md_m = 1234.5f; }), 0, 1234.5f},
      {with(MessageId::kSetD, [](auto& c) { c.set_d.d_m = 0.75f; }), static_cast<uint8_t>(K::kDM), 0.75f},
      {with(MessageId::kSetGeomagneticReference,
            [](auto& c) { c.set_reference = {561.25f, 70.1f, 14.2f}; }),
       static_cast<uint8_t>(K::kBTotalMgauss), 561.25f},
      {with(MessageId::kSetDecimation, [](auto& c) { c.set_decimation.decimation = 16; }),
       static_cast<uint8_t>(K::kTelemetryDecimation), 16.0f},
      {cmd(MessageId::kStopStreaming), static_cast<uint8_t>(K::kStreaming), 0.0f},
      {cmd(MessageId::kStartStreaming), static_cast<uint8_t>(K::kStreaming), 1.0f},
      {cmd(MessageId::kTakeSurvey), 0, 1.0f},  // station 1
      {with(MessageId::kStartCalibration,
            [](auto& c) { c.start_calibration = {comms::CalibrationKind::kGyroBias, 30}; }),
       0, 30.0f},
      {cmd(MessageId::kStopCalibration), 0, 0.0f},
      {with(MessageId::kReadConfig, [](auto& c) { c.read_config.key = 1; }), 1, 0.75f},
      {with(MessageId::kWriteConfig, [](auto& c) { c.write_config = {6, 2.5f}; }), 6, 2.5f},
      {with(MessageId::kWriteConfig, [](auto& c) { c.write_config = {8, 17.0f}; }), 8, 17.0f},
      {cmd(MessageId::kResetCounters), 0, 0.0f},
      {cmd(MessageId::kPing), static_cast<uint8_t>(K::kProtocolVersion), 1.0f},
      {with(MessageId::kSetMounting, [](auto& c) { c.set_mounting.mounting = comms::Mounting::kRig; }),
       static_cast<uint8_t>(K::kMounting), 0.0f},
  };
  for (const Expect& e : cases) {
    SCOPED_TRACE(comms::to_string(e.command.id));
    const uint16_t seq = r.surface.next_seq();
    const auto reply = r.command(r.surface.command(e.command));
    ASSERT_TRUE(nacks(reply).empty());
    const auto a = acks(reply);
    ASSERT_EQ(a.size(), 1u);
    EXPECT_EQ(a[0].command_seq, seq);
    EXPECT_EQ(a[0].command_id, static_cast<uint8_t>(e.command.id));
    EXPECT_EQ(a[0].key, e.key);
    EXPECT_EQ(a[0].value, e.value);
  }
  const firmware::LinkSettingsInEffect s = r.link.settings();
  EXPECT_TRUE(s.md_valid);
  EXPECT_EQ(s.md_m, 1234.5f);
  EXPECT_EQ(s.d_m, 0.75f);
  EXPECT_EQ(s.btotal_mgauss, 561.25f);
  EXPECT_EQ(s.dip_deg, 70.1f);
  EXPECT_EQ(s.declination_deg, 14.2f);
  EXPECT_EQ(s.telemetry_decimation, 16);
  EXPECT_TRUE(s.streaming);
  EXPECT_FALSE(r.link.calibrating());
  EXPECT_EQ(r.link.config().get(comms::ConfigKey::kStatusPeriodS), 2.5f);
  EXPECT_EQ(r.link.config().get(comms::ConfigKey::kModbusAddress), 17.0f);
  EXPECT_EQ(r.link.counters().commands_acked, std::size(cases));
  EXPECT_EQ(r.link.counters().commands_nacked, 0u);
  EXPECT_EQ(r.link.surveys_taken(), 1u);
}

TEST(SurfaceLink, SurveyUsesTheTickAfterTheCommandAndTheMeasuredDepth) {
  Rig r;
  r.run(3);
  comms::Command md = cmd(MessageId::kSetMeasuredDepth);
  md.set_md.md_m = 1500.25f;
  r.command(r.surface.command(md));
  r.port.send(r.surface.command(cmd(MessageId::kTakeSurvey)));
  const int survey_tick = r.next_tick;
  const auto frames = r.run(1);
  const auto s = only<comms::Survey>(frames);
  ASSERT_EQ(s.size(), 1u);
  const firmware::Tick t = make_tick(survey_tick);
  EXPECT_EQ(s[0].station, 1u);
  EXPECT_EQ(s[0].md_m, 1500.25f);
  EXPECT_EQ(s[0].azimuth_deg, t.slkf.azimuth.angle_deg);
  EXPECT_EQ(s[0].inclination_deg, t.slkf.inclination.angle_deg);
  EXPECT_EQ(s[0].gtotal_g, 1.001f);
  EXPECT_EQ(s[0].btotal_mgauss, 561.0f);
  EXPECT_EQ(s[0].dip_deg, 73.0f);
  EXPECT_EQ(s[0].gtotal_qc, comms::QcVerdict::kPass);   // |1.001 − 1| ≤ 0.003
  EXPECT_EQ(s[0].btotal_qc, comms::QcVerdict::kPass);   // |561 − 561.25| ≤ 3
  EXPECT_EQ(s[0].dip_qc, comms::QcVerdict::kPass);      // |73 − 73.31| ≤ 0.45
  EXPECT_EQ(s[0].flags, comms::survey_flags::kRequested);  // no position, magnetic azimuth
  EXPECT_EQ(s[0].north_m, 0.0f);
  // A tighter dip tolerance now fails the same field.
  comms::Command w = cmd(MessageId::kWriteConfig);
  w.write_config = {static_cast<uint8_t>(comms::ConfigKey::kDipTolDeg), 0.1f};
  r.command(r.surface.command(w));
  r.port.send(r.surface.command(cmd(MessageId::kTakeSurvey)));
  const auto s2 = only<comms::Survey>(r.run(1));
  ASSERT_EQ(s2.size(), 1u);
  EXPECT_EQ(s2[0].station, 2u);
  EXPECT_EQ(s2[0].dip_qc, comms::QcVerdict::kFail);
}

TEST(SurfaceLink, CalibrationCaptureSetsTheFlagAndEndsOnTime) {
  Rig r;
  r.run(1);
  comms::Command c = cmd(MessageId::kStartCalibration);
  c.start_calibration = {comms::CalibrationKind::kMagnetometer, 1};
  const auto reply = r.command(r.surface.command(c));
  ASSERT_EQ(acks(reply).size(), 1u);
  EXPECT_TRUE(r.link.calibrating());
  auto ev = only<comms::Event>(reply);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, comms::EventKind::kCalibrationStarted);
  EXPECT_EQ(ev[0].code, 1u);
  const auto during = only<comms::Telemetry>(r.run(16));
  ASSERT_FALSE(during.empty());
  for (const auto& t : during) EXPECT_NE(t.flags & comms::health::kCalibrating, 0u);
  const auto rest = r.run(205);  // past 1 s
  EXPECT_FALSE(r.link.calibrating());
  bool done = false;
  for (const auto& e : only<comms::Event>(rest)) done = done || e.kind == comms::EventKind::kCalibrationDone;
  EXPECT_TRUE(done);
  EXPECT_EQ(only<comms::Telemetry>(rest).back().flags & comms::health::kCalibrating, 0u);
}

TEST(SurfaceLink, ResetCountersRebasesTheStatusCounts) {
  Rig r;
  r.run(1);
  r.port.send({0x11, 0x22, 0x00, 0x33, 0x44, 0x55, 0x00});  // two bad frames
  firmware::LinkInputs in = inputs(777);
  in.timing.overruns = 5;
  in.imu[0].crc_errors = 9;
  in.imu[0].samples_ok = 1000;
  auto st = only<comms::Status>(r.run(205, &in));
  ASSERT_EQ(st.size(), 1u);
  EXPECT_EQ(st[0].rx_bad_frames, 2u);
  EXPECT_EQ(st[0].overruns, 5u);
  EXPECT_EQ(st[0].imu[0].crc_errors, 9u);
  r.port.send(r.surface.command(cmd(MessageId::kResetCounters)));
  in.imu[0].samples_ok = 1200;
  const auto after = r.run(205, &in);
  const auto ev = only<comms::Event>(after);
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev[0].kind, comms::EventKind::kCountersReset);
  st = only<comms::Status>(after);
  ASSERT_EQ(st.size(), 1u);
  EXPECT_EQ(st[0].rx_bad_frames, 0u);
  EXPECT_EQ(st[0].overruns, 0u);
  EXPECT_EQ(st[0].imu[0].crc_errors, 0u);
  EXPECT_EQ(st[0].imu[0].samples_ok, 0u);  // in was baselined at the reset, unchanged since
  EXPECT_EQ(st[0].rx_frames_ok, 0u);       // the baseline includes the reset command
  EXPECT_EQ(st[0].ticks, 777u);            // a tick count, not a counter to reset
}

struct BadCase {
  const char* name;
  Bytes frame_id_payload;  // id, then payload
  NackReason reason;
};

TEST(SurfaceLink, BadCommandsAreNackedAndChangeNothing) {
  Rig r;
  r.run(1);
  using K = comms::ConfigKey;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto with_id = [](MessageId id, Bytes payload) {
    payload.insert(payload.begin(), static_cast<uint8_t>(id));
    return payload;
  };
  auto cat = [](Bytes a, const Bytes& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  const BadCase cases[] = {
      {"set-md NaN", with_id(MessageId::kSetMeasuredDepth, f32_bytes(nan)), NackReason::kNotFinite},
      {"set-md negative", with_id(MessageId::kSetMeasuredDepth, f32_bytes(-1.0f)), NackReason::kOutOfRange},
      {"set-md short", with_id(MessageId::kSetMeasuredDepth, {1, 2}), NackReason::kBadLength},
      {"set-d 0", with_id(MessageId::kSetD, f32_bytes(0.0f)), NackReason::kOutOfRange},
      {"set-d 12", with_id(MessageId::kSetD, f32_bytes(12.0f)), NackReason::kOutOfRange},
      {"set-ref bad dip",
       with_id(MessageId::kSetGeomagneticReference,
               cat(cat(f32_bytes(500.0f), f32_bytes(95.0f)), f32_bytes(1.0f))),
       NackReason::kOutOfRange},
      {"set-decimation 0", with_id(MessageId::kSetDecimation, {0, 0}), NackReason::kOutOfRange},
      {"set-decimation 2000", with_id(MessageId::kSetDecimation, {0xD0, 0x07}), NackReason::kOutOfRange},
      {"ping with payload", with_id(MessageId::kPing, {0}), NackReason::kBadLength},
      {"start-cal kind 9", with_id(MessageId::kStartCalibration, {9, 10, 0}), NackReason::kBadValue},
      {"start-cal 0 s", with_id(MessageId::kStartCalibration, {1, 0, 0}), NackReason::kOutOfRange},
      {"stop-cal when idle", with_id(MessageId::kStopCalibration, {}), NackReason::kWrongState},
      {"read unknown key", with_id(MessageId::kReadConfig, {99}), NackReason::kUnknownKey},
      {"write read-only key", with_id(MessageId::kWriteConfig, cat({14}, f32_bytes(2.0f))),
       NackReason::kReadOnlyKey},
      {"write decimation 2.5", with_id(MessageId::kWriteConfig, cat({2}, f32_bytes(2.5f))),
       NackReason::kNotInteger},
      {"write baud", with_id(MessageId::kWriteConfig, cat({static_cast<uint8_t>(K::kBaud)}, f32_bytes(9600.0f))),
       NackReason::kWrongState},
      {"set-mounting 2", with_id(MessageId::kSetMounting, {2}), NackReason::kBadValue},
      {"set-mounting short", with_id(MessageId::kSetMounting, {}), NackReason::kBadLength},
      {"write mounting 2",
       with_id(MessageId::kWriteConfig, cat({static_cast<uint8_t>(K::kMounting)}, f32_bytes(2.0f))),
       NackReason::kOutOfRange},
      {"unknown command", {0x50}, NackReason::kUnknownCommand},
      {"down-link id out of the set", {0x7E, 1, 2}, NackReason::kUnknownCommand},
  };
  const comms::ConfigStore before = r.link.config();
  const firmware::LinkSettingsInEffect s_before = r.link.settings();
  const uint32_t gen = r.link.generation();
  uint32_t nacked = 0;
  for (const BadCase& b : cases) {
    SCOPED_TRACE(b.name);
    const uint16_t seq = r.surface.next_seq();
    const Bytes payload(b.frame_id_payload.begin() + 1, b.frame_id_payload.end());
    const auto reply = r.command(r.surface.raw(b.frame_id_payload[0], payload));
    ASSERT_TRUE(acks(reply).empty());
    const auto n = nacks(reply);
    ASSERT_EQ(n.size(), 1u);
    EXPECT_EQ(n[0].command_seq, seq);
    EXPECT_EQ(n[0].command_id, b.frame_id_payload[0]);
    EXPECT_EQ(n[0].reason, b.reason);
    ++nacked;
    for (uint8_t k = 1; k <= comms::kConfigKeyCount; ++k) {
      float a = 0, c = 0;
      before.read(k, a);
      r.link.config().read(k, c);
      EXPECT_EQ(a, c) << "key " << int(k);
    }
    EXPECT_EQ(r.link.generation(), gen);
    EXPECT_FALSE(r.link.calibrating());
    EXPECT_FALSE(r.link.settings().md_valid);
    EXPECT_EQ(r.link.settings().d_m, s_before.d_m);
    EXPECT_TRUE(only<comms::Event>(reply).empty());  // a nack announces no change
  }
  EXPECT_EQ(r.link.counters().commands_nacked, nacked);
  EXPECT_EQ(r.link.surveys_taken(), 0u);
  EXPECT_EQ(r.link.mounting_requests(), 0u);
  const auto st = only<comms::Status>(r.run(205));
  ASSERT_EQ(st.size(), 1u);
  EXPECT_EQ(st[0].commands_nacked, nacked);
}

TEST(SurfaceLink, SetMountingIsAckedAsARequestAndTheKeyFollowsTheLoop) {
  Rig r;
  r.run(1);  // a rig tick: the key reads 0
  const auto key = static_cast<uint8_t>(comms::ConfigKey::kMounting);
  EXPECT_EQ(r.link.config().get(comms::ConfigKey::kMounting), 0.0f);
  comms::Command c = cmd(MessageId::kSetMounting);
  c.set_mounting.mounting = comms::Mounting::kTool;
  const uint16_t seq = r.surface.next_seq();
  const uint32_t gen = r.link.generation();
  const auto reply = r.command(r.surface.command(c));
  const auto a = acks(reply);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].command_seq, seq);
  EXPECT_EQ(a[0].command_id, 0x4D);
  EXPECT_EQ(a[0].key, key);
  EXPECT_EQ(a[0].value, 1.0f);
  EXPECT_EQ(r.link.counters().commands_acked, 1u);
  EXPECT_EQ(r.link.mounting_requests(), 1u);
  EXPECT_EQ(r.link.requested_mounting(), fusion::Mounting::kTool);
  EXPECT_EQ(r.link.generation(), gen + 1);
  const auto ev = only<comms::Event>(reply);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, comms::EventKind::kConfigChanged);
  EXPECT_EQ(ev[0].code, key);
  EXPECT_STREQ(ev[0].text, "mounting");
  EXPECT_EQ(r.link.config().get(comms::ConfigKey::kMounting), 1.0f);  // until the next tick
  // No loop took it: the next tick is still on the rig, and the key says so.
  r.run(1);
  EXPECT_EQ(r.link.config().get(comms::ConfigKey::kMounting), 0.0f);
  // A loop on the tool: read-config reads it.
  firmware::Tick t = make_tick(r.next_tick++);
  t.mounting = fusion::Mounting::kTool;
  r.link.on_tick(t, inputs(r.next_tick));
  comms::Command rc = cmd(MessageId::kReadConfig);
  rc.read_config.key = key;
  r.port.send(r.surface.command(rc));
  t = make_tick(r.next_tick++);
  t.mounting = fusion::Mounting::kTool;
  r.link.on_tick(t, inputs(r.next_tick));
  const auto read = acks(r.surface.take(r.port));
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].value, 1.0f);
  // Asking for the mounting in effect is still a request (acked, handed
  // over), but no change: no event.
  r.port.send(r.surface.command(c));
  t = make_tick(r.next_tick++);
  t.mounting = fusion::Mounting::kTool;
  r.link.on_tick(t, inputs(r.next_tick));
  const auto again = r.surface.take(r.port);
  EXPECT_EQ(acks(again).size(), 1u);
  EXPECT_TRUE(only<comms::Event>(again).empty());
  EXPECT_EQ(r.link.mounting_requests(), 2u);
  EXPECT_EQ(r.link.generation(), gen + 1);
  // write-config of the key is the same request.
  comms::Command wc = cmd(MessageId::kWriteConfig);
  wc.write_config = {key, 0.0f};
  EXPECT_EQ(acks(r.command(r.surface.command(wc))).size(), 1u);
  EXPECT_EQ(r.link.mounting_requests(), 3u);
  EXPECT_EQ(r.link.requested_mounting(), fusion::Mounting::kRig);
}

TEST(SurfaceLink, BusyWhileACaptureOrASurveyIsPending) {
  Rig r;
  r.run(1);
  comms::Command c = cmd(MessageId::kStartCalibration);
  c.start_calibration = {comms::CalibrationKind::kAccelerometer, 60};
  ASSERT_EQ(acks(r.command(r.surface.command(c))).size(), 1u);
  c.start_calibration = {comms::CalibrationKind::kGyroBias, 5};
  const auto n = nacks(r.command(r.surface.command(c)));
  ASSERT_EQ(n.size(), 1u);
  EXPECT_EQ(n[0].reason, NackReason::kBusy);
  EXPECT_EQ(r.link.calibration_kind(), comms::CalibrationKind::kAccelerometer);  // unchanged
  // Two take-survey commands before one tick: the second is busy, one survey.
  r.port.send(r.surface.command(cmd(MessageId::kTakeSurvey)));
  r.port.send(r.surface.command(cmd(MessageId::kTakeSurvey)));
  const auto frames = r.run(1);
  EXPECT_EQ(acks(frames).size(), 1u);
  ASSERT_EQ(nacks(frames).size(), 1u);
  EXPECT_EQ(nacks(frames)[0].reason, NackReason::kBusy);
  EXPECT_EQ(only<comms::Survey>(frames).size(), 1u);
}

// ---- Receive side: garbage, resync, echoes ----------------------------------

TEST(SurfaceLink, GarbageIsCountedAndTheNextCommandIsStillServed) {
  Rig r;
  r.run(1);
  std::mt19937 rng(6);
  std::uniform_int_distribution<int> byte(0, 255);
  Bytes junk;
  for (int i = 0; i < 1000; ++i) junk.push_back(static_cast<uint8_t>(byte(rng)));
  Bytes long_run(400, 0x5A);  // no delimiter for 400 bytes: one overflow
  long_run.push_back(0x00);
  r.port.send(junk);
  r.port.send({0x00});
  r.run(6);
  const uint32_t overflows_from_junk = r.link.rx_counters().overflow_errors;
  r.port.send(long_run);
  const uint16_t seq = r.surface.next_seq();
  r.port.send(r.surface.command(cmd(MessageId::kPing)));
  // The RX budget is 256 B a tick: 1.4 kB take a few ticks, none blocks.
  const auto frames = r.run(10);
  const auto a = acks(frames);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].command_seq, seq);
  const comms::RxCounters& rx = r.link.rx_counters();
  EXPECT_GE(rx.bad_frames(), 1u);
  EXPECT_EQ(rx.overflow_errors, overflows_from_junk + 1);
  EXPECT_EQ(rx.frames_ok, 1u);  // the ping: no junk passed COBS, length and CRC
  EXPECT_EQ(r.link.counters().rx_read_errors, 0u);
  EXPECT_TRUE(r.port.rx.empty());
}

TEST(SurfaceLink, RxBudgetBoundsWorkPerTick) {
  Rig r;
  r.run(1);
  r.port.send(Bytes(1000, 0x00));  // idle fill
  r.run(1);
  EXPECT_EQ(r.port.rx.size(), 1000u - 256u);
  r.run(3);
  EXPECT_TRUE(r.port.rx.empty());
  EXPECT_EQ(r.link.rx_counters().bad_frames(), 0u);  // idle fill is not an error
}

TEST(SurfaceLink, EchoedUplinkFramesAreNotAnswered) {
  Rig r;
  r.run(8);
  // Our own frames come back (RS485 with receive-during-transmit).
  r.port.send(r.port.tx);
  const auto frames = r.run(1);
  EXPECT_TRUE(acks(frames).empty());
  EXPECT_TRUE(nacks(frames).empty());
  EXPECT_EQ(r.link.counters().commands_nacked, 0u);
}

TEST(SurfaceLink, ReadErrorsAreCountedAndTheLoopGoesOn) {
  Rig r;
  r.port.read_status = hal::Status::kIoError;  // e.g. the pty peer hung up
  const auto frames = r.run(16);
  EXPECT_EQ(only<comms::Telemetry>(frames).size(), 2u);
  EXPECT_EQ(r.link.counters().rx_read_errors, 16u);
}

// ---- Mapping and guards -----------------------------------------------------

TEST(SurfaceLink, TelemetryCarriesTheSlfWeightsAndFallsBackToKfABeforeTheSlkf) {
  firmware::Tick t = make_tick(5);
  t.slf.azimuth_valid = true;
  t.slf.azimuth_deg = 11.5f;
  t.slf.azimuth_weight = {0.6f, 0.0f, 0.2f, 0.2f, 0.0f, 0.0f, 0.0f};
  t.slf.azimuth_error_deg = {0.5f, 30.0f, 1.0f, 1.0f, 0.0f, 0.0f, 0.0f};
  t.orientation.azimuth[static_cast<size_t>(fusion::AzimuthSource::mag_b)].valid = true;
  comms::Telemetry tel = firmware::telemetry_from_tick(t, 5, 0);
  EXPECT_EQ(tel.slf_azimuth_deg, 11.5f);
  EXPECT_EQ(tel.weight[0], 0.6f);
  EXPECT_EQ(tel.weight[2], 0.2f);
  EXPECT_NE(tel.flags & comms::health::kMagDisturbed, 0u) << "mag_b modelled 30 deg off";
  t.slkf.azimuth.valid = false;
  tel = firmware::telemetry_from_tick(t, 5, 0);
  EXPECT_EQ(tel.azimuth_deg, t.orientation.kf_a.azimuth_deg);
  EXPECT_EQ(tel.inclination_deg, t.orientation.kf_a.inclination_deg);
}

TEST(SurfaceLink, TelemetryCarriesEachAngleSigmaFromTheFilterThatReportsIt) {
  // Rig: the SL-KF's sigma (its P and the SLF's modelled error, not its P
  // alone); before it starts, KF A's sqrt(var); no toolface sigma.
  firmware::Tick t = make_tick(2);
  t.slkf.azimuth.var_angle_deg2 = 0.01f;
  t.slkf.azimuth.sigma_deg = 0.5f;
  t.slkf.inclination.var_angle_deg2 = 0.01f;
  t.slkf.inclination.sigma_deg = 0.25f;
  t.orientation.kf_a.var_azimuth_deg2 = 4.0f;
  t.orientation.kf_a.var_inclination_deg2 = 1.0f;
  comms::Telemetry tel = firmware::telemetry_from_tick(t, 2, 0);
  EXPECT_FLOAT_EQ(tel.sigma_azimuth_deg, 0.5f);
  EXPECT_FLOAT_EQ(tel.sigma_inclination_deg, 0.25f);
  EXPECT_EQ(tel.sigma_toolface_deg, 0.0f);
  t.slkf.azimuth.valid = false;
  tel = firmware::telemetry_from_tick(t, 2, 0);
  EXPECT_FLOAT_EQ(tel.sigma_azimuth_deg, 2.0f);
  EXPECT_FLOAT_EQ(tel.sigma_inclination_deg, 1.0f);
  // Tool: the tool attitude's, toolface included; capped at 180 deg.
  t = make_tick(2);
  t.mounting = fusion::Mounting::kTool;
  fusion::ToolAngles& a = t.tool_attitude;
  a.azimuth_valid = a.inclination_valid = a.toolface_valid = true;
  a.sigma_azimuth_deg = 0.75f;
  a.sigma_inclination_deg = 0.125f;
  a.sigma_toolface_deg = 400.0f;
  tel = firmware::telemetry_from_tick(t, 2, 0);
  EXPECT_EQ(tel.sigma_azimuth_deg, 0.75f);
  EXPECT_EQ(tel.sigma_inclination_deg, 0.125f);
  EXPECT_EQ(tel.sigma_toolface_deg, 180.0f);
  // No angle, no sigma: with neither unit feeding the fusion all are 0.
  t.valid[0] = t.valid[1] = false;
  tel = firmware::telemetry_from_tick(t, 2, 0);
  EXPECT_EQ(tel.sigma_azimuth_deg, 0.0f);
  EXPECT_EQ(tel.sigma_inclination_deg, 0.0f);
  EXPECT_EQ(tel.sigma_toolface_deg, 0.0f);
  // A non-finite sigma is guarded like any value.
  t = make_tick(2);
  t.slkf.azimuth.sigma_deg = std::numeric_limits<float>::quiet_NaN();
  tel = firmware::telemetry_from_tick(t, 2, 0);
  EXPECT_EQ(tel.sigma_azimuth_deg, 0.0f);
  uint8_t buf[comms::kMaxPayload];
  EXPECT_EQ(comms::serialise(tel, buf, sizeof buf), comms::wire_size<comms::Telemetry>());
}

TEST(SurfaceLink, TelemetryFromTickGuardsNonFiniteValues) {
  firmware::Tick t = make_tick(3);
  t.slkf.azimuth.angle_deg = std::numeric_limits<float>::quiet_NaN();
  t.sample[0].gyro_dps[1] = std::numeric_limits<float>::infinity();
  const comms::Telemetry tel = firmware::telemetry_from_tick(t, 3, 0);
  EXPECT_NE(tel.flags & comms::health::kNonFiniteGuarded, 0u);
  EXPECT_EQ(tel.azimuth_deg, 0.0f);
  EXPECT_EQ(tel.rate_dps[1], 0.0f);
  uint8_t buf[comms::kMaxPayload];
  EXPECT_EQ(comms::serialise(tel, buf, sizeof buf), comms::wire_size<comms::Telemetry>());
}

TEST(SurfaceLink, TelemetryFlagsFollowTheTick) {
  firmware::Tick t = make_tick(0);
  t.valid[1] = false;
  t.single_imu = true;
  t.calibration_flags = 1;
  t.slkf.azimuth.valid = false;  // SL-KF not started: the baseline KF stands in...
  t.orientation.kf_a.valid = false;  // ...and it is not valid either
  t.orientation.inclination[0].flags = fusion::kSrcAccelDisturbed;
  const comms::Telemetry tel = firmware::telemetry_from_tick(t, 0, comms::health::kCalibrating);
  namespace h = comms::health;
  EXPECT_EQ(tel.flags, h::kImuAValid | h::kSingleImu | h::kCalibrationMissing | h::kShock | h::kCalibrating);
}

TEST(SurfaceLink, SingleImuAndUnitEventsAreSent) {
  Rig r;
  r.run(1);
  firmware::LoopEvent e;
  e.unit = 1;
  e.event = adis16448::Event::kFailed;
  r.link.on_loop_event(e, 12345000, "drdy timeout");
  auto ev = only<comms::Event>(r.surface.take(r.port));
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, comms::EventKind::kUnitFailed);
  EXPECT_EQ(ev[0].unit, 1u);
  EXPECT_EQ(ev[0].t_us, 12345u);
  EXPECT_STREQ(ev[0].text, "drdy timeout");
  // The loop degrades: one kSingleImu event, not one per tick.
  firmware::LinkInputs in = inputs(0);
  std::vector<Frame> frames;
  for (int i = 0; i < 20; ++i) {
    firmware::Tick t = make_tick(r.next_tick++);
    t.valid[1] = false;
    t.single_imu = true;
    r.link.on_tick(t, in);
  }
  ev = only<comms::Event>(r.surface.take(r.port));
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, comms::EventKind::kSingleImu);
  r.run(1);  // both units again
  ev = only<comms::Event>(r.frames);
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev.back().kind, comms::EventKind::kDualImu);
}

}  // namespace

namespace {

// On the tool mounting every link reports the tool's full attitude: its
// azimuth, inclination and both toolfaces, not the rig's SL-KF or a unit's
// per-tick accelerometer toolface; near vertical the azimuth is not valid.
TEST(SurfaceLinkTool, TelemetryCarriesTheToolAttitude) {
  firmware::Tick tick;
  tick.fused = true;
  tick.valid[0] = tick.valid[1] = true;
  tick.primary = 0;
  tick.mounting = fusion::Mounting::kTool;
  tick.tool_attitude.azimuth_deg = 123.5f;
  tick.tool_attitude.inclination_deg = 64.25f;
  tick.tool_attitude.toolface_deg = 271.0f;
  tick.tool_attitude.magnetic_toolface_deg = 15.5f;
  tick.tool_attitude.azimuth_valid = tick.tool_attitude.inclination_valid = true;
  tick.tool_attitude.toolface_valid = tick.tool_attitude.magnetic_toolface_valid = true;
  // The rig outputs hold other values, which must not be reported.
  tick.slkf.azimuth = {10.0f, 0.0f, true};
  tick.slkf.inclination = {20.0f, 0.0f, true};
  tick.orientation.unit[0].present = true;
  tick.orientation.unit[0].gravity_toolface_deg = 5.0f;
  tick.orientation.unit[0].gravity_toolface_valid = true;
  const comms::Telemetry t = firmware::telemetry_from_tick(tick, 7, 0);
  EXPECT_FLOAT_EQ(t.azimuth_deg, 123.5f);
  EXPECT_FLOAT_EQ(t.inclination_deg, 64.25f);
  EXPECT_FLOAT_EQ(t.gravity_toolface_deg, 271.0f);
  EXPECT_FLOAT_EQ(t.magnetic_toolface_deg, 15.5f);
  EXPECT_TRUE(t.flags & comms::health::kAzimuthValid);
  tick.tool_attitude.azimuth_valid = tick.tool_attitude.toolface_valid = false;  // near vertical
  const comms::Telemetry v = firmware::telemetry_from_tick(tick, 8, 0);
  EXPECT_FALSE(v.flags & comms::health::kAzimuthValid);
  EXPECT_FLOAT_EQ(v.gravity_toolface_deg, 0.0f);
  EXPECT_FLOAT_EQ(v.magnetic_toolface_deg, 15.5f);
  // The rig mounting keeps the SL-KF and the unit's toolface.
  tick.mounting = fusion::Mounting::kRig;
  const comms::Telemetry r = firmware::telemetry_from_tick(tick, 9, 0);
  EXPECT_FLOAT_EQ(r.azimuth_deg, 10.0f);
  EXPECT_FLOAT_EQ(r.gravity_toolface_deg, 5.0f);
}

}  // namespace
