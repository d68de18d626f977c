// probe-wellpath's survey reader on files that are not surveys (F6): read
// line by line, a line over 64 KiB is refused naming the file and the line
// after reading no further, and a bad cell is quoted to at most 80
// characters.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "test_common/temp_dir.hpp"

#include "probe_wellpath/survey_csv.hpp"

namespace {

using probe_wellpath::Survey;
using probe_wellpath::Units;

std::string temp(const std::string& name) { return test_common::temp_path(name); }

std::string refusal(const std::string& path) {
  Survey s;
  std::string err;
  if (probe_wellpath::read_survey_file(path, Units::kMetres, s, err)) return "";
  // Refused at a line over the limit: not even the rows before it are kept.
  if (err.find("a line longer than") != std::string::npos) {
    EXPECT_TRUE(s.stations.empty());
  }
  return err;
}

TEST(BoundedSurvey, AFileWithoutNewlinesIsRefusedAtItsFirstLine) {
  const std::string path = temp("flat.csv");
  std::ofstream(path) << std::string(300'000, '7');
  const std::string err = refusal(path);
  EXPECT_EQ(err, path + ":1: a line longer than 65536 bytes (not a survey CSV)");
}

TEST(BoundedSurvey, ALongLineAfterGoodRowsNamesItsLine) {
  const std::string path = temp("long_line.csv");
  std::ofstream(path) << "md_m,inc_deg,azi_deg\n0,0,0\n" << std::string(65'537, '1') << "\n30,1,2\n";
  EXPECT_EQ(refusal(path), path + ":3: a line longer than 65536 bytes (not a survey CSV)");
}

TEST(BoundedSurvey, ALineOfExactlyTheLimitIsRead) {
  // 65536 bytes is allowed: the cell is then judged as a number.
  const std::string path = temp("at_limit.csv");
  std::ofstream(path) << "md_m,inc_deg,azi_deg\n0,0," << std::string(65'536 - 4, '1') << "\n";
  const std::string err = refusal(path);
  EXPECT_EQ(err.rfind(path + ":2: ", 0), 0u) << err.substr(0, 200);
  EXPECT_NE(err.find("..."), std::string::npos);
  EXPECT_LT(err.size(), path.size() + 200);
}

TEST(BoundedSurvey, ABadCellIsQuotedToEightyCharacters) {
  const std::string path = temp("bad_cell.csv");
  std::ofstream(path) << "md_m,inc_deg,azi_deg\n0,0,0\n30," << std::string(1000, 'z') << ",1\n";
  const std::string err = refusal(path);
  EXPECT_EQ(err, path + ":3: bad number '" + std::string(80, 'z') + "...' in column inc_deg");
}

TEST(BoundedSurvey, TheFileAndTheTextReadersAgree) {
  const std::string text = "# a survey\nmd_m,inc_deg,azi_deg\n0,0,0\n30,1.5,20\n\n60,3,21";  // no final newline
  const std::string path = temp("good.csv");
  std::ofstream(path) << text;
  Survey from_file, from_text;
  std::string e1, e2;
  ASSERT_TRUE(probe_wellpath::read_survey_file(path, Units::kMetres, from_file, e1)) << e1;
  ASSERT_TRUE(probe_wellpath::read_survey(path, text, Units::kMetres, from_text, e2)) << e2;
  ASSERT_EQ(from_file.stations.size(), 3u);
  EXPECT_EQ(from_file.line, from_text.line);
  EXPECT_EQ(from_file.line, (std::vector<int>{3, 4, 6}));
  EXPECT_EQ(from_file.azi_text, from_text.azi_text);
}

TEST(BoundedSurvey, AMissingFileIsOneLine) {
  EXPECT_EQ(refusal("/nonexistent/s.csv"), "cannot open /nonexistent/s.csv: No such file or directory");
}

}  // namespace
