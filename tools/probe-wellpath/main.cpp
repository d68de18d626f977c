// probe-wellpath: survey stations in, well path out (DESIGN.md §6, contract).
//   probe-wellpath --method mcm|tangential|radius|asc --in S.csv --out P.csv [--units m|ft]
// Input and output formats: README.md. Every failure is one line on stderr
// and a non-zero exit: 1 bad input file or path, 2 bad arguments.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>
#include <string>
#include <vector>

#include "fusion/wellpath.hpp"
#include "probe/output_file.hpp"
#include "probe_wellpath/survey_csv.hpp"

namespace {

namespace wp = fusion::wellpath;
using probe_wellpath::Units;

constexpr int kExitOk = 0;
constexpr int kExitBadFile = 1;
constexpr int kExitUsage = 2;

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

void fail_line(const std::string& msg) { std::fprintf(stderr, "probe-wellpath: %s\n", one_line(msg).c_str()); }

std::string reason(wp::Status s) {
  switch (s) {
    case wp::Status::kDoglegUndefined:
      return "the survey turns back on itself (dogleg of ~180°): minimum curvature is undefined there";
    case wp::Status::kBadStation: return "invalid station";
    case wp::Status::kDepthNotIncreasing: return "depth not increasing";
    default: return std::string("well path calculation failed (") + wp::to_string(s) + ")";
  }
}

int run(int argc, char** argv) {
  CLI::App app{
      "Well path from survey stations: minimum curvature, balanced tangential, radius of curvature or the ASC "
      "spline (Abughaban 2016, not-a-knot).\nInput columns md_m,inc_deg,azi_deg (other columns ignored); optional "
      "north_m,east_m,tvd_m give the first row's position (tie-on), otherwise the first station is at north = "
      "east = 0, TVD = its MD. Output: md_m,inc_deg,azi_deg,north_m,east_m,tvd_m,dls_deg_30m. With --units ft "
      "every length column is in feet (md_ft, north_ft, ...) and DLS in deg/100ft."};
  app.name("probe-wellpath");

  std::string method_name, in_path, out_path;
  Units units = Units::kMetres;
  const std::map<std::string, wp::Method> methods{{"mcm", wp::Method::kMinimumCurvature},
                                                  {"tangential", wp::Method::kBalancedTangential},
                                                  {"radius", wp::Method::kRadiusOfCurvature},
                                                  {"asc", wp::Method::kAdvancedSplineCurve}};
  app.add_option("--method", method_name, "mcm | tangential | radius | asc")
      ->required()
      ->check(CLI::IsMember({"mcm", "tangential", "radius", "asc"}));
  app.add_option("--in", in_path, "survey CSV (md_m,inc_deg,azi_deg, ...)")->required();
  app.add_option("--out", out_path, "well-path CSV to write ('-' for standard output)")->required();
  const std::map<std::string, Units> unit_map{{"m", Units::kMetres}, {"ft", Units::kFeet}};
  app.add_option("--units", units, "length unit of the files: m (default) or ft")
      ->transform(CLI::CheckedTransformer(unit_map));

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
  const wp::Method method = methods.at(method_name);

  probe_wellpath::Survey survey;
  std::string err;
  if (!probe_wellpath::read_survey_file(in_path, units, survey, err)) {
    fail_line(err);
    return kExitBadFile;
  }
  const wp::Position tie = survey.has_tie_on ? survey.tie_on : probe_wellpath::default_tie_on(survey.stations[0]);
  std::vector<wp::PathPoint<double>> path(survey.stations.size());
  std::vector<double> scratch(method == wp::Method::kAdvancedSplineCurve ? wp::asc_scratch_size(path.size()) : 0);
  const wp::PathResult r =
      wp::compute_path<double>(method, std::span<const wp::StationD>(survey.stations),
                               tie, std::span<wp::PathPoint<double>>(path), std::span<double>(scratch));
  if (r.status != wp::Status::kOk) {
    const std::size_t i = std::min(r.station, survey.line.size() - 1);
    fail_line(in_path + ":" + std::to_string(survey.line[i]) + ": " + reason(r.status));
    return kExitBadFile;
  }

  const std::string text = probe_wellpath::format_path(survey, units, path);
  if (out_path == "-") {
    if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0) {
      fail_line("cannot write to standard output");
      return kExitBadFile;
    }
    return kExitOk;
  }
  // Beside the target, renamed onto it when whole: a failed write leaves
  // the previous file, never a truncated one.
  probe::OutputFile out;
  std::string werr;
  if (!out.open(out_path, werr)) {
    fail_line("cannot create " + out_path + ": " + werr);
    return kExitBadFile;
  }
  if (std::fwrite(text.data(), 1, text.size(), out.get()) != text.size()) {
    out.discard();
    fail_line("cannot write " + out_path);
    return kExitBadFile;
  }
  if (!out.commit(werr)) {
    fail_line("cannot write " + out_path + ": " + werr);
    return kExitBadFile;
  }
  return kExitOk;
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
