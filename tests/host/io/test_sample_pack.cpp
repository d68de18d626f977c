// The sample pack (hal/sim/sample_pack.hpp): PackSampleSource gives bit for
// bit what fw_host::CsvSampleSource gives on the CSV the pack was made from,
// for both units read in lockstep from one stream; corrupt packs end with the
// documented error and never hand a chip a NaN.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <random>

#include "fw_host/sim_board.hpp"
#include "pack_util.hpp"

namespace {

using hal::sim::PackHeader;
using hal::sim::PackReader;
using hal::sim::PackRow;
using hal::sim::PackSampleSource;
using hal::sim::PackStatus;
using hal::sim::PackStream;
using hal::sim::PhysicalSample;
using namespace packtest;

// Both units from one pack and from the CSV rows, compared at every instant.
struct Pair {
  MemoryReader mem;
  PackStream stream;
  PackSampleSource pack[2];
  fw_host::CsvSampleSource csv[2];
  PhysicalSample out_pack[2] = {sentinel(), sentinel()};
  PhysicalSample out_csv[2] = {sentinel(), sentinel()};
  const std::vector<probe::SampleRow>& rows;
  size_t compared = 0, answered = 0;

  Pair(std::vector<uint8_t> bytes, const std::vector<probe::SampleRow>& r, size_t chunk = 0)
      : mem(std::move(bytes), chunk),
        stream(mem),
        pack{PackSampleSource(stream, 0), PackSampleSource(stream, 1)},
        csv{fw_host::CsvSampleSource(r, 0), fw_host::CsvSampleSource(r, 1)},
        rows(r) {}

  // The outputs persist between calls, as a chip's would: a unit absent in a
  // row must leave them alone on both sides.
  void at(int64_t t, bool check_md = true) {
    bool got_pack[2], got_csv[2];
    for (int u = 0; u < 2; ++u) got_pack[u] = pack[u].sample_at(t, out_pack[u]);
    for (int u = 0; u < 2; ++u) got_csv[u] = csv[u].sample_at(t, out_csv[u]);
    for (int u = 0; u < 2; ++u) {
      ASSERT_EQ(got_pack[u], got_csv[u]) << "unit " << u << " t_ns " << t;
      ASSERT_TRUE(same_bits(out_pack[u], out_csv[u])) << "unit " << u << " t_ns " << t;
      ASSERT_FALSE(has_nan(out_pack[u]));
      const long i = csv[u].row_at(t);
      ASSERT_EQ(pack[u].last_row(), got_csv[u] ? i : -1) << "t_ns " << t;
      double md = -1.0;
      const bool has_md = got_csv[u] && rows[static_cast<size_t>(i)].md_m.has_value();
      ASSERT_EQ(pack[u].last_md(md), has_md);
      if (has_md) {
        ASSERT_EQ(md, *rows[static_cast<size_t>(i)].md_m);
      }
    }
    if (check_md) {
      double md = -1.0;
      const long i = csv[0].row_at(t);
      const bool has_md = i >= 0 && rows[static_cast<size_t>(i)].md_m.has_value();
      ASSERT_EQ(stream.md_at(t, md), has_md) << "t_ns " << t;
      if (has_md) {
        ASSERT_EQ(md, *rows[static_cast<size_t>(i)].md_m);
      }
    }
    ++compared;
    answered += got_csv[0] ? 1 : 0;
  }
};

std::vector<int64_t> off_grid(const std::vector<probe::SampleRow>& rows) {
  std::vector<int64_t> t;
  std::mt19937 rng(99);
  const double end = rows.back().t_s + 0.1;
  std::uniform_real_distribution<double> any(rows.front().t_s - 0.5, end);
  for (int i = 0; i < 2000; ++i) t.push_back(static_cast<int64_t>(any(rng) * 1e9));
  for (size_t i = 0; i < rows.size(); ++i) {
    const int64_t at = static_cast<int64_t>(std::llround(rows[i].t_s * 1e9));
    for (int64_t d : {-1, 0, 1}) t.push_back(at + d);
    if (i + 1 < rows.size()) {
      const int64_t mid = static_cast<int64_t>(std::llround(0.5 * (rows[i].t_s + rows[i + 1].t_s) * 1e9));
      for (int64_t d : {-2, -1, 0, 1, 2}) t.push_back(mid + d);
    }
  }
  // The end: last row + half a tick, either side.
  const int64_t half = static_cast<int64_t>(std::llround((rows.back().t_s + 0.5 / 204.8) * 1e9));
  for (int64_t d = -3; d <= 3; ++d) t.push_back(half + d);
  std::sort(t.begin(), t.end());
  return t;
}

TEST(SamplePackFormat, Crc32CheckValue) {
  const uint8_t s[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(hal::sim::pack_crc32(0, s, sizeof s), 0xCBF43926u);
}

TEST(SamplePackFormat, RowSizes) {
  EXPECT_EQ(hal::sim::pack_row_bytes(hal::sim::kPackUnitA | hal::sim::kPackUnitB), 101u);
  EXPECT_EQ(hal::sim::pack_row_bytes(hal::sim::kPackUnitA), 61u);
  EXPECT_EQ(hal::sim::pack_row_bytes(hal::sim::kPackUnitB), 61u);
  EXPECT_EQ(hal::sim::pack_row_bytes(0), 21u);
}

TEST(SamplePackFormat, FileIsHeaderPlusRows) {
  const auto rows = via_csv(make_rows({}), temp("s.csv"));
  const auto bytes = pack_bytes(rows, temp("s.psmp"));
  EXPECT_EQ(bytes.size(), 36u + 101u * rows.size());
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 4), "PSMP");
  PackHeader h;
  std::vector<PackRow> back;
  probe::CsvError err;
  ASSERT_TRUE(probe::read_sample_pack(temp("s.psmp"), h, back, err)) << err.message;
  EXPECT_EQ(h.rows, rows.size());
  EXPECT_EQ(h.units, 3);
  EXPECT_TRUE(h.has_md());
  EXPECT_EQ(h.t_first_s, rows.front().t_s);
  EXPECT_EQ(h.t_last_s, rows.back().t_s);
  ASSERT_EQ(back.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(back[i].t_s, rows[i].t_s);
    EXPECT_EQ(back[i].has_unit(0), rows[i].a.has_value());
    EXPECT_EQ(back[i].has_unit(1), rows[i].b.has_value());
    EXPECT_EQ(back[i].has_md(), rows[i].md_m.has_value());
  }
  // +Inf (1e39 cast to float) is kept, as the CSV path passes it on.
  EXPECT_TRUE(std::isinf(back[7].unit[0].gyro_dps[0]));
  EXPECT_TRUE(std::signbit(back[8].unit[0].accel_g[1]));
}

TEST(SamplePackSource, SameAsCsvOnTheChipGrid) {
  const auto rows = via_csv(make_rows({}), temp("s.csv"));
  Pair p(pack_bytes(rows, temp("s.psmp")), rows);
  for (int64_t t : chip_grid(rows.back().t_s + 0.5)) {
    p.at(t);
    if (::testing::Test::HasFatalFailure()) return;
  }
  EXPECT_GT(p.answered, rows.size());  // the pre-roll holds row 0
  EXPECT_LT(p.answered, p.compared);   // and it ends
  EXPECT_EQ(p.stream.misses(), 0u);
  EXPECT_EQ(p.stream.status(), PackStatus::kEnd);
  EXPECT_EQ(p.stream.rows_read(), rows.size());
  EXPECT_EQ(p.stream.errors(), 0u);
}

TEST(SamplePackSource, SameAsCsvOffGridWithIrregularRows) {
  RowOptions o;
  o.jitter = true;
  o.t0 = 0.37;
  const auto rows = via_csv(make_rows(o), temp("s.csv"));
  Pair p(pack_bytes(rows, temp("s.psmp")), rows);
  for (int64_t t : off_grid(rows)) {
    p.at(t);
    if (::testing::Test::HasFatalFailure()) return;
  }
  EXPECT_EQ(p.stream.misses(), 0u);
  EXPECT_EQ(p.stream.status(), PackStatus::kEnd);
}

TEST(SamplePackSource, SameAsCsvWithShortReads) {
  const auto rows = via_csv(make_rows({}), temp("s.csv"));
  Pair p(pack_bytes(rows, temp("s.psmp")), rows, 7);
  for (int64_t t : chip_grid(rows.back().t_s + 0.5)) {
    p.at(t);
    if (::testing::Test::HasFatalFailure()) return;
  }
  EXPECT_EQ(p.stream.status(), PackStatus::kEnd);
}

TEST(SamplePackSource, ExactTiesGoToTheEarlierRow) {
  // Rows 0.25 s apart (exact doubles): instants whose distances to the two
  // rows are equal in double arithmetic exist near each midpoint.
  RowOptions o;
  o.n = 40;
  auto rows = make_rows(o);
  for (size_t k = 0; k < rows.size(); ++k) rows[k].t_s = 0.25 * static_cast<double>(k);
  rows = via_csv(rows, temp("s.csv"));
  Pair p(pack_bytes(rows, temp("s.psmp")), rows);
  size_t ties = 0;
  for (size_t k = 0; k + 1 < rows.size(); ++k) {
    const int64_t mid = 125'000'000 + 250'000'000 * static_cast<int64_t>(k);
    for (int64_t t = mid - 50; t <= mid + 50; ++t) {
      const double t_s = static_cast<double>(t) * 1e-9;
      if (t_s - rows[k].t_s == rows[k + 1].t_s - t_s) {
        ++ties;
        ASSERT_EQ(p.csv[0].row_at(t), static_cast<long>(k));
      }
      p.at(t);
      if (::testing::Test::HasFatalFailure()) return;
    }
  }
  EXPECT_GT(ties, 10u);
  EXPECT_EQ(p.stream.misses(), 0u);
}

TEST(SamplePackSource, TheEndIsHalfATickAfterTheLastRow) {
  // A last row exactly half a tick (in double arithmetic) before an integer
  // ns instant: that instant is still served, the next ns is past the end.
  RowOptions o;
  o.n = 20;
  auto rows = make_rows(o);  // not through the CSV: t_s must stay exact
  const double half = 0.5 / 204.8;
  int64_t end_ns = 0;
  for (int64_t t = 95'000'000; t < 95'001'000; ++t) {
    const double b = static_cast<double>(t) * 1e-9;
    if ((b - half) + half == b && b - half > rows[rows.size() - 2].t_s) {
      end_ns = t;
      rows.back().t_s = b - half;
      break;
    }
  }
  ASSERT_NE(end_ns, 0);
  Pair p(pack_bytes(rows, temp("s.psmp")), rows);
  for (int64_t t = end_ns - 3'000'000; t <= end_ns - 10; t += 100'000) p.at(t);
  for (int64_t t = end_ns - 3; t <= end_ns + 3; ++t) {
    p.at(t);
    if (::testing::Test::HasFatalFailure()) return;
  }
  fw_host::CsvSampleSource csv(rows, 0);
  EXPECT_EQ(csv.row_at(end_ns), static_cast<long>(rows.size() - 1));
  EXPECT_EQ(csv.row_at(end_ns + 1), -1);
}

TEST(SamplePackSource, SparseInstantsSkipRows) {
  // Instants 30 rows apart: the window moves on without misses.
  const auto rows = via_csv(make_rows({}), temp("s.csv"));
  Pair p(pack_bytes(rows, temp("s.psmp")), rows);
  const auto grid = chip_grid(rows.back().t_s + 0.5);
  for (size_t i = 0; i < grid.size(); i += 30) {
    p.at(grid[i]);
    if (::testing::Test::HasFatalFailure()) return;
  }
  EXPECT_EQ(p.stream.misses(), 0u);
}

TEST(SamplePackSource, UnitMissingInSomeRowsAndSingleUnitPack) {
  RowOptions o;
  o.unit_b = false;
  const auto rows = via_csv(make_rows(o), temp("s.csv"));
  const auto bytes = pack_bytes(rows, temp("s.psmp"));
  EXPECT_EQ(bytes.size(), 36u + 61u * rows.size());
  Pair p(bytes, rows);
  EXPECT_EQ(p.stream.open(), PackStatus::kOk);
  EXPECT_EQ(p.stream.header().units, hal::sim::kPackUnitA);
  for (int64_t t : chip_grid(rows.back().t_s + 0.5)) {
    p.at(t);
    if (::testing::Test::HasFatalFailure()) return;
  }
  // Unit B never appears: its output was never written, on either side.
  EXPECT_TRUE(same_bits(p.out_pack[1], sentinel()));
}

TEST(SamplePackSource, BothUnitsNeedNotAlternateStrictly) {
  // Unit A two rows ahead of unit B (a chip that prefetches), then B catches up.
  const auto rows = via_csv(make_rows({}), temp("s.csv"));
  Pair p(pack_bytes(rows, temp("s.psmp")), rows);
  const auto grid = chip_grid(rows.back().t_s + 0.5);
  fw_host::CsvSampleSource csv_a(rows, 0), csv_b(rows, 1);
  PhysicalSample pa = sentinel(), pb = sentinel(), ca = sentinel(), cb = sentinel();
  for (size_t i = 0; i + 2 < grid.size(); ++i) {
    ASSERT_EQ(p.pack[0].sample_at(grid[i + 2], pa), csv_a.sample_at(grid[i + 2], ca));
    ASSERT_EQ(p.pack[1].sample_at(grid[i], pb), csv_b.sample_at(grid[i], cb));
    ASSERT_TRUE(same_bits(pa, ca));
    ASSERT_TRUE(same_bits(pb, cb));
  }
  EXPECT_EQ(p.stream.misses(), 0u);
}

TEST(SamplePackSource, BackwardsWithinTheWindowIsExact) {
  const auto rows = via_csv(make_rows({}), temp("s.csv"));
  Pair p(pack_bytes(rows, temp("s.psmp")), rows);
  const auto grid = chip_grid(rows.back().t_s);
  for (size_t i = 300; i < 320; ++i) p.at(grid[i]);
  for (size_t i = 319; i > 314; --i) p.at(grid[i]);  // 5 back: inside 8 rows
  EXPECT_EQ(p.stream.misses(), 0u);
}

TEST(SamplePackSource, ALaggingUnitMissesThenCatchesUpExactly) {
  const auto rows = via_csv(make_rows({}), temp("s.csv"));
  Pair p(pack_bytes(rows, temp("s.psmp")), rows);
  const auto grid = chip_grid(rows.back().t_s);
  // Both at row 0, then only unit A runs 40 rows on.
  p.at(grid[256]);
  PhysicalSample ca = sentinel();
  fw_host::CsvSampleSource csv_a(rows, 0);
  for (size_t i = 257; i < 296; ++i) {
    ASSERT_TRUE(p.pack[0].sample_at(grid[i], p.out_pack[0]));
    ASSERT_TRUE(csv_a.sample_at(grid[i], ca));
    ASSERT_TRUE(same_bits(p.out_pack[0], ca));
  }
  // Unit B asks for row 1: gone from the window. A miss, counted, served
  // with B's values of the newest dropped row that had B (no NaN, no end).
  PhysicalSample b = sentinel();
  ASSERT_TRUE(p.pack[1].sample_at(grid[257], b));
  EXPECT_EQ(p.pack[1].misses(), 1u);
  EXPECT_EQ(p.stream.misses(), 1u);
  EXPECT_EQ(p.pack[1].last_row(), -1);
  ASSERT_NE(p.stream.carry(1), nullptr);
  EXPECT_EQ(b.gyro_dps[0], p.stream.carry(1)->gyro_dps[0]);
  EXPECT_FALSE(has_nan(b));
  // Catching up to unit A's instant: exact again.
  fw_host::CsvSampleSource csv_b(rows, 1);
  PhysicalSample cb = sentinel(), pb = sentinel();
  ASSERT_TRUE(p.pack[1].sample_at(grid[295], pb));
  ASSERT_TRUE(csv_b.sample_at(grid[295], cb));
  EXPECT_TRUE(same_bits(pb, cb));
  EXPECT_EQ(p.pack[1].last_row(), csv_b.row_at(grid[295]));
}

// ---------------------------------------------------------------------------
// Errors

// Runs both units over the whole grid on `bytes` and checks: every answer the
// pack gives equals the CSV's, all instants before the last good row are
// answered, no NaN, and the stream ends with `want`.
void check_broken(const std::vector<uint8_t>& bytes, const std::vector<probe::SampleRow>& rows, PackStatus want,
                  uint32_t good_rows) {
  MemoryReader mem(bytes);
  PackStream stream(mem);
  PackSampleSource src[2] = {PackSampleSource(stream, 0), PackSampleSource(stream, 1)};
  fw_host::CsvSampleSource csv[2] = {fw_host::CsvSampleSource(rows, 0), fw_host::CsvSampleSource(rows, 1)};
  PhysicalSample po[2] = {sentinel(), sentinel()}, co[2] = {sentinel(), sentinel()};
  bool ended[2] = {false, false};
  for (int64_t t : chip_grid(rows.back().t_s + 0.5)) {
    const double t_s = static_cast<double>(t) * 1e-9;
    for (int u = 0; u < 2; ++u) {
      if (ended[u]) continue;  // a chip stops asking once its source is exhausted
      const bool gp = src[u].sample_at(t, po[u]);
      const bool gc = csv[u].sample_at(t, co[u]);
      ASSERT_FALSE(has_nan(po[u]));
      if (gp) {
        ASSERT_TRUE(gc);
        ASSERT_TRUE(same_bits(po[u], co[u])) << "t_ns " << t;
      } else {
        ended[u] = true;
        // Only instants that need a row past the good ones end early.
        if (good_rows >= 2) {
          ASSERT_GE(t_s, rows[good_rows - 1].t_s) << "t_ns " << t;
        }
      }
    }
  }
  EXPECT_TRUE(ended[0] && ended[1]);
  EXPECT_EQ(stream.status(), want);
  EXPECT_EQ(stream.errors(), 1u);
  EXPECT_EQ(stream.rows_read(), good_rows);
}

class SamplePackErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    RowOptions o;
    o.n = 12;
    rows = via_csv(make_rows(o), temp("s.csv"));
    bytes = pack_bytes(rows, temp("s.psmp"));
    ASSERT_EQ(bytes.size(), 36u + 101u * rows.size());
  }
  std::vector<probe::SampleRow> rows;
  std::vector<uint8_t> bytes;
};

TEST_F(SamplePackErrors, TruncatedAtEveryLength) {
  for (size_t len = 0; len < bytes.size(); ++len) {
    SCOPED_TRACE("length " + std::to_string(len));
    const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<long>(len));
    const uint32_t good = len < 36 ? 0u : static_cast<uint32_t>((len - 36) / 101);
    check_broken(cut, rows, PackStatus::kTruncated, good);
    if (HasFatalFailure()) return;
  }
}

TEST_F(SamplePackErrors, EveryFlippedByteIsCaught) {
  for (size_t pos = 0; pos < bytes.size(); ++pos) {
    SCOPED_TRACE("byte " + std::to_string(pos));
    for (uint8_t mask : {uint8_t{0x01}, uint8_t{0x80}, uint8_t{0xFF}}) {
      auto bad = bytes;
      bad[pos] = static_cast<uint8_t>(bad[pos] ^ mask);
      PackStatus want = PackStatus::kRowCrc;
      uint32_t good = 0;
      if (pos < 4) {
        want = PackStatus::kBadMagic;
      } else if (pos < 6) {
        want = PackStatus::kBadVersion;
      } else if (pos < 36) {
        want = PackStatus::kHeaderCrc;
      } else {
        good = static_cast<uint32_t>((pos - 36) / 101);
      }
      check_broken(bad, rows, want, good);
      if (HasFatalFailure()) return;
    }
  }
}

TEST_F(SamplePackErrors, SwappedRowsFailTheirCrc) {
  auto bad = bytes;
  std::swap_ranges(bad.begin() + 36 + 3 * 101, bad.begin() + 36 + 4 * 101, bad.begin() + 36 + 4 * 101);
  check_broken(bad, rows, PackStatus::kRowCrc, 3);
}

TEST_F(SamplePackErrors, WrongMagicAndVersion) {
  // A CSV is not a pack.
  check_broken(file_bytes(temp("s.csv")), rows, PackStatus::kBadMagic, 0);
  // A later version, with a valid CRC.
  PackHeader h = probe::pack_header_for(rows);
  h.version = 2;
  uint8_t head[hal::sim::kPackHeaderBytes];
  hal::sim::encode_pack_header(h, head);
  auto bad = bytes;
  std::copy(head, head + sizeof head, bad.begin());
  check_broken(bad, rows, PackStatus::kBadVersion, 0);
}

TEST_F(SamplePackErrors, ZeroRows) {
  PackHeader h = probe::pack_header_for(rows);
  h.rows = 0;
  uint8_t head[hal::sim::kPackHeaderBytes];
  hal::sim::encode_pack_header(h, head);
  MemoryReader mem(std::vector<uint8_t>(head, head + sizeof head));
  PackStream stream(mem);
  PackSampleSource a(stream, 0);
  PhysicalSample s = sentinel();
  EXPECT_FALSE(a.sample_at(0, s));
  EXPECT_FALSE(a.sample_at(-1'000'000'000, s));
  EXPECT_TRUE(same_bits(s, sentinel()));
  EXPECT_EQ(stream.status(), PackStatus::kNoRows);
  EXPECT_EQ(stream.errors(), 1u);
  EXPECT_EQ(stream.rows_read(), 0u);
  EXPECT_TRUE(stream.reader().error_in_header());
  // The packer refuses to write one.
  probe::CsvError err;
  const std::string path = temp("empty.psmp");
  EXPECT_FALSE(probe::write_sample_pack({}, path, err));
  EXPECT_NE(err.message.find("no rows"), std::string::npos);
  EXPECT_EQ(std::fopen(path.c_str(), "rb"), nullptr);
}

TEST_F(SamplePackErrors, EmptyInput) {
  MemoryReader mem({});
  PackStream stream(mem);
  PackSampleSource a(stream, 0);
  PhysicalSample s = sentinel();
  EXPECT_FALSE(a.sample_at(0, s));
  EXPECT_EQ(stream.status(), PackStatus::kTruncated);
  EXPECT_EQ(stream.reader().truncated_got(), 0u);
  EXPECT_EQ(probe::describe_pack_error("x.psmp", stream.reader()), "x.psmp: empty file (not a sample pack)");
}

TEST_F(SamplePackErrors, TrailingData) {
  auto bad = bytes;
  bad.push_back(0);
  // Every row is still served; the end is reported as the error.
  check_broken(bad, rows, PackStatus::kTrailingData, static_cast<uint32_t>(rows.size()));
}

// Rows with a valid CRC but invalid content (a broken packer, not the disk).
std::vector<uint8_t> with_row(const std::vector<uint8_t>& bytes, uint32_t index, const PackRow& r, uint8_t units) {
  auto out = bytes;
  uint8_t buf[hal::sim::kPackMaxRowBytes];
  const size_t n = hal::sim::encode_pack_row(r, index, units, buf, sizeof buf);
  EXPECT_EQ(n, hal::sim::pack_row_bytes(units));
  std::copy(buf, buf + n, out.begin() + 36 + static_cast<long>(index * n));
  return out;
}

TEST_F(SamplePackErrors, ValidCrcButInvalidRows) {
  const uint8_t units = hal::sim::kPackUnitA | hal::sim::kPackUnitB;
  PackRow r = probe::to_pack_row(rows[5]);
  ASSERT_TRUE(r.has_unit(0));
  r.unit[0].accel_g[2] = std::numeric_limits<float>::quiet_NaN();
  check_broken(with_row(bytes, 5, r, units), rows, PackStatus::kBadRow, 5);
  r = probe::to_pack_row(rows[5]);
  r.t_s = rows[3].t_s;  // time goes back
  check_broken(with_row(bytes, 5, r, units), rows, PackStatus::kBadRow, 5);
  r = probe::to_pack_row(rows[5]);
  r.t_s = std::numeric_limits<double>::infinity();
  check_broken(with_row(bytes, 5, r, units), rows, PackStatus::kBadRow, 5);
  {
    // An unknown flag bit (the encoder never writes one), CRC made to match.
    auto bad = bytes;
    uint8_t* row = bad.data() + 36 + 5 * 101;
    row[16] = static_cast<uint8_t>(row[16] | 0x40);
    const uint8_t idx[4] = {5, 0, 0, 0};
    const uint32_t crc = hal::sim::pack_crc32(hal::sim::pack_crc32(0, idx, 4), row, 97);
    for (int k = 0; k < 4; ++k) row[97 + k] = static_cast<uint8_t>(crc >> (8 * k));
    check_broken(bad, rows, PackStatus::kBadRow, 5);
  }
  r = probe::to_pack_row(rows[0]);
  r.t_s = rows[0].t_s - 1.0;  // not the header's first time
  check_broken(with_row(bytes, 0, r, units), rows, PackStatus::kBadRow, 0);
}

TEST_F(SamplePackErrors, HeaderAndRowsMustAgree) {
  RowOptions o;
  o.n = 12;
  o.unit_b = false;
  const auto a_only = via_csv(make_rows(o), temp("a.csv"));
  // The header allows no md_m, row 1 has one: an invalid row.
  auto packed = pack_bytes(a_only, temp("a.psmp"));
  PackHeader h = probe::pack_header_for(a_only);
  h.flags = 0;
  uint8_t head[hal::sim::kPackHeaderBytes];
  hal::sim::encode_pack_header(h, head);
  std::copy(head, head + sizeof head, packed.begin());
  {
    MemoryReader mem(packed);
    PackReader reader(mem);
    PackRow row;
    EXPECT_EQ(reader.next(row), PackStatus::kOk);  // row 0 has no md_m (k % 3 == 0)
    EXPECT_EQ(reader.next(row), PackStatus::kBadRow);
    EXPECT_EQ(reader.error_row(), 1u);
    EXPECT_EQ(reader.next(row), PackStatus::kBadRow);  // sticky
    EXPECT_EQ(probe::describe_pack_error("a.psmp", reader), "a.psmp: row 1 of 12: invalid row");
  }
  // The header lists unit B, no row has it: every row reads, then the end
  // is an inconsistent header.
  const uint8_t both = hal::sim::kPackUnitA | hal::sim::kPackUnitB;
  h = probe::pack_header_for(a_only);
  h.units = both;
  hal::sim::encode_pack_header(h, head);
  std::vector<uint8_t> claim(head, head + sizeof head);
  for (size_t i = 0; i < a_only.size(); ++i) {
    uint8_t buf[hal::sim::kPackMaxRowBytes];
    const size_t n = hal::sim::encode_pack_row(probe::to_pack_row(a_only[i]), static_cast<uint32_t>(i), both, buf,
                                               sizeof buf);
    claim.insert(claim.end(), buf, buf + n);
  }
  check_broken(claim, a_only, PackStatus::kBadHeader, 12);
}

TEST_F(SamplePackErrors, Messages) {
  auto cut = bytes;
  cut.resize(36 + 101 * 4 + 40);
  write_bytes(temp("cut.psmp"), cut);
  PackHeader h;
  std::vector<PackRow> back;
  probe::CsvError err;
  EXPECT_FALSE(probe::read_sample_pack(temp("cut.psmp"), h, back, err));
  EXPECT_NE(err.message.find("truncated: file ends inside row 4 of 12 (40 of 101 bytes)"), std::string::npos)
      << err.message;
  EXPECT_EQ(back.size(), 4u);
  auto flip = bytes;
  flip[36 + 101 * 2 + 20] ^= 0x10;
  write_bytes(temp("flip.psmp"), flip);
  EXPECT_FALSE(probe::read_sample_pack(temp("flip.psmp"), h, back, err));
  EXPECT_NE(err.message.find("row 2 of 12: row CRC-32 mismatch"), std::string::npos) << err.message;
  EXPECT_FALSE(probe::read_sample_pack(temp("missing.psmp"), h, back, err));
  EXPECT_NE(err.message.find("cannot open"), std::string::npos);
}

TEST(SamplePackWriter, RefusesWhatTheCsvReaderWouldRefuse) {
  auto rows = make_rows({});
  probe::CsvError err;
  const std::string path = temp("bad.psmp");
  auto back = rows;
  back[10].t_s = back[9].t_s;
  EXPECT_FALSE(probe::write_sample_pack(back, path, err));
  EXPECT_NE(err.message.find("row 10 of 300: time does not increase"), std::string::npos) << err.message;
  auto nan = rows;
  nan[4].a->temp_c = std::nan("");
  EXPECT_FALSE(probe::write_sample_pack(nan, path, err));
  EXPECT_NE(err.message.find("NaN"), std::string::npos);
  EXPECT_EQ(std::fopen(path.c_str(), "rb"), nullptr);
  EXPECT_FALSE(probe::write_sample_pack(rows, "/nonexistent-dir/x.psmp", err));
  EXPECT_NE(err.message.find("cannot create"), std::string::npos);
}

}  // namespace
