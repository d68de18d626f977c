#include "hal/status.hpp"

namespace hal {

const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kTimeout: return "timeout";
    case Status::kBusError: return "bus error";
    case Status::kInvalidArgument: return "invalid argument";
    case Status::kNotSupported: return "not supported";
    case Status::kIoError: return "i/o error";
    case Status::kEndOfStream: return "end of stream";
    case Status::kDiverged: return "replay diverged";
  }
  return "unknown";
}

}  // namespace hal
