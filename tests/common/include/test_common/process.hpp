#pragma once
// Child processes for HIL tests (probe-fw, socat, probe-can): started with
// fork/exec, output to files, always reaped. Every wait has a deadline, and
// the destructor kills (SIGTERM, then SIGKILL) what is still running, so a
// failing test never leaves a process behind or hangs.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "test_common/run_tool.hpp"

namespace test_common {

/// Is `name` an executable on PATH?
inline bool have_program(const std::string& name) { return run_shell("command -v " + shell_quote(name)).code == 0; }

class Process {
 public:
  Process() = default;
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process() { stop(); }

  /// Start argv[0] (a path, or a name looked up on PATH) with stdout and
  /// stderr into the given files. False when fork fails.
  bool start(const std::vector<std::string>& argv, const std::string& out_path, const std::string& err_path) {
    pid_ = ::fork();
    if (pid_ < 0) return false;
    if (pid_ == 0) {
      const int o = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (o >= 0) ::dup2(o, 1);
      if (e >= 0) ::dup2(e, 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      ::_exit(127);
    }
    return true;
  }

  bool running() {
    if (pid_ <= 0) return false;
    int st = 0;
    const pid_t r = ::waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      pid_ = -1;
      status_ = st;
      return false;
    }
    return r == 0;
  }

  /// Wait up to `timeout_s` for the process to exit; its exit code, or −1
  /// (still running: it is left running) / −2 (killed by a signal).
  int wait(double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (running()) {
      if (std::chrono::steady_clock::now() >= end) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return exit_code();
  }

  int exit_code() const {
    if (status_ < 0) return -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : -2;
  }

  /// SIGTERM, up to 2 s, then SIGKILL; reaped in every case.
  void stop() {
    if (!running()) return;
    ::kill(pid_, SIGTERM);
    if (wait(2.0) != -1) return;
    ::kill(pid_, SIGKILL);
    int st = 0;
    ::waitpid(pid_, &st, 0);
    status_ = st;
    pid_ = -1;
  }

  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int status_ = -1;
};

/// Wait up to `timeout_s` for `path` to exist.
inline bool wait_for_path(const std::string& path, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  struct stat st {};
  while (::stat(path.c_str(), &st) != 0) {
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

/// A linked pty pair from socat (linux-hal.md §3): bytes written to one end
/// come out of the other. `a` and `b` are the symlinks socat creates.
class PtyPair {
 public:
  bool start(const std::string& a, const std::string& b, const std::string& log) {
    a_ = a;
    b_ = b;
    ::unlink(a.c_str());
    ::unlink(b.c_str());
    if (!proc_.start({"socat", "pty,raw,echo=0,link=" + a, "pty,raw,echo=0,link=" + b}, log, log)) return false;
    return wait_for_path(a, 5.0) && wait_for_path(b, 5.0);
  }
  ~PtyPair() {
    proc_.stop();
    ::unlink(a_.c_str());
    ::unlink(b_.c_str());
  }
  const std::string& a() const { return a_; }
  const std::string& b() const { return b_; }

 private:
  Process proc_;
  std::string a_, b_;
};

}  // namespace test_common
