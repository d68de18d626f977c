#pragma once
// Survey CSV files for probe-wellpath (host-only). Format: README.md beside
// this folder. Readers never throw; errors are one line "FILE:LINE: reason".
#include <string>
#include <vector>

#include "fusion/wellpath.hpp"
#include "probe/line_source.hpp"

namespace probe_wellpath {

enum class Units { kMetres, kFeet };

inline constexpr double kFootM = 0.3048;  ///< international foot, exact

/// Column suffix of a length unit: "m" or "ft".
const char* suffix(Units u);

struct Survey {
  std::vector<fusion::wellpath::StationD> stations;  ///< md in metres
  /// Original text of md, inc, azi per row, echoed to the output unchanged.
  std::vector<std::string> md_text, inc_text, azi_text;
  bool has_tie_on = false;
  fusion::wellpath::Position tie_on{};  ///< metres; when has_tie_on
  std::vector<int> line;                ///< 1-based file line of each station
};

/// Read a survey: header with md_<u>, inc_deg, azi_deg (any order, other
/// columns ignored), optionally north_<u>, east_<u>, tvd_<u> giving the
/// first row's position (the tie-on). Checks numbers, ranges and depth order.
bool read_survey(const std::string& path, const std::string& text, Units units, Survey& out,
                 std::string& err);
/// The file is read line by line (probe/line_source.hpp, plain text): a line
/// longer than kSurveyLineLimits is refused, "FILE:LINE: a line longer than
/// 65536 bytes (not a survey CSV)", after reading no further than it.
bool read_survey_file(const std::string& path, Units units, Survey& out, std::string& err);
inline constexpr probe::LineLimits kSurveyLineLimits{65536, 0, false, "a survey CSV"};

/// Position of the first station when the file has no tie-on: north = east
/// = 0 and TVD = its MD (hole taken as vertical from MD 0).
fusion::wellpath::Position default_tie_on(const fusion::wellpath::StationD& first);

/// Output text: the input's md, inc, azi then north, east, tvd, dls, in the
/// input's length unit (dls in deg/30 m, or deg/100 ft for feet).
std::string format_path(const Survey& s, Units units,
                        const std::vector<fusion::wellpath::PathPoint<double>>& path);

}  // namespace probe_wellpath
