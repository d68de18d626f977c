#pragma once
// `probe-sim --trace X.trc`: the SPI trace the simulated chips produce for the
// samples when the firmware reads them (firmware on the simulated board with
// recording decorators: the same as probe-fw --samples S.csv --record X.trc).
#include <memory>
#include <string>

#include "probe/csv.hpp"

namespace probe::sim {

class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual bool write(const SampleRow& row, std::string& err) = 0;
  virtual bool close(std::string& err) = 0;
};

/// nullptr and `err` set when a trace cannot be written.
std::unique_ptr<TraceSink> open_trace_sink(const std::string& path, std::string& err);

}  // namespace probe::sim
