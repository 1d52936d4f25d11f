#pragma once

/// @file
/// Files as armtwin reads and writes them: a whole text file at once, and
/// an output that appears under its name complete or not at all, even if
/// the process is killed or the machine loses power while writing it.

#include <ext/stdio_filebuf.h>

#include <fstream>
#include <memory>
#include <ostream>
#include <optional>
#include <string>

namespace armtwin::util {

/// Reads a whole file into a string; throws std::runtime_error naming the
/// path when it cannot be read.
std::string ReadTextFile(const std::string& path);

/// A file written under a temporary name beside `path`
/// (path + ".tmp.<pid>.<random>", created with O_CREAT|O_EXCL|O_NOFOLLOW and
/// written through that descriptor: a name planted beforehand, a symlink
/// included, makes the open fail instead of being written through) and, on
/// Commit(), synced, renamed over `path` and made durable by syncing
/// the directory: after a crash at any moment `path` holds its old content or
/// the new one, whole. If destroyed without Commit() (an exception, an early
/// return) the temporary is removed and `path` is untouched; a process killed
/// before Commit() leaves the temporary (RemoveStaleTemporaries).
class AtomicFile {
 public:
  /// Opens the temporary for writing; throws std::runtime_error naming the
  /// path when it cannot.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// The stream to write to.
  std::ostream& stream() { return out_; }
  /// Flushes and checks the stream, syncs the temporary, renames it into
  /// place and syncs the directory; throws std::runtime_error naming the
  /// path on any failure.
  void Commit();

 private:
  // Flushes and closes the temporary; false when a write or the close failed.
  bool Close();

  std::string path_;
  std::string tmp_path_;
  int fd_ = -1;
  std::unique_ptr<__gnu_cxx::stdio_filebuf<char>> buffer_;
  std::ostream out_{nullptr};
  bool committed_ = false;
};

/// Whether a file name (no directory) is an AtomicFile temporary,
/// NAME.tmp.<pid>.<random> (or an older writer's NAME.tmp.<pid>); its writer's process id in `pid` when it is.
bool IsAtomicTemporary(const std::string& file_name, long* pid = nullptr);

/// Removes the AtomicFile temporaries directly in `dir` whose writer is no
/// longer running: what a process killed while writing leaves behind. A
/// missing `dir` has none. @return how many were removed.
int RemoveStaleTemporaries(const std::string& dir);

/// Syncs an existing file's content to the disk (fsync), e.g. an appended
/// log before a file that refers to it is written; throws
/// std::runtime_error naming the path on failure.
void SyncFile(const std::string& path);

/// The directory of the running executable (/proc/self/exe), or nothing
/// where it cannot be told: where installed data is looked for.
std::optional<std::string> ExecutableDir();

}  // namespace armtwin::util
