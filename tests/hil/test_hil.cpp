// HIL over a simulated RS485 line (README.md): probe-fw runs the firmware on
// one end of a pty pair, probe-surface decodes (and commands) on the other.
//   RealtimeCase1ThroughSocat   socat pty pair, a 59 s case1 run paced at
//                               204.8 Hz: every frame arrives, no gaps,
//                               telemetry equals probe-fw --out's slkf, and
//                               commands round-trip.
//   FastRunThroughSocat         unpaced (≈ 150× real time): the probe may
//                               outrun the line, but whatever its queue took
//                               arrives whole, and drops are counted.
//   FaultyLine                  hil-fault-relay corrupts 1 % and drops 0.2 %
//                               of the bytes (seeded): exactly the frames those
//                               bytes touched are lost, at both ends, the
//                               stream resyncs, and commands still round-trip
//                               with retries.
// Every process runs under a deadline and is killed past it.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "comms/frame.hpp"
#include "test_common/process.hpp"
#include "test_common/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kBin = PROBE_BIN_DIR;
const std::string kRelay = HIL_RELAY_BIN;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

bool have_socat() { return test_common::have_program("socat"); }

/// A child process with stdout/stderr in files, waited for with a deadline.
class Proc {
 public:
  Proc(const std::vector<std::string>& argv, const fs::path& out, const fs::path& err) : out_(out), err_(err) {
    start_ = Clock::now();
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(o, 1);
      ::dup2(e, 2);
      const int devnull = ::open("/dev/null", O_RDONLY);
      ::dup2(devnull, 0);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      ::_exit(127);
    }
  }
  Proc(const Proc&) = delete;
  ~Proc() { kill(); }

  /// Exit code, or nullopt (and the process killed) past the deadline.
  std::optional<int> wait(std::chrono::milliseconds timeout) {
    if (done_) return code_;
    const auto until = Clock::now() + timeout;
    while (true) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        done_ = true;
        elapsed_ = Clock::now() - start_;
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return code_;
      }
      if (Clock::now() >= until) {
        kill();
        return std::nullopt;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // polling waitpid, bounded above
    }
  }
  void signal(int sig) {
    if (!done_ && pid_ > 0) ::kill(pid_, sig);
  }
  void kill() {
    if (done_ || pid_ <= 0) return;
    ::kill(-pid_, SIGKILL);
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    done_ = true;
    code_ = std::nullopt;
  }
  std::string out() const { return slurp(out_); }
  std::string err() const { return slurp(err_); }
  double elapsed_s() const { return std::chrono::duration<double>(elapsed_).count(); }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  fs::path out_, err_;
  bool done_ = false;
  std::optional<int> code_;
  Clock::time_point start_;
  Clock::duration elapsed_{};
};

/// Poll until `pred` holds or the timeout passes.
template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

/// Named unsigned numbers of a summary line: "frames ok 12, bad 0 (...)".
uint64_t field(const std::string& text, const std::string& pattern) {
  std::smatch m;
  const std::regex re(pattern);
  if (!std::regex_search(text, m, re)) {
    ADD_FAILURE() << "no '" << pattern << "' in:\n" << text;
    return 0;
  }
  return std::stoull(m[1].str());
}

/// case1 samples, cut to the first `seconds` (0: all). Built once per test.
fs::path case1_samples(const fs::path& dir, double seconds) {
  const fs::path s = dir / "S_full.csv", t = dir / "T.csv";
  Proc sim({kBin + "/probe-sim", "--scenario", "case1", "--seed", "9001", "--samples", s.string(), "--truth",
            t.string()},
           dir / "sim.out", dir / "sim.err");
  const auto rc = sim.wait(std::chrono::seconds(60));
  EXPECT_EQ(rc, std::optional<int>(0)) << sim.err();
  if (seconds <= 0) return s;
  const fs::path cut = dir / "S.csv";
  std::ifstream in(s);
  std::ofstream out(cut);
  std::string line;
  std::getline(in, line);
  out << line << "\n";
  while (std::getline(in, line)) {
    if (std::strtod(line.c_str(), nullptr) > seconds) break;
    out << line << "\n";
  }
  return cut;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

struct CsvTable {
  std::map<std::string, size_t> col;
  std::vector<std::vector<std::string>> rows;
};
CsvTable read_csv(const fs::path& p) {
  CsvTable t;
  std::ifstream f(p);
  std::string line;
  if (!std::getline(f, line)) return t;
  const auto head = split(line);
  for (size_t i = 0; i < head.size(); ++i) t.col[head[i]] = i;
  while (std::getline(f, line)) t.rows.push_back(split(line));
  return t;
}

/// Every telemetry row equals probe-fw --out's slkf at the same tick. Returns
/// the number of rows checked.
size_t check_telemetry_against_out(const fs::path& tel_csv, const fs::path& out_csv) {
  const CsvTable tel = read_csv(tel_csv), out = read_csv(out_csv);
  EXPECT_FALSE(tel.rows.empty());
  std::map<int64_t, size_t> by_us;  // --out t_s in µs → row
  const size_t t_col = out.col.at("t_s"), az = out.col.at("slkf_azimuth_deg"), inc = out.col.at("slkf_inclination_deg");
  for (size_t i = 0; i < out.rows.size(); ++i)
    by_us[std::llround(std::strtod(out.rows[i][t_col].c_str(), nullptr) * 1e6)] = i;
  size_t checked = 0;
  long prev_seq = -1;
  for (const auto& r : tel.rows) {
    const long seq = std::stol(r[tel.col.at("seq")]);
    EXPECT_GT(seq, prev_seq);
    prev_seq = seq;
    const int64_t t_us = std::stoll(r[tel.col.at("t_us")]);
    auto it = by_us.lower_bound(t_us - 100);  // ticks are 4883 µs apart; --out prints 9 digits
    if (it == by_us.end() || std::llabs(it->first - t_us) > 100) {
      ADD_FAILURE() << "telemetry at t_us " << t_us << " has no --out row";
      continue;
    }
    const auto& o = out.rows[it->second];
    const bool valid = (std::stoul(r[tel.col.at("flags")]) & 0x8u) != 0;
    EXPECT_EQ(valid, !o[az].empty()) << "t_us " << t_us;
    if (valid && !o[az].empty()) {
      // --out prints 4 decimals; telemetry carries the float itself.
      EXPECT_NEAR(std::stod(r[tel.col.at("azimuth_deg")]), std::stod(o[az]), 5.1e-5) << "t_us " << t_us;
      EXPECT_NEAR(std::stod(r[tel.col.at("inclination_deg")]), std::stod(o[inc]), 5.1e-5) << "t_us " << t_us;
    }
    ++checked;
  }
  return checked;
}

// True once process `pid` holds `path` (a pty link) open. probe-surface
// flushes its tty when it opens it (TCIOFLUSH, hal/linux serial.cpp), so a
// frame written before that is gone: start the probe only after this.
bool has_open(pid_t pid, const fs::path& path) {
  std::error_code ec;
  const fs::path target = fs::canonical(path, ec);
  if (ec) return false;
  for (const auto& fd : fs::directory_iterator(fs::path("/proc") / std::to_string(pid) / "fd", ec)) {
    std::error_code e2;
    if (fs::read_symlink(fd.path(), e2) == target) return true;
  }
  return false;
}

fs::path start_socat(const fs::path& dir, std::unique_ptr<Proc>& socat) {
  // -T 3: socat ends 3 s after the last byte (the probe's exit), closing both
  // masters, so probe-surface sees the hang-up and finishes.
  socat = std::make_unique<Proc>(
      std::vector<std::string>{"socat", "-d", "-d", "-T", "3", "pty,raw,echo=0,link=" + (dir / "A").string(),
                               "pty,raw,echo=0,link=" + (dir / "B").string()},
      dir / "socat.out", dir / "socat.err");
  EXPECT_TRUE(eventually([&] { return fs::exists(dir / "A") && fs::exists(dir / "B"); }, std::chrono::seconds(5)))
      << socat->err();
  return dir;
}

// ---- (a) a clean line ---------------------------------------------------------

TEST(Hil, RealtimeCase1ThroughSocat) {
  if (!have_socat()) GTEST_SKIP() << "socat not installed (scripts/setup.sh installs it): pty-pair HIL skipped";
  const fs::path dir = test_common::fresh_dir("realtime");
  const fs::path samples = case1_samples(dir, 0);
  std::unique_ptr<Proc> socat;
  start_socat(dir, socat);

  Proc surface({kBin + "/probe-surface", "--in", (dir / "B").string(), "--csv", (dir / "tel.csv").string(),
                "--surveys", (dir / "sv.csv").string(), "--send", "ping", "--send", "set-md 1234.5", "--send",
                "survey", "--send", "read-config d_m", "--listen", "--duration", "120"},
               dir / "surface.out", dir / "surface.err");
  ASSERT_TRUE(eventually([&] { return has_open(surface.pid(), dir / "B"); }, std::chrono::seconds(10)))
      << "probe-surface did not open its end of the line";
  Proc fw({kBin + "/probe-fw", "--hal", "sim", "--samples", samples.string(), "--calib", "sim", "--rs485", (dir / "A").string(),
           "--realtime", "--out", (dir / "O.csv").string()},
          dir / "fw.out", dir / "fw.err");
  const auto fw_rc = fw.wait(std::chrono::seconds(100));
  ASSERT_EQ(fw_rc, std::optional<int>(0)) << fw.err();
  const auto s_rc = surface.wait(std::chrono::seconds(20));
  ASSERT_EQ(s_rc, std::optional<int>(0)) << surface.err() << surface.out();
  socat->wait(std::chrono::seconds(5));

  const std::string fo = fw.out(), so = surface.out();
  std::printf("probe-fw (%.1f s wall): %s", fw.elapsed_s(), fo.substr(fo.find("link:")).c_str());
  std::printf("probe-surface:\n%s", so.c_str());
  // --realtime paces 59 s of data (plus ~0.9 s of boot ticks) to the wall clock.
  EXPECT_GT(fw.elapsed_s(), 58.0);
  EXPECT_LT(fw.elapsed_s(), 75.0);

  const uint64_t queued = field(fo, R"(link: queued (\d+) frames)");
  const uint64_t telemetry = field(fo, R"(\(telemetry (\d+),)");
  EXPECT_EQ(field(fo, R"(tx dropped (\d+) frames)"), 0u);
  EXPECT_EQ(field(fo, R"(left (\d+) B)"), 0u);
  EXPECT_EQ(field(fo, R"(commands acked (\d+))"), 4u);
  EXPECT_GE(telemetry, 1500u);  // 12084 ticks / 8
  // Every frame the probe queued was decoded, in sequence.
  EXPECT_EQ(field(so, R"(frames ok (\d+))"), queued);
  EXPECT_EQ(field(so, R"(frames ok \d+, bad (\d+))"), 0u);
  EXPECT_EQ(field(so, R"(seq gaps (\d+))"), 0u);
  EXPECT_EQ(field(so, R"(backwards (\d+))"), 0u);
  EXPECT_EQ(field(so, R"(messages: telemetry (\d+))"), telemetry);
  EXPECT_EQ(field(so, R"(acked (\d+), nacked)"), 4u);
  EXPECT_NE(so.find("ack: set-md 1234.5: seq"), std::string::npos);
  EXPECT_NE(so.find("d_m = 0.6"), std::string::npos);
  // Values: the telemetry is probe-fw --out's SL-KF, tick for tick.
  EXPECT_EQ(check_telemetry_against_out(dir / "tel.csv", dir / "O.csv"), telemetry);
  // take-survey's row (requested), and the station set-md started if the
  // loop found its still window before the run ended (not requested; the
  // first station of the path, tied on at tvd = md).
  const CsvTable sv = read_csv(dir / "sv.csv");
  ASSERT_GE(sv.rows.size(), 1u);
  ASSERT_LE(sv.rows.size(), 2u);
  int requested = 0;
  for (const auto& row : sv.rows) {
    EXPECT_EQ(row[sv.col.at("md_m")], "1234.5");
    if (row[sv.col.at("requested")] == "1") {
      ++requested;
    } else {
      EXPECT_EQ(row[sv.col.at("tvd_m")], "1234.5");
      EXPECT_EQ(row[sv.col.at("north_m")], "0");
    }
  }
  EXPECT_EQ(requested, 1);
  fs::remove_all(dir);
}

TEST(Hil, FastRunThroughSocat) {
  if (!have_socat()) GTEST_SKIP() << "socat not installed (scripts/setup.sh installs it): pty-pair HIL skipped";
  const fs::path dir = test_common::fresh_dir("fast");
  const fs::path samples = case1_samples(dir, 0);
  std::unique_ptr<Proc> socat;
  start_socat(dir, socat);
  Proc surface({kBin + "/probe-surface", "--in", (dir / "B").string(), "--csv", (dir / "tel.csv").string(),
                "--duration", "60"},
               dir / "surface.out", dir / "surface.err");
  ASSERT_TRUE(eventually([&] { return has_open(surface.pid(), dir / "B"); }, std::chrono::seconds(10)))
      << "probe-surface did not open its end of the line";
  Proc fw({kBin + "/probe-fw", "--hal", "sim", "--samples", samples.string(), "--calib", "sim", "--rs485", (dir / "A").string(),
           "--out", (dir / "O.csv").string()},
          dir / "fw.out", dir / "fw.err");
  ASSERT_EQ(fw.wait(std::chrono::seconds(60)), std::optional<int>(0)) << fw.err();
  ASSERT_EQ(surface.wait(std::chrono::seconds(20)), std::optional<int>(0)) << surface.err();
  socat->wait(std::chrono::seconds(5));
  const std::string fo = fw.out(), so = surface.out();
  std::printf("probe-fw (%.2f s wall): %s", fw.elapsed_s(), fo.substr(fo.find("link:")).c_str());
  std::printf("probe-surface:\n%s", so.c_str());
  const uint64_t queued = field(fo, R"(link: queued (\d+) frames)");
  const uint64_t dropped = field(fo, R"(tx dropped (\d+) frames)");
  // The probe never blocked on the line (it ran far faster than 204.8 Hz),
  // never tore a frame, and everything its queue accepted arrived.
  EXPECT_LT(fw.elapsed_s(), 30.0);
  EXPECT_EQ(field(so, R"(frames ok \d+, bad (\d+))"), 0u);
  // "queued" counts the frames the TX queue accepted; a dropped frame was
  // refused at the queue (full under a slow reader) and is counted apart.
  EXPECT_EQ(field(so, R"(frames ok (\d+))"), queued);
  // Each drop is a skipped sequence number (unless it was the very last frame).
  EXPECT_LE(field(so, R"(missed (\d+))"), dropped);
  EXPECT_GE(field(so, R"(missed (\d+))") + 2, dropped);
  check_telemetry_against_out(dir / "tel.csv", dir / "O.csv");
  fs::remove_all(dir);
}

// ---- (b) a faulty line --------------------------------------------------------

/// Frame candidates of a byte stream: [begin, delimiter] offsets.
struct Candidate {
  uint64_t begin, delim;
  bool empty() const { return delim == begin; }
};
std::vector<Candidate> candidates(const std::string& bytes) {
  std::vector<Candidate> c;
  uint64_t begin = 0;
  for (uint64_t i = 0; i < bytes.size(); ++i) {
    if (static_cast<uint8_t>(bytes[i]) == 0) {
      c.push_back({begin, i});
      begin = i + 1;
    }
  }
  return c;
}

/// Which non-empty candidates the faults at `offsets` touch: the one holding
/// the byte, and when the byte is a delimiter, the next one too (a damaged
/// or missing delimiter merges two candidates).
std::set<size_t> touched(const std::vector<Candidate>& c, const std::vector<uint64_t>& offsets) {
  std::set<size_t> t;
  for (uint64_t off : offsets) {
    size_t lo = 0, hi = c.size();
    while (lo < hi) {  // first candidate whose delimiter is ≥ off
      const size_t mid = (lo + hi) / 2;
      if (c[mid].delim < off) lo = mid + 1; else hi = mid;
    }
    if (lo >= c.size()) continue;  // after the last delimiter: no frame to spoil
    t.insert(lo);
    if (c[lo].delim == off && lo + 1 < c.size()) t.insert(lo + 1);
  }
  std::set<size_t> frames;
  for (size_t i : t)
    if (!c[i].empty()) frames.insert(i);
  return frames;
}

TEST(Hil, FaultyLine) {
  const fs::path dir = test_common::fresh_dir("faulty");
  const fs::path samples = case1_samples(dir, 20.0);  // 20 s of case1, paced
  Proc relay({kRelay, "--probe", (dir / "A").string(), "--surface", (dir / "B").string(), "--seed", "42",
              "--corrupt-pct", "1", "--drop-pct", "0.2", "--drop-first-down", "1", "--log",
              (dir / "faults.txt").string(), "--tap-up", (dir / "up.bin").string(), "--tap-down",
              (dir / "down.bin").string(), "--max-seconds", "90"},
             dir / "relay.out", dir / "relay.err");
  ASSERT_TRUE(eventually([&] { return relay.out().find("ready") != std::string::npos; }, std::chrono::seconds(5)))
      << relay.err();
  const std::vector<std::string> commands = {"ping", "set-md 1234.5", "set-ref 56125 70.1 14.2",
                                             "read-config dip_deg", "survey", "set-d 0.65"};
  std::vector<std::string> sargs = {kBin + "/probe-surface", "--in", (dir / "B").string(), "--csv",
                                    (dir / "tel.csv").string(), "--listen", "--timeout", "0.5", "--retries", "8",
                                    "--duration", "100"};
  for (const auto& c : commands) {
    sargs.push_back("--send");
    sargs.push_back(c);
  }
  Proc surface(sargs, dir / "surface.out", dir / "surface.err");
  ASSERT_TRUE(eventually([&] { return has_open(surface.pid(), dir / "B"); }, std::chrono::seconds(10)))
      << "probe-surface did not open its end of the line";
  Proc fw({kBin + "/probe-fw", "--hal", "sim", "--samples", samples.string(), "--calib", "sim", "--rs485", (dir / "A").string(),
           "--realtime", "--out", (dir / "O.csv").string()},
          dir / "fw.out", dir / "fw.err");
  ASSERT_EQ(fw.wait(std::chrono::seconds(60)), std::optional<int>(0)) << fw.err();
  ASSERT_EQ(relay.wait(std::chrono::seconds(15)), std::optional<int>(0)) << relay.err();
  ASSERT_EQ(surface.wait(std::chrono::seconds(15)), std::optional<int>(0)) << surface.err() << surface.out();
  const std::string fo = fw.out(), so = surface.out(), ro = relay.out();
  std::printf("relay:\n%sprobe-fw (%.1f s wall): %s", ro.c_str(), fw.elapsed_s(), fo.substr(fo.find("link:")).c_str());
  std::printf("probe-surface:\n%s", so.c_str());
  EXPECT_NE(ro.find("end probe closed"), std::string::npos);

  // Faults by direction, as offsets in the original streams.
  std::vector<uint64_t> up_faults, down_faults;
  {
    std::ifstream f(dir / "faults.txt");
    std::string dirn, what;
    uint64_t off = 0;
    while (f >> dirn >> off >> what) (dirn == "up" ? up_faults : down_faults).push_back(off);
  }
  const std::string up = slurp(dir / "up.bin"), down = slurp(dir / "down.bin");
  ASSERT_EQ(up.size(), field(ro, R"(up bytes (\d+))"));
  // ≈ 1.2 % of ~45 kB: the line really was noisy.
  EXPECT_GT(up_faults.size(), up.size() / 200);

  // Up-link: exactly the untouched frames arrive; the skipped sequence
  // numbers are exactly the touched frames (and any probe TX drops).
  const auto up_c = candidates(up);
  const auto up_lost = touched(up_c, up_faults);
  std::vector<uint16_t> seqs;  // sequence of each non-empty candidate, from the clean tap
  comms::FrameReceiver clean;
  size_t frames_total = 0;
  for (size_t i = 0; i < up_c.size(); ++i) {
    if (up_c[i].empty()) continue;
    ++frames_total;
    bool good = false;
    for (uint64_t k = up_c[i].begin; k <= up_c[i].delim; ++k) good = clean.push(static_cast<uint8_t>(up[k]));
    ASSERT_TRUE(good) << "the tap holds what the probe sent, so every frame in it is good";
    if (up_lost.count(i) == 0) seqs.push_back(clean.frame().seq);
  }
  uint64_t missed = 0;
  for (size_t k = 1; k < seqs.size(); ++k) missed += static_cast<uint16_t>(seqs[k] - seqs[k - 1] - 1);
  const uint64_t tx_dropped = field(fo, R"(tx dropped (\d+) frames)");
  EXPECT_EQ(tx_dropped, 0u);
  EXPECT_EQ(field(so, R"(frames ok (\d+))"), frames_total - up_lost.size());
  EXPECT_EQ(field(so, R"(missed (\d+))"), missed);
  EXPECT_GE(field(so, R"(frames ok \d+, bad (\d+))"), 1u);
  EXPECT_EQ(field(so, R"(backwards (\d+))"), 0u);
  std::printf("up-link: %zu frames sent, %zu touched by %zu faults, %llu sequence numbers missed at the surface\n",
              frames_total, up_lost.size(), up_faults.size(), static_cast<unsigned long long>(missed));

  // Down-link: the probe decoded exactly the untouched command frames and
  // counted the damaged ones as bad frames.
  const auto down_c = candidates(down);
  const auto down_lost = touched(down_c, down_faults);
  size_t down_frames = 0;
  for (const auto& c : down_c) down_frames += c.empty() ? 0 : 1;
  EXPECT_EQ(field(fo, R"(rx \d+ B, frames ok (\d+))"), down_frames - down_lost.size());
  // The first command frame was dropped whole (--drop-first-down): no bad
  // frame for it, but a retry. Any other touched frame is a bad frame.
  EXPECT_GE(field(so, R"(retries (\d+))"), 1u);
  if (down_lost.size() > 1) {
    EXPECT_GE(field(fo, R"(frames ok \d+, bad (\d+))"), 1u);
  }
  std::printf("down-link: %zu command frames, %zu lost (%zu faults)\n", down_frames, down_lost.size(),
              down_faults.size());

  // Every command round-tripped.
  EXPECT_EQ(field(so, R"(acked (\d+), nacked)"), commands.size());
  for (const auto& c : commands) EXPECT_NE(so.find("ack: " + c + ": seq"), std::string::npos) << c;
  EXPECT_NE(so.find("dip_deg = 70.1"), std::string::npos);
  // A command whose ack was lost is applied again on the retry: the probe
  // acks at least as many as the surface saw.
  EXPECT_GE(field(fo, R"(commands acked (\d+))"), commands.size());
  // The frames that did arrive carry the right values.
  check_telemetry_against_out(dir / "tel.csv", dir / "O.csv");
  fs::remove_all(dir);
}

}  // namespace
