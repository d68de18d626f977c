// Semihosting calls (ARM "Semihosting for AArch32 and AArch64", v2.0): the
// operation number goes in r0, a pointer to its argument (block) in r1, and
// `bkpt 0xAB` (the Thumb/M-profile trap) hands control to the host; the result
// comes back in r0.
#include "cortexm/semihost.hpp"

#include <cstdint>

namespace cortexm::semihost {
namespace {

// Operation numbers.
constexpr uint32_t kSysOpen = 0x01;
constexpr uint32_t kSysClose = 0x02;
constexpr uint32_t kSysWriteC = 0x03;
constexpr uint32_t kSysWrite0 = 0x04;
constexpr uint32_t kSysRead = 0x06;
constexpr uint32_t kSysFlen = 0x0C;
constexpr uint32_t kSysErrno = 0x13;
constexpr uint32_t kSysGetCmdline = 0x15;
constexpr uint32_t kSysExit = 0x18;
constexpr uint32_t kSysExitExtended = 0x20;
constexpr uint32_t kSysElapsed = 0x30;
constexpr uint32_t kSysTickFreq = 0x31;
// SYS_EXIT reason codes (ADP_Stopped_*).
constexpr uint32_t kApplicationExit = 0x20026;
constexpr uint32_t kRunTimeErrorUnknown = 0x20023;

uint32_t call(uint32_t op, const void* arg) {
  register uint32_t r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  // "memory": the host reads the argument block and writes results into it
  // (SYS_ELAPSED, SYS_GET_CMDLINE) and into buffers it points to (SYS_READ).
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

}  // namespace

void write(const char* text) {
  if (text != nullptr) call(kSysWrite0, text);
}

void write_char(char c) { call(kSysWriteC, &c); }

void write_line(const char* text) {
  write(text);
  write_char('\n');
}

void exit(int code) {
  // SYS_EXIT_EXTENDED carries the exit status on AArch32; qemu turns it into
  // its own exit status. Plain SYS_EXIT on AArch32 passes the reason in r1
  // itself (not a block) and can only tell success from failure.
  const uint32_t block[2] = {kApplicationExit, static_cast<uint32_t>(code)};
  call(kSysExitExtended, block);
  call(kSysExit, reinterpret_cast<const void*>(
                     static_cast<uintptr_t>(code == 0 ? kApplicationExit : kRunTimeErrorUnknown)));
  // No host answered: stay here (the test's timeout reports it).
  for (;;) {
    asm volatile("wfi");
  }
}

bool elapsed(uint64_t& ticks, uint64_t& ticks_per_s) {
  uint32_t block[2] = {0, 0};  // low word first
  if (call(kSysElapsed, block) != 0) return false;
  const uint32_t freq = call(kSysTickFreq, nullptr);
  if (freq == 0xFFFF'FFFFu) return false;
  ticks = (static_cast<uint64_t>(block[1]) << 32) | block[0];
  ticks_per_s = freq;
  return true;
}

}  // namespace cortexm::semihost

namespace cortexm::semihost {
namespace {
uint32_t word(const void* p) { return static_cast<uint32_t>(reinterpret_cast<uintptr_t>(p)); }
}  // namespace

int32_t open(const char* path, OpenMode mode) {
  if (path == nullptr) return -1;
  size_t len = 0;
  while (path[len] != '\0') ++len;
  // {path, mode, length of path without its NUL}.
  const uint32_t block[3] = {word(path), static_cast<uint32_t>(mode), static_cast<uint32_t>(len)};
  return static_cast<int32_t>(call(kSysOpen, block));
}

bool close(int32_t handle) {
  const uint32_t block[1] = {static_cast<uint32_t>(handle)};
  return call(kSysClose, block) == 0;
}

int32_t read(int32_t handle, void* buf, size_t len) {
  if (len == 0) return 0;
  if (len > 0x7FFF'FFFFu) len = 0x7FFF'FFFFu;
  const uint32_t block[3] = {static_cast<uint32_t>(handle), word(buf), static_cast<uint32_t>(len)};
  const uint32_t not_read = call(kSysRead, block);
  if (not_read > len) return -1;
  return static_cast<int32_t>(len - not_read);
}

int32_t flen(int32_t handle) {
  const uint32_t block[1] = {static_cast<uint32_t>(handle)};
  return static_cast<int32_t>(call(kSysFlen, block));
}

int32_t last_errno() { return static_cast<int32_t>(call(kSysErrno, nullptr)); }

int32_t get_cmdline(char* buf, size_t cap) {
  if (buf == nullptr || cap == 0) return -1;
  // {buffer, its size}; the host overwrites the size with the length.
  uint32_t block[2] = {word(buf), static_cast<uint32_t>(cap)};
  if (call(kSysGetCmdline, block) != 0) return -1;
  if (block[1] >= cap) return -1;
  buf[block[1]] = '\0';
  return static_cast<int32_t>(block[1]);
}

bool FileReader::open(const char* path) {
  close();
  error_ = false;
  handle_ = semihost::open(path, OpenMode::kReadBinary);
  error_ = handle_ < 0;
  if (error_) handle_ = -1;
  return !error_;
}

void FileReader::close() {
  if (handle_ >= 0) semihost::close(handle_);
  handle_ = -1;
  pos_ = end_ = 0;
  host_eof_ = false;
  host_reads_ = 0;
}

int32_t FileReader::length() const { return is_open() ? semihost::flen(handle_) : -1; }

size_t FileReader::read_host(uint8_t* dst, size_t len) {
  ++host_reads_;
  const int32_t n = semihost::read(handle_, dst, len);
  if (n < 0) {
    error_ = true;
    host_eof_ = true;
    return 0;
  }
  // End of file only when a read returns nothing: a short read is normal
  // for a console or a pipe, and the one extra trap per file is cheap.
  if (n == 0) host_eof_ = true;
  return static_cast<size_t>(n);
}

size_t FileReader::read(uint8_t* dst, size_t len) {
  if (!is_open() || dst == nullptr) return 0;
  size_t done = 0;
  while (done < len) {
    if (pos_ < end_) {
      size_t n = end_ - pos_;
      if (n > len - done) n = len - done;
      for (size_t i = 0; i < n; ++i) dst[done + i] = buf_[pos_ + i];
      pos_ += n;
      done += n;
      continue;
    }
    if (host_eof_) break;
    if (len - done >= kBufferSize) {
      // Big request, empty buffer: no point copying through buf_.
      const size_t n = read_host(dst + done, len - done);
      done += n;
      continue;
    }
    pos_ = 0;
    end_ = read_host(buf_, kBufferSize);
  }
  return done;
}

}  // namespace cortexm::semihost
