#include "util/file.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace armtwin::util {
namespace {

TEST(AtomicFileTest, AppearsOnlyOnCommit) {
  const std::string path = ::testing::TempDir() + "/atomic.txt";
  std::filesystem::remove(path);
  {
    AtomicFile file(path);
    file.stream() << "half";
    EXPECT_FALSE(std::filesystem::exists(path));
  }
  // Abandoned: neither the file nor its temporary is left.
  EXPECT_FALSE(std::filesystem::exists(path));
  for (const auto& entry : std::filesystem::directory_iterator(::testing::TempDir())) {
    EXPECT_EQ(entry.path().filename().string().find("atomic.txt.tmp"), std::string::npos);
  }
  {
    AtomicFile file(path);
    file.stream() << "whole\n";
    file.Commit();
  }
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "whole");
  EXPECT_THROW(AtomicFile("/nonexistent-dir/x.csv"), std::runtime_error);
}

TEST(FileTest, ReadTextFileReadsItWholeOrSaysWhichFile) {
  const std::string path = ::testing::TempDir() + "/whole.txt";
  {
    AtomicFile file(path);
    file.stream() << "a\n\nb";
    file.Commit();
  }
  EXPECT_EQ(ReadTextFile(path), "a\n\nb");
  try {
    ReadTextFile("/nonexistent/file.yaml");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/file.yaml"), std::string::npos) << e.what();
  }
  ASSERT_TRUE(ExecutableDir().has_value());
  EXPECT_TRUE(std::filesystem::is_directory(*ExecutableDir()));
}

}  // namespace
}  // namespace armtwin::util
