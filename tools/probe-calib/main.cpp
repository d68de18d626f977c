// probe-calib: per-unit calibration from a sample CSV into the probe's blob.
//   probe-calib --method 2d|minmax|ellipsoid --samples S.csv [--unit a|b|both] --out calib.bin [--json]
//               [--field MGAUSS] [--field-horizontal MGAUSS] [--latitude DEG] [--min-coverage F]
//   probe-calib show calib.bin [--json]
// Every failure is one line on stderr and a non-zero exit: 1 unusable data or
// file, 2 bad arguments.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <string>
#include <vector>

#include "fusion/calibration.hpp"
#include "probe/calib_file.hpp"
#include "probe/cli_number.hpp"
#include "probe/csv.hpp"
#include "probe/output_file.hpp"
#include "probe_calib/calib.hpp"

namespace {

namespace fc = fusion::calib;
using namespace probe::calib;

constexpr int kExitOk = 0;
constexpr int kExitBadData = 1;
constexpr int kExitUsage = 2;

int fail(const std::string& msg, int code = kExitBadData) {
  std::string s = msg;
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::fprintf(stderr, "probe-calib: %s\n", s.c_str());
  return code;
}

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}
std::string jvec(const V3& v) { return "[" + num(v.x()) + "," + num(v.y()) + "," + num(v.z()) + "]"; }
std::string jmat(const M3& m) {
  std::string s = "[";
  for (int r = 0; r < 3; ++r) s += (r ? "," : "") + jvec(m.row(r).transpose());
  return s + "]";
}
std::string jstr(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}
V3 v3(const fc::Vec3& v) { return {v[0], v[1], v[2]}; }
M3 m3(const fc::Mat3& m) {
  M3 r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = m[static_cast<size_t>(i)][static_cast<size_t>(j)];
  }
  return r;
}

std::string tvec(const V3& v, int prec = 4) {
  char b[120];
  std::snprintf(b, sizeof b, "[%.*f, %.*f, %.*f]", prec, v.x(), prec, v.y(), prec, v.z());
  return b;
}
std::string tmat(const M3& m) {
  std::string s = "[";
  for (int r = 0; r < 3; ++r) s += (r ? ", " : "") + tvec(m.row(r).transpose(), 6);
  return s + "]";
}

const char* method_text(fc::MagMethod m) {
  switch (m) {
    case fc::MagMethod::kNone: return "none";
    case fc::MagMethod::kHorizontal2d: return "2d";
    case fc::MagMethod::kMinMax: return "minmax";
    case fc::MagMethod::kEllipsoid: return "ellipsoid";
  }
  return "?";
}

/// One unit's fit quality as text: "mag 2.250 mgauss, accel 0.00021 g".
std::string fit_text(const fc::FitQuality& f) {
  char b[96];
  auto part = [](float v, const char* fmt) {
    if (v == fc::kNoFit) return std::string("not fitted");
    char x[32];
    std::snprintf(x, sizeof x, fmt, static_cast<double>(v));
    return std::string(x);
  };
  std::snprintf(b, sizeof b, "mag %s, accel %s", part(f.mag_residual_rms_mgauss, "%.3f mgauss").c_str(),
                part(f.accel_residual_rms_g, "%.5f g").c_str());
  return b;
}

/// `probe-calib show`: the blob as text (or JSON). Its CRC-32 is of the
/// whole blob: what the probe reports in status and in its identity line.
int show(const std::string& path, bool json) {
  std::vector<uint8_t> bytes;
  fc::CalibrationSet set;
  std::string err;
  if (!probe::read_calibration_file(path, bytes, set, err)) return fail(err);
  const fc::LoadedCalibration loaded = fc::load(bytes);
  const uint32_t crc = loaded.crc32;
  const unsigned version = loaded.version;
  if (json) {
    std::printf("{\"version\":%u,\"length\":%zu,\"crc32\":\"%08X\",\"method\":\"%s\",\"reference_field_mgauss\":%s,\"units\":{",
                version, bytes.size(), crc, method_text(set.method), num(set.reference_field_mgauss).c_str());
    for (size_t u = 0; u < 2; ++u) {
      const fc::UnitCalibration& c = set.unit[u];
      const fc::FitQuality& f = set.fit[u];
      auto fit = [](float v) { return v == fc::kNoFit ? std::string("null") : num(v); };
      std::printf("%s\"%c\":{\"calibrated\":%s,\"gyro\":{\"bias_dps\":%s,\"scale_misalignment\":%s},"
                  "\"accel\":{\"bias_g\":%s,\"scale_misalignment\":%s,\"residual_rms_g\":%s},"
                  "\"mag\":{\"hard_iron_mgauss\":%s,\"soft_iron\":%s,\"residual_rms_mgauss\":%s}}",
                  u ? "," : "", u ? 'b' : 'a', (set.calibrated_units >> u) & 1u ? "true" : "false",
                  jvec(v3(c.gyro.bias_dps)).c_str(), jmat(m3(c.gyro.scale_misalignment)).c_str(),
                  jvec(v3(c.accel.bias_g)).c_str(), jmat(m3(c.accel.scale_misalignment)).c_str(),
                  fit(f.accel_residual_rms_g).c_str(), jvec(v3(c.mag.hard_iron_mgauss)).c_str(),
                  jmat(m3(c.mag.soft_iron)).c_str(), fit(f.mag_residual_rms_mgauss).c_str());
    }
    std::printf("}}\n");
    return kExitOk;
  }
  std::printf("calibration blob v%u, %zu bytes, CRC-32 %08X, magnetometer method %s, reference field %.4f mgauss\n",
              version, bytes.size(), crc, method_text(set.method), static_cast<double>(set.reference_field_mgauss));
  for (size_t u = 0; u < 2; ++u) {
    const fc::UnitCalibration& c = set.unit[u];
    std::printf("unit %c: %s\n", u ? 'b' : 'a', (set.calibrated_units >> u) & 1u ? "calibrated" : "identity (not calibrated)");
    std::printf("  gyro  bias_dps          %s\n", tvec(v3(c.gyro.bias_dps), 6).c_str());
    std::printf("  gyro  scale_misalignment %s\n", tmat(m3(c.gyro.scale_misalignment)).c_str());
    std::printf("  accel bias_g            %s\n", tvec(v3(c.accel.bias_g), 6).c_str());
    std::printf("  accel scale_misalignment %s\n", tmat(m3(c.accel.scale_misalignment)).c_str());
    std::printf("  mag   hard_iron_mgauss  %s\n", tvec(v3(c.mag.hard_iron_mgauss), 4).c_str());
    std::printf("  mag   soft_iron (W)     %s\n", tmat(m3(c.mag.soft_iron)).c_str());
    std::printf("  fit residual RMS        %s\n",
                version == fc::kBlobVersion1 ? "not recorded (blob version 1)" : fit_text(set.fit[u]).c_str());
  }
  return kExitOk;
}

std::string unit_json(const UnitResult& r, Method method) {
  const MagResult& m = r.mag;
  std::string s = "{\"mag\":{\"method\":" + jstr(method_name(method)) + ",\"hard_iron_mgauss\":" + jvec(m.hard_iron) +
                  ",\"soft_iron\":" + jmat(m.soft_iron) + ",\"soft_iron_distortion\":" + jmat(m.soft_iron.inverse()) +
                  ",\"coverage\":" + num(m.coverage) + ",\"samples_used\":" + std::to_string(m.samples_used) +
                  ",\"residual_rms_mgauss\":" + num(m.residual_rms_mgauss) +
                  ",\"residual_max_mgauss\":" + num(m.residual_max_mgauss) +
                  ",\"raw_residual_rms_mgauss\":" + num(m.raw_residual_rms_mgauss);
  if (method == Method::kHorizontal2d) {
    s += ",\"horizontal_residual_rms_mgauss\":" + num(m.horizontal_residual_rms_mgauss) +
         ",\"tilt_inclination_deg\":" + num(m.tilt_deg);
  }
  s += "},\"accel\":{\"calibrated\":" + std::string(r.accel.calibrated ? "true" : "false") +
       ",\"bias_g\":" + jvec(r.accel.bias) + ",\"scale_misalignment\":" + jmat(r.accel.matrix) +
       ",\"rests\":" + std::to_string(r.accel.rests) + ",\"rest_residual_rms_g\":" + num(r.accel.rest_rms_g) +
       ",\"raw_rest_residual_rms_g\":" + num(r.accel.raw_rest_rms_g) + ",\"note\":" + jstr(r.accel.note) + "}";
  s += ",\"gyro\":{\"bias_calibrated\":" + std::string(r.gyro.bias_calibrated ? "true" : "false") +
       ",\"matrix_calibrated\":" + std::string(r.gyro.matrix_calibrated ? "true" : "false") +
       ",\"bias_dps\":" + jvec(r.gyro.bias) + ",\"scale_misalignment\":" + jmat(r.gyro.matrix) +
       ",\"rest_s\":" + num(r.gyro.rest_s) + ",\"moves\":" + std::to_string(r.gyro.moves) +
       ",\"move_residual_rms_deg\":" + num(r.gyro.move_rms_deg) +
       ",\"raw_move_residual_rms_deg\":" + num(r.gyro.raw_move_rms_deg) + ",\"note\":" + jstr(r.gyro.note) + "}}";
  return s;
}

void unit_text(char name, const UnitResult& r, Method method, double field) {
  const MagResult& m = r.mag;
  std::printf("unit %c\n", name);
  std::printf("  mag (%s): %zu samples, coverage %.2f\n", method_name(method), m.samples_used, m.coverage);
  std::printf("    hard iron h [mgauss]      %s\n", tvec(m.hard_iron).c_str());
  std::printf("    soft iron W (B = W(m-h))  %s\n", tmat(m.soft_iron).c_str());
  std::printf("    soft iron S = W^-1        %s\n", tmat(m.soft_iron.inverse()).c_str());
  std::printf("    residual |B| - %.2f: RMS %.3f mgauss, max %.3f (raw: RMS %.3f)\n", field, m.residual_rms_mgauss,
              m.residual_max_mgauss, m.raw_residual_rms_mgauss);
  if (method == Method::kHorizontal2d) {
    std::printf("    horizontal residual RMS %.3f mgauss at tilt %.2f deg; %s\n", m.horizontal_residual_rms_mgauss,
                m.tilt_deg, m.note.c_str());
  }
  std::printf("  accel: %s (%zu rests; | |f| - 1 g | RMS %.5f g, raw %.5f g)\n",
              r.accel.calibrated ? "calibrated" : "bias/scale not calibrated", r.accel.rests, r.accel.rest_rms_g,
              r.accel.raw_rest_rms_g);
  if (r.accel.calibrated) {
    std::printf("    bias [g] %s\n    matrix   %s\n", tvec(r.accel.bias, 6).c_str(), tmat(r.accel.matrix).c_str());
  }
  if (!r.accel.note.empty()) std::printf("    %s\n", r.accel.note.c_str());
  std::printf("  gyro: bias %s (%.1f s of rest)", r.gyro.bias_calibrated ? "from rests" : "not calibrated", r.gyro.rest_s);
  if (r.gyro.bias_calibrated) std::printf(" %s deg/s", tvec(r.gyro.bias, 5).c_str());
  std::printf("\n");
  if (r.gyro.matrix_calibrated) {
    std::printf("    matrix %s from %zu turns (mismatch RMS %.4f deg, bias only %.4f deg)\n", tmat(r.gyro.matrix).c_str(),
                r.gyro.moves, r.gyro.move_rms_deg, r.gyro.raw_move_rms_deg);
  }
  if (!r.gyro.note.empty()) std::printf("    %s\n", r.gyro.note.c_str());
}

int run(int argc, char** argv) {
  CLI::App app{
      "Per-unit calibration of the dual-IMU probe (thesis §3.3) into the probe's calibration blob.\n"
      "Magnetometer hard and soft iron by the 2D horizontal method (§3.3.2, eq 3.3.7), the 3D min/max method "
      "(eq 3.3.8-3.3.17) or a least-squares ellipsoid fit; accelerometer bias and scale/misalignment from rest "
      "segments in many attitudes; gyro bias from the rests and scale/misalignment from the turns between them.\n"
      "The soft iron is scaled so that the calibrated |B| equals --field. `probe-calib show calib.bin` prints a blob."};
  app.name("probe-calib");
  std::string method_s, samples, unit_s = "both", out_path;
  bool json = false;
  Options opt;
  app.add_option("--method", method_s, "2d | minmax | ellipsoid")->check(CLI::IsMember({"2d", "minmax", "ellipsoid"}));
  app.add_option("--samples", samples, "sample CSV (DESIGN.md §5)");
  app.add_option("--unit", unit_s, "a | b | both (default both)")->check(CLI::IsMember({"a", "b", "both"}));
  app.add_option("--out", out_path, "calibration blob to write");
  app.add_flag("--json", json, "print the results as one JSON object");
  app.add_option("--field", opt.field_mgauss, "reference total field, mgauss (default 561.25 = 56125 nT)")
      ->check(probe::cli::decimal_in(1.0, 10000.0));
  app.add_option("--field-horizontal", opt.field_horizontal_mgauss,
                 "reference horizontal field for --method 2d, mgauss (default 161.15)")
      ->check(probe::cli::decimal_in(1.0, 10000.0));
  app.add_option("--latitude", opt.latitude_deg, "latitude for the Earth rate, deg (default 51.08)")
      ->check(probe::cli::decimal_in(-90.0, 90.0));
  app.add_option("--min-coverage", opt.min_coverage, "refuse below this coverage fraction (default 0.75)")
      ->check(probe::cli::decimal_in(0.0, 1.0));
  CLI::App* show_cmd = app.add_subcommand("show", "print a calibration blob");
  std::string show_path;
  bool show_json = false;
  show_cmd->add_option("blob", show_path, "calibration blob")->required();
  show_cmd->add_flag("--json", show_json, "as JSON");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    return fail(what.substr(0, what.find('\n')), kExitUsage);
  }
  if (*show_cmd) return show(show_path, show_json || json);
  if (method_s.empty()) return fail("--method is required (2d, minmax or ellipsoid)", kExitUsage);
  if (samples.empty()) return fail("--samples is required", kExitUsage);
  if (out_path.empty()) return fail("--out is required", kExitUsage);
  opt.method = method_s == "2d" ? Method::kHorizontal2d : method_s == "minmax" ? Method::kMinMax : Method::kEllipsoid;
  if (opt.method == Method::kHorizontal2d && !(opt.field_horizontal_mgauss < opt.field_mgauss)) {
    return fail("--field-horizontal must be below --field", kExitUsage);
  }

  std::vector<probe::SampleRow> rows;
  probe::CsvError err;
  if (!probe::read_sample_csv(samples, rows, err)) return fail(err.message);
  if (rows.size() > 1) opt.dt_s = (rows.back().t_s - rows.front().t_s) / static_cast<double>(rows.size() - 1);

  fc::CalibrationSet set;
  set.method = to_blob_method(opt.method);
  set.reference_field_mgauss = static_cast<float>(opt.field_mgauss);
  std::string json_units;
  std::array<UnitData, 2> data;
  for (int u = 0; u < 2; ++u) {
    const char name = u == 0 ? 'a' : 'b';
    if (unit_s != "both" && unit_s[0] != name) continue;
    UnitData& d = data[static_cast<size_t>(u)];
    for (const probe::SampleRow& row : rows) {
      const std::optional<probe::UnitSample>& s = u == 0 ? row.a : row.b;
      if (!s) continue;
      d.gyro_dps.emplace_back(s->gyro_dps[0], s->gyro_dps[1], s->gyro_dps[2]);
      d.accel_g.emplace_back(s->accel_g[0], s->accel_g[1], s->accel_g[2]);
      d.mag_mgauss.emplace_back(s->mag_mgauss[0], s->mag_mgauss[1], s->mag_mgauss[2]);
    }
    if (d.mag_mgauss.empty()) {
      return fail(samples + ": unit " + std::string(1, name) + " is absent (no values in its columns)" +
                  (unit_s == "both" ? std::string("; calibrate the other one with --unit ") + (u == 0 ? "b" : "a") : ""));
    }
  }
  for (int u = 0; u < 2; ++u) {
    const char name = u == 0 ? 'a' : 'b';
    if (unit_s != "both" && unit_s[0] != name) continue;
    UnitResult r;
    if (auto e = calibrate_unit(data[static_cast<size_t>(u)], opt, r)) {
      return fail(samples + ": unit " + std::string(1, name) + ": " + *e);
    }
    set.unit[static_cast<size_t>(u)] = r.cal;
    // The fit quality travels with the blob: the probe reports it in status.
    set.fit[static_cast<size_t>(u)] = {static_cast<float>(r.mag.residual_rms_mgauss),
                                       r.accel.calibrated ? static_cast<float>(r.accel.rest_rms_g) : fc::kNoFit};
    set.calibrated_units = static_cast<uint8_t>(set.calibrated_units | (1u << u));
    if (json) {
      json_units += (json_units.empty() ? "" : ",") + std::string("\"") + name + "\":" + unit_json(r, opt.method);
    } else {
      unit_text(name, r, opt.method, opt.field_mgauss);
    }
  }
  std::vector<uint8_t> blob(fc::kBlobSize);
  if (const fc::BlobStatus st = fc::serialize(set, blob); st != fc::BlobStatus::kOk) {
    return fail(std::string("cannot write the blob: ") + fc::to_string(st));
  }
  // Written beside the target and renamed onto it: a blob installed where a
  // probe reads it is replaced whole or not at all (a crash keeps the old one).
  probe::OutputFile out;
  std::string werr;
  if (!out.open(out_path, werr)) return fail(out_path + ": " + werr);
  if (std::fwrite(blob.data(), 1, blob.size(), out.get()) != blob.size()) {
    out.discard();
    return fail(out_path + ": cannot write");
  }
  if (!out.commit(werr)) return fail(out_path + ": " + werr);
  if (json) {
    std::printf("{\"method\":%s,\"samples\":%s,\"out\":%s,\"field_mgauss\":%s,\"units\":{%s}}\n",
                jstr(method_name(opt.method)).c_str(), jstr(samples).c_str(), jstr(out_path).c_str(),
                num(opt.field_mgauss).c_str(), json_units.c_str());
  } else {
    std::printf("wrote %s (%zu bytes)\n", out_path.c_str(), blob.size());
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}
