// Semihosting file input: the command line (qemu's -semihosting-config
// arg=...) names a data file; it is read through FileReader in several
// chunk sizes, and must give the same length and CRC-32 each time, equal to
// SYS_FLEN and to what semihost_file_test.expected says (computed on the
// host). A missing file and a too-small command-line buffer must fail
// cleanly. Also measures what a trap costs (host time: under -icount a
// trap counts as one instruction).
#include <cstddef>
#include <cstdint>

#include "check.hpp"
#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"

namespace {

using cortexm::Text;
namespace semihost = cortexm::semihost;

using cortexm_test::check;
using cortexm_test::g_failures;

// CRC-32 (IEEE 802.3, reflected 0xEDB88320), as zlib's crc32().
uint32_t crc32_update(uint32_t crc, const uint8_t* p, size_t n) {
  crc = ~crc;
  for (size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB8'8320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

struct Digest {
  uint32_t length = 0;
  uint32_t crc = 0;
  uint32_t host_reads = 0;
  bool eof = false;
  bool error = false;
};

Digest digest(const char* path, size_t chunk) {
  static uint8_t buf[1200];
  Digest d;
  semihost::FileReader f;
  if (!f.open(path)) {
    d.error = true;
    return d;
  }
  for (;;) {
    const size_t n = f.read(buf, chunk);
    d.crc = crc32_update(d.crc, buf, n);
    d.length += n;
    if (n < chunk) break;
  }
  d.host_reads = f.host_reads();
  d.eof = f.eof();
  d.error = f.error();
  return d;
}

uint64_t host_ns() {
  uint64_t ticks = 0, hz = 0;
  if (!semihost::elapsed(ticks, hz) || hz == 0) return 0;
  return ticks * (1'000'000'000 / hz);
}

}  // namespace

int main() {
  // "<program> <data file>".
  char cmdline[256];
  const int32_t len = semihost::get_cmdline(cmdline, sizeof cmdline);
  check(len > 0, "get_cmdline");
  const char* path = nullptr;
  for (int32_t i = 0; i < len; ++i) {
    if (cmdline[i] == ' ') {
      cmdline[i] = '\0';
      path = &cmdline[i + 1];
      break;
    }
  }
  Text<160> t;
  t.str("argv0 '").str(cmdline).chr('\'');
  semihost::write_line(t.c_str());
  check(path != nullptr && *path != '\0', "command line names a file");
  if (path == nullptr) return 1;
  char small[4];
  check(semihost::get_cmdline(small, sizeof small) == -1, "get_cmdline: too small a buffer refused");

  // Raw calls: open, flen, close.
  const int32_t h = semihost::open(path, semihost::OpenMode::kReadBinary);
  const int32_t flen = semihost::flen(h);
  check(h >= 0 && flen > 0, "open + flen");
  check(semihost::close(h), "close");
  check(!semihost::close(h), "close twice refused");

  // The same file in chunks of 1, 7, 512 and 1200 bytes.
  const size_t chunks[] = {1, 7, 512, 1200};
  Digest first{};
  bool same = true;
  for (size_t i = 0; i < sizeof chunks / sizeof chunks[0]; ++i) {
    const Digest d = digest(path, chunks[i]);
    if (i == 0) first = d;
    same = same && d.length == first.length && d.crc == first.crc && d.eof && !d.error;
    t.clear();
    t.str("chunk ").dec(chunks[i]).str(": ").dec(d.host_reads).str(" SYS_READ calls");
    semihost::write_line(t.c_str());
  }
  t.clear();
  t.str("file length ").dec(first.length).str(" crc32 0x").hex(first.crc, 8);
  semihost::write_line(t.c_str());
  check(same, "every chunk size reads the same bytes, to end of file");
  check(static_cast<int32_t>(first.length) == flen, "length = SYS_FLEN");

  // Missing file: open fails, reads return nothing, nothing crashes.
  char missing[300];
  {
    Text<300> m;
    m.str(path).str(".does-not-exist");
    size_t i = 0;
    for (const char* p = m.c_str(); *p != '\0' && i + 1 < sizeof missing; ++p) missing[i++] = *p;
    missing[i] = '\0';
  }
  semihost::FileReader f;
  uint8_t b[8];
  const bool opened = f.open(missing);
  const int32_t err = semihost::last_errno();
  t.clear();
  t.str("missing file: open ").str(opened ? "succeeded" : "failed").str(", errno ").dec(err);
  semihost::write_line(t.c_str());
  check(!opened && f.error() && !f.is_open() && f.read(b, sizeof b) == 0 && !f.eof(),
        "missing file: error(), read() 0, no crash");
  check(semihost::open(missing, semihost::OpenMode::kReadBinary) == -1, "missing file: raw open -1");
  check(semihost::read(-1, b, sizeof b) == 0, "read on a bad handle: 0 bytes");

  // Cost of a trap, in host time: 1-byte reads without and with the buffer.
  semihost::FileReader g;
  g.open(path);
  uint32_t n = 0;
  const uint64_t u0 = host_ns();
  const int32_t raw = semihost::open(path, semihost::OpenMode::kReadBinary);
  while (semihost::read(raw, b, 1) == 1) ++n;
  semihost::close(raw);
  const uint64_t u1 = host_ns();
  uint32_t m = 0;
  while (g.read(b, 1) == 1) ++m;
  const uint64_t u2 = host_ns();
  t.clear();
  t.str("1-byte reads: unbuffered ").dec(n).str(" traps ").dec((u1 - u0) / 1000).str(" us host (");
  t.dec(n > 0 ? (u1 - u0) / n : 0).str(" ns per byte); FileReader ").dec(g.host_reads());
  t.str(" traps ").dec((u2 - u1) / 1000).str(" us host (").dec(m > 0 ? (u2 - u1) / m : 0).str(" ns per byte)");
  semihost::write_line(t.c_str());
  check(n == first.length && m == first.length, "both read every byte");

  semihost::write_line(g_failures == 0 ? "semihost_file_test: PASS" : "semihost_file_test: FAIL");
  return g_failures == 0 ? 0 : 1;
}
