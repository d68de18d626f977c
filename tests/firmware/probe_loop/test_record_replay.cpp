// Record the firmware's HAL traffic on the simulated board, replay it: the
// replay gives identical output, and a changed driver sequence is caught.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>

#include "comms/commands.hpp"
#include "comms/frame.hpp"
#include "firmware/surface_link.hpp"
#include "fw_host/link.hpp"
#include "fw_host/run.hpp"
#include "hal/sim/lines.hpp"
#include "hal/trace/recorder.hpp"
#include "test_common/link_rig.hpp"
#include "hal/trace/replay.hpp"
#include "test_util.hpp"

namespace {

struct Recorded {
  std::string trace;  ///< path of the trace file
  std::vector<firmware::Tick> ticks;
};

Recorded record(const std::vector<probe::SampleRow>& rows, const std::string& name) {
  Recorded out;
  out.trace = ::testing::TempDir() + name;
  fw_host::SimBoard board(rows);
  hal::trace::TraceRecorder rec(board.clock());
  hal::trace::TraceError err;
  hal::trace::TraceHeader header;
  header.producer = "test";
  EXPECT_TRUE(rec.open(out.trace, header, err)) << err.message;
  hal::trace::RecordingSpiDevice spi_a(*board.ports(0).spi, rec), spi_b(*board.ports(1).spi, rec);
  hal::trace::RecordingDataReady dr_a(*board.data_ready(0), 0, rec), dr_b(*board.data_ready(1), 1, rec);
  hal::trace::RecordingOutputLine rs_a(*board.reset(0), 0, rec), rs_b(*board.reset(1), 1, rec);
  firmware::ProbeLoop loop(board.clock(), {&spi_a, &dr_a, &rs_a}, {&spi_b, &dr_b, &rs_b});
  fw_host::RunOptions opt;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  fw_host::run_loop(loop, board.clock(), opt, [&](const firmware::Tick& t) { out.ticks.push_back(t); });
  EXPECT_TRUE(rec.close(err)) << err.message;
  return out;
}

struct Replayed {
  std::vector<firmware::Tick> ticks;
  bool diverged = false;
  std::string message;
  bool finished = false;
};

Replayed replay(const std::string& trace, const firmware::LoopSettings& settings) {
  Replayed out;
  hal::trace::ReplayBus bus;
  hal::trace::TraceError err;
  EXPECT_TRUE(bus.open(trace, err)) << err.message;
  firmware::ProbeLoop loop(bus.clock(), {&bus.device(0), &bus.data_ready(0), &bus.output_line(0)},
                           {&bus.device(1), &bus.data_ready(1), &bus.output_line(1)}, settings);
  fw_host::RunOptions opt;
  fw_host::run_loop(loop, bus.clock(), opt, [&](const firmware::Tick& t) { out.ticks.push_back(t); });
  out.diverged = bus.diverged();
  if (out.diverged) out.message = bus.divergence()->message();
  out.finished = bus.finished();
  return out;
}

bool same_sample(const adis16448::Sample& a, const adis16448::Sample& b) {
  for (int k = 0; k < 3; ++k) {
    if (a.gyro_dps[k] != b.gyro_dps[k] || a.accel_g[k] != b.accel_g[k] ||
        a.mag_mgauss[k] != b.mag_mgauss[k]) {
      return false;
    }
  }
  return a.t_ns == b.t_ns && a.temp_c == b.temp_c && a.baro_mbar == b.baro_mbar &&
         a.diag_stat == b.diag_stat;
}

TEST(RecordReplay, ReplayGivesIdenticalOutput) {
  const auto rows = test_util::random_rows(1500, 31, 300.0, 3.0, 600.0);
  const Recorded rec = record(rows, "rr_identical.trc");
  ASSERT_EQ(rec.ticks.size(), rows.size());
  const Replayed rep = replay(rec.trace, {});
  EXPECT_FALSE(rep.diverged) << rep.message;
  EXPECT_TRUE(rep.finished);
  ASSERT_EQ(rep.ticks.size(), rec.ticks.size());
  for (size_t i = 0; i < rec.ticks.size(); ++i) {
    for (int u = 0; u < 2; ++u) {
      ASSERT_EQ(rep.ticks[i].valid[u], rec.ticks[i].valid[u]) << i;
      ASSERT_TRUE(same_sample(rep.ticks[i].sample[u], rec.ticks[i].sample[u])) << "tick " << i;
    }
  }
}

TEST(RecordReplay, ChangedDriverSequenceIsDetected) {
  const auto rows = test_util::random_rows(600, 32, 300.0, 3.0, 600.0);
  const Recorded rec = record(rows, "rr_changed.trc");
  // The same firmware with the round-robin register check every 10 samples
  // instead of 20: its SPI sequence differs from the recorded one.
  firmware::LoopSettings changed;
  changed.driver.config_check_every = 10;
  const Replayed rep = replay(rec.trace, changed);
  EXPECT_TRUE(rep.diverged);
  EXPECT_NE(rep.message.find("replay diverged at record"), std::string::npos) << rep.message;
  EXPECT_LT(rep.ticks.size(), rows.size());
  // A slower burst clock is a changed sequence too.
  firmware::LoopSettings slower;
  slower.driver.burst_sclk_hz = 500'000;
  EXPECT_TRUE(replay(rec.trace, slower).diverged);
}

// The surface's commands arrive over the serial port and depth from the
// sample rows: neither is on the SPI bus. A trace (format version 2) holds
// both, so the replay's link applies the same commands on the same ticks,
// and its DAD-KF and survey stations follow the live run exactly.
struct LinkedTick {
  std::string cells;  ///< every estimate column, as probe-fw --out writes them
  bool survey_made = false;
  double station_md_m = 0.0;
};

TEST(RecordReplay, SurfaceCommandsAndDepthReplayWithTheRun) {
  const auto rows = test_common::rest_rows(8.0, 30.0, 410);
  const std::string trace = ::testing::TempDir() + "rr_link.trc";
  std::vector<LinkedTick> live;
  {
    test_common::QueuedSerialPort port;
    std::unique_ptr<hal::trace::RecordingSerialPort> recording;
    std::unique_ptr<firmware::SurfaceLink> link = std::make_unique<firmware::SurfaceLink>(&port);
    firmware::AppliedLinkSettings applied;
    comms::FrameSender surface;
    auto send = [&](comms::MessageId id, auto fill) {
      comms::Command c;
      c.id = id;
      fill(c);
      uint8_t out[comms::kMaxWireFrame];
      const comms::EncodeResult r = comms::encode_command(surface, c, out, sizeof out);
      ASSERT_TRUE(r.ok());
      port.rx.insert(port.rx.end(), out, out + r.size);
    };
    int sent = 0;
    fw_host::SimRunExtras extras;
    extras.recording = [&](hal::trace::TraceRecorder& rec) {
      recording = std::make_unique<hal::trace::RecordingSerialPort>(port, 0, rec);
      link = std::make_unique<firmware::SurfaceLink>(recording.get());
    };
    extras.hooks.tick = [&](const firmware::Tick& tick, firmware::ProbeLoop& l) {
      link->on_tick(tick, firmware::link_inputs(l));
      firmware::apply_link_settings(*link, l, applied);
      const double t = static_cast<double>(tick.t_ns) * 1e-9;
      if (t > 3.0 && sent == 0) {
        send(comms::MessageId::kSetMeasuredDepth, [](comms::Command& c) { c.set_md.md_m = 250.0f; });
        ++sent;
      } else if (t > 4.0 && sent == 1) {
        send(comms::MessageId::kSetGeomagneticReference,
             [](comms::Command& c) { c.set_reference = {561.25f, 73.3f, 12.5f}; });
        ++sent;
      } else if (t > 5.0 && sent == 2) {
        send(comms::MessageId::kSetD, [](comms::Command& c) { c.set_d.d_m = 0.75f; });
        ++sent;
      }
    };
    fw_host::RunReport report;
    std::string err;
    ASSERT_TRUE(fw_host::run_sim(rows, trace, "test", [&](const firmware::Tick& t) {
      live.push_back({fw_host::estimate_cells(t), t.survey_made, t.survey.station.md_m});
    }, report, err, {}, nullptr, extras)) << err;
    ASSERT_EQ(sent, 3);
    EXPECT_EQ(link->counters().commands_acked, 3u);
  }

  const auto replay_run = [&](bool with_link, std::vector<LinkedTick>& out, std::string& divergence) {
    hal::trace::ReplayBus bus;
    hal::trace::TraceError err;
    EXPECT_TRUE(bus.open(trace, err)) << err.message;
    EXPECT_EQ(bus.depth_records(), live.size());
    EXPECT_GT(bus.serial_read_records(0), live.size());  // one empty read a tick at least
    const fw_host::TraceRunInfo info = fw_host::parse_trace_description(bus.header().description);
    firmware::ImuPorts ports[firmware::kUnits];
    fw_host::trace_ports(bus, info, ports);
    fw_host::TraceDepthInput depth(bus);
    firmware::ProbeLoop loop(bus.clock(), ports[0], ports[1], fw_host::trace_loop_settings(info, bus, depth));
    loop.load_calibration(&bus.storage());  // run_sim recorded the loop's storage read
    firmware::SurfaceLink link(&bus.serial_port(0));
    firmware::AppliedLinkSettings applied;
    fw_host::RunOptions opt;
    opt.first_t_s = info.first_t_s;
    if (with_link) {
      opt.hooks.tick = [&](const firmware::Tick& tick, firmware::ProbeLoop& l) {
        link.on_tick(tick, firmware::link_inputs(l));
        firmware::apply_link_settings(link, l, applied);
      };
    }
    fw_host::run_loop(loop, bus.clock(), opt, [&](const firmware::Tick& t) {
      out.push_back({fw_host::estimate_cells(t), t.survey_made, t.survey.station.md_m});
    });
    if (bus.diverged()) divergence = bus.divergence()->message();
    EXPECT_EQ(bus.finished(), with_link);
    return loop.orientation_settings();
  };

  std::vector<LinkedTick> rep;
  std::string divergence;
  const fusion::OrientationCore::Settings s = replay_run(true, rep, divergence);
  EXPECT_EQ(divergence, "");
  ASSERT_EQ(rep.size(), live.size());
  int stations = 0;
  for (size_t i = 0; i < live.size(); ++i) {
    ASSERT_EQ(rep[i].cells, live[i].cells) << "tick " << i;
    ASSERT_EQ(rep[i].survey_made, live[i].survey_made) << "tick " << i;
    if (live[i].survey_made) {
      ++stations;
      EXPECT_EQ(rep[i].station_md_m, live[i].station_md_m);
    }
  }
  EXPECT_GE(stations, 1);  // the set-md's station, at 250 m
  EXPECT_FLOAT_EQ(s.declination_deg, 12.5f);
  EXPECT_FLOAT_EQ(s.geometry.d_m(), 0.75f);

  // Without the link the replay meets the first serial-read record at the
  // next bus call: divergence, not a quietly different run.
  std::vector<LinkedTick> bare;
  replay_run(false, bare, divergence);
  EXPECT_NE(divergence.find("expected serial read port 0"), std::string::npos) << divergence;
  EXPECT_LT(bare.size(), 3u);
}

// What probe-fw --hal linux --record does: fw_host::TraceRecording around the
// board's ports, the configuration's D and declination in the description,
// every tick reported (first_t_s = -inf). The replay takes the geometry and
// declination from the trace and follows the run tick for tick.
TEST(RecordReplay, ABoardRunKeepsItsConfigurationInTheTrace) {
  const auto rows = test_common::rest_rows(8.0, 30.0, 410);
  const std::string path = ::testing::TempDir() + "rr_board.trc";
  fw_host::SimBoard board(rows);
  firmware::ImuPorts ports[firmware::kUnits] = {board.ports(0), board.ports(1)};
  firmware::LoopSettings settings;
  settings.orientation.geometry = fusion::Geometry{0.25f, 1.0f};
  settings.orientation.declination_deg = -4.25f;
  fw_host::TraceRecording recording(board.clock());
  fw_host::TraceRunInfo info;
  info.first_t_s = -INFINITY;
  info.d_m = settings.orientation.geometry.d_m();
  info.rho_a_m = settings.orientation.geometry.rho_a_m;
  info.rho_b_m = settings.orientation.geometry.rho_b_m;
  info.declination_deg = settings.orientation.declination_deg;
  std::string err;
  ASSERT_TRUE(recording.open(path, "probe-fw --hal linux config=probe.toml", info, err)) << err;
  recording.wrap(ports);
  firmware::ProbeLoop loop(board.clock(), ports[0], ports[1], settings);
  fw_host::RunOptions opt;
  opt.first_t_s = -1e300;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  std::vector<std::string> live;
  fw_host::run_loop(loop, board.clock(), opt, [&](const firmware::Tick& t) { live.push_back(fw_host::estimate_cells(t)); });
  ASSERT_TRUE(recording.close(err)) << err;

  hal::trace::ReplayBus bus;
  hal::trace::TraceError terr;
  ASSERT_TRUE(bus.open(path, terr)) << terr.message;
  const fw_host::TraceRunInfo back = fw_host::parse_trace_description(bus.header().description);
  EXPECT_EQ(back.first_t_s, -INFINITY);
  EXPECT_EQ(back.d_m, 0.75f);
  EXPECT_EQ(back.rho_a_m, 0.25f);
  EXPECT_EQ(back.rho_b_m, 1.0f);
  EXPECT_EQ(back.declination_deg, -4.25f);
  firmware::ImuPorts rports[firmware::kUnits];
  fw_host::trace_ports(bus, back, rports);
  fw_host::TraceDepthInput depth(bus);
  const firmware::LoopSettings rs = fw_host::trace_loop_settings(back, bus, depth);
  EXPECT_EQ(rs.fusion_start_ns, INT64_MIN);
  EXPECT_EQ(rs.depth, nullptr);  // no depth input on this run: none in the trace
  firmware::ProbeLoop rloop(bus.clock(), rports[0], rports[1], rs);
  fw_host::RunOptions ropt;
  ropt.first_t_s = back.first_t_s;
  std::vector<std::string> rep;
  fw_host::run_loop(rloop, bus.clock(), ropt, [&](const firmware::Tick& t) { rep.push_back(fw_host::estimate_cells(t)); });
  EXPECT_FALSE(bus.diverged()) << (bus.diverged() ? bus.divergence()->message() : "");
  EXPECT_TRUE(bus.finished());
  EXPECT_GT(live.size(), rows.size());  // the boot ticks are reported too
  EXPECT_EQ(rep, live);
  EXPECT_EQ(rloop.orientation_settings().geometry.rho_a_m, 0.25f);
  EXPECT_EQ(rloop.orientation_settings().geometry.rho_b_m, 1.0f);
}

// --record over yesterday's trace: the new recording goes to NAME.tmp-XXXXXX
// beside it, and the old file stays whole until the new one closes, when
// the rename replaces it in one step (a run killed on the way leaves both).
TEST(RecordReplay, ANewRecordingLeavesTheOldTraceWholeUntilItCloses) {
  const auto rows = test_common::rest_rows(2.0, 30.0, 411);
  const std::string dir = ::testing::TempDir() + "rr_keep/";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string path = dir + "run.trc";
  const std::string old_bytes = "yesterday's trace\n";
  { std::ofstream(path, std::ios::binary) << old_bytes; }
  auto read_all = [](const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  auto temporaries = [&dir]() {
    size_t n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      n += e.path().filename().string().rfind("run.trc.tmp-", 0) == 0 ? 1 : 0;
    }
    return n;
  };
  fw_host::SimBoard board(rows);
  firmware::ImuPorts ports[firmware::kUnits] = {board.ports(0), board.ports(1)};
  fw_host::TraceRecording recording(board.clock());
  std::string err;
  ASSERT_TRUE(recording.open(path, "test", fw_host::TraceRunInfo{}, err)) << err;
  recording.wrap(ports);
  firmware::ProbeLoop loop(board.clock(), ports[0], ports[1], firmware::LoopSettings{});
  fw_host::RunOptions opt;
  opt.stop_after_t_s = rows.back().t_s;
  size_t ticks = 0;
  fw_host::run_loop(loop, board.clock(), opt, [&](const firmware::Tick&) { ++ticks; });
  EXPECT_GT(ticks, 300u);
  EXPECT_EQ(read_all(path), old_bytes);  // still yesterday's, the run recorded beside it
  EXPECT_EQ(temporaries(), 1u);
  ASSERT_TRUE(recording.close(err)) << err;
  EXPECT_EQ(temporaries(), 0u);
  hal::trace::ReplayBus bus;
  hal::trace::TraceError terr;
  ASSERT_TRUE(bus.open(path, terr)) << terr.message;  // today's, whole
  EXPECT_NE(read_all(path), old_bytes);
}

// The calibration is in the probe's storage, not on the SPI bus: run_sim
// records the loop's storage read (format version 3). Its replay loads the
// recorded blob from the trace and follows the run; a replay given another
// calibration still consumes the read, so it finishes, on the given one.
TEST(RecordReplay, TheStorageReadCarriesTheCalibration) {
  const auto rows = test_util::random_rows(600, 33, 300.0, 3.0, 600.0);
  std::vector<uint8_t> blob;
  std::string err;
  ASSERT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), blob, err)) << err;
  const std::string path = ::testing::TempDir() + "rr_calib.trc";
  std::vector<std::string> live;
  fw_host::RunReport report;
  ASSERT_TRUE(fw_host::run_sim(rows, path, "test", [&](const firmware::Tick& t) { live.push_back(fw_host::estimate_cells(t)); },
                               report, err, {}, &blob))
      << err;
  ASSERT_EQ(report.calibration.rfind("ok (", 0), 0u) << report.calibration;

  const auto replay_with = [&](hal::sim::SimNvStorage<4096>* given, std::vector<std::string>& cells,
                               fusion::calib::BlobStatus& status) {
    hal::trace::ReplayBus bus;
    hal::trace::TraceError terr;
    EXPECT_TRUE(bus.open(path, terr)) << terr.message;
    EXPECT_EQ(bus.storage_read_records(), 1u);
    EXPECT_TRUE(bus.first_storage_read().has_value());
    const fw_host::TraceRunInfo info = fw_host::parse_trace_description(bus.header().description);
    firmware::ImuPorts ports[firmware::kUnits];
    fw_host::trace_ports(bus, info, ports);
    fw_host::TraceDepthInput depth(bus);
    firmware::ProbeLoop loop(bus.clock(), ports[0], ports[1], fw_host::trace_loop_settings(info, bus, depth));
    if (given == nullptr) {
      status = loop.load_calibration(&bus.storage());
    } else {
      EXPECT_FALSE(fw_host::compare_calibration(*given, *bus.first_storage_read()).same());
      fw_host::GivenCalibrationStorage storage(bus, *given);
      status = loop.load_calibration(&storage);
    }
    fw_host::RunOptions opt;
    opt.first_t_s = info.first_t_s;
    fw_host::run_loop(loop, bus.clock(), opt, [&](const firmware::Tick& t) { cells.push_back(fw_host::estimate_cells(t)); });
    EXPECT_FALSE(bus.diverged()) << (bus.diverged() ? bus.divergence()->message() : "");
    EXPECT_TRUE(bus.finished());
  };
  std::vector<std::string> rep;
  fusion::calib::BlobStatus status{};
  replay_with(nullptr, rep, status);
  EXPECT_EQ(status, fusion::calib::BlobStatus::kOk);
  EXPECT_EQ(rep, live);

  hal::sim::SimNvStorage<4096> erased;
  std::vector<std::string> uncalibrated;
  replay_with(&erased, uncalibrated, status);
  EXPECT_EQ(status, fusion::calib::BlobStatus::kMissing);
  EXPECT_EQ(uncalibrated.size(), live.size());
  EXPECT_NE(uncalibrated, live);
  // The blob itself compares equal to what the trace holds.
  hal::trace::ReplayBus bus;
  hal::trace::TraceError terr;
  ASSERT_TRUE(bus.open(path, terr)) << terr.message;
  hal::sim::SimNvStorage<4096> same;
  same.write(0, blob.data(), blob.size());
  EXPECT_TRUE(fw_host::compare_calibration(same, *bus.first_storage_read()).same());
}

TEST(RecordReplay, DescriptionKeysRoundTripAndUnsetOnesStayUnset) {
  fw_host::TraceRunInfo info;
  info.first_t_s = 12.5;
  info.drdy_line[1] = false;
  std::string keys = fw_host::trace_description_keys(info);
  EXPECT_EQ(keys, " first_t_s=12.5 drdy=10");
  // A free part that happens to hold a key does not shadow the recorder's.
  fw_host::TraceRunInfo back = fw_host::parse_trace_description("probe-fw samples=/x first_t_s=99 d_m=3" + keys);
  EXPECT_EQ(back.first_t_s, 12.5);
  EXPECT_TRUE(back.drdy_line[0]);
  EXPECT_FALSE(back.drdy_line[1]);
  EXPECT_TRUE(std::isnan(back.d_m));  // the free part's d_m is not a key
  info.d_m = 0.6f;
  info.declination_deg = 0.0f;
  keys = fw_host::trace_description_keys(info);
  EXPECT_EQ(keys, " first_t_s=12.5 drdy=10 d_m=0.600000024 declination_deg=0");
  back = fw_host::parse_trace_description("x" + keys);
  EXPECT_EQ(back.d_m, 0.6f);
  EXPECT_EQ(back.declination_deg, 0.0f);
  // The offsets from the tool axis, written only where one is not 0; four
  // numbers within +-0.5 m or none.
  EXPECT_EQ(back.offsets_m[0], 0.0f);
  info.offsets_m[0] = 0.03f;
  info.offsets_m[3] = -0.02f;
  keys = fw_host::trace_description_keys(info);
  EXPECT_NE(keys.find(" offsets_m=0.0299999993,0,0,-0.0199999996"), std::string::npos) << keys;
  back = fw_host::parse_trace_description("x" + keys);
  EXPECT_EQ(back.offsets_m[0], 0.03f);
  EXPECT_EQ(back.offsets_m[1], 0.0f);
  EXPECT_EQ(back.offsets_m[3], -0.02f);
  back = fw_host::parse_trace_description("x first_t_s=0 offsets_m=0.03,0.9,0,0");
  EXPECT_EQ(back.offsets_m[0], 0.0f);
  back = fw_host::parse_trace_description("x first_t_s=0 offsets_m=0.03,0");
  EXPECT_EQ(back.offsets_m[0], 0.0f);
  EXPECT_EQ(back.unrecorded_links, "");
  info.unrecorded_links = "modbus+can";
  back = fw_host::parse_trace_description("x unrecorded=nonsense" + fw_host::trace_description_keys(info));
  EXPECT_EQ(back.unrecorded_links, "modbus+can");
  EXPECT_EQ(back.d_m, 0.6f);
  back = fw_host::parse_trace_description("probe-fw --hal sim samples=s.csv");
  EXPECT_EQ(back.first_t_s, 0.0);
  EXPECT_TRUE(std::isnan(back.d_m));
  EXPECT_TRUE(std::isnan(back.declination_deg));
}

// After the run the link leaves the recording: finish() services the port
// once more, and that read must not reach a recorder that is closed (in
// probe-fw, already destroyed with run_sim: valgrind showed the read).
TEST(RecordReplay, TheLinkStopsRecordingWhenTheRunEnds) {
  fw_host::LinkOptions lo;
  lo.path = ::testing::TempDir() + "rr_link_stream.bin";
  std::string err;
  auto link = fw_host::HostLink::open(lo, err);
  ASSERT_TRUE(link) << err;
  fw_host::SimBoard board(test_common::rest_rows(0.5, 0.0));
  hal::trace::TraceRecorder rec(board.clock());
  hal::trace::TraceError terr;
  ASSERT_TRUE(rec.open(::testing::TempDir() + "rr_link_end.trc", {}, terr)) << terr.message;
  link->record_reads(rec);
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1));
  fw_host::RunOptions opt;
  opt.hooks = link->hooks();
  opt.stop_after_t_s = 0.3;
  fw_host::run_loop(loop, board.clock(), opt, [](const firmware::Tick&) {});
  ASSERT_TRUE(rec.close(terr)) << terr.message;
  hal::trace::Trace t;
  ASSERT_EQ(hal::trace::load_trace_file(::testing::TempDir() + "rr_link_end.trc", t, terr),
            hal::trace::LoadResult::kOk)
      << terr.message;
  size_t reads = 0;
  for (const auto& r : t.records) reads += std::holds_alternative<hal::trace::SerialReadRecord>(r) ? 1 : 0;
  EXPECT_GT(reads, 0u);  // the run's reads were recorded
  ASSERT_TRUE(link->finish(0, err)) << err;
  EXPECT_EQ(rec.stats().records_dropped, 0u) << "finish() read through the closed recorder";
}

}  // namespace

