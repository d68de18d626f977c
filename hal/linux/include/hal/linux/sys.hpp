#pragma once
// The system-call seam of the Linux backend. Every backend in hal/linux takes
// a Sys& and calls the kernel only through it, so tests inject a fake that
// records each call with its bytes and scripts the answers (this machine has
// no spidev, GPIO or CAN: linux-hal.md "Checked here"). The real
// implementation is a one-line forward per call.
//
// Convention: each call behaves like its libc namesake: it returns what libc
// returns (-1 on failure, `if_nametoindex` 0) and leaves the reason in errno.
// A fake sets errno the same way, so the backends have one error path.
//
// Namespace note: `linux` is a predefined macro in GNU C++ modes, so the
// backend lives in hal::linux_io, never hal::linux.
#include <poll.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <termios.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace hal::linux_io {

class Sys {
 public:
  virtual ~Sys() = default;

  virtual int open(const char* path, int flags) = 0;
  virtual int close(int fd) = 0;
  /// Every ioctl this backend uses takes a pointer argument.
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
  virtual ssize_t read(int fd, void* buf, size_t len) = 0;
  virtual ssize_t write(int fd, const void* buf, size_t len) = 0;
  /// ppoll() with a relative timeout in nanoseconds (< 0: wait forever).
  /// Nanoseconds rather than poll()'s milliseconds: the serial and CAN reads
  /// take microsecond timeouts from the hal:: interfaces.
  virtual int poll(struct pollfd* fds, nfds_t nfds, int64_t timeout_ns) = 0;

  virtual int socket(int domain, int type, int protocol) = 0;
  virtual int bind(int fd, const struct sockaddr* addr, socklen_t len) = 0;
  virtual int setsockopt(int fd, int level, int name, const void* value, socklen_t len) = 0;
  virtual unsigned if_nametoindex(const char* name) = 0;

  virtual int tcgetattr(int fd, struct termios* t) = 0;
  virtual int tcsetattr(int fd, int action, const struct termios* t) = 0;
  virtual int tcflush(int fd, int queue) = 0;
  virtual int tcdrain(int fd) = 0;

  /// The process's real system calls.
  static Sys& real();
};

/// "No such file or directory" for an errno value (strerror, thread-safe).
std::string errno_text(int err);

/// An owned file descriptor closed through its Sys on destruction.
class Fd {
 public:
  Fd() = default;
  Fd(Sys& sys, int fd) : sys_(&sys), fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  Fd(Fd&& o) noexcept : sys_(o.sys_), fd_(o.fd_) { o.fd_ = -1; }
  Fd& operator=(Fd&& o) noexcept {
    if (this != &o) {
      reset();
      sys_ = o.sys_;
      fd_ = o.fd_;
      o.fd_ = -1;
    }
    return *this;
  }
  ~Fd() { reset(); }
  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  void reset() {
    if (fd_ >= 0 && sys_ != nullptr) sys_->close(fd_);
    fd_ = -1;
  }

 private:
  Sys* sys_ = nullptr;
  int fd_ = -1;
};

}  // namespace hal::linux_io
