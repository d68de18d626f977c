#include "hal/linux/sys.hpp"

#include <fcntl.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace hal::linux_io {

namespace {

class RealSys final : public Sys {
 public:
  int open(const char* path, int flags) override { return ::open(path, flags); }
  int close(int fd) override { return ::close(fd); }
  int ioctl(int fd, unsigned long request, void* arg) override { return ::ioctl(fd, request, arg); }
  ssize_t read(int fd, void* buf, size_t len) override { return ::read(fd, buf, len); }
  ssize_t write(int fd, const void* buf, size_t len) override { return ::write(fd, buf, len); }
  int poll(struct pollfd* fds, nfds_t nfds, int64_t timeout_ns) override {
    if (timeout_ns < 0) return ::ppoll(fds, nfds, nullptr, nullptr);
    struct timespec ts {};
    ts.tv_sec = static_cast<time_t>(timeout_ns / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(timeout_ns % 1'000'000'000);
    return ::ppoll(fds, nfds, &ts, nullptr);
  }
  int socket(int domain, int type, int protocol) override { return ::socket(domain, type, protocol); }
  int bind(int fd, const struct sockaddr* addr, socklen_t len) override { return ::bind(fd, addr, len); }
  int setsockopt(int fd, int level, int name, const void* value, socklen_t len) override {
    return ::setsockopt(fd, level, name, value, len);
  }
  unsigned if_nametoindex(const char* name) override { return ::if_nametoindex(name); }
  int tcgetattr(int fd, struct termios* t) override { return ::tcgetattr(fd, t); }
  int tcsetattr(int fd, int action, const struct termios* t) override { return ::tcsetattr(fd, action, t); }
  int tcflush(int fd, int queue) override { return ::tcflush(fd, queue); }
  int tcdrain(int fd) override { return ::tcdrain(fd); }
};

}  // namespace

Sys& Sys::real() {
  static RealSys sys;
  return sys;
}

std::string errno_text(int err) {
  char buf[128];
  // GNU strerror_r returns the message (maybe not in buf); XSI returns int.
  // _GNU_SOURCE is on with g++/glibc, so this is the GNU variant.
  const char* msg = ::strerror_r(err, buf, sizeof buf);
  return msg != nullptr ? std::string(msg) : std::string("errno ") + std::to_string(err);
}

}  // namespace hal::linux_io
