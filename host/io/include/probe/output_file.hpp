#pragma once
// An output file that appears under its name only when the run succeeds.
// Host-only.
//
// open() creates a temporary file beside the target (same directory, so the
// rename is atomic); commit() flushes, closes and renames it onto the
// target; destroying it uncommitted (an error return, an exception) removes
// the temporary. A failed run therefore leaves no file that looks valid and
// never truncates the target's previous contents. A target that exists and
// is not a regular file (a FIFO, a tty, /dev/null: a live consumer) is
// written directly, as it cannot be replaced by a rename.
#include <cstdio>
#include <string>

namespace probe {

class OutputFile {
 public:
  OutputFile() = default;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile();

  /// False with `err` = the reason (a directory, a missing folder, no
  /// permission; the caller names the file); the target is untouched.
  bool open(const std::string& path, std::string& err);
  explicit operator bool() const { return f_ != nullptr; }
  std::FILE* get() const { return f_; }
  /// The target's name (not the temporary's).
  const std::string& path() const { return path_; }
  /// Flush, close and rename onto the target. False with `err`, the reason
  /// (a write error, a full disk): the temporary is removed and the target untouched.
  /// True when nothing was open.
  bool commit(std::string& err);
  /// Close and remove the temporary; the target keeps what it had.
  void discard();

 private:
  std::FILE* f_ = nullptr;
  std::string path_;
  std::string temp_;  ///< empty when writing the target directly
};

}  // namespace probe
