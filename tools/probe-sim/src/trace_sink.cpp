#include "probe_sim/trace_sink.hpp"

#include <cstdio>
#include <vector>

#include "fw_host/run.hpp"
#include "probe/output_file.hpp"

namespace probe::sim {

namespace {

// The trace the simulated chips produce is the SPI traffic of the firmware
// reading them: the rows are collected, and at close the firmware runs on the
// simulated board fed from them, exactly as `probe-fw --hal sim --samples
// S.csv --record X.trc` does, so the two give the same file.
class FirmwareTraceSink final : public TraceSink {
 public:
  FirmwareTraceSink(std::string path, std::string description)
      : path_(std::move(path)), description_(std::move(description)) {}
  bool write(const SampleRow& row, std::string&) override {
    rows_.push_back(row);
    return true;
  }
  bool close(std::string& err) override {
    fw_host::RunReport report;
    if (!fw_host::run_sim(rows_, path_, description_, [](const firmware::Tick&) {}, report, err)) {
      err = "--trace " + path_ + ": " + err;
      return false;
    }
    return true;
  }

 private:
  std::string path_;
  std::string description_;
  std::vector<SampleRow> rows_;
};

}  // namespace

std::unique_ptr<TraceSink> open_trace_sink(const std::string& path, std::string& err) {
  // Fail early on an unwritable path rather than after the whole
  // simulation, without touching a trace already there: a temporary file
  // beside it, removed at once.
  probe::OutputFile probe_file;
  std::string why;
  if (!probe_file.open(path, why)) {
    err = "--trace " + path + ": cannot create the file: " + why;
    return nullptr;
  }
  probe_file.discard();
  return std::make_unique<FirmwareTraceSink>(path, "probe-sim --trace samples=(generated)");
}

}  // namespace probe::sim
