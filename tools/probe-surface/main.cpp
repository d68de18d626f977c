// probe-surface: decodes the probe's RS485 up-link at the surface (DESIGN.md §6, contract).
//   probe-surface --in PATH [--csv OUT.csv] [--surveys OUT.csv] [--wits0 OUT] [--send CMD]...
//                 [--listen] [--timeout S] [--retries N] [--baud N] [--duration S]
// PATH is a plain file (a recorded byte stream, read to EOF), a FIFO, a pty or a
// serial device (raw 8N1 at --baud, read until --duration, SIGINT/SIGTERM or
// hang-up). --send frames a command, writes it to the tty and waits for its
// ack or nack (matched by sequence), retrying on timeout. Output formats and
// exit codes: README.md. Every failure is one line on stderr and a non-zero
// exit: 1 file or device problem, 2 bad arguments, 3 nacked, 4 no reply.
#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "command_text.hpp"
#include "comms/commands.hpp"
#include "comms/frame.hpp"
#include "comms/messages.hpp"
#include "fusion/calibration.hpp"
#include "fusion/wellpath.hpp"
#include "probe/cli_number.hpp"
#include "probe/output_file.hpp"

namespace {

/// Status's calibration identity (extension 1) as one line:
/// "calibration: ok, blob v2 crc32 0x1A2B3C4D, fit A mag 2.250 mgauss accel 0.00021 g, B ...".
std::string calibration_text(const comms::Status& st) {
  using comms::CalibrationState;
  std::string s = std::string("calibration: ") + comms::to_string(st.calibration_state);
  if (st.calibration_state == CalibrationState::kNotReported) return s + " (a probe built before the field)";
  if (st.calibration_state == CalibrationState::kCorrupt) {
    s += std::string(" (") + fusion::calib::to_string(static_cast<fusion::calib::BlobStatus>(st.calibration_reason)) + ")";
  }
  char b[64];
  if (st.calibration_state != CalibrationState::kMissing) {
    if (st.calibration_version != 0) {
      std::snprintf(b, sizeof b, ", blob v%u", static_cast<unsigned>(st.calibration_version));
      s += b;
    }
    std::snprintf(b, sizeof b, "%s crc32 0x%08X", st.calibration_version != 0 ? "" : ",",
                  static_cast<unsigned>(st.calibration_crc32));
    s += b;
  }
  if (st.calibration_state != CalibrationState::kOk) return s + ": identity calibration in use";
  auto part = [&b](float v, const char* what, const char* fmt) {
    if (v == comms::kNoFitQuality) return std::string(" ") + what + " not fitted";
    std::snprintf(b, sizeof b, fmt, static_cast<double>(v));
    return std::string(" ") + what + " " + b;
  };
  for (int u = 0; u < comms::kImuCount; ++u) {
    const comms::CalibrationFit& f = st.calibration_fit[u];
    s += u == 0 ? ", fit A" : ", B";
    s += part(f.mag_residual_rms_mgauss, "mag", "%.3f mgauss");
    s += part(f.accel_residual_rms_g, "accel", "%.5f g");
  }
  return s;
}

constexpr int kExitOk = 0;
constexpr int kExitBadFile = 1;
/// A regular --in file with no good frame in this many bytes is refused.
constexpr uint64_t kMaxBytesWithoutFrame = 1u << 20;
constexpr int kExitUsage = 2;
constexpr int kExitNacked = 3;
constexpr int kExitNoReply = 4;

/// --duration at most 30 days: a field run, not a value whose clock arithmetic overflows.
constexpr double kMaxDurationS = 30.0 * 86400.0;

volatile sig_atomic_t g_stop = 0;
void on_stop_signal(int) { g_stop = 1; }

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}
void fail_line(const std::string& msg) {
  std::fprintf(stderr, "probe-surface: %s\n", one_line(msg).c_str());
}

double d(float v) { return static_cast<double>(v); }

std::optional<speed_t> baud_constant(long baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    default: return std::nullopt;
  }
}

const char* qc_name(comms::QcVerdict v) {
  switch (v) {
    case comms::QcVerdict::kNotChecked: return "not-checked";
    case comms::QcVerdict::kPass: return "pass";
    case comms::QcVerdict::kFail: return "fail";
  }
  return "?";
}

/// health:: bit names in bit order (README.md "Telemetry CSV").
constexpr const char* kHealthNames[] = {
    "imu_a_valid", "imu_b_valid",         "single_imu",  "azimuth_valid", "inclination_valid",
    "mag_disturbed", "shock",             "true_azimuth", "position_valid", "calibration_missing",
    "calibrating", "overrun",             "imu_crc_errors", "non_finite_guarded",
};
static_assert(sizeof kHealthNames / sizeof kHealthNames[0] == 14);

std::string health_text(uint32_t flags) {
  std::string s;
  for (unsigned bit = 0; bit < 14; ++bit) {
    if ((flags & (1u << bit)) == 0) continue;
    if (!s.empty()) s += '|';
    s += kHealthNames[bit];
  }
  return s;
}

/// The output files: written under a temporary name beside the target and
/// renamed onto it only when the run succeeds (probe/output_file.hpp).
using OutFile = probe::OutputFile;

struct Counts {
  uint32_t telemetry = 0, survey = 0, status = 0, event = 0, ack = 0, nack = 0;
  uint32_t malformed = 0;  ///< good frame, payload does not parse as its message id
  uint32_t unknown = 0;    ///< good frame with an id that is not an up-link message
};

class Decoder {
 public:
  OutFile csv, surveys, wits;

  void start_files() {
    if (csv) {
      std::fputs(
          "seq,t_us,tick,azimuth_deg,inclination_deg,gravity_toolface_deg,magnetic_toolface_deg,"
          "rate_x_dps,rate_y_dps,rate_z_dps,w_mag_a,w_mag_b,w_gyro_a,w_gyro_b,w_acc_tangential,"
          "w_acc_ratio_a,w_acc_ratio_b,slf_azimuth_deg,flags,health,azimuth_sigma_deg,inclination_sigma_deg,"
          "gravity_toolface_sigma_deg\n",
          csv.get());
    }
    if (surveys) {
      std::fputs(
          "seq,t_us,station,md_m,inclination_deg,azimuth_deg,azimuth_ref,north_m,east_m,tvd_m,"
          "gtotal_g,btotal_mgauss,dip_deg,gtotal_qc,btotal_qc,dip_qc,requested,dls_deg_30m\n",
          surveys.get());
    }
  }

  void push(const uint8_t* data, size_t n) {
    rx_.feed(data, n, [this](const comms::FrameView& f) { on_frame(f); });
  }

  const comms::RxCounters& rx() const { return rx_.counters(); }
  const Counts& counts() const { return counts_; }

  /// Acks and nacks received and not yet taken by the command sender.
  struct Reply {
    bool ack = false;
    comms::Ack a{};
    comms::Nack n{};
  };
  std::vector<Reply>& replies() { return replies_; }

  /// A few lines: link quality and the latest values. `lines` gets the count.
  std::string view() const {
    const auto& c = rx_.counters();
    char buf[512];
    std::string s;
    std::snprintf(buf, sizeof buf,
                  "link: %" PRIu64 " bytes, frames ok %u, bad %u (cobs %u, crc %u, length %u, version %u, "
                  "overflow %u), seq gaps %u (missed %u, backwards %u)\n",
                  c.bytes, c.frames_ok, c.bad_frames(), c.cobs_errors, c.crc_errors,
                  c.length_errors, c.version_errors, c.overflow_errors, c.seq_gaps,
                  c.frames_missed, c.seq_backwards);
    s += buf;
    std::snprintf(buf, sizeof buf,
                  "messages: telemetry %u, survey %u, status %u, event %u, ack %u, nack %u, "
                  "malformed %u, unknown %u\n",
                  counts_.telemetry, counts_.survey, counts_.status, counts_.event, counts_.ack,
                  counts_.nack, counts_.malformed, counts_.unknown);
    s += buf;
    if (have_tel_) {
      const auto& t = tel_;
      std::snprintf(buf, sizeof buf,
                    "telemetry: t %.3f s, azimuth %.2f deg, inclination %.2f deg, gtf %.2f deg, "
                    "mtf %.2f deg, rates %.2f %.2f %.2f dps, flags 0x%04X %s\n",
                    static_cast<double>(t.t_us) * 1e-6, d(t.azimuth_deg), d(t.inclination_deg),
                    d(t.gravity_toolface_deg), d(t.magnetic_toolface_deg), d(t.rate_dps[0]),
                    d(t.rate_dps[1]), d(t.rate_dps[2]), static_cast<unsigned>(t.flags),
                    health_text(t.flags).c_str());
    } else {
      std::snprintf(buf, sizeof buf, "telemetry: none yet\n");
    }
    s += buf;
    if (have_survey_) {
      const auto& v = survey_;
      std::snprintf(buf, sizeof buf,
                    "survey: station %u, md %.2f m, inclination %.2f deg, azimuth %.2f deg, "
                    "gtotal %.4f g (%s), btotal %.1f mgauss (%s), dip %.2f deg (%s)\n",
                    static_cast<unsigned>(v.station), d(v.md_m), d(v.inclination_deg),
                    d(v.azimuth_deg), d(v.gtotal_g), qc_name(v.gtotal_qc), d(v.btotal_mgauss),
                    qc_name(v.btotal_qc), d(v.dip_deg), qc_name(v.dip_qc));
      s += buf;
    }
    if (have_status_) {
      const auto& st = status_;
      std::snprintf(buf, sizeof buf,
                    "status: build %s, ticks %u, overruns %u, imu crc errors %u/%u, temp %.1f/%.1f C, "
                    "probe rx bad %u, tx dropped %u\n",
                    st.build_version, st.ticks, st.overruns, st.imu[0].crc_errors,
                    st.imu[1].crc_errors, d(st.temp_c[0]), d(st.temp_c[1]), st.rx_bad_frames,
                    st.tx_frames_dropped);
      s += buf;
      s += calibration_text(st) + "\n";
    }
    if (have_event_) {
      std::snprintf(buf, sizeof buf, "event: %s unit %s code %u \"%s\" at %.3f s\n",
                    comms::to_string(event_.kind),
                    event_.unit == 0 ? "A" : (event_.unit == 1 ? "B" : "-"),
                    static_cast<unsigned>(event_.code), event_.text,
                    static_cast<double>(event_.t_us) * 1e-6);
      s += buf;
    }
    return s;
  }

 private:
  void on_frame(const comms::FrameView& f) {
    using comms::MessageId;
    switch (static_cast<MessageId>(f.message_id)) {
      case MessageId::kTelemetry: {
        comms::Telemetry t;
        if (!comms::parse_message(f, t)) break;
        ++counts_.telemetry;
        tel_ = t;
        have_tel_ = true;
        write_telemetry(f.seq, t);
        return;
      }
      case MessageId::kSurvey: {
        comms::Survey v;
        if (!comms::parse_message(f, v)) break;
        ++counts_.survey;
        on_survey(f.seq, v);
        return;
      }
      case MessageId::kStatus: {
        comms::Status st;
        if (!comms::parse_message(f, st)) break;
        ++counts_.status;
        status_ = st;
        have_status_ = true;
        return;
      }
      case MessageId::kEvent: {
        comms::Event e;
        if (!comms::parse_message(f, e)) break;
        ++counts_.event;
        event_ = e;
        have_event_ = true;
        return;
      }
      case MessageId::kAck: {
        comms::Ack a;
        if (!comms::parse_message(f, a)) break;
        ++counts_.ack;
        replies_.push_back({true, a, {}});
        return;
      }
      case MessageId::kNack: {
        comms::Nack n;
        if (!comms::parse_message(f, n)) break;
        ++counts_.nack;
        replies_.push_back({false, {}, n});
        return;
      }
      default:
        ++counts_.unknown;
        return;
    }
    ++counts_.malformed;
  }

  void write_telemetry(uint16_t seq, const comms::Telemetry& t) {
    if (!csv) return;
    FILE* o = csv.get();
    std::fprintf(o, "%u,%llu,%u", static_cast<unsigned>(seq),
                 static_cast<unsigned long long>(t.t_us), t.tick);
    const float fields[] = {t.azimuth_deg,     t.inclination_deg, t.gravity_toolface_deg,
                            t.magnetic_toolface_deg, t.rate_dps[0], t.rate_dps[1],
                            t.rate_dps[2],     t.weight[0],       t.weight[1],
                            t.weight[2],       t.weight[3],       t.weight[4],
                            t.weight[5],       t.weight[6],       t.slf_azimuth_deg};
    for (float v : fields) std::fprintf(o, ",%.9g", d(v));  // %.9g: the float round-trips
    std::fprintf(o, ",%u,%s", t.flags, health_text(t.flags).c_str());
    // 1 sigma: empty where the probe sends none (0: the angle not valid, or
    // a probe whose telemetry has no sigma).
    for (float v : {t.sigma_azimuth_deg, t.sigma_inclination_deg, t.sigma_toolface_deg}) {
      if (v > 0.0f) {
        std::fprintf(o, ",%.9g", d(v));
      } else {
        std::fputs(",", o);
      }
    }
    std::fputs("\n", o);
  }

  void on_survey(uint16_t seq, const comms::Survey& v) {
    namespace wp = fusion::wellpath;
    // DLS: the probe's own (survey flag bit 3: over its stations, in its
    // path's arithmetic), else - a probe built before the field - by minimum
    // curvature from the previous station received (none for the first, or
    // when the depth did not increase).
    std::optional<double> dls;
    const wp::StationD here{d(v.md_m), d(v.inclination_deg), d(v.azimuth_deg)};
    if ((v.flags & comms::survey_flags::kDlsValid) != 0) {
      dls = d(v.dls_deg_30m);
    } else if (have_survey_) {
      const wp::StationD prev{d(survey_.md_m), d(survey_.inclination_deg), d(survey_.azimuth_deg)};
      wp::Step<double> step;
      if (wp::step(wp::Method::kMinimumCurvature, prev, here, step) == wp::Status::kOk)
        dls = step.dls_deg_30m;
    }
    survey_ = v;
    have_survey_ = true;
    const bool position = (v.flags & comms::survey_flags::kPositionValid) != 0;
    const bool true_azi = (v.flags & comms::survey_flags::kTrueAzimuth) != 0;

    if (surveys) {
      FILE* o = surveys.get();
      std::fprintf(o, "%u,%llu,%u,%.9g,%.9g,%.9g,%s,", static_cast<unsigned>(seq),
                   static_cast<unsigned long long>(v.t_us), static_cast<unsigned>(v.station),
                   d(v.md_m), d(v.inclination_deg), d(v.azimuth_deg), true_azi ? "true" : "magnetic");
      if (position)
        std::fprintf(o, "%.9g,%.9g,%.9g,", d(v.north_m), d(v.east_m), d(v.tvd_m));
      else
        std::fputs(",,,", o);
      std::fprintf(o, "%.9g,%.9g,%.9g,%s,%s,%s,%d,", d(v.gtotal_g), d(v.btotal_mgauss),
                   d(v.dip_deg), qc_name(v.gtotal_qc), qc_name(v.btotal_qc), qc_name(v.dip_qc),
                   (v.flags & comms::survey_flags::kRequested) != 0 ? 1 : 0);
      if (dls) std::fprintf(o, "%.4f", *dls);
      std::fputc('\n', o);
    }

    if (wits) {
      FILE* o = wits.get();
      std::fputs("&&\r\n", o);
      std::fprintf(o, "0708%.2f\r\n", d(v.md_m));
      if (position) std::fprintf(o, "0709%.2f\r\n", d(v.tvd_m));
      std::fprintf(o, "0713%.2f\r\n", d(v.inclination_deg));
      std::fprintf(o, "%s%.2f\r\n", true_azi ? "0715" : "0714", d(v.azimuth_deg));
      // The survey message has no toolface: the latest telemetry's gravity
      // toolface, when that telemetry had a valid inclination.
      if (have_tel_ && (tel_.flags & comms::health::kInclinationValid) != 0)
        std::fprintf(o, "0717%.2f\r\n", d(tel_.gravity_toolface_deg));
      if (position) {
        std::fprintf(o, "0718%.2f\r\n", d(v.north_m));
        std::fprintf(o, "0719%.2f\r\n", d(v.east_m));
      }
      if (dls) std::fprintf(o, "0720%.2f\r\n", *dls);
      std::fputs("!!\r\n", o);
      std::fflush(o);  // rig software may tail the file
    }
  }

  comms::FrameReceiver rx_;
  Counts counts_;
  std::vector<Reply> replies_;
  comms::Telemetry tel_{};
  comms::Survey survey_{};
  comms::Status status_{};
  comms::Event event_{};
  bool have_tel_ = false, have_survey_ = false, have_status_ = false, have_event_ = false;
};

/// Redraws the live view in place (stdout is a terminal).
class LiveView {
 public:
  void draw(const std::string& text) {
    if (lines_ > 0) std::printf("\x1b[%dA\x1b[J", lines_);
    // Auto-wrap off while drawing: a long line stays one line, so moving
    // up by the line count returns to the top of the view.
    std::fputs("\x1b[?7l", stdout);
    std::fputs(text.c_str(), stdout);
    std::fputs("\x1b[?7h", stdout);
    std::fflush(stdout);
    lines_ = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  }

 private:
  int lines_ = 0;
};

/// The input: a file read to EOF, or a FIFO/tty that is polled.
struct Input {
  int fd = -1;
  bool tty = false;
  bool polled = false;  ///< poll before reading (anything but a regular file)
  bool regular = false;
  std::string path;
  Input() = default;
  Input(const Input&) = delete;
  Input& operator=(const Input&) = delete;
  ~Input() {
    if (fd >= 0) ::close(fd);
  }
};

/// Open and configure PATH. `read_write`: --send talks back on a tty.
int open_input(const std::string& path, long baud, bool read_write, Input& in) {
  in.path = path;
  // O_NONBLOCK only for talking: a write must never hang on a stuck line.
  in.fd = ::open(path.c_str(), (read_write ? O_RDWR | O_NONBLOCK : O_RDONLY) | O_NOCTTY);
  if (in.fd < 0) {
    fail_line("cannot open " + path + ": " + std::strerror(errno));
    return kExitBadFile;
  }
  struct stat st {};
  if (::fstat(in.fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    fail_line(path + " is a directory, not a byte stream");
    return kExitBadFile;
  }
  in.tty = ::isatty(in.fd) == 1;
  in.regular = S_ISREG(st.st_mode);
  // A FIFO, socket or device is polled (live view, --duration, Ctrl-C);
  // a regular file is read straight to EOF.
  in.polled = !in.regular;
  if (read_write && !in.tty) {
    fail_line("--send needs a tty, pty or serial device to talk to; " + path + " is not one");
    return kExitUsage;
  }
  if (in.tty) {
    termios tio{};
    if (::tcgetattr(in.fd, &tio) != 0) {
      fail_line("cannot read the line settings of " + path + ": " + std::strerror(errno));
      return kExitBadFile;
    }
    ::cfmakeraw(&tio);
    tio.c_cflag |= CREAD | CLOCAL;
    tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
    tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
    tio.c_cc[VMIN] = 0;
    tio.c_cc[VTIME] = 0;
    const speed_t speed = *baud_constant(baud);
    // TCSANOW: keep bytes already waiting in the input queue.
    if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0 ||
        ::tcsetattr(in.fd, TCSANOW, &tio) != 0) {
      fail_line("cannot set " + path + " to raw 8N1 at " + std::to_string(baud) +
                " baud: " + std::strerror(errno));
      return kExitBadFile;
    }
  }
  return kExitOk;
}

using Clock = std::chrono::steady_clock;

/// Reads and decodes; owns the live view and the --duration deadline.
class Session {
 public:
  enum class End { kDone, kUntil, kEof, kStopped, kError };

  Session(Input& in, Decoder& dec, double duration_s) : in_(in), dec_(dec) {
    live_ = ::isatty(STDOUT_FILENO) == 1;
    start_ = Clock::now();
    next_draw_ = start_;
    timed_ = duration_s > 0.0;
    deadline_ = start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timed_ ? duration_s : 0.0));
  }

  /// Read until `done()` holds, `until` passes, the input ends (EOF,
  /// hang-up), --duration passes, or a stop signal.
  End pump(std::optional<Clock::time_point> until, const std::function<bool()>& done) {
    uint8_t buf[4096];
    while (true) {
      if (done && done()) return End::kDone;
      if (g_stop != 0) return End::kStopped;
      const auto now = Clock::now();
      if (timed_ && now >= deadline_) return End::kStopped;
      if (until && now >= *until) return End::kUntil;
      if (live_ && now >= next_draw_) {
        view_.draw(dec_.view());
        next_draw_ = now + std::chrono::seconds(1);
      }
      if (in_.polled || timed_ || until) {
        auto wake = live_ ? next_draw_ : now + std::chrono::milliseconds(200);
        if (timed_) wake = std::min(wake, deadline_);
        if (until) wake = std::min(wake, *until);
        const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(wake - now).count();
        pollfd p{in_.fd, POLLIN, 0};
        const int pr = ::poll(&p, 1, static_cast<int>(std::max<long long>(ms, 1)));
        if (pr < 0) {
          if (errno == EINTR) continue;
          fail_line("cannot poll " + in_.path + ": " + std::strerror(errno));
          return End::kError;
        }
        if (pr == 0) continue;
      }
      const ssize_t n = ::read(in_.fd, buf, sizeof buf);
      if (n > 0) {
        dec_.push(buf, static_cast<size_t>(n));
        // A recording carries a frame every few milliseconds: a file with
        // none in its first MiB is not one, and is read no further.
        if (in_.regular && dec_.rx().frames_ok == 0 && dec_.rx().bytes > kMaxBytesWithoutFrame) {
          fail_line(in_.path + ": no frame in the first " + std::to_string(kMaxBytesWithoutFrame) +
                    " bytes (not a recorded probe byte stream)");
          return End::kError;
        }
        continue;
      }
      // End of file, a FIFO's writer gone, or a tty hang-up (VMIN 0 reads
      // 0 when poll said readable only because of the hang-up).
      if (n == 0) return End::kEof;
      if (errno == EINTR || errno == EAGAIN) continue;
      if (in_.tty && errno == EIO) return End::kEof;  // pty master closed: the peer is gone
      fail_line("cannot read " + in_.path + ": " + std::strerror(errno));
      return End::kError;
    }
  }

  /// Write all of `data` within `timeout` (the fd is non-blocking).
  bool write_all(const uint8_t* data, size_t len, Clock::duration timeout) {
    const auto until = Clock::now() + timeout;
    size_t done = 0;
    while (done < len) {
      const ssize_t n = ::write(in_.fd, data + done, len - done);
      if (n > 0) {
        done += static_cast<size_t>(n);
        continue;
      }
      if (n < 0 && errno != EAGAIN && errno != EINTR) {
        fail_line("cannot write to " + in_.path + ": " + std::strerror(errno));
        return false;
      }
      const auto now = Clock::now();
      if (now >= until) {
        fail_line("cannot write to " + in_.path + ": the line took nothing for " +
                  std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()) + " ms");
        return false;
      }
      pollfd p{in_.fd, POLLOUT, 0};
      const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count();
      ::poll(&p, 1, static_cast<int>(std::max<long long>(ms, 1)));
    }
    return true;
  }

  void final_view() {
    if (live_) {
      view_.draw(dec_.view());
    } else {
      std::fputs(dec_.view().c_str(), stdout);
    }
    std::fflush(stdout);
  }

 private:
  Input& in_;
  Decoder& dec_;
  LiveView view_;
  bool live_ = false;
  bool timed_ = false;
  Clock::time_point start_, next_draw_, deadline_;
};

struct SendOptions {
  std::vector<std::string> commands;  ///< already checked by parse_command_text
  double timeout_s = 1.0;             ///< per attempt
  int retries = 3;                    ///< attempts after the first, on timeout
};

struct SendStats {
  uint32_t frames_sent = 0, acked = 0, nacked = 0, retries = 0, stale = 0;
};

/// Send each command in turn and wait for its reply. kExitOk when all were
/// acked; the exit code (line printed) otherwise.
int send_commands(Session& session, Decoder& dec, const SendOptions& opt, SendStats& stats) {
  const auto timeout = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(opt.timeout_s));
  // A fresh sequence per run (time and pid), so a late reply to an earlier
  // run's command never matches one of ours.
  const auto seed = static_cast<uint64_t>(Clock::now().time_since_epoch().count()) ^
                    (static_cast<uint64_t>(::getpid()) << 16);
  comms::FrameSender sender(static_cast<uint16_t>(seed ^ (seed >> 16) ^ (seed >> 32)));
  // The probe is up once it sends anything (telemetry, or status once a
  // second): wait for that, at most max(--timeout, 1.5 s: more than one
  // status period), so the first attempt is not spent on a port that is
  // still opening (its open flushes the input).
  const uint32_t ok_before = dec.rx().frames_ok;
  session.pump(Clock::now() + std::max<Clock::duration>(timeout, std::chrono::milliseconds(1500)),
               [&] { return dec.rx().frames_ok > ok_before; });
  for (const std::string& text : opt.commands) {
    surface::CommandText ct = surface::parse_command_text(text);
    std::vector<uint16_t> seqs;
    std::optional<Decoder::Reply> reply;
    const int attempts = opt.retries + 1;
    int used = 0;  // attempts made
    Clock::time_point sent_at{};
    for (int attempt = 1; attempt <= attempts && !reply; ++attempt) {
      used = attempt;
      if (attempt > 1) ++stats.retries;
      uint8_t frame[1 + comms::kMaxWireFrame];
      frame[0] = 0x00;  // ends any partial frame the probe's receiver holds
      ct.command.seq = sender.next_seq();
      const comms::EncodeResult r = comms::encode_command(sender, ct.command, frame + 1, sizeof frame - 1);
      if (!r.ok()) {
        fail_line("--send '" + text + "': cannot encode: " + comms::to_string(r.error));
        return kExitUsage;
      }
      seqs.push_back(ct.command.seq);
      sent_at = Clock::now();
      if (!session.write_all(frame, r.size + 1, timeout)) return kExitBadFile;
      ++stats.frames_sent;
      const auto match = [&]() {
        auto& in = dec.replies();
        for (auto it = in.begin(); it != in.end(); ++it) {
          const uint8_t id = it->ack ? it->a.command_id : it->n.command_id;
          const uint16_t seq = it->ack ? it->a.command_seq : it->n.command_seq;
          if (id == static_cast<uint8_t>(ct.command.id) &&
              std::find(seqs.begin(), seqs.end(), seq) != seqs.end()) {
            reply = *it;
            in.erase(it);
            return true;
          }
        }
        stats.stale += static_cast<uint32_t>(in.size());  // replies to someone else's commands
        in.clear();
        return false;
      };
      const Session::End end = session.pump(sent_at + timeout, match);
      if (end == Session::End::kError) return kExitBadFile;
      if (end == Session::End::kEof || end == Session::End::kStopped) {
        if (reply) break;
        fail_line("--send '" + text + "': the line ended before a reply (" +
                  (end == Session::End::kEof ? std::string("hang-up or end of input") : std::string("stopped")) + ")");
        return kExitNoReply;
      }
    }
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - sent_at).count();
    if (!reply) {
      fail_line("--send '" + text + "': no reply after " + std::to_string(attempts) + " attempts of " +
                std::to_string(static_cast<int>(opt.timeout_s * 1000.0)) + " ms");
      return kExitNoReply;
    }
    if (!reply->ack) {
      ++stats.nacked;
      fail_line("nack: " + text + ": " + surface::describe_nack(reply->n));
      return kExitNacked;
    }
    ++stats.acked;
    std::printf("ack: %s: %s (attempt %d of %d, %.1f ms)\n", text.c_str(),
                surface::describe_ack(ct.command, reply->a).c_str(), used, attempts, ms);
    std::fflush(stdout);
  }
  return kExitOk;
}

int run(const std::string& in_path, long baud, double duration_s, const SendOptions& send, bool listen,
        Decoder& dec) {
  Input in;
  const bool sending = !send.commands.empty();
  if (const int rc = open_input(in_path, baud, sending, in); rc != kExitOk) return rc;

  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocked read/poll returns on Ctrl-C
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);

  Session session(in, dec, duration_s);
  int rc = kExitOk;
  SendStats stats;
  if (sending) rc = send_commands(session, dec, send, stats);
  if (!sending || (listen && rc == kExitOk)) {
    if (session.pump(std::nullopt, {}) == Session::End::kError) rc = kExitBadFile;
  }
  session.final_view();
  if (sending) {
    std::printf("commands: %u frames sent, acked %u, nacked %u, retries %u, stale replies %u\n",
                stats.frames_sent, stats.acked, stats.nacked, stats.retries, stats.stale);
    std::fflush(stdout);
  }
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"probe-surface: decode the probe's RS485 up-link at the surface (live view, CSV, WITS Level 0)"};
  std::string in_path, csv_path, surveys_path, wits_path;
  long baud = 115200;
  double duration_s = 0.0;
  app.add_option("--in", in_path, "recorded byte stream (file), FIFO, pty or serial device")->required();
  app.add_option("--csv", csv_path, "telemetry CSV, one row per telemetry frame");
  app.add_option("--surveys", surveys_path, "survey CSV, one row per survey frame");
  app.add_option("--wits0", wits_path, "WITS Level 0 record-07 blocks, one per survey");
  SendOptions send;
  bool listen = false;
  app.add_option("--send", send.commands,
                 std::string("send a command and wait for its ack (repeat for several, in order): ") +
                     surface::command_text_usage())
      ->allow_extra_args(false);  // one command per --send: 'set-md 1' is one argument
  app.add_option("--timeout", send.timeout_s, "--send: seconds to wait for each reply (default 1)")
      ->check(probe::cli::decimal_in(0.01, 60.0));
  app.add_option("--retries", send.retries, "--send: attempts after the first when no reply comes (default 3)")
      ->check(probe::cli::integer_in(0, 20));
  app.add_flag("--listen", listen, "--send: keep decoding after the commands, as without --send");
  app.add_option("--baud", baud, "line rate for a tty (8N1)")
      ->check([](const std::string& s) -> std::string {
        char* end = nullptr;
        const long v = std::strtol(s.c_str(), &end, 10);
        if (end == s.c_str() || *end != '\0' || !baud_constant(v))
          return s + " is not a supported rate (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)";
        return {};
      });
  app.add_option("--duration", duration_s, "stop after S seconds (default: EOF, hang-up or Ctrl-C)")
      ->check(probe::cli::decimal_in(0.0, kMaxDurationS));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    fail_line(std::string(e.what()) + " (see --help)");
    return kExitUsage;
  }
  for (const std::string& text : send.commands) {
    const surface::CommandText ct = surface::parse_command_text(text);
    if (!ct.ok) {
      fail_line("--send " + ct.error);
      return kExitUsage;
    }
  }
  if (listen && send.commands.empty()) {
    fail_line("--listen goes with --send (without --send the stream is always decoded)");
    return kExitUsage;
  }
  try {
    Decoder dec;
    const std::pair<OutFile*, const std::string*> outs[] = {
        {&dec.csv, &csv_path}, {&dec.surveys, &surveys_path}, {&dec.wits, &wits_path}};
    for (const auto& [file, path] : outs) {
      if (path->empty()) continue;
      std::string why;
      if (!file->open(*path, why)) {
        fail_line("cannot write " + *path + ": " + why);
        return kExitBadFile;
      }
    }
    dec.start_files();
    int rc = run(in_path, baud, duration_s, send, listen, dec);
    // Only a run that succeeded puts its files under their names; a failed
    // one leaves the targets as they were.
    for (const auto& [file, path] : outs) {
      if (rc != kExitOk) {
        file->discard();
        continue;
      }
      std::string why;
      if (!file->commit(why)) {
        fail_line("error writing " + *path + ": " + why);
        rc = kExitBadFile;
      }
    }
    return rc;
  } catch (const std::exception& e) {
    fail_line(std::string("internal error: ") + e.what());
    return kExitBadFile;
  }
}
