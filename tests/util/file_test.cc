#include "util/file.h"

#include <sys/wait.h>
#include <unistd.h>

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

TEST(AtomicFileTest, OnlyTheTemporariesOfEndedWritersAreStale) {
  long pid = 0;
  EXPECT_TRUE(IsAtomicTemporary("checkpoint.ckpt.tmp.4242", &pid));
  EXPECT_EQ(pid, 4242);
  EXPECT_TRUE(IsAtomicTemporary("checkpoint.ckpt.tmp.4242.k3x9q0", &pid));
  EXPECT_EQ(pid, 4242);
  for (const char* name : {"checkpoint.ckpt", "x.tmp", "x.tmp.", "x.tmp.12a", ".tmp.12", "x.tmp.-3", "x.tmp.0",
                           "x.tmp.12.", "x.tmp.12.a.b"}) {
    EXPECT_FALSE(IsAtomicTemporary(name)) << name;
  }
  const std::string dir = ::testing::TempDir() + "/stale_temporaries";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // A writer that has ended: a child that exited and was reaped.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) ::_exit(0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);
  const std::string dead = dir + "/a.csv.tmp." + std::to_string(child);
  const std::string live = dir + "/a.csv.tmp." + std::to_string(::getpid());
  const std::string plain = dir + "/notes.tmp";
  for (const std::string& path : {dead, live, plain}) std::ofstream(path) << "x";
  EXPECT_EQ(RemoveStaleTemporaries(dir), 1);
  EXPECT_FALSE(std::filesystem::exists(dead));
  EXPECT_TRUE(std::filesystem::exists(live));
  EXPECT_TRUE(std::filesystem::exists(plain));
  EXPECT_EQ(RemoveStaleTemporaries(dir + "/missing"), 0);
  // A committed file leaves no temporary of its own.
  {
    AtomicFile file(dir + "/b.csv");
    file.stream() << "b\n";
    file.Commit();
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/b.csv.tmp." + std::to_string(::getpid())));
  EXPECT_EQ(ReadTextFile(dir + "/b.csv"), "b\n");
}

// A temporary's name cannot be guessed and is never written through a link:
// a symlink planted at the name an older writer used (NAME.tmp.<pid>) leaves
// its target untouched, and two writers of one file in one process do not
// share a temporary.
TEST(AtomicFileTest, TemporariesAreFreshFilesNotPlantedLinks) {
  const std::string dir = ::testing::TempDir() + "/planted";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string target = dir + "/victim.txt", path = dir + "/out.json";
  std::ofstream(target) << "precious\n";
  std::filesystem::create_symlink(target, path + ".tmp." + std::to_string(::getpid()));
  {
    AtomicFile first(path), second(path);
    first.stream() << "first\n";
    second.stream() << "second\n";
    first.Commit();
    EXPECT_EQ(ReadTextFile(path), "first\n");
    second.Commit();
  }
  EXPECT_EQ(ReadTextFile(path), "second\n");
  EXPECT_EQ(ReadTextFile(target), "precious\n");
  int temporaries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("out.json.tmp.", 0) == 0 && !entry.is_symlink()) ++temporaries;
  }
  EXPECT_EQ(temporaries, 0);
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
