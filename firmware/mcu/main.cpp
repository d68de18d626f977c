// probe-m4: the Cortex-M4F image (qemu mps2-an386).
//
// Runs the firmware as the probe runs it: the driver bringing up two
// register-level simulated ADIS16448s compiled into the image, fed by the
// built-in source or by a sample pack (--samples PACK [--calib BLOB] on the
// semihosting command line), and the 204.8 Hz loop paced by SysTick. It
// reports what happened (the mission's lines, its counters, the stack's
// high-water mark) and judges nothing: its tests in tests/firmware/mcu judge
// the printed figures. Exit status (semihosting) 0 = the mission ran to the
// end with every unit up; 1 = the firmware failed (README.md).
#include <cstdint>

#include "cortexm/format.hpp"
#include "cortexm/semihost.hpp"
#include "cortexm/stack.hpp"
#include "cortexm/tick_scheduler.hpp"
#include "mission.hpp"

namespace {

using cortexm::Text;
namespace semihost = cortexm::semihost;

// The value after `flag` on the semihosting command line (qemu
// -semihosting-config ...,arg=probe-m4,arg=--samples,arg=PATH), or null.
// `argv` points into `buf`, split in place at the spaces.
struct Args {
  char buf[512];
  const char* argv[16];
  int argc = 0;
  void load() {
    const int32_t n = semihost::get_cmdline(buf, sizeof buf);
    if (n <= 0) return;
    char* p = buf;
    while (*p != '\0' && argc < 16) {
      while (*p == ' ') *p++ = '\0';
      if (*p == '\0') break;
      argv[argc++] = p;
      while (*p != '\0' && *p != ' ') ++p;
    }
  }
  const char* value(const char* flag) const {
    for (int i = 0; i + 1 < argc; ++i) {
      const char* a = argv[i];
      const char* f = flag;
      while (*a != '\0' && *a == *f) ++a, ++f;
      if (*a == '\0' && *f == '\0') return argv[i + 1];
    }
    return nullptr;
  }
};

}  // namespace

int main() {
  static Args args;
  args.load();
  semihost::write_line("probe-m4: Cortex-M4F on qemu mps2-an386");
  // The whole firmware on the pack (null: the built-in source, 1 s), paced
  // by the SysTick scheduler.
  static cortexm::TickScheduler scheduler;
  scheduler.start();
  const int rc = mcu::run_mission(args.value("--samples"), args.value("--calib"), scheduler);
  Text<96> t;
  t.str("stack: ").dec(cortexm::stack_high_water_bytes()).str(" of ").dec(cortexm::stack_size_bytes());
  t.str(" bytes used");
  semihost::write_line(t.c_str());
  return rc;
}
