#include "util/file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace armtwin::util {
namespace {

namespace fs = std::filesystem;

constexpr char kTemporaryMark[] = ".tmp.";

std::string ErrnoText() { return std::strerror(errno); }

// fsync of a file or a directory opened with `flags`. EINVAL means the file
// system cannot sync it (nothing to make durable there).
void Sync(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open '" + path + "' to sync it: " + ErrnoText());
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0 && error != EINVAL) {
    throw std::runtime_error("cannot sync '" + path + "' to disk: " + std::strerror(error));
  }
}

std::string ParentDir(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

}  // namespace

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read file '" + path + "'");
  std::ostringstream contents;
  contents << in.rdbuf();
  if (in.bad()) throw std::runtime_error("error while reading file '" + path + "'");
  return contents.str();
}

AtomicFile::AtomicFile(std::string path)
    : path_(std::move(path)), tmp_path_(path_ + kTemporaryMark + std::to_string(::getpid())) {
  out_.open(tmp_path_, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error("cannot open '" + tmp_path_ + "' for writing");
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::remove(tmp_path_.c_str());
  }
}

void AtomicFile::Commit() {
  out_.flush();
  if (!out_) throw std::runtime_error("error while writing '" + tmp_path_ + "'");
  out_.close();
  if (out_.fail()) throw std::runtime_error("error while closing '" + tmp_path_ + "'");
  // The content first, then the name: a rename that reached the disk before
  // the data would leave `path_` empty or torn after a power loss.
  Sync(tmp_path_, O_WRONLY);
  if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    throw std::runtime_error("cannot rename '" + tmp_path_ + "' to '" + path_ + "': " + ErrnoText());
  }
  committed_ = true;
  Sync(ParentDir(path_), O_RDONLY | O_DIRECTORY);
}

bool IsAtomicTemporary(const std::string& file_name, long* pid) {
  const std::size_t mark = file_name.rfind(kTemporaryMark);
  if (mark == std::string::npos || mark == 0) return false;
  const char* first = file_name.data() + mark + std::strlen(kTemporaryMark);
  const char* last = file_name.data() + file_name.size();
  long value = 0;
  const auto [end, error] = std::from_chars(first, last, value);
  if (first == last || error != std::errc() || end != last || value <= 0) return false;
  if (pid) *pid = value;
  return true;
}

int RemoveStaleTemporaries(const std::string& dir) {
  std::error_code error;
  if (!fs::is_directory(dir, error)) return 0;
  int removed = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    long pid = 0;
    if (!entry.is_regular_file(error) || !IsAtomicTemporary(entry.path().filename().string(), &pid)) continue;
    // A live writer (this process, or another one, EPERM) keeps its file.
    if (pid == ::getpid() || ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    if (fs::remove(entry.path(), error)) ++removed;
  }
  return removed;
}

void SyncFile(const std::string& path) { Sync(path, O_WRONLY); }

std::optional<std::string> ExecutableDir() {
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return std::nullopt;
  return exe.parent_path().string();
}

}  // namespace armtwin::util
