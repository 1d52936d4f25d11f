#include "sim/csv.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "test_util.h"

namespace armtwin::sim {
namespace {

std::string WriteFile(const std::string& name, const std::string& contents) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << contents;
  return path;
}

void ExpectCsvError(const std::string& contents, const std::string& needle) {
  const std::string path = WriteFile("bad.csv", contents);
  try {
    ReadCsvColumns(path, {"a", "b"});
    FAIL() << "parsed: " << contents;
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(CsvTest, ReadsNamedColumnsInAnyOrder) {
  const std::string path = WriteFile("good.csv", "b, extra ,a\n1.5,x,-2\n\n+3e-3,y, 4 \n");
  const Eigen::MatrixXd t = ReadCsvColumns(path, {"a", "b"});
  ASSERT_EQ(t.rows(), 2);
  EXPECT_EQ(t(0, 0), -2.0);
  EXPECT_EQ(t(0, 1), 1.5);
  EXPECT_EQ(t(1, 0), 4.0);
  EXPECT_EQ(t(1, 1), 3e-3);
}

TEST(CsvTest, ErrorsNameTheFileAndLine) {
  ExpectCsvError("a,c\n1,2\n", "bad.csv:1: missing column 'b'");
  ExpectCsvError("a,b\n1,2\n3\n", "bad.csv:3: expected 2 fields, got 1");
  ExpectCsvError("a,b\n1,2\n3,four\n", "bad.csv:3: column 'b': 'four' is not a number");
  ExpectCsvError("a,b\n1,2\n3,nan\n", "bad.csv:3: column 'b': 'nan' is not finite");
  ExpectCsvError("a,b\n1,inf\n", "bad.csv:2: column 'b': 'inf' is not finite");
  ExpectCsvError("a,b\n1,1e999\n", "bad.csv:2");
  ExpectCsvError("a,b\n1,\n", "bad.csv:2: column 'b': '' is not a number");
  ExpectCsvError("a,b\n1,2 3\n", "bad.csv:2");
  ExpectCsvError("", "empty file");
  EXPECT_THROW(ReadCsvColumns("/nonexistent.csv", {"a"}), CsvError);
}

// What a file may hold is bounded before it is read into memory: a million
// rows (hours at 100 Hz), 256 MB.
TEST(CsvTest, AFileBeyondItsBoundsIsRefused) {
  std::string rows = "a,b\n";
  rows.reserve(4 * 1000002);
  for (long i = 0; i <= kMaxCsvRows; ++i) rows += "0,0\n";
  ExpectCsvError(rows, "more than 1000000 rows");
  const std::string big = ::testing::TempDir() + "/big.csv";
  std::ofstream(big) << "a,b\n0,0\n";
  std::filesystem::resize_file(big, kMaxCsvBytes + 1);  // a sparse file: nothing is written
  try {
    ReadCsvColumns(big, {"a", "b"});
    FAIL() << "read";
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("beyond the 268435456"), std::string::npos) << e.what();
  }
  std::filesystem::remove(big);
}

}  // namespace
}  // namespace armtwin::sim
