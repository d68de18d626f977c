// hil-fault-relay: a noisy RS485 line between two pty pairs, for the HIL tests.
//
//   hil-fault-relay --probe PATH_A --surface PATH_B [--seed N] [--corrupt-pct P]
//                   [--drop-pct P] [--drop-first-down N] [--log FILE]
//                   [--tap-up FILE] [--tap-down FILE] [--max-seconds S]
//
// It opens two pty pairs and links their slave names at PATH_A (the probe's
// end) and PATH_B (the surface's end). Bytes read from one master are written
// to the other, and on the way each byte is, independently and from a seeded
// generator per direction, corrupted (XOR with a random non-zero value) with
// probability P_corrupt, or dropped with probability P_drop. --drop-first-down
// drops the first N frames the surface sends (a forced timeout and retry).
// Every fault is logged as "<up|down> <offset> <corrupt|drop>", offsets
// counted in the direction's original byte stream, which --tap-up/--tap-down
// save, so a test can tell exactly which frames the faults touched.
//
// Sequence: wait until both ends are open and the probe has sent its first
// byte (so nothing reaches the probe's pty before the probe has set it raw),
// relay, and when the probe closes its end forward the rest, wait (bounded)
// until the surface has read everything, then close: the surface sees the
// hang-up. Always ends by --max-seconds. Prints the counts on stdout.
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

struct Options {
  std::string probe_path, surface_path, log_path, tap_up_path, tap_down_path;
  uint64_t seed = 1;
  double corrupt_pct = 0.0, drop_pct = 0.0;
  int drop_first_down = 0;
  double max_seconds = 120.0;
};

[[noreturn]] void die(const std::string& msg) {
  std::fprintf(stderr, "hil-fault-relay: %s\n", msg.c_str());
  std::exit(2);
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) die(a + " needs a value");
      return argv[++i];
    };
    auto number = [&](const std::string& v) {
      char* end = nullptr;
      const double d = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0') die(a + ": '" + v + "' is not a number");
      return d;
    };
    if (a == "--probe") o.probe_path = value();
    else if (a == "--surface") o.surface_path = value();
    else if (a == "--seed") o.seed = static_cast<uint64_t>(number(value()));
    else if (a == "--corrupt-pct") o.corrupt_pct = number(value());
    else if (a == "--drop-pct") o.drop_pct = number(value());
    else if (a == "--drop-first-down") o.drop_first_down = static_cast<int>(number(value()));
    else if (a == "--log") o.log_path = value();
    else if (a == "--tap-up") o.tap_up_path = value();
    else if (a == "--tap-down") o.tap_down_path = value();
    else if (a == "--max-seconds") o.max_seconds = number(value());
    else die("unknown option " + a);
  }
  if (o.probe_path.empty() || o.surface_path.empty()) die("--probe PATH and --surface PATH are required");
  return true;
}

/// One pty pair: the master we relay on, the slave name linked for a peer.
struct Pty {
  int master = -1;
  int slave = -1;  ///< kept open only on the surface side (input-queue checks)
  std::string link;
};

Pty make_pty(const std::string& link) {
  Pty p;
  char name[128] = {};
  if (::openpty(&p.master, &p.slave, name, nullptr, nullptr) != 0) die(std::string("openpty: ") + std::strerror(errno));
  termios t{};
  ::tcgetattr(p.slave, &t);
  ::cfmakeraw(&t);  // no echo or line editing even before a peer sets it
  ::tcsetattr(p.slave, TCSANOW, &t);
  ::fcntl(p.master, F_SETFL, ::fcntl(p.master, F_GETFL) | O_NONBLOCK);
  ::unlink(link.c_str());
  if (::symlink(name, link.c_str()) != 0) die("symlink " + link + ": " + std::strerror(errno));
  p.link = link;
  return p;
}

/// True while a peer holds the slave open (the master reports no hang-up).
bool peer_open(int master) {
  pollfd p{master, 0, 0};
  return ::poll(&p, 1, 0) >= 0 && (p.revents & POLLHUP) == 0;
}

/// One direction of the line.
class Direction {
 public:
  Direction(const char* name, uint64_t seed, const Options& o, FILE* log, FILE* tap)
      : name_(name), rng_(seed), corrupt_p_(o.corrupt_pct / 100.0), drop_p_(o.drop_pct / 100.0), log_(log), tap_(tap) {}

  /// Frames (delimiter after ≥ 1 data byte) dropped whole from the start.
  void drop_first_frames(int n) { drop_frames_left_ = n; }

  void take(const uint8_t* data, size_t n) {
    if (tap_ != nullptr) std::fwrite(data, 1, n, tap_);
    for (size_t i = 0; i < n; ++i, ++offset_) {
      uint8_t b = data[i];
      const bool dropping_frame = drop_frames_left_ > 0;
      if (dropping_frame) {
        if (b != 0x00) in_frame_ = true;
        if (b == 0x00 && in_frame_) {
          in_frame_ = false;
          --drop_frames_left_;
        }
        fault("drop");
        ++dropped_;
        continue;
      }
      // Two draws per byte whatever happens, so a byte's fate depends only
      // on its offset and the seed.
      const double u_drop = uniform_(rng_), u_corrupt = uniform_(rng_);
      const auto flip = static_cast<uint8_t>(1 + byte_(rng_));
      if (u_drop < drop_p_) {
        fault("drop");
        ++dropped_;
        continue;
      }
      if (u_corrupt < corrupt_p_) {
        b = static_cast<uint8_t>(b ^ flip);
        fault("corrupt");
        ++corrupted_;
      }
      pending_.push_back(b);
    }
  }
  /// Write what is pending to `fd` (non-blocking); false on a hard error.
  bool flush(int fd) {
    while (!pending_.empty()) {
      const ssize_t w = ::write(fd, pending_.data(), pending_.size());
      if (w > 0) {
        pending_.erase(pending_.begin(), pending_.begin() + w);
        continue;
      }
      if (w < 0 && (errno == EAGAIN || errno == EINTR)) return true;
      return false;
    }
    return true;
  }
  bool idle() const { return pending_.empty(); }
  uint64_t bytes() const { return offset_; }
  uint64_t corrupted() const { return corrupted_; }
  uint64_t dropped() const { return dropped_; }

 private:
  void fault(const char* what) {
    if (log_ != nullptr) std::fprintf(log_, "%s %llu %s\n", name_, static_cast<unsigned long long>(offset_), what);
  }
  const char* name_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::uniform_int_distribution<int> byte_{0, 254};
  double corrupt_p_, drop_p_;
  FILE* log_;
  FILE* tap_;
  std::vector<uint8_t> pending_;
  uint64_t offset_ = 0, corrupted_ = 0, dropped_ = 0;
  int drop_frames_left_ = 0;
  bool in_frame_ = false;
};

FILE* open_out(const std::string& path) {
  if (path.empty()) return nullptr;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) die("cannot write " + path + ": " + std::strerror(errno));
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  parse(argc, argv, o);
  ::signal(SIGPIPE, SIG_IGN);
  FILE* log = open_out(o.log_path);
  FILE* tap_up = open_out(o.tap_up_path);
  FILE* tap_down = open_out(o.tap_down_path);
  Pty a = make_pty(o.probe_path);
  Pty b = make_pty(o.surface_path);
  // The probe's slave is closed here, so its hang-up shows on the master;
  // the surface's stays open (its input queue is checked at the end).
  ::close(a.slave);
  a.slave = -1;
  std::printf("ready %s %s\n", o.probe_path.c_str(), o.surface_path.c_str());
  std::fflush(stdout);

  Direction up("up", o.seed * 2 + 1, o, log, tap_up);
  Direction down("down", o.seed * 2 + 2, o, log, tap_down);
  down.drop_first_frames(o.drop_first_down);
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<int64_t>(o.max_seconds * 1000));
  const char* end_reason = "max-seconds";

  // 1. Wait for the probe to open its end and send (it sets raw mode first).
  bool probe_seen = false, probe_talked = false;
  uint8_t buf[4096];
  while (Clock::now() < deadline) {
    if (!probe_seen) {
      probe_seen = peer_open(a.master);
      if (!probe_seen) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));  // nothing to poll on until it opens
        continue;
      }
    }
    pollfd p[2] = {{a.master, POLLIN, 0}, {b.master, static_cast<short>(up.idle() ? POLLIN : POLLIN | POLLOUT), 0}};
    // Until the probe has talked, the surface's bytes wait in its pty.
    if (!probe_talked) p[1].events = up.idle() ? 0 : POLLOUT;
    const int pr = ::poll(p, 2, 50);
    if (pr < 0 && errno != EINTR) die(std::string("poll: ") + std::strerror(errno));
    bool probe_gone = false;
    if ((p[0].revents & POLLIN) != 0 || (p[0].revents & POLLHUP) != 0) {
      const ssize_t n = ::read(a.master, buf, sizeof buf);
      if (n > 0) {
        probe_talked = true;
        up.take(buf, static_cast<size_t>(n));
      } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
        probe_gone = true;  // EIO: the probe closed its end and nothing is left
      }
    }
    if (probe_talked && (p[1].revents & POLLIN) != 0) {
      const ssize_t n = ::read(b.master, buf, sizeof buf);
      if (n > 0) down.take(buf, static_cast<size_t>(n));
    }
    if (!up.flush(b.master)) die(std::string("write to the surface: ") + std::strerror(errno));
    if (!down.flush(a.master) && errno != EIO) die(std::string("write to the probe: ") + std::strerror(errno));
    if (probe_gone) {
      end_reason = "probe closed";
      break;
    }
  }
  // 2. The rest to the surface, then wait (bounded) until it has read it.
  // A write to the master lands in the tty's flip buffer first and reaches
  // the slave's input queue from a kernel work item, so FIONREAD can read 0
  // for a moment while the last bytes are still in flight; closing then
  // hangs up the line and the kernel discards them (one CI run lost the
  // last frame that way). So the queue must stay empty for 200 ms.
  const auto tail_deadline = std::min(deadline, Clock::now() + std::chrono::seconds(5));
  auto empty_since = Clock::time_point::max();
  while (Clock::now() < tail_deadline) {
    if (!up.flush(b.master)) break;
    int queued = 0;
    const bool empty = up.idle() && ::ioctl(b.slave, FIONREAD, &queued) == 0 && queued == 0;
    if (!empty) {
      empty_since = Clock::time_point::max();
    } else if (empty_since == Clock::time_point::max()) {
      empty_since = Clock::now();
    } else if (Clock::now() - empty_since >= std::chrono::milliseconds(200)) {
      break;
    }
    pollfd p{b.master, POLLOUT, 0};
    ::poll(&p, 1, 10);
  }
  std::printf("end %s\nup bytes %llu corrupted %llu dropped %llu\ndown bytes %llu corrupted %llu dropped %llu\n",
              end_reason, static_cast<unsigned long long>(up.bytes()), static_cast<unsigned long long>(up.corrupted()),
              static_cast<unsigned long long>(up.dropped()), static_cast<unsigned long long>(down.bytes()),
              static_cast<unsigned long long>(down.corrupted()), static_cast<unsigned long long>(down.dropped()));
  std::fflush(stdout);
  for (FILE* f : {log, tap_up, tap_down})
    if (f != nullptr) std::fclose(f);
  ::close(b.slave);
  ::close(b.master);  // the surface sees the hang-up
  ::close(a.master);
  ::unlink(a.link.c_str());
  ::unlink(b.link.c_str());
  return 0;
}
