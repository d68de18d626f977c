#pragma once
// ARM semihosting (the "bkpt 0xAB" calls a debugger or qemu answers), the only
// console and the only way out of the image under qemu. Needs qemu's
// `-semihosting-config enable=on,target=native`; without a host listening, a
// semihosting call is a breakpoint the core cannot take (HardFault or lockup).
#include <cstddef>
#include <cstdint>

namespace cortexm::semihost {

/// Write a NUL-terminated string to the host console (SYS_WRITE0).
void write(const char* text);
/// Write one character (SYS_WRITEC).
void write_char(char c);
/// Write `text` and a newline.
void write_line(const char* text);
/// Stop the emulator with `code` as its exit status (SYS_EXIT_EXTENDED; falls
/// back to SYS_EXIT, which can only say "success" or "failure").
[[noreturn]] void exit(int code);
/// Host wall-clock time since the emulator started, in host ticks, and the
/// tick rate (SYS_ELAPSED / SYS_TICKFREQ). For checking the emulated clocks
/// against the host; returns false if the host does not implement them.
bool elapsed(uint64_t& ticks, uint64_t& ticks_per_s);

// ---- Host files and the command line ----------------------------------
// Each call is one trap to the host (under qemu: an exit from the translated
// code into qemu's C, a host syscall, and back), far dearer than the few
// instructions it counts as: read through FileReader, not byte by byte.
// Under qemu `target=native`, paths are the host's, relative to qemu's
// working directory.

/// SYS_OPEN modes (the spec's index into fopen's mode strings).
enum class OpenMode : uint32_t {
  kRead = 0,          ///< "r"
  kReadBinary = 1,    ///< "rb"
  kWrite = 4,         ///< "w"
  kWriteBinary = 5,   ///< "wb"
  kAppend = 8,        ///< "a"
  kAppendBinary = 9,  ///< "ab"
};

/// Open a host file (SYS_OPEN). Returns a handle >= 0, or -1 (then
/// last_errno() says why).
int32_t open(const char* path, OpenMode mode);
/// SYS_CLOSE; false if the host refused (bad handle).
bool close(int32_t handle);
/// SYS_READ: up to `len` bytes into `buf`; returns the number read, 0 at end
/// of file. (The call itself returns the number NOT read. qemu also reports
/// a host read error as 0 bytes read, so an error looks like end of file.)
/// -1 only if the host's answer is out of range.
int32_t read(int32_t handle, void* buf, size_t len);
/// SYS_FLEN: the file's length in bytes, or -1.
int32_t flen(int32_t handle);
/// SYS_ERRNO: the host errno of the last failed call (qemu keeps the last
/// one; successful calls do not reset it).
int32_t last_errno();
/// SYS_GET_CMDLINE: copy the command line, NUL-terminated, into `buf`.
/// Returns its length (without the NUL), or -1 if it does not fit in `cap`
/// (the host then writes nothing) or the host has none. qemu's is its
/// `-semihosting-config arg=...` values joined by single spaces (without
/// arg=: the kernel's file name and -append text).
int32_t get_cmdline(char* buf, size_t cap);

/// Buffered sequential reader of a host file: one SYS_READ per 512 bytes
/// (reads of 512 bytes or more go straight into the caller's buffer).
class FileReader {
 public:
  static constexpr size_t kBufferSize = 512;

  FileReader() = default;
  ~FileReader() { close(); }
  FileReader(const FileReader&) = delete;
  FileReader& operator=(const FileReader&) = delete;

  /// Open `path` read-only, binary ("rb"); closes any file open before.
  /// False (and error() true) if the host cannot open it.
  bool open(const char* path);
  void close();
  bool is_open() const { return handle_ >= 0; }
  /// Copy up to `len` bytes; fewer only at end of file or on error.
  size_t read(uint8_t* dst, size_t len);
  /// Every byte of the file has been returned.
  bool eof() const { return is_open() && host_eof_ && pos_ == end_; }
  /// The open failed, or the host answered a read out of range.
  bool error() const { return error_; }
  /// SYS_FLEN of the open file, or -1.
  int32_t length() const;
  /// SYS_READ calls made since open() (to see what buffering saves).
  uint32_t host_reads() const { return host_reads_; }

 private:
  size_t read_host(uint8_t* dst, size_t len);

  int32_t handle_ = -1;
  size_t pos_ = 0;
  size_t end_ = 0;
  bool host_eof_ = false;
  bool error_ = false;
  uint32_t host_reads_ = 0;
  uint8_t buf_[kBufferSize];
};

}  // namespace cortexm::semihost
