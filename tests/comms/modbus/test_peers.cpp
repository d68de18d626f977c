// Real Modbus peers against a running probe-fw (HIL over a socat pty pair):
//   probe-fw --hal sim --samples S.csv --rs485 X --rs485-mode modbus
// with libmodbus as the master (reads the documented input registers and
// checks them against probe-fw --out for the same tick, writes a holding
// register and reads it back, gets exception 03 for a bad value, 02 for a
// bad address, nothing for a broadcast or another slave) and mbpoll reading
// input registers (its output parsed). The samples are probe-sim's case1,
// seed 9001, cut to 10 s so a real-time run stays short. Skipped with a
// message when socat or mbpoll is missing; every wait has a deadline.
#include <gtest/gtest.h>
#include <modbus/modbus.h>

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "comms/modbus/crc.hpp"
#include "comms/modbus/probe_registers.hpp"
#include "test_common/process.hpp"
#include "test_common/run_tool.hpp"

namespace {

using test_common::Process;
using test_common::PtyPair;
using test_common::run_tool;
using test_common::temp_path;
namespace in = modbus::input;
namespace hold = modbus::holding;

constexpr int kRows = 2048;  // 10 s at 204.8 Hz

// probe-sim's case1 samples, cut to kRows rows, and probe-fw's --out for
// them (run as fast as possible: the same ticks as the live run, since the
// simulation is deterministic).
struct Reference {
  std::string samples;
  std::vector<std::map<std::string, std::string>> rows;  // --out, one map per tick
};

bool make_reference(Reference& ref, std::string& why) {
  const std::string full = temp_path("S_full.csv"), truth = temp_path("T.csv");
  ref.samples = temp_path("S.csv");
  const auto sim = run_tool(PROBE_SIM_BIN, "--scenario case1 --seed 9001 --samples " + full + " --truth " + truth);
  if (sim.code != 0) {
    why = "probe-sim failed: " + sim.err;
    return false;
  }
  if (test_common::run_shell("head -n " + std::to_string(kRows + 1) + " " + full + " > " + ref.samples).code != 0) {
    why = "cannot cut the samples";
    return false;
  }
  const std::string out = temp_path("O.csv");
  const auto fw = run_tool(PROBE_FW_BIN, "--hal sim --samples " + ref.samples + " --calib sim --out " + out);
  if (fw.code != 0) {
    why = "probe-fw --out failed: " + fw.err;
    return false;
  }
  std::ifstream f(out);
  std::string line;
  std::getline(f, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) header.push_back(c);
  }
  while (std::getline(f, line)) {
    std::map<std::string, std::string> row;
    std::stringstream ss(line);
    std::string c;
    size_t i = 0;
    while (std::getline(ss, c, ',')) {
      if (i < header.size()) row[header[i]] = c;
      ++i;
    }
    ref.rows.push_back(row);
  }
  if (ref.rows.size() < kRows - 5) {
    why = "probe-fw --out has " + std::to_string(ref.rows.size()) + " rows";
    return false;
  }
  return true;
}

// Circular difference in centidegrees.
int cdeg_diff(int a, int b) {
  int d = (a - b) % 36000;
  if (d > 18000) d -= 36000;
  if (d < -18000) d += 36000;
  return d;
}

int cdeg_of(const std::string& cell) { return static_cast<int>(std::lround(std::stod(cell) * 100.0)) % 36000; }

uint32_t u32(const uint16_t* r, int at) { return (uint32_t{r[at]} << 16) | r[at + 1]; }

class ModbusPeers : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test_common::have_program("socat")) GTEST_SKIP() << "socat not installed (scripts/setup.sh installs it)";
    std::string why;
    ASSERT_TRUE(make_reference(ref_, why)) << why;
    ASSERT_TRUE(ptys_.start(temp_path("X"), temp_path("Y"), temp_path("socat.log"))) << "socat pty pair did not come up";
  }

  // probe-fw as the slave on end X; stdout/stderr into files.
  void start_probe(int address) {
    fw_out_ = temp_path("fw.out");
    fw_err_ = temp_path("fw.err");
    ASSERT_TRUE(fw_.start({PROBE_FW_BIN, "--hal", "sim", "--samples", ref_.samples, "--calib", "sim", "--rs485", ptys_.a(),
                           "--rs485-mode", "modbus", "--modbus-address", std::to_string(address)},
                          fw_out_, fw_err_));
  }

  std::string fw_stderr() { return test_common::slurp(fw_err_); }

  Reference ref_;
  PtyPair ptys_;
  Process fw_;
  std::string fw_out_, fw_err_;
};

// libmodbus master on end Y.
class Master {
 public:
  Master(const std::string& dev, int slave) {
    ctx_ = modbus_new_rtu(dev.c_str(), 115200, 'N', 8, 1);
    if (ctx_ == nullptr) return;
    modbus_set_slave(ctx_, slave);
    modbus_set_response_timeout(ctx_, 0, 300'000);
    if (modbus_connect(ctx_) != 0) {
      modbus_free(ctx_);
      ctx_ = nullptr;
    }
  }
  ~Master() {
    if (ctx_ != nullptr) {
      modbus_close(ctx_);
      modbus_free(ctx_);
    }
  }
  modbus_t* ctx() { return ctx_; }

 private:
  modbus_t* ctx_ = nullptr;
};

}  // namespace

TEST_F(ModbusPeers, LibmodbusReadsTheMapAndWritesHoldingRegisters) {
  start_probe(17);
  Master m(ptys_.b(), 17);
  ASSERT_NE(m.ctx(), nullptr) << modbus_strerror(errno);

  // Poll the whole input map (one request: one consistent snapshot) until
  // the azimuth is valid (the KF learns over its first ~4.9 s).
  uint16_t r[in::kCount] = {};
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(12);
  int reads = 0, failures = 0;
  bool valid = false;
  while (std::chrono::steady_clock::now() < deadline && fw_.running()) {
    if (modbus_read_input_registers(m.ctx(), 0, in::kCount, r) == in::kCount) {
      ++reads;
      if ((r[in::kStatus] & modbus::status::kAzimuthValid) != 0) {
        valid = true;
        break;
      }
    } else if (reads > 0) {
      ++failures;  // before the first answer the probe may not have opened its end yet
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(valid) << "no valid azimuth after " << reads << " reads (" << failures << " failed)\n" << fw_stderr();
  EXPECT_EQ(failures, 0) << "every request is answered within 300 ms";
  EXPECT_EQ(r[in::kMapVersion], modbus::kRegisterMapVersion);

  // Plausible values, and the same values probe-fw --out has for that tick.
  EXPECT_LT(r[in::kAzimuth], 36000);
  EXPECT_LE(r[in::kInclination], 18000);
  const uint32_t tick = u32(r, in::kTick);
  ASSERT_LT(tick, ref_.rows.size());
  const auto& row = ref_.rows[tick];
  ASSERT_FALSE(row.at("slkf_azimuth_deg").empty()) << "the reference is valid at tick " << tick;
  EXPECT_LE(std::abs(cdeg_diff(r[in::kAzimuth], cdeg_of(row.at("slkf_azimuth_deg")))), 1) << "tick " << tick;
  EXPECT_LE(std::abs(static_cast<int>(r[in::kInclination]) - cdeg_of(row.at("slkf_inclination_deg"))), 1);
  EXPECT_NEAR(static_cast<int16_t>(r[in::kTempA]) / 100.0, std::stod(row.at("a_temp_c")), 0.006);
  EXPECT_NEAR(u32(r, in::kTimeMs), std::stod(row.at("t_s")) * 1000.0, 1.0);
  EXPECT_NE(r[in::kStatus] & modbus::status::kImuAValid, 0);
  EXPECT_NE(r[in::kStatus] & modbus::status::kImuBValid, 0);
  EXPECT_EQ(u32(r, in::kModbusCrcErrors), 0u);
  EXPECT_EQ(u32(r, in::kModbusBadFrames), 0u);
  EXPECT_EQ(u32(r, in::kModbusExceptions), 0u);
  EXPECT_GE(u32(r, in::kModbusRequests) + 1, static_cast<uint32_t>(reads)) << "requests count";

  // The loop runs at 204.8 Hz of wall time: ~205 ticks in a second.
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  uint16_t r2[in::kCount] = {};
  ASSERT_EQ(modbus_read_input_registers(m.ctx(), 0, in::kCount, r2), in::kCount) << modbus_strerror(errno);
  const double dt_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rate_hz = (u32(r2, in::kTick) - tick) / dt_s;
  // Wide enough for a loaded CI host (the schedule is absolute, so a stall is
  // caught up); "as fast as possible" would be ~150x, half speed ~100.
  EXPECT_NEAR(rate_hz, 204.8, 50.0) << "ticks per wall-clock second";
  std::printf("measured: loop %.1f ticks/s of wall time; %d reads to a valid azimuth\n", rate_hz, reads);

  // Round trip of a full-map read (35 registers, 75-byte response) while
  // the loop runs: request → t3.5 → response, plus the pty and scheduling.
  double sum_ms = 0.0, max_ms = 0.0;
  constexpr int kTimed = 20;
  for (int i = 0; i < kTimed; ++i) {
    const auto q0 = std::chrono::steady_clock::now();
    ASSERT_EQ(modbus_read_input_registers(m.ctx(), 0, in::kCount, r2), in::kCount) << modbus_strerror(errno);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - q0).count();
    sum_ms += ms;
    max_ms = std::max(max_ms, ms);
  }
  std::printf("measured: full-map read round trip mean %.2f ms, max %.2f ms (%d reads)\n", sum_ms / kTimed, max_ms,
              kTimed);
  EXPECT_LT(max_ms, 100.0) << "answered within the loop's service, not ticks later";

  // Holding registers: write one, read it back.
  ASSERT_EQ(modbus_write_register(m.ctx(), hold::kDMm, 750), 1) << modbus_strerror(errno);
  uint16_t h[hold::kCount] = {};
  ASSERT_EQ(modbus_read_registers(m.ctx(), 0, hold::kCount, h), hold::kCount);
  EXPECT_EQ(h[hold::kSlaveAddress], 17);
  EXPECT_EQ(h[hold::kBaudCode], 4);
  EXPECT_EQ(h[hold::kDMm], 750);
  // Several at once (FC 16): B 500.0 mgauss, dip 60.00, declination −12.34.
  const uint16_t ref3[3] = {5000, 6000, static_cast<uint16_t>(-1234)};
  ASSERT_EQ(modbus_write_registers(m.ctx(), hold::kBtotalRef, 3, ref3), 3) << modbus_strerror(errno);
  ASSERT_EQ(modbus_read_registers(m.ctx(), hold::kBtotalRef, 3, h), 3);
  EXPECT_EQ(h[0], 5000);
  EXPECT_EQ(h[1], 6000);
  EXPECT_EQ(static_cast<int16_t>(h[2]), -1234);

  // A bad value: exception 03, and nothing changes.
  EXPECT_EQ(modbus_write_register(m.ctx(), hold::kDMm, 0), -1);
  EXPECT_EQ(errno, EMBXILVAL) << modbus_strerror(errno);
  const uint16_t bad3[3] = {5100, 9001, 0};  // dip 90.01: refused, so B stays 500.0 too
  EXPECT_EQ(modbus_write_registers(m.ctx(), hold::kBtotalRef, 3, bad3), -1);
  EXPECT_EQ(errno, EMBXILVAL);
  ASSERT_EQ(modbus_read_registers(m.ctx(), 0, hold::kCount, h), hold::kCount);
  EXPECT_EQ(h[hold::kDMm], 750);
  EXPECT_EQ(h[hold::kBtotalRef], 5000);
  // A bad address: exception 02.
  EXPECT_EQ(modbus_read_input_registers(m.ctx(), in::kCount - 2, 4, r2), -1);
  EXPECT_EQ(errno, EMBXILADD) << modbus_strerror(errno);
  EXPECT_EQ(modbus_write_register(m.ctx(), hold::kCount, 1), -1);
  EXPECT_EQ(errno, EMBXILADD);

  // Diagnostics echo (FC 08 sub 0) as a raw request from libmodbus (which
  // adds the CRC). libmodbus cannot parse FC 08 confirmations (it expects a
  // byte count), so the 8-byte echo is read from the port directly.
  const uint8_t diag[] = {17, 0x08, 0x00, 0x00, 0x5A, 0xC3};
  ASSERT_EQ(modbus_send_raw_request(m.ctx(), diag, sizeof diag), 8);
  uint8_t rsp[16] = {};
  size_t got = 0;
  const int fd = modbus_get_socket(m.ctx());
  const auto echo_deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (got < 8 && std::chrono::steady_clock::now() < echo_deadline) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) == 1) {
      const ssize_t n = ::read(fd, rsp + got, sizeof rsp - got);
      if (n > 0) got += static_cast<size_t>(n);
    }
  }
  ASSERT_EQ(got, 8u);
  EXPECT_EQ(0, std::memcmp(rsp, diag, sizeof diag)) << "Return Query Data echoes the request";
  EXPECT_TRUE(modbus::crc_ok(rsp, 8));

  // Broadcast write: applied, never answered. libmodbus 3.1.6 still waits
  // for a confirmation and so times out; newer versions return at once.
  modbus_set_slave(m.ctx(), MODBUS_BROADCAST_ADDRESS);
  const int brc = modbus_write_register(m.ctx(), hold::kDecimation, 2);
  EXPECT_TRUE(brc == 1 || (brc == -1 && errno == ETIMEDOUT)) << brc << " " << modbus_strerror(errno);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // Another slave address: no answer (timeout).
  modbus_set_slave(m.ctx(), 18);
  EXPECT_EQ(modbus_read_registers(m.ctx(), 0, 1, h), -1);
  EXPECT_EQ(errno, ETIMEDOUT);
  modbus_set_slave(m.ctx(), 17);
  ASSERT_EQ(modbus_read_registers(m.ctx(), hold::kDecimation, 1, h), 1) << modbus_strerror(errno);
  EXPECT_EQ(h[0], 2) << "the broadcast write was carried out";

  // The slave's own counters: 4 exceptions, no CRC or framing errors.
  ASSERT_EQ(modbus_read_input_registers(m.ctx(), 0, in::kCount, r2), in::kCount);
  EXPECT_EQ(u32(r2, in::kModbusExceptions), 4u);
  EXPECT_EQ(u32(r2, in::kModbusCrcErrors), 0u);
  EXPECT_EQ(u32(r2, in::kModbusBadFrames), 0u);
  fw_.stop();
  const std::string err = fw_stderr();
  EXPECT_NE(err.find("modbus: RTU slave 17, 115200 baud 8N1, t1.5 750 us, t3.5 1750 us"), std::string::npos) << err;
  EXPECT_NE(err.find("holding register 2 (D (mm)) = 750"), std::string::npos) << err;
}

TEST_F(ModbusPeers, MbpollReadsInputRegisters) {
  if (!test_common::have_program("mbpoll")) GTEST_SKIP() << "mbpoll not installed (scripts/setup.sh installs it)";
  start_probe(1);
  // mbpoll numbers registers from 1 (-r 1 is PDU address 0); -t 3 input
  // registers; -P none: the line is 8N1 (mbpoll's default parity is even).
  auto poll = [&](std::map<int, long>& regs) {
    const auto res = run_tool("timeout 5 mbpoll", "-m rtu -b 115200 -P none -a 1 -r 1 -c " +
                                                      std::to_string(in::kCount) + " -t 3 -1 -o 1 " + ptys_.b());
    regs.clear();
    std::stringstream ss(res.out);
    std::string line;
    while (std::getline(ss, line)) {
      int n = 0;
      long v = 0;
      if (std::sscanf(line.c_str(), "[%d]: %ld", &n, &v) == 2) regs[n] = v;
    }
    return res.code;
  };
  std::map<int, long> regs;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(12);
  bool valid = false;
  int runs = 0;
  while (std::chrono::steady_clock::now() < deadline && fw_.running()) {
    ++runs;
    if (poll(regs) == 0 && regs.size() == in::kCount &&
        (regs[in::kStatus + 1] & modbus::status::kAzimuthValid) != 0) {
      valid = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  ASSERT_TRUE(valid) << runs << " mbpoll runs, last parsed " << regs.size() << " registers\n" << fw_stderr();
  EXPECT_EQ(regs[in::kMapVersion + 1], modbus::kRegisterMapVersion);
  EXPECT_GE(regs[in::kAzimuth + 1], 0);
  EXPECT_LT(regs[in::kAzimuth + 1], 36000);
  EXPECT_LE(regs[in::kInclination + 1], 18000);
  const uint32_t tick = static_cast<uint32_t>(regs[in::kTick + 1] << 16 | regs[in::kTick + 2]);
  ASSERT_LT(tick, ref_.rows.size());
  EXPECT_LE(std::abs(cdeg_diff(static_cast<int>(regs[in::kAzimuth + 1]),
                               cdeg_of(ref_.rows[tick].at("slkf_azimuth_deg")))), 1);
  // A write through mbpoll (holding register 3 = PDU 2 = D) and a refused one.
  auto w = run_tool("timeout 5 mbpoll", "-m rtu -b 115200 -P none -a 1 -r 3 -t 4 -1 -o 1 " + ptys_.b() + " 650");
  EXPECT_EQ(w.code, 0) << w.out << w.err;
  w = run_tool("timeout 5 mbpoll", "-m rtu -b 115200 -P none -a 1 -r 3 -t 4 -1 -o 1 " + ptys_.b() + " 0");
  EXPECT_NE(w.code, 0);
  EXPECT_NE((w.out + w.err).find("Illegal data value"), std::string::npos) << w.out << w.err;
  const auto r = run_tool("timeout 5 mbpoll", "-m rtu -b 115200 -P none -a 1 -r 3 -c 1 -t 4 -1 -o 1 " + ptys_.b());
  EXPECT_NE(r.out.find("[3]: \t650"), std::string::npos) << r.out;
}

TEST(ModbusCli, BadAddressAndMissingPortAreOneLineAndExitTwo) {
  const std::string samples = temp_path("S.csv");
  ASSERT_EQ(run_tool(PROBE_SIM_BIN, "--scenario case1 --seed 9001 --samples " + samples + " --truth " +
                                        temp_path("T.csv")).code, 0);
  for (const char* bad : {"0", "248", "-1"}) {
    const auto r = run_tool(PROBE_FW_BIN, "--hal sim --samples " + samples +
                                              " --rs485 /dev/null --rs485-mode modbus --modbus-address " + bad);
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.err.find(std::string("--modbus-address ") + bad + ": must be 1..247"), std::string::npos) << r.err;
    EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
  }
  auto r = run_tool(PROBE_FW_BIN, "--hal sim --samples " + samples + " --rs485-mode modbus");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--rs485-mode modbus needs --rs485 PATH"), std::string::npos) << r.err;
  // A plain file is not a serial line: Modbus needs a tty.
  r = run_tool(PROBE_FW_BIN, "--hal sim --samples " + samples + " --rs485 " + samples + " --rs485-mode modbus");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(test_common::count_lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("(modbus)"), std::string::npos) << r.err;
}
