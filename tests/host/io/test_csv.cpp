// The CSV readers of host/io (DESIGN.md §5): the truth file's tool form
// (toolface_deg, valid), unknown positions (empty cells), one-line errors
// naming file, line and column, and gzip-compressed input (told by the magic
// bytes; truncated or corrupt data is an error, never a crash).
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "probe/csv.hpp"
#include "test_common/run_tool.hpp"

namespace {

using probe::CsvError;
using probe::SampleRow;
using probe::TruthRow;

const std::string kTool = std::string(probe::kTruthHeader) + "," + probe::kTruthToolHeader;
const std::string kToolDyn = kTool + "," + probe::kTruthDynHeader;

std::string tmp(const std::string& name) { return test_common::temp_path("csv_" + name); }

std::string write(const std::string& name, const std::string& text) {
  const std::string p = tmp(name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

std::string slurp_binary(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// gzip `text` into `path` (one member, or appended as another member).
void gzip_to(const std::string& path, const std::string& text, bool append = false) {
  gzFile g = gzopen(path.c_str(), append ? "ab" : "wb");
  ASSERT_NE(g, nullptr);
  ASSERT_EQ(gzwrite(g, text.data(), static_cast<unsigned>(text.size())), static_cast<int>(text.size()));
  ASSERT_EQ(gzclose(g), Z_OK);
}

bool one_line(const std::string& s) { return !s.empty() && s.find('\n') == std::string::npos; }

// A plausible sample row at time t (both units present, md empty).
std::string sample_row(double t) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%.9g,0.1,-0.2,0.3,0.01,0.02,-1,200,30,-500,25,0.1,-0.2,0.3,0.01,0.02,-1,200,30,-500,26,", t);
  return buf;
}

std::string sample_text(size_t rows) {
  std::string s = std::string(probe::kSampleHeader) + "\n";
  for (size_t i = 0; i < rows; ++i) s += sample_row(static_cast<double>(i) / 204.8) + "\n";
  return s;
}

// A tool-form truth text of `rows` rows; every 7th row invalid, every 5th
// without IMU B's position.
std::string tool_truth_text(size_t rows) {
  std::string s = kTool + "\n";
  char buf[200];
  for (size_t i = 0; i < rows; ++i) {
    const double t = static_cast<double>(i) / 204.8, x = static_cast<double>(i);
    const bool b_known = i % 5 != 0;
    std::snprintf(buf, sizeof buf, "%.9g,%.6f,%.6f,0.1,0.2,0.3,%s,%.4f,%d\n", t, std::fmod(7.0 * x, 360.0),
                  10.0 + 0.01 * x, b_known ? "1.1,1.2,1.3" : ",,", std::fmod(3.0 * x, 360.0), i % 7 == 0 ? 0 : 1);
    s += buf;
  }
  return s;
}

void expect_same(const std::vector<TruthRow>& a, const std::vector<TruthRow>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t_s, b[i].t_s) << i;
    EXPECT_EQ(a[i].azimuth_deg, b[i].azimuth_deg) << i;
    EXPECT_EQ(a[i].inclination_deg, b[i].inclination_deg) << i;
    EXPECT_EQ(a[i].toolface_deg, b[i].toolface_deg) << i;
    EXPECT_EQ(a[i].valid, b[i].valid) << i;
    EXPECT_EQ(a[i].tool_form, b[i].tool_form) << i;
    EXPECT_EQ(a[i].have_position, b[i].have_position) << i;
    if (a[i].have_position[0]) {
      EXPECT_EQ(a[i].a_ned_m, b[i].a_ned_m) << i;
    }
    if (a[i].have_position[1]) {
      EXPECT_EQ(a[i].b_ned_m, b[i].b_ned_m) << i;
    }
  }
}

TEST(TruthCsv, ReadsTheToolForm) {
  const std::string p = write("tool.csv", kTool +
                                              "\n0,10,20,1,2,3,4,5,6,30,1\n"
                                              "0.5,11,21,,,,4,5,6,359.5,0\n"
                                              "1,12,22, 1 ,2,3,,,,0,1\r\n");
  std::vector<TruthRow> rows;
  CsvError err;
  ASSERT_TRUE(probe::read_truth_csv(p, rows, err)) << err.message;
  ASSERT_EQ(rows.size(), 3u);
  for (const TruthRow& r : rows) {
    EXPECT_TRUE(r.tool_form);
    EXPECT_FALSE(r.have_dyn);
  }
  EXPECT_DOUBLE_EQ(rows[0].azimuth_deg, 10.0);
  EXPECT_DOUBLE_EQ(rows[0].inclination_deg, 20.0);
  EXPECT_DOUBLE_EQ(rows[0].toolface_deg, 30.0);
  EXPECT_TRUE(rows[0].valid);
  EXPECT_EQ(rows[0].have_position, (std::array<bool, 2>{true, true}));
  EXPECT_EQ(rows[0].a_ned_m, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(rows[0].b_ned_m, (std::array<double, 3>{4, 5, 6}));
  EXPECT_DOUBLE_EQ(rows[1].toolface_deg, 359.5);
  EXPECT_FALSE(rows[1].valid);
  EXPECT_EQ(rows[1].have_position, (std::array<bool, 2>{false, true}));
  EXPECT_EQ(rows[2].have_position, (std::array<bool, 2>{true, false}));
  EXPECT_EQ(rows[2].a_ned_m, (std::array<double, 3>{1, 2, 3}));
  EXPECT_TRUE(rows[2].valid);
}

TEST(TruthCsv, ReadsTheExtensionColumnsAfterTheToolColumns) {
  const std::string p = write("tool_dyn.csv", kToolDyn +
                                                  "\n0,10,20,1,2,3,4,5,6,30,1,0.1,0.2,0.3,0.4,0.5,0.6\n"
                                                  "1,10,20,1,2,3,4,5,6,30,0,,,,,,\n");
  std::vector<TruthRow> rows;
  CsvError err;
  ASSERT_TRUE(probe::read_truth_csv(p, rows, err)) << err.message;
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_TRUE(rows[0].have_dyn);
  EXPECT_EQ(rows[0].a_dyn_g, (std::array<double, 3>{0.1, 0.2, 0.3}));
  EXPECT_EQ(rows[0].b_dyn_g, (std::array<double, 3>{0.4, 0.5, 0.6}));
  EXPECT_DOUBLE_EQ(rows[0].toolface_deg, 30.0);
  EXPECT_FALSE(rows[1].have_dyn);
  EXPECT_FALSE(rows[1].valid);
}

TEST(TruthCsv, RigFileKeepsItsFormAndEmptyPositionsAreUnknown) {
  const std::string p = write("rig.csv", std::string(probe::kTruthHeader) +
                                             ",something_else\n"
                                             "0,10,20,,,,4,5,6,junk\n"
                                             "1,10,20,1,2,3,4,5,6,junk\n");
  std::vector<TruthRow> rows;
  CsvError err;
  ASSERT_TRUE(probe::read_truth_csv(p, rows, err)) << err.message;
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_FALSE(rows[0].tool_form);
  EXPECT_TRUE(rows[0].valid);  // a rig file: every row is a reference
  EXPECT_EQ(rows[0].have_position, (std::array<bool, 2>{false, true}));
  EXPECT_EQ(rows[1].have_position, (std::array<bool, 2>{true, true}));
}

TEST(TruthCsv, BadCellsGiveOneLineNamingFileLineAndColumn) {
  struct Case {
    std::string header, row, expect;  // expect follows "PATH:"
  } cases[] = {
      {kTool, "1,10,20,1,2,3,4,5,6,x,1", "3: column toolface_deg is not a finite number: 'x'"},
      {kTool, "1,10,20,1,2,3,4,5,6,nan,1", "3: column toolface_deg is not a finite number: 'nan'"},
      {kTool, "1,10,20,1,2,3,4,5,6,30,2", "3: column valid is not 0 or 1: '2'"},
      {kTool, "1,10,20,1,2,3,4,5,6,30,", "3: column valid is not 0 or 1: ''"},
      {kTool, "1,10,20,1,2,3,4,5,6,30,1.0", "3: column valid is not 0 or 1: '1.0'"},
      {kTool, "1,10,20,1,2,3,4,5,6,,1", "3: column toolface_deg is not a finite number: ''"},
      {kTool, "1,inf,20,1,2,3,4,5,6,30,1", "3: column azimuth_deg is not a finite number: 'inf'"},
      {kTool, "1,1e308,20,1,2,3,4,5,6,30,1", "3: column azimuth_deg 1e308 is outside [-360, 360] deg"},
      {probe::kTruthHeader, "1,10,-720,1,2,3,4,5,6", "3: column inclination_deg -720 is outside [-360, 360] deg"},
      {kTool, "1,10,20,1,2,3,4,5,6,361,1", "3: column toolface_deg 361 is outside [-360, 360] deg"},
      {kTool, "1,10,20,1,zz,3,4,5,6,30,1", "3: column a_e_m is not a finite number: 'zz'"},
      {kTool, "1,10,20,,2,3,4,5,6,30,1",
       "3: column a_n_m is empty but not the other position cells of unit a (all three empty = unknown)"},
      {probe::kTruthHeader, "1,10,20,1,2,3,4,5,",
       "3: column b_d_m is empty but not the other position cells of unit b (all three empty = unknown)"},
      {probe::kTruthHeader, "1,10,x20,1,2,3,4,5,6", "3: column inclination_deg is not a finite number: 'x20'"},
      {kToolDyn, "1,10,20,1,2,3,4,5,6,30,1,0,0,0,0,0,q", "3: column b_dyn_z_g is not a finite number: 'q'"},
      {kToolDyn, "1,10,20,1,2,3,4,5,6,30,1,0,,0,0,0,0", "3: column a_dyn_y_g is not a finite number: ''"},
      {kTool, "1,10,20,1,2,3,4,5,6,30", "3: has 10 columns, expected 11 (truncated row?)"},
      {kTool, "0,10,20,1,2,3,4,5,6,30,1", "3: time does not increase"},
      {std::string(probe::kTruthHeader) + ",toolface_deg", "1,10,20,1,2,3,4,5,6,30",
       "1: header column 11 is '(missing)', expected 'valid' (a tool file has toolface_deg,valid after b_d_m)"},
      {std::string(probe::kTruthHeader) + ",toolface_deg,ok", "1,10,20,1,2,3,4,5,6,30,1",
       "1: header column 11 is 'ok', expected 'valid' (a tool file has toolface_deg,valid after b_d_m)"},
  };
  int n = 0;
  for (const Case& c : cases) {
    const bool tool = c.header.find("toolface_deg,valid") != std::string::npos;
    const std::string first = tool ? "0,10,20,1,2,3,4,5,6,30,1" : "0,10,20,1,2,3,4,5,6";
    const std::string first_dyn = c.header == kToolDyn ? first + ",0,0,0,0,0,0" : first;
    const std::string p = write("bad" + std::to_string(n++) + ".csv", c.header + "\n" + first_dyn + "\n" + c.row + "\n");
    std::vector<TruthRow> rows;
    CsvError err;
    EXPECT_FALSE(probe::read_truth_csv(p, rows, err)) << c.row;
    EXPECT_EQ(err.message, p + ":" + c.expect) << c.row;
    EXPECT_TRUE(one_line(err.message)) << err.message;
  }
}

TEST(SampleCsv, BadCellsNameTheColumn) {
  std::string row = sample_row(0.1);
  row.replace(row.find(",0.01,"), 6, ",0.0x,");  // the first a_ax_g
  const std::string p = write("bad_samples.csv", std::string(probe::kSampleHeader) + "\n" + sample_row(0) + "\n" + row + "\n");
  std::vector<SampleRow> rows;
  CsvError err;
  EXPECT_FALSE(probe::read_sample_csv(p, rows, err));
  EXPECT_EQ(err.message, p + ":3: column a_ax_g is not a finite number: '0.0x'");
}

TEST(TruthCsv, WritersRoundTripUnknownPositionsInBothForms) {
  for (const bool tool_form : {false, true}) {
    std::vector<TruthRow> rows(4);
    for (size_t i = 0; i < rows.size(); ++i) {
      TruthRow& r = rows[i];
      r.t_s = 0.25 * static_cast<double>(i);
      r.azimuth_deg = 359.9 - static_cast<double>(i);
      r.inclination_deg = 45.125;
      r.a_ned_m = {0.1, -0.2, 0.3};
      r.b_ned_m = {1.0, -2.0, 3.0};
      r.have_position = {i != 1, i != 2};
      r.tool_form = tool_form;
      if (tool_form) {
        r.toolface_deg = 0.5 + 90.0 * static_cast<double>(i);
        r.valid = i != 3;
      }
    }
    const std::string p = tmp(tool_form ? "rt_tool.csv" : "rt_rig.csv");
    probe::TruthCsvWriter w;
    CsvError err;
    ASSERT_TRUE(w.open(p, err, false, tool_form)) << err.message;
    for (const TruthRow& r : rows) w.write(r);
    ASSERT_TRUE(w.close(err)) << err.message;
    std::vector<TruthRow> back;
    ASSERT_TRUE(probe::read_truth_csv(p, back, err)) << err.message;
    expect_same(rows, back);
  }
}

TEST(CsvGzip, ReadsCompressedSamplesAndTruthAsThePlainFiles) {
  const std::string s_text = sample_text(3000), t_text = tool_truth_text(3000);
  const std::string s_plain = write("s.csv", s_text), t_plain = write("t.csv", t_text);
  const std::string s_gz = tmp("s.csv.gz"), t_gz = tmp("t.csv.gz");
  gzip_to(s_gz, s_text);
  gzip_to(t_gz, t_text);
  ASSERT_EQ(static_cast<unsigned char>(slurp_binary(t_gz)[0]), 0x1f);
  CsvError err;
  std::vector<SampleRow> sp, sg;
  ASSERT_TRUE(probe::read_sample_csv(s_plain, sp, err)) << err.message;
  ASSERT_TRUE(probe::read_sample_csv(s_gz, sg, err)) << err.message;
  ASSERT_EQ(sg.size(), 3000u);
  ASSERT_EQ(sp.size(), sg.size());
  for (size_t i = 0; i < sp.size(); ++i) {
    ASSERT_EQ(sp[i].t_s, sg[i].t_s);
    ASSERT_TRUE(sg[i].a && sg[i].b);
    EXPECT_EQ(sp[i].a->mag_mgauss, sg[i].a->mag_mgauss);
    EXPECT_EQ(sp[i].b->temp_c, sg[i].b->temp_c);
  }
  std::vector<TruthRow> tp, tg;
  ASSERT_TRUE(probe::read_truth_csv(t_plain, tp, err)) << err.message;
  ASSERT_TRUE(probe::read_truth_csv(t_gz, tg, err)) << err.message;
  ASSERT_EQ(tg.size(), 3000u);
  expect_same(tp, tg);
  EXPECT_FALSE(tg[0].valid);
  EXPECT_FALSE(tg[5].have_position[1]);
}

TEST(CsvGzip, CompressionIsToldByTheMagicBytesNotTheName) {
  const std::string t_text = tool_truth_text(50);
  const std::string gz_named_csv = tmp("really_gzip.csv");
  gzip_to(gz_named_csv, t_text);
  const std::string plain_named_gz = write("really_plain.csv.gz", t_text);
  CsvError err;
  std::vector<TruthRow> a, b;
  ASSERT_TRUE(probe::read_truth_csv(gz_named_csv, a, err)) << err.message;
  ASSERT_TRUE(probe::read_truth_csv(plain_named_gz, b, err)) << err.message;
  EXPECT_EQ(a.size(), 50u);
  expect_same(a, b);
}

TEST(CsvGzip, ReadsEveryMemberOfAMultiMemberFile) {
  const std::string t_text = tool_truth_text(400);
  const size_t cut = t_text.find('\n', t_text.size() / 2) + 1;
  const std::string p = tmp("multi.csv.gz");
  gzip_to(p, t_text.substr(0, cut));
  gzip_to(p, t_text.substr(cut), true);
  std::vector<TruthRow> rows;
  CsvError err;
  ASSERT_TRUE(probe::read_truth_csv(p, rows, err)) << err.message;
  EXPECT_EQ(rows.size(), 400u);
}

TEST(CsvGzip, TruncatedFileGivesOneClearLine) {
  const std::string t_text = tool_truth_text(3000);
  const std::string whole = tmp("whole.csv.gz");
  gzip_to(whole, t_text);
  const std::string gz = slurp_binary(whole);
  ASSERT_GT(gz.size(), 100u);
  // Inside the header, inside the deflate data (mid-row), inside the trailer.
  for (const size_t keep : {size_t{2}, size_t{9}, gz.size() / 3, gz.size() / 2, gz.size() - 5, gz.size() - 1}) {
    const std::string p = write("cut_" + std::to_string(keep) + ".csv.gz", gz.substr(0, keep));
    std::vector<TruthRow> rows;
    CsvError err;
    EXPECT_FALSE(probe::read_truth_csv(p, rows, err)) << keep;
    EXPECT_TRUE(one_line(err.message)) << err.message;
    EXPECT_EQ(err.message.rfind(p + ":", 0), 0u) << err.message;
    EXPECT_NE(err.message.find("gzip data truncated (the file ends inside the compressed stream)"), std::string::npos)
        << keep << ": " << err.message;
    std::vector<SampleRow> srows;
    EXPECT_FALSE(probe::read_sample_csv(p, srows, err)) << keep;
    EXPECT_TRUE(one_line(err.message)) << err.message;
  }
}

TEST(CsvGzip, CorruptDataIsAnErrorNotARowOfGarbage) {
  const std::string t_text = tool_truth_text(3000);
  const std::string whole = tmp("whole.csv.gz");
  gzip_to(whole, t_text);
  std::string gz = slurp_binary(whole);
  // The CRC-32 in the trailer (bytes -8..-5): the data decode, the check fails.
  std::string bad_crc = gz;
  bad_crc[bad_crc.size() - 8] = static_cast<char>(bad_crc[bad_crc.size() - 8] ^ 0x5a);
  const std::string p = write("bad_crc.csv.gz", bad_crc);
  std::vector<TruthRow> rows;
  CsvError err;
  EXPECT_FALSE(probe::read_truth_csv(p, rows, err));
  EXPECT_EQ(err.message.rfind(p + ":", 0), 0u) << err.message;
  EXPECT_NE(err.message.find("corrupt gzip data (incorrect data check)"), std::string::npos) << err.message;
  EXPECT_TRUE(one_line(err.message)) << err.message;
  // Bytes flipped in the middle of the deflate data: whatever the rows read
  // as, the file is reported corrupt (or a bad row), in one line, no crash.
  for (size_t at : {gz.size() / 4, gz.size() / 2}) {
    std::string mid = gz;
    for (size_t i = 0; i < 4; ++i) mid[at + i] = static_cast<char>(mid[at + i] ^ 0xff);
    const std::string q = write("bad_mid_" + std::to_string(at) + ".csv.gz", mid);
    EXPECT_FALSE(probe::read_truth_csv(q, rows, err)) << at;
    EXPECT_TRUE(one_line(err.message)) << err.message;
    EXPECT_NE(err.message.find("gzip"), std::string::npos) << err.message;
  }
}

TEST(CsvGzip, AnEmptyCompressedFileSaysSo) {
  const std::string p = tmp("empty.csv.gz");
  gzip_to(p, "");
  std::vector<TruthRow> rows;
  CsvError err;
  EXPECT_FALSE(probe::read_truth_csv(p, rows, err));
  EXPECT_EQ(err.message.rfind(p + ":1: empty file", 0), 0u) << err.message;
}

}  // namespace

TEST(SampleCsv, AFileWithoutNewlinesIsReadNoFurtherThanALine) {
  // 8 MB of digits and commas with no newline after the header: refused at
  // the reader's line limit (64 KiB), not read into memory whole.
  const std::string p = tmp("no_newlines.csv");
  {
    std::FILE* f = std::fopen(p.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fputs((std::string(probe::kSampleHeader) + "\n").c_str(), f);
    const std::string chunk(1 << 20, '7');
    for (int i = 0; i < 8; ++i) std::fwrite(chunk.data(), 1, chunk.size(), f);
    std::fclose(f);
  }
  std::vector<SampleRow> rows;
  CsvError err;
  EXPECT_FALSE(probe::read_sample_csv(p, rows, err));
  EXPECT_NE(err.message.find(p + ":2: a line longer than 65536 bytes"), std::string::npos) << err.message;
  EXPECT_LT(err.message.size(), 200u);
}

TEST(SampleCsv, ABadCellIsQuotedShort) {
  // A 10 000-character cell: the message quotes at most ~80 characters of it.
  std::string row = sample_row(0.1);
  row.replace(row.find(",0.01,"), 6, "," + std::string(10000, 'x') + ",");
  const std::string p = write("long_cell.csv", std::string(probe::kSampleHeader) + "\n" + sample_row(0) + "\n" + row + "\n");
  std::vector<SampleRow> rows;
  CsvError err;
  EXPECT_FALSE(probe::read_sample_csv(p, rows, err));
  EXPECT_NE(err.message.find("column a_ax_g is not a finite number"), std::string::npos) << err.message.substr(0, 200);
  EXPECT_LT(err.message.size(), p.size() + 200);
}
