#include "csv_reader.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "app_test_util.hpp"

namespace glint::app {
namespace {

using testing::TempDir;

std::vector<TraceSample> read_all(const std::string& path, unsigned bits = 8,
                                  std::size_t buffer = CsvTraceReader::kDefaultBufferSize) {
  CsvTraceReader r(path, bits, buffer);
  std::vector<TraceSample> v;
  TraceSample s;
  while (r.next(s)) v.push_back(s);
  return v;
}

// Expects a CsvError at `line` whose message contains `needle`.
void expect_error(const std::string& path, std::size_t line, const std::string& needle,
                  unsigned bits = 8) {
  try {
    read_all(path, bits);
    FAIL() << "no error for " << path;
  } catch (const CsvError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << "message must start with the path";
  }
}

TEST(CsvReader, ReadsAdcColumn) {
  TempDir d;
  const auto f = d.write("t.csv", "adc\n1\n2\n255\n0\n");
  const auto v = read_all(f);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0].adc, 1);
  EXPECT_EQ(v[2].adc, 255);
  EXPECT_EQ(v[3].adc, 0);
  for (const auto& s : v) EXPECT_TRUE(s.driven);
}

TEST(CsvReader, CommentsAndBlankLinesAreSkipped) {
  TempDir d;
  const auto f = d.write("t.csv", "# recorded by hand\n#\nsample,adc\n# mid comment\n0,10\n\n1,11\n\n\n");
  CsvTraceReader r(f, 8);
  TraceSample s;
  ASSERT_TRUE(r.next(s));
  EXPECT_EQ(s.adc, 10);
  ASSERT_TRUE(r.next(s));
  EXPECT_EQ(s.adc, 11);
  EXPECT_FALSE(r.next(s));
  EXPECT_EQ(r.samples_read(), 2u);
}

TEST(CsvReader, ToleratesCrlfAndMissingFinalNewline) {
  TempDir d;
  const auto f = d.write("t.csv", "sample,adc,driven\r\n0,100,1\r\n1,101,0\r\n2,102,1");
  const auto v = read_all(f);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[1].adc, 101);
  EXPECT_FALSE(v[1].driven);
  EXPECT_EQ(v[2].adc, 102);
  EXPECT_TRUE(v[2].driven);
}

TEST(CsvReader, ExtraColumnsAreIgnoredInAnyOrder) {
  TempDir d;
  const auto f = d.write("t.csv", "t,driven,note,adc,sample\n0.5,0,x y z,7,0\n1.5e-3,1,,8,1\n");
  CsvTraceReader r(f, 8);
  EXPECT_TRUE(r.has_driven_column());
  EXPECT_EQ(r.columns().size(), 5u);
  const auto v = read_all(f);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].adc, 7);
  EXPECT_FALSE(v[0].driven);
  EXPECT_EQ(v[1].adc, 8);
  EXPECT_TRUE(v[1].driven);
}

TEST(CsvReader, DrivenDefaultsToOneAndMustBeBinary) {
  TempDir d;
  CsvTraceReader r(d.write("a.csv", "adc\n5\n"), 8);
  EXPECT_FALSE(r.has_driven_column());
  expect_error(d.write("b.csv", "adc,driven\n5,1\n5,2\n"), 3, "'2' in column driven is not 0 or 1");
  expect_error(d.write("c.csv", "adc,driven\n5,yes\n"), 2, "column driven");
}

TEST(CsvReader, SpacesAroundFieldsAndHeaderNames) {
  TempDir d;
  const auto v = read_all(d.write("t.csv", " sample , \"adc\" \n 0 ,  42 \n"));
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].adc, 42);
}

TEST(CsvReader, MissingFile) {
  try {
    CsvTraceReader r("/nonexistent/glint/trace.csv", 8);
    FAIL();
  } catch (const CsvError& e) {
    EXPECT_EQ(e.line(), 0u);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/glint/trace.csv: cannot open"),
              std::string::npos)
        << e.what();
  }
}

TEST(CsvReader, EmptyFileAndNoHeader) {
  TempDir d;
  expect_error(d.write("e.csv", ""), 1, "empty");
  expect_error(d.write("c.csv", "# only\n# comments\n\n"), 3, "no header");
}

TEST(CsvReader, MissingAdcColumn) {
  TempDir d;
  expect_error(d.write("t.csv", "# c\nsample,value\n0,1\n"), 2, "no 'adc' column");
  expect_error(d.write("u.csv", "adc,adc\n1,2\n"), 1, "twice");
}

TEST(CsvReader, NonNumber) {
  TempDir d;
  expect_error(d.write("t.csv", "adc\n1\n2\nabc\n"), 4, "'abc' in column adc is not an integer");
  expect_error(d.write("f.csv", "adc\n1.5\n"), 2, "'1.5' in column adc is not an integer");
  expect_error(d.write("h.csv", "adc\n0x10\n"), 2, "is not an integer");
  expect_error(d.write("g.csv", "sample,adc\n0,\n"), 2, "'' in column adc is empty");
}

TEST(CsvReader, ErrorMessageFormat) {
  TempDir d;
  const auto f = d.write("t.csv", "adc\n1\nabc\n");
  try {
    read_all(f);
    FAIL();
  } catch (const CsvError& e) {
    EXPECT_EQ(std::string(e.what()), f + ":3: 'abc' in column adc is not an integer");
  }
}

TEST(CsvReader, OutOfRange8Bit) {
  TempDir d;
  EXPECT_EQ(read_all(d.write("ok.csv", "adc\n255\n"), 8)[0].adc, 255);
  expect_error(d.write("a.csv", "adc\n100\n256\n"), 3, "'256' in column adc is out of range 0..255");
  expect_error(d.write("b.csv", "adc\n-1\n"), 2, "out of range");
  expect_error(d.write("c.csv", "adc\n99999999999999999999\n"), 2, "out of range");
  expect_error(d.write("d.csv", "adc\n1023\n"), 2, "out of range 0..255 (8-bit ADC)");
}

TEST(CsvReader, OutOfRange10Bit) {
  TempDir d;
  const auto v = read_all(d.write("ok.csv", "adc\n1023\n256\n0\n"), 10);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].adc, 1023);
  expect_error(d.write("a.csv", "adc\n1024\n"), 2, "'1024' in column adc is out of range 0..1023 (10-bit ADC)",
               10);
}

TEST(CsvReader, WrongNumberOfFields) {
  TempDir d;
  expect_error(d.write("a.csv", "sample,adc\n0,1\n1,2,3\n"), 3, "3 fields, expected 2");
  expect_error(d.write("b.csv", "sample,adc,driven\n0,1\n"), 2, "2 fields, expected 3");
}

TEST(CsvReader, LinesAcrossBufferBoundaries) {
  // A tiny buffer forces refills mid-line and growth for long lines.
  TempDir d;
  std::string content = "sample,comment,adc\n";
  for (int i = 0; i < 500; ++i)
    content += std::to_string(i) + "," + std::string(static_cast<std::size_t>(i % 97), 'x') + "," +
               std::to_string(i % 256) + (i % 3 ? "\r\n" : "\n");
  const auto v = read_all(d.write("t.csv", content), 8, 64);
  ASSERT_EQ(v.size(), 500u);
  for (int i = 0; i < 500; ++i) ASSERT_EQ(v[static_cast<std::size_t>(i)].adc, i % 256) << i;
}

TEST(CsvReader, BatchReadMatchesSingle) {
  TempDir d;
  std::string content = "adc\n";
  for (int i = 0; i < 10000; ++i) content += std::to_string((i * 7) % 256) + "\n";
  const auto f = d.write("t.csv", content);
  CsvTraceReader r(f, 8, 1000);
  std::vector<TraceSample> batch(333);
  std::size_t total = 0;
  for (std::size_t got; (got = r.next_batch(batch.data(), batch.size())) > 0;) {
    for (std::size_t i = 0; i < got; ++i)
      ASSERT_EQ(batch[i].adc, ((total + i) * 7) % 256);
    total += got;
  }
  EXPECT_EQ(total, 10000u);
}

TEST(CsvReader, Utf8BomBeforeHeader) {
  TempDir d;
  const auto v = read_all(d.write("t.csv", "\xEF\xBB\xBF" "adc\n3\n"));
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].adc, 3);
}

std::string numbered_trace(std::size_t n) {
  std::string content = "sample,adc,driven\n";
  for (std::size_t i = 0; i < n; ++i)
    content += std::to_string(i) + "," + std::to_string(i % 256) + "," + std::to_string(i % 2) + "\n";
  return content;
}

TEST(ThreadedReader, SameSamplesInOrderAcrossChunks) {
  TempDir d;
  const std::size_t n = ThreadedTraceReader::kChunk * (ThreadedTraceReader::kChunks + 3) + 17;
  const auto f = d.write("t.csv", numbered_trace(n));
  ThreadedTraceReader r(f, 8);
  std::size_t total = 0;
  const TraceSample* data = nullptr;
  for (std::size_t got; (got = r.next_chunk(data)) > 0; total += got)
    for (std::size_t i = 0; i < got; ++i) {
      ASSERT_EQ(data[i].adc, (total + i) % 256);
      ASSERT_EQ(data[i].driven, (total + i) % 2 == 1);
    }
  EXPECT_EQ(total, n);
  EXPECT_EQ(r.next_chunk(data), 0u);
  EXPECT_EQ(r.line(), n + 1);
}

TEST(ThreadedReader, ErrorAfterManyChunksIsRethrownWithItsLine) {
  TempDir d;
  const std::size_t n = ThreadedTraceReader::kChunk * 6 + 5;
  const auto f = d.write("t.csv", numbered_trace(n) + "x,1000,1\n" + numbered_trace(10).substr(18));
  ThreadedTraceReader r(f, 8);
  std::size_t total = 0;
  const TraceSample* data = nullptr;
  try {
    for (std::size_t got; (got = r.next_chunk(data)) > 0;) total += got;
    FAIL() << "no error";
  } catch (const CsvError& e) {
    EXPECT_EQ(e.line(), n + 2) << e.what();
    EXPECT_NE(std::string(e.what()).find("'1000' in column adc is out of range"), std::string::npos);
  }
  EXPECT_LE(total, n);
}

TEST(ThreadedReader, DestroyedEarlyStopsCleanly) {
  TempDir d;
  const auto f = d.write("t.csv", numbered_trace(ThreadedTraceReader::kChunk * 10));
  for (int k = 0; k < 3; ++k) {
    ThreadedTraceReader r(f, 8);
    const TraceSample* data = nullptr;
    for (int i = 0; i < k; ++i) ASSERT_GT(r.next_chunk(data), 0u);
  }
}

TEST(ThreadedReader, HeaderErrorsThrowFromTheConstructor) {
  TempDir d;
  EXPECT_THROW(ThreadedTraceReader(d.write("t.csv", "sample\n1\n"), 8), CsvError);
  EXPECT_THROW(ThreadedTraceReader(d.file("missing.csv"), 8), CsvError);
}

}  // namespace
}  // namespace glint::app
