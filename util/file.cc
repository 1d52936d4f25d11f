#include "util/file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/random.h>
#include <unistd.h>

#include <algorithm>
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

// Six characters from [a-z0-9], from the kernel's random source.
std::string RandomSuffix() {
  constexpr char kAlphabet[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  unsigned char bytes[6] = {};
  if (::getrandom(bytes, sizeof bytes, 0) != static_cast<ssize_t>(sizeof bytes)) {
    throw std::runtime_error(std::string("cannot draw a temporary file name: ") + ErrnoText());
  }
  std::string suffix;
  for (unsigned char b : bytes) suffix += kAlphabet[b % (sizeof kAlphabet - 1)];
  return suffix;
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

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  // A name nobody can guess, opened only if it did not exist and is not a
  // link (mkstemp's rule, with the pid kept for RemoveStaleTemporaries).
  for (int attempt = 0; attempt < 16 && fd_ < 0; ++attempt) {
    tmp_path_ = path_ + kTemporaryMark + std::to_string(::getpid()) + "." + RandomSuffix();
    fd_ = ::open(tmp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd_ < 0 && errno != EEXIST) break;
  }
  if (fd_ < 0) throw std::runtime_error("cannot create '" + tmp_path_ + "' for writing: " + ErrnoText());
  buffer_ = std::make_unique<__gnu_cxx::stdio_filebuf<char>>(fd_, std::ios::out | std::ios::binary);
  out_.rdbuf(buffer_.get());
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    Close();
    std::remove(tmp_path_.c_str());
  }
}

bool AtomicFile::Close() {
  if (!buffer_) return true;
  out_.flush();
  const bool written = static_cast<bool>(out_) && buffer_->close() != nullptr;
  out_.rdbuf(nullptr);
  buffer_.reset();  // the descriptor is the buffer's: closed with it
  fd_ = -1;
  return written;
}

void AtomicFile::Commit() {
  out_.flush();
  if (!out_) throw std::runtime_error("error while writing '" + tmp_path_ + "'");
  // The content first, then the name: a rename that reached the disk before
  // the data would leave `path_` empty or torn after a power loss.
  if (::fsync(fd_) != 0 && errno != EINVAL) {
    throw std::runtime_error("cannot sync '" + tmp_path_ + "' to disk: " + ErrnoText());
  }
  if (!Close()) throw std::runtime_error("error while closing '" + tmp_path_ + "'");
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
  if (first == last || error != std::errc() || value <= 0) return false;
  // NAME.tmp.<pid>.<suffix>, or an older writer's NAME.tmp.<pid>.
  if (end != last && (*end != '.' || end + 1 == last || std::find(end + 1, last, '.') != last)) return false;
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
