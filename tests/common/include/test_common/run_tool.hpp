#pragma once
// Run a built tool as a user would (through the shell) and capture its exit
// code, stdout and stderr. Files are named per test and process: ctest runs
// each TEST in its own process, in parallel.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace test_common {

struct ToolResult {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// A temporary path unique to this test and process.
inline std::string temp_path(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string test = info != nullptr ? info->name() : "suite";
  return ::testing::TempDir() + test + "_" + std::to_string(getpid()) + "_" + name;
}

inline ToolResult run_tool(const std::string& bin, const std::string& args) {
  const std::string out = temp_path("stdout.txt"), err = temp_path("stderr.txt");
  const int status = std::system((bin + " " + args + " >" + out + " 2>" + err).c_str());
  ToolResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

inline size_t count_lines(const std::string& s) {
  size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace test_common
