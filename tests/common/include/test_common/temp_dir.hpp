#pragma once
// Scratch files of a test, all under TEST_TMPDIR (tests/CMakeLists.txt,
// probe_test_tmpdir: one folder per test executable in the build tree; gtest's
// TempDir() reads it, /tmp/ when a binary runs outside ctest). Each test gets
// its own folder there, named after the test and the process (ctest runs
// every TEST in its own process, in parallel), emptied the first time the
// test asks for it and left in place after it, for a look when it fails.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <string>
#include <system_error>

namespace test_common {

namespace fs = std::filesystem;

/// The folder of the running test: TEST_TMPDIR/<Suite>.<Test>.<pid>/
/// ("/" of a parameterised name as "_"), empty at the test's first call,
/// created if missing. Outside a test: TEST_TMPDIR/suite.<pid>/.
inline fs::path test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info != nullptr ? std::string(info->test_suite_name()) + "." + info->name() : "suite";
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const fs::path dir = fs::path(::testing::TempDir()) / (name + "." + std::to_string(::getpid()));
  static std::mutex mutex;
  static std::set<std::string> fresh;  // the folders emptied by this process
  const std::lock_guard<std::mutex> lock(mutex);
  std::error_code ec;
  if (fresh.insert(name).second) fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  return dir;
}

/// A path in the running test's folder (the file is not created).
inline std::string temp_path(const std::string& name) { return (test_dir() / name).string(); }

/// A fresh, empty sub-folder `name` of the running test's folder.
inline fs::path fresh_dir(const std::string& name) {
  const fs::path dir = test_dir() / name;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir;
}

/// A sub-folder of the running test's folder of its own (numbered), removed
/// with what it holds when the object goes out of scope.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    path_ = fresh_dir("tmp" + std::to_string(counter++));
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path file(const std::string& name) const { return path_ / name; }
  /// Writes `text` to file `name` in it; the file's path.
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = file(name);
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

 private:
  fs::path path_;
};

}  // namespace test_common
