#pragma once
// Bounded, streaming reading of the host's text files, one line at a time.
// Host-only. Every tool that reads a text file (the sample and truth CSVs,
// surveys, settings, scenarios, probe.toml, training data) reads it through
// LineSource, so a file without newlines or a file of gigabytes is refused
// after at most one line's worth of memory, naming the file and the line.
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

namespace probe {

struct LineLimits {
  /// Longest line accepted, bytes (without its '\n').
  size_t max_line_bytes = 65536;
  /// Most bytes read in all (after decompression); 0 = no limit.
  size_t max_total_bytes = 0;
  /// A file that starts with the gzip magic (1f 8b) is decompressed; false:
  /// read as it is (its bytes then fail the parser's checks).
  bool gzip = true;
  /// What the file should be, for the refusals: "a line longer than 65536
  /// bytes (not <what>)".
  const char* what = "a CSV file of this kind";
};

/// The lines of a file, plain or gzip-compressed. Compression is told by the
/// magic bytes 1f 8b, not by the name (a ".csv.gz" that is plain text reads
/// as text). Decompression is zlib's inflate on the bytes as read, so a pipe
/// works too; every gzip member is read, and the gzip trailer's CRC-32 and
/// length are checked.
class LineSource {
 public:
  explicit LineSource(LineLimits limits = {});
  ~LineSource();
  LineSource(const LineSource&) = delete;
  LineSource& operator=(const LineSource&) = delete;

  /// False with `err` = "PATH: cannot open: reason" (or a read error).
  bool open(const std::string& path, std::string& err);

  bool gzip() const;

  /// One line without its '\n'; false at the end of the file or on an error
  /// (then error() says what, and a partial line is dropped). A line longer
  /// than max_line_bytes, or reading past max_total_bytes, is an error: the
  /// file is read no further.
  bool read_line(std::string& line);

  /// Why the last read_line returned false, or "" at a clean end. One
  /// phrase without the file's name ("a line longer than ... bytes (...)").
  const std::string& error() const;

  /// Whether the line read last ended with '\n' (false for a last line
  /// the file ends inside).
  bool ended_with_newline() const;

  /// The 1-based number of the line read last (0 before the first).
  size_t line_number() const;

  /// errno of a failed open(), 0 when the file opened.
  int open_errno() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A whole text file of at most `max_bytes` (plain, no gzip), read through
/// LineSource: lines of at most `max_line_bytes`. Refusals are one line,
/// "PATH: No such file or directory", "PATH:LINE: a line longer than ...
/// bytes (not <what>)" or "PATH:LINE: the file is longer than ... bytes
/// (not <what>)"; the file's text is never quoted.
struct TextFileLimits {
  size_t max_bytes = 1u << 20;
  size_t max_line_bytes = 65536;
  const char* what = "a text file of this kind";
};
bool read_text_file(const std::string& path, const TextFileLimits& limits, std::string& text, std::string& err);

/// Why `text` cannot be TOML before any parser sees it, or "" when it can:
/// TOML is UTF-8 (no overlong forms, surrogates or code points past
/// U+10FFFF) without control characters other than tab, CR and LF, and
/// ASCII outside its strings and comments. The answer is one phrase with the
/// line: "line 3: byte 0xE7 is not UTF-8". (toml++ 3.3 reaches undefined
/// behaviour on some invalid UTF-8 and on some non-ASCII characters between
/// tokens, found by tests/fuzz: every TOML reader checks this first.)
std::string toml_text_problem(std::string_view text);

}  // namespace probe
