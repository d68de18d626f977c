// probe-trace: look inside SPI trace files (DESIGN.md §5, §6).
//   probe-trace dump [--events] [--salvage] X.trc
//   probe-trace info [--salvage] X.trc
// Every failure is one line on stderr and a non-zero exit.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <exception>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "hal/trace/format.hpp"
#include "hal/trace/text.hpp"

namespace {

using hal::trace::TraceError;
using hal::trace::TraceReader;
using hal::trace::TraceRecord;

constexpr int kExitOk = 0;
constexpr int kExitBadFile = 1;
constexpr int kExitUsage = 2;

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

void fail_line(const std::string& msg) { std::fprintf(stderr, "probe-trace: %s\n", one_line(msg).c_str()); }

/// Reads the whole file once, so that nothing is printed from a file that
/// turns out to be corrupt further on. Returns the number of records that may
/// be printed, or -1 after reporting the error.
long long verify(const std::string& path, bool salvage, TraceError& err) {
  TraceReader r;
  if (!r.open_file(path, err)) return -1;
  TraceRecord rec;
  TraceReader::Next n;
  while ((n = r.next(rec, err)) == TraceReader::Next::kRecord) {
  }
  if (n == TraceReader::Next::kEnd) return static_cast<long long>(r.records_read());
  if (salvage && err.kind == TraceError::Kind::kTruncated) {
    fail_line("warning: " + err.message + "; showing the " + std::to_string(r.records_read()) +
              " records before it (salvaged, not CRC-checked)");
    return static_cast<long long>(r.records_read());
  }
  return -1;
}

int run_dump(const std::string& path, bool events, bool salvage) {
  TraceError err;
  const long long count = verify(path, salvage, err);
  if (count < 0) {
    fail_line(err.message);
    return kExitBadFile;
  }
  TraceReader r;
  if (!r.open_file(path, err)) {
    fail_line(err.message);
    return kExitBadFile;
  }
  static char outbuf[1 << 16];
  std::setvbuf(stdout, outbuf, _IOFBF, sizeof outbuf);
  TraceRecord rec;
  std::string line;
  for (long long i = 0; i < count; ++i) {
    if (r.next(rec, err) != TraceReader::Next::kRecord) {
      fail_line(err.message);
      return kExitBadFile;
    }
    line.clear();
    if (const auto* s = std::get_if<hal::trace::SpiRecord>(&rec)) {
      line = hal::trace::format_dump_line(*s);
      line += '\n';
    }
    if (events) {
      const std::string ev = hal::trace::format_event_line(rec);
      if (!ev.empty()) line += ev + '\n';
    }
    if (!line.empty()) std::fwrite(line.data(), 1, line.size(), stdout);
  }
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    fail_line("cannot write the dump to standard output");
    return kExitBadFile;
  }
  return kExitOk;
}

struct CsStats {
  uint64_t transfers = 0, bursts = 0, words = 0, errors = 0;
};
struct LineStats {
  uint64_t waits = 0, edges = 0, timeouts = 0, end_of_stream = 0, other = 0;
};

int run_info(const std::string& path, bool salvage) {
  TraceReader r;
  TraceError err;
  if (!r.open_file(path, err)) {
    fail_line(err.message);
    return kExitBadFile;
  }
  uint64_t n_spi = 0, n_dr = 0, n_out = 0, n_depth = 0, n_depth_valid = 0;
  std::map<unsigned, std::pair<uint64_t, uint64_t>> serial;  // port -> reads, bytes
  std::vector<hal::trace::StorageReadRecord> storage;  // the loop reads its calibration once
  bool any = false;
  int64_t first = 0, last = 0;
  std::map<unsigned, CsStats> cs;
  std::map<unsigned, LineStats> dr;
  std::map<unsigned, uint64_t> out;
  TraceRecord rec;
  TraceReader::Next n;
  while ((n = r.next(rec, err)) == TraceReader::Next::kRecord) {
    int64_t t0 = hal::trace::record_time_ns(rec), t1 = t0;
    if (const auto* s = std::get_if<hal::trace::SpiRecord>(&rec)) {
      ++n_spi;
      auto& c = cs[s->cs];
      ++c.transfers;
      if (s->hold_cs) ++c.bursts;
      c.words += s->mosi.size();
      if (s->status != hal::Status::kOk) ++c.errors;
    } else if (const auto* d = std::get_if<hal::trace::DataReadyRecord>(&rec)) {
      ++n_dr;
      auto& l = dr[d->line];
      ++l.waits;
      switch (d->status) {
        case hal::Status::kOk: ++l.edges; break;
        case hal::Status::kTimeout: ++l.timeouts; break;
        case hal::Status::kEndOfStream: ++l.end_of_stream; break;
        default: ++l.other; break;
      }
      t1 = std::max(t1, d->done_ns);
    } else if (const auto* o = std::get_if<hal::trace::OutputRecord>(&rec)) {
      ++n_out;
      ++out[o->line];
    } else if (const auto* m = std::get_if<hal::trace::DepthRecord>(&rec)) {
      ++n_depth;
      if (m->valid) ++n_depth_valid;
    } else if (const auto* sr = std::get_if<hal::trace::SerialReadRecord>(&rec)) {
      ++serial[sr->port].first;
      serial[sr->port].second += sr->data.size();
    } else {
      storage.push_back(std::get<hal::trace::StorageReadRecord>(rec));
    }
    first = any ? std::min(first, t0) : t0;
    last = any ? std::max(last, t1) : t1;
    any = true;
  }
  bool salvaged = false;
  if (n == TraceReader::Next::kError) {
    if (!(salvage && err.kind == TraceError::Kind::kTruncated)) {
      fail_line(err.message);
      return kExitBadFile;
    }
    salvaged = true;
    fail_line("warning: " + err.message + "; counts cover the " + std::to_string(r.records_read()) +
              " records before it (salvaged, not CRC-checked)");
  }

  const auto& h = r.header();
  std::printf("file          %s\n", path.c_str());
  std::printf("format        version %u\n", unsigned{h.version});
  std::printf("producer      %s\n", one_line(h.producer).c_str());
  std::printf("description   %s\n", one_line(h.description).c_str());
  if (h.created_unix_s != 0) {
    const std::time_t t = static_cast<std::time_t>(h.created_unix_s);
    std::tm tm{};
    char buf[32] = "?";
    if (gmtime_r(&t, &tm)) std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    std::printf("created       %s\n", buf);
  } else {
    std::printf("created       unknown\n");
  }
  std::printf("clock start   %s s\n", hal::trace::format_seconds(h.start_ns).c_str());
  uint64_t n_serial = 0;
  for (const auto& [k, c] : serial) n_serial += c.first;
  std::printf("records       %llu (spi %llu, data-ready %llu, output %llu",
              static_cast<unsigned long long>(n_spi + n_dr + n_out + n_depth + n_serial + storage.size()),
              static_cast<unsigned long long>(n_spi), static_cast<unsigned long long>(n_dr),
              static_cast<unsigned long long>(n_out));
  if (n_depth + n_serial != 0) {
    std::printf(", depth %llu, serial-read %llu", static_cast<unsigned long long>(n_depth),
                static_cast<unsigned long long>(n_serial));
  }
  if (!storage.empty()) std::printf(", storage-read %zu", storage.size());
  std::printf(")\n");
  if (any) {
    std::printf("first         %s s\n", hal::trace::format_seconds(first).c_str());
    std::printf("last          %s s\n", hal::trace::format_seconds(last).c_str());
    std::printf("duration      %s s\n", hal::trace::format_seconds(last - first).c_str());
  }
  for (const auto& [k, c] : cs) {
    std::printf("cs%-11u %llu transfers (%llu bursts, %llu frames), %llu words, %llu failed\n", k,
                static_cast<unsigned long long>(c.transfers), static_cast<unsigned long long>(c.bursts),
                static_cast<unsigned long long>(c.transfers - c.bursts), static_cast<unsigned long long>(c.words),
                static_cast<unsigned long long>(c.errors));
  }
  for (const auto& [k, l] : dr) {
    std::printf("data-ready %-2u %llu waits (%llu edges, %llu timeouts, %llu end of stream, %llu other)\n", k,
                static_cast<unsigned long long>(l.waits), static_cast<unsigned long long>(l.edges),
                static_cast<unsigned long long>(l.timeouts), static_cast<unsigned long long>(l.end_of_stream),
                static_cast<unsigned long long>(l.other));
  }
  for (const auto& [k, c] : out) {
    std::printf("output %-6u %llu sets\n", k, static_cast<unsigned long long>(c));
  }
  if (n_depth != 0) {
    std::printf("depth         %llu queries, %llu with a reading\n", static_cast<unsigned long long>(n_depth),
                static_cast<unsigned long long>(n_depth_valid));
  }
  for (const auto& [k, c] : serial) {
    std::printf("serial %-6u %llu reads, %llu bytes received\n", k, static_cast<unsigned long long>(c.first),
                static_cast<unsigned long long>(c.second));
  }
  for (const auto& sr : storage) {
    std::printf("storage       read of %u bytes at offset %u: %s, crc32 %08X\n", sr.len, sr.offset,
                hal::trace::status_token(sr.status).c_str(),
                hal::trace::crc32_update(0, sr.data.data(), sr.data.size()));
  }
  if (salvaged) {
    std::printf("crc           not checked (truncated file)\n");
  } else {
    std::printf("crc           %08X ok\n", r.crc());
  }
  return kExitOk;
}

int run(int argc, char** argv) {
  CLI::App app{"Inspect SPI trace files (.trc) recorded by probe-fw or probe-sim."};
  app.name("probe-trace");
  app.require_subcommand(1);

  std::string dump_path;
  bool events = false;
  bool dump_salvage = false;
  auto* dump = app.add_subcommand(
      "dump", "Print one SPI transfer (one chip-select assertion) per line: t_us cs mosi miso");
  dump->add_option("file", dump_path, "trace file")->required();
  dump->add_flag("--events", events, "also print data-ready and output-line events as lines starting with '#'");
  dump->add_flag("--salvage", dump_salvage,
                 "print the records of a truncated trace up to where it ends (warning on stderr)");

  std::string info_path;
  bool info_salvage = false;
  auto* info = app.add_subcommand("info", "Header, record counts, duration and per-chip-select transfer counts");
  info->add_option("file", info_path, "trace file")->required();
  info->add_flag("--salvage", info_salvage, "summarise a truncated trace up to where it ends");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    fail_line(std::string(e.what()) + " (see --help)");
    return kExitUsage;
  }
  if (dump->parsed()) return run_dump(dump_path, events, dump_salvage);
  if (info->parsed()) return run_info(info_path, info_salvage);
  fail_line("no command given (see --help)");
  return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    fail_line(std::string("internal error: ") + e.what());
  } catch (...) {
    fail_line("internal error");
  }
  return kExitBadFile;
}
