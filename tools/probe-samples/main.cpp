// probe-samples: sample CSV <-> sample pack (hal/sim/sample_pack.hpp), the
// binary form the Cortex-M4 image streams through semihosting.
//   probe-samples pack --in S.csv --out S.psmp
//   probe-samples info S.psmp
// Every failure is one line on stderr and exit status 2.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "probe/csv.hpp"
#include "probe/sample_pack.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFail = 2;  // bad arguments and bad files alike

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

void fail_line(const std::string& msg) { std::fprintf(stderr, "probe-samples: %s\n", one_line(msg).c_str()); }

std::string units_text(uint8_t units) {
  std::string s;
  if ((units & hal::sim::kPackUnitA) != 0) s += "A";
  if ((units & hal::sim::kPackUnitB) != 0) s += s.empty() ? "B" : " B";
  return s.empty() ? "none" : s;
}

int run_pack(const std::string& in, const std::string& out) {
  if (in == out) {
    fail_line("--in and --out are the same file: " + in);
    return kExitFail;
  }
  std::vector<probe::SampleRow> rows;
  probe::CsvError err;
  if (!probe::read_sample_csv(in, rows, err)) {
    fail_line(err.message);
    return kExitFail;
  }
  if (!probe::write_sample_pack(rows, out, err)) {
    fail_line(err.message);
    return kExitFail;
  }
  const hal::sim::PackHeader h = probe::pack_header_for(rows);
  const unsigned long long bytes =
      hal::sim::kPackHeaderBytes + static_cast<unsigned long long>(h.rows) * h.row_bytes;
  std::printf("%s: %u rows, units %s, md_m %s, %u bytes per row, %llu bytes\n", out.c_str(), h.rows,
              units_text(h.units).c_str(), h.has_md() ? "present" : "absent", unsigned{h.row_bytes}, bytes);
  return kExitOk;
}

int run_info(const std::string& path) {
  hal::sim::PackHeader h;
  std::vector<hal::sim::PackRow> rows;
  probe::CsvError err;
  if (!probe::read_sample_pack(path, h, rows, err)) {
    fail_line(err.message);
    return kExitFail;
  }
  uint32_t with_unit[2] = {0, 0};
  uint32_t with_md = 0;
  double md_min = 0.0, md_max = 0.0;
  for (const auto& r : rows) {
    for (int u = 0; u < 2; ++u) with_unit[u] += r.has_unit(u) ? 1u : 0u;
    if (r.has_md()) {
      md_min = with_md == 0 ? r.md_m : std::min(md_min, r.md_m);
      md_max = with_md == 0 ? r.md_m : std::max(md_max, r.md_m);
      ++with_md;
    }
  }
  std::printf("file          %s\n", path.c_str());
  std::printf("format        sample pack version %u, %zu-byte header, %u bytes per row\n", unsigned{h.version},
              hal::sim::kPackHeaderBytes, unsigned{h.row_bytes});
  std::printf("rows          %u\n", h.rows);
  std::printf("units         %s\n", units_text(h.units).c_str());
  for (int u = 0; u < 2; ++u) {
    if (h.has_unit(u)) std::printf("unit %c rows   %u\n", u == 0 ? 'A' : 'B', with_unit[u]);
  }
  std::printf("time          %.9g .. %.9g s (span %.9g s)\n", h.t_first_s, h.t_last_s, h.t_last_s - h.t_first_s);
  if (with_md > 0) {
    std::printf("md_m          present in %u rows (%.9g .. %.9g m)\n", with_md, md_min, md_max);
  } else {
    std::printf("md_m          absent\n");
  }
  std::printf("crc           ok (header and every row)\n");
  return kExitOk;
}

int run(int argc, char** argv) {
  CLI::App app{"Convert sample CSVs to sample packs (.psmp), the binary form the Cortex-M4 image reads."};
  app.name("probe-samples");
  app.require_subcommand(1);

  std::string in_path, out_path;
  auto* pack = app.add_subcommand("pack", "Pack a sample CSV (DESIGN.md §5) into a sample pack");
  pack->add_option("--in", in_path, "sample CSV")->required();
  pack->add_option("--out", out_path, "sample pack to write")->required();

  std::string info_path;
  auto* info = app.add_subcommand("info", "Check a sample pack and print rows, units, time span and md_m");
  info->add_option("file", info_path, "sample pack")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    fail_line(std::string(e.what()) + " (see --help)");
    return kExitFail;
  }
  if (pack->parsed()) return run_pack(in_path, out_path);
  if (info->parsed()) return run_info(info_path);
  fail_line("no command given (see --help)");
  return kExitFail;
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
  return kExitFail;
}
