#pragma once

// What the fuzz targets share: a scratch file for the loaders that take a
// path, and the rule for exceptions. A loader may refuse input only with
// the exception its header documents (the message naming the key, file or
// field); any other exception escaping is a finding, reported and aborted
// on, so that libFuzzer keeps the input as a crash.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <typeinfo>

namespace armtwin::fuzz {

// A file of this process's own in a directory of its own (a fleet file's
// relative scenario paths resolve there), rewritten for every input and
// removed at exit.
class ScratchFile {
 public:
  explicit ScratchFile(const std::string& name) {
    const char* tmp = std::getenv("TMPDIR");
    dir_ = std::filesystem::path(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") /
           ("armtwin_fuzz_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / name).string();
  }
  ~ScratchFile() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  // Replaces the file's contents with `size` bytes; returns its path.
  const std::string& Write(const std::uint8_t* data, std::size_t size) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) {
      std::fprintf(stderr, "fuzz: cannot write %s\n", path_.c_str());
      std::abort();
    }
    return path_;
  }
  const std::string& path() const { return path_; }

 private:
  std::filesystem::path dir_;
  std::string path_;
};

// Runs `f`; returns true when it returned, false when it threw `Expected`
// (the documented refusal). Any other exception aborts, naming its type,
// what it says and `what` (the loader).
template <typename Expected, typename F>
bool Accepts(const char* what, F&& f) {
  try {
    f();
    return true;
  } catch (const Expected&) {
    return false;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: %s let an undocumented exception escape: %s: %s\n", what, typeid(e).name(),
                 e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz: %s let a non-std exception escape\n", what);
    std::abort();
  }
}

// Aborts with `why` when `ok` is false: an invariant the code promises.
inline void Check(bool ok, const char* why) {
  if (!ok) {
    std::fprintf(stderr, "fuzz: invariant broken: %s\n", why);
    std::abort();
  }
}

}  // namespace armtwin::fuzz
