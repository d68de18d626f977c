#include "fw_host/modbus_link.hpp"

#include <time.h>

#include <cmath>
#include <cstdio>

#include "firmware/surface_link.hpp"
#include "hal/linux/sys.hpp"

namespace fw_host {

namespace {
constexpr uint32_t kBitsPerChar8N1 = 10;  // start + 8 data + stop (the link is 8N1)

const char* holding_name(uint16_t addr) {
  switch (addr) {
    case modbus::holding::kSlaveAddress: return "slave address";
    case modbus::holding::kBaudCode: return "baud code";
    case modbus::holding::kDMm: return "D (mm)";
    case modbus::holding::kBtotalRef: return "B total reference (0.1 mgauss)";
    case modbus::holding::kDipRef: return "dip reference (0.01 deg)";
    case modbus::holding::kDeclination: return "declination (0.01 deg)";
    case modbus::holding::kDecimation: return "refresh decimation";
    default: return "?";
  }
}
}  // namespace

modbus::ProbeValues to_probe_values(const firmware::Tick& tick, uint32_t tick_index, const LoopHealth& health) {
  modbus::ProbeValues v;
  v.tick = tick_index;
  v.t_ms = tick.t_ns > 0 ? static_cast<uint32_t>((tick.t_ns / 1'000'000) & 0xFFFF'FFFFll) : 0u;
  // Azimuth and inclination: what every link reports (surface_link.hpp).
  const firmware::ReportedAttitude att = firmware::reported_attitude(tick);
  v.azimuth_deg = att.azimuth_deg;
  v.azimuth_valid = att.valid;
  v.inclination_deg = att.inclination_deg;
  v.inclination_valid = att.valid;
  // Per-unit values from the unit that paced the tick (A when both run).
  const int u = tick.primary >= 0 && tick.primary < firmware::kUnits ? tick.primary : 0;
  const fusion::UnitOutput& uo = tick.orientation.unit[static_cast<size_t>(u)];
  const firmware::ReportedToolface tf = firmware::reported_toolface(tick);
  v.gravity_toolface_deg = tf.gravity_deg;
  v.gravity_toolface_valid = tf.gravity_valid;
  v.magnetic_toolface_deg = tf.magnetic_deg;
  v.magnetic_toolface_valid = tf.magnetic_valid;
  v.gtotal_g = uo.gravity_g;
  v.btotal_mgauss = uo.field_mgauss;
  v.dip_deg = uo.dip_deg;
  v.field_valid = uo.present;
  if (tick.valid[u]) {
    for (int k = 0; k < 3; ++k) v.rate_dps[k] = tick.sample[u].gyro_dps[static_cast<size_t>(k)];
    v.rate_valid = true;
  }
  for (int k = 0; k < firmware::kUnits; ++k) {
    v.temp_c[k] = tick.sample[k].temp_c;
    v.temp_valid[k] = tick.valid[k];
    v.imu_crc_errors[k] = health.imu_crc_errors[k];
  }
  v.overruns = health.overruns;
  v.missed_edges = health.missed_edges;
  uint16_t st = 0;
  if (tick.valid[0]) st |= modbus::status::kImuAValid;
  if (tick.valid[1]) st |= modbus::status::kImuBValid;
  if (tick.single_imu) st |= modbus::status::kSingleImu;
  if ((tick.calibration_flags & fusion::calib::kCalibrationMissing) != 0 ||
      (tick.calibration_flags & fusion::calib::kCalibrationCorrupt) != 0)
    st |= modbus::status::kCalibrationMissing;
  if (health.overruns > 0) st |= modbus::status::kOverrun;
  if (health.imu_crc_errors[0] + health.imu_crc_errors[1] > 0) st |= modbus::status::kCrcErrors;
  v.status = st;  // the valid bits are added by ProbeRegisters::refresh from what it encodes
  return v;
}

std::unique_ptr<ModbusLink> ModbusLink::open(const ModbusLinkOptions& opt, std::string& err) {
  if (opt.address < modbus::kMinSlaveAddress || opt.address > modbus::kMaxSlaveAddress) {
    err = "--modbus-address " + std::to_string(opt.address) + ": must be 1..247 (Modbus serial line §2.2)";
    return nullptr;
  }
  if (modbus::baud_code(opt.baud) == 0xFFFF) {
    err = "--baud " + std::to_string(opt.baud) + ": not one of " + hal::linux_io::supported_bauds_text();
    return nullptr;
  }
  hal::linux_io::SerialConfig cfg;
  cfg.path = opt.path;
  cfg.baud = opt.baud;
  auto port = hal::linux_io::LinuxSerialPort::open(hal::linux_io::Sys::real(), cfg, nullptr, err);
  if (!port) return nullptr;
  return std::unique_ptr<ModbusLink>(new ModbusLink(std::move(port), opt));
}

ModbusLink::ModbusLink(std::unique_ptr<hal::linux_io::LinuxSerialPort> port, const ModbusLinkOptions& opt)
    : port_(std::move(port)), opt_(opt), slave_(regs_, modbus::rtu_timing(opt.baud, kBitsPerChar8N1)) {
  regs_.set_slave_address(opt.address);
  // The baud code register starts as the rate in use, not the map's default.
  const uint16_t code = modbus::baud_code(opt.baud);
  regs_.write_holding(modbus::holding::kBaudCode, 1, &code);
  regs_.take_changes();
  slave_.reset(static_cast<uint32_t>(now_ns() / 1000));
}

int64_t ModbusLink::now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string ModbusLink::describe() const {
  const modbus::RtuTiming& t = slave_.framer().timing();
  char buf[256];
  std::snprintf(buf, sizeof buf, "modbus: RTU slave %u, %u baud 8N1, t1.5 %u us, t3.5 %u us; %s",
                static_cast<unsigned>(regs_.slave_address()), static_cast<unsigned>(opt_.baud),
                static_cast<unsigned>(t.t1_5_us), static_cast<unsigned>(t.t3_5_us), port_->description().c_str());
  return buf;
}

std::string ModbusLink::summary() const {
  const modbus::RxCounters& rx = slave_.framer().counters();
  const modbus::SlaveCounters& s = slave_.counters();
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "modbus: frames ok %u, CRC errors %u, bad frames %u (gap %u, overrun %u, short %u), "
                "requests %u, responses %u, exceptions %u, broadcast writes %u, other slaves %u, dropped bytes %u",
                rx.frames_ok, rx.crc_errors, rx.bad_frames, rx.gap_errors, rx.overruns, rx.too_short,
                s.slave_messages, s.responses, s.exceptions, s.broadcast_writes, s.other_address,
                counters_.bytes_dropped);
  return buf;
}

void ModbusLink::send(const modbus::Response& r) {
  if (r.size == 0) return;
  port_->set_direction(hal::SerialDirection::kTransmit);
  size_t off = 0;
  // The response is ≤ 256 bytes and the port is non-blocking: a few tries
  // for a kernel buffer that is momentarily full, then give up and count it
  // (the master times out and retries; the loop never stalls on the line).
  for (int tries = 0; off < r.size && tries < 50; ++tries) {
    size_t written = 0;
    if (port_->write(r.bytes + off, r.size - off, written) != hal::Status::kOk) break;
    off += written;
    if (off < r.size) {
      const timespec pause{0, 100'000};
      nanosleep(&pause, nullptr);
    }
  }
  port_->set_direction(hal::SerialDirection::kReceive);
  if (off < r.size) counters_.bytes_dropped += static_cast<uint32_t>(r.size - off);
  else ++counters_.responses_written;
}

void ModbusLink::after_request() {
  const modbus::ChangeMask changed = regs_.take_changes();
  if (changed == 0) return;
  for (uint16_t a = 0; a < modbus::holding::kCount; ++a) {
    if ((changed & (1u << a)) == 0) continue;
    const char* effect = "";
    switch (a) {
      case modbus::holding::kSlaveAddress: effect = "answering on it from the next request"; break;
      case modbus::holding::kDecimation: effect = "input registers refresh at this rate now"; break;
      case modbus::holding::kBaudCode: effect = "stored; the port keeps its rate until the next start"; break;
      case modbus::holding::kDMm:
      case modbus::holding::kDeclination: effect = "handed to the loop at the next tick"; break;
      default: effect = "stored (survey QC reference)"; break;
    }
    std::fprintf(stderr, "probe-fw: modbus: holding register %u (%s) = %u: %s\n", static_cast<unsigned>(a),
                 holding_name(a), static_cast<unsigned>(regs_.holding(a)), effect);
  }
  if ((changed & (1u << modbus::holding::kDecimation)) != 0) since_refresh_ = 0;
}

void ModbusLink::service_until(int64_t deadline_ns) {
  uint8_t buf[256];
  modbus::Response resp;
  const int64_t t35_ns = static_cast<int64_t>(slave_.framer().timing().t3_5_us) * 1000;
  // A request still arriving at the deadline is finished first (its t3.5 is
  // short), but a line that never falls silent (a flood, a babbling master)
  // must not hold the loop: past this limit the frame is left to the next
  // tick, where the framer counts it as an overrun.
  const int64_t hard_limit_ns = (deadline_ns > now_ns() ? deadline_ns : now_ns()) + 4 * t35_ns + 2'000'000;
  for (bool first = true;; first = false) {
    const int64_t now = now_ns();
    if (slave_.poll(static_cast<uint32_t>(static_cast<uint64_t>(now / 1000) & 0xFFFF'FFFFu), resp)) send(resp);
    after_request();  // writes (broadcast ones too, which get no response)
    const bool open_frame = slave_.framer().busy();
    if (now >= hard_limit_ns) return;
    if (!first && now >= deadline_ns && !open_frame) return;
    // Wait for bytes until the deadline, or while a frame is open until its
    // t3.5 could have passed, whichever is later.
    int64_t wait_ns = deadline_ns - now;
    if (open_frame && wait_ns < t35_ns + 200'000) wait_ns = t35_ns + 200'000;
    if (wait_ns > hard_limit_ns - now) wait_ns = hard_limit_ns - now;
    if (wait_ns < 0) wait_ns = 0;
    if (wait_ns > 50'000'000) wait_ns = 50'000'000;
    size_t got = 0;
    if (port_->read(buf, sizeof buf, got, static_cast<uint32_t>(wait_ns / 1000)) != hal::Status::kOk) {
      ++counters_.read_errors;
      // The far end went away (pty peer closed): do not spin on it.
      const timespec pause{0, 1'000'000};
      nanosleep(&pause, nullptr);
      continue;
    }
    // Every byte of one read carries the time the read returned (header).
    const auto t_us = static_cast<uint32_t>(static_cast<uint64_t>(now_ns() / 1000) & 0xFFFF'FFFFu);
    for (size_t i = 0; i < got; ++i) {
      if (slave_.feed(buf[i], t_us, resp)) send(resp);
    }
  }
}

void ModbusLink::on_tick(const firmware::Tick& tick, const LoopHealth& health) {
  last_ = to_probe_values(tick, ticks_, health);
  ++ticks_;
  have_values_ = true;
  const uint16_t decimation = regs_.settings().decimation;
  if (since_refresh_ == 0) regs_.refresh(last_, slave_.framer().counters(), slave_.counters());
  if (++since_refresh_ >= decimation) since_refresh_ = 0;
  service_until(0);
}

void ModbusLink::pace_and_service(int64_t tick_t_ns) {
  const int64_t now = now_ns();
  if (!anchored_) {
    anchored_ = true;
    wall0_ns_ = now;
    tick0_ns_ = tick_t_ns;
  }
  const int64_t deadline = wall0_ns_ + (tick_t_ns - tick0_ns_);
  if (deadline < now) ++counters_.late_ticks;
  service_until(deadline);
}

}  // namespace fw_host
