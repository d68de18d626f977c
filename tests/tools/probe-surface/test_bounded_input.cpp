// probe-surface --in on a regular file that is no recording (F6): no good
// frame in its first MiB is one line and exit 1, read no further.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "test_common/temp_dir.hpp"

namespace {

std::string temp(const std::string& name) { return test_common::temp_path(name); }

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(BoundedSurfaceInput, AFileWithoutFramesIsRefusedAfterOneMebibyte) {
  const std::string in = temp("flat.bin"), err = temp("stderr.txt");
  std::ofstream(in) << std::string(3u << 20, 'x');
  const int status =
      std::system((std::string(PROBE_SURFACE_BIN) + " --in " + in + " --csv " + temp("t.csv") + " 2>" + err).c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_EQ(slurp(err),
            "probe-surface: " + in + ": no frame in the first 1048576 bytes (not a recorded probe byte stream)\n");
}

TEST(BoundedSurfaceInput, ASmallFileWithoutFramesIsReadToItsEnd) {
  // Below the limit a file is read as a (bad) recording: a summary, exit 0.
  const std::string in = temp("small.bin"), err = temp("stderr_small.txt");
  std::ofstream(in) << std::string(1000, 'x');
  const int status = std::system((std::string(PROBE_SURFACE_BIN) + " --in " + in + " >/dev/null 2>" + err).c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << slurp(err);
}

}  // namespace
