#pragma once
// The tests' one way to run a program to its end, as a user would (through
// /bin/sh), capturing its exit code, stdout and stderr. The output goes to
// files in the running test's folder under TEST_TMPDIR (temp_dir.hpp), a pair
// per run, unless the caller names them. A program that runs beside the test
// (probe-fw on a link, socat) is a test_common::Process (process.hpp).
#include <sys/wait.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "test_common/temp_dir.hpp"

namespace test_common {

struct ToolResult {
  int code = -1;  ///< the exit status; 128 + the signal's number when one ended it
  std::string out, err;
};

/// Where a run's stdout and stderr go; empty: a pair of files in the running
/// test's folder.
struct Capture {
  std::string out, err;
};

/// A file's bytes; empty when it cannot be read.
inline std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// `s` as one word of the shell, whatever it holds.
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// Runs `command`, shell text (its quoting, redirections and pipes are the
/// caller's), with stdout and stderr into `files`.
inline ToolResult run_shell(const std::string& command, Capture files = {}) {
  if (files.out.empty() || files.err.empty()) {
    static std::atomic<int> runs{0};
    const std::string stem = "run" + std::to_string(runs++);
    files.out = temp_path(stem + ".stdout");
    files.err = temp_path(stem + ".stderr");
  }
  // A group, so that a redirection of the command's own stays its own.
  const std::string line = "{ " + command + "\n} >" + shell_quote(files.out) + " 2>" + shell_quote(files.err);
  const int status = std::system(line.c_str());
  ToolResult r;
  if (status != -1) r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(files.out);
  r.err = slurp(files.err);
  return r;
}

/// Runs program `bin` with `args`, both shell text (`bin` may carry a prefix:
/// "timeout 10 " + PROBE_CAN_BIN).
inline ToolResult run_tool(const std::string& bin, const std::string& args, Capture files = {}) {
  return run_shell(bin + " " + args, std::move(files));
}

/// Runs program `bin` with `args`, each one word whatever it holds.
inline ToolResult run_tool(const std::string& bin, const std::vector<std::string>& args, Capture files = {}) {
  std::string line = shell_quote(bin);
  for (const auto& a : args) line += " " + shell_quote(a);
  return run_shell(line, std::move(files));
}

inline size_t count_lines(const std::string& s) {
  size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace test_common
