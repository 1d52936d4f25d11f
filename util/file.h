#pragma once

/// @file
/// Files as armtwin reads and writes them: a whole text file at once, and
/// an output that appears under its name complete or not at all.

#include <fstream>
#include <optional>
#include <string>

namespace armtwin::util {

/// Reads a whole file into a string; throws std::runtime_error naming the
/// path when it cannot be read.
std::string ReadTextFile(const std::string& path);

/// A file written under a temporary name and renamed over `path` on
/// Commit(); if destroyed without Commit() (an exception, an early return)
/// the temporary is removed and `path` is untouched.
class AtomicFile {
 public:
  /// Opens `path` + ".tmp.<pid>" for writing; throws std::runtime_error
  /// naming the path when it cannot.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// The stream to write to.
  std::ofstream& stream() { return out_; }
  /// Flushes, checks the stream, and renames the file into place; throws
  /// std::runtime_error naming the path on any failure.
  void Commit();

 private:
  std::string path_;
  std::string tmp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

/// The directory of the running executable (/proc/self/exe), or nothing
/// where it cannot be told: where installed data is looked for.
std::optional<std::string> ExecutableDir();

}  // namespace armtwin::util
