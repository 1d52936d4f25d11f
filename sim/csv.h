#pragma once

/// @file
/// Strict numeric CSV: a header line of column names, then rows of finite
/// numbers. Errors name the file and the line. Writing goes through
/// AtomicFile, so a reader never sees a half-written file under the final
/// name.

#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace armtwin::sim {

/// A malformed CSV file; the message starts with "path:line:".
class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads the named columns of a numeric CSV file (header first; columns in
/// any order; extra columns ignored; blank lines and a trailing newline
/// allowed; fields may be surrounded by spaces). Numbers are parsed with
/// correct rounding (std::from_chars).
/// @param line_numbers if given, receives the 1-based file line of each
///   row returned, so later checks can name the line too.
/// @return rows × columns.size(), in the order of `columns`.
/// @throws CsvError when the file cannot be read, a column is missing, a
///   row has the wrong number of fields, a field is not a number, or a
///   number is NaN or infinite; the message names the file and line.
Eigen::MatrixXd ReadCsvColumns(const std::string& path,
                               const std::vector<std::string>& columns,
                               std::vector<int>* line_numbers = nullptr);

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

/// Formats a double so that reading it back gives the same bits
/// (shortest round-trip form, std::to_chars).
std::string FormatDouble(double value);

}  // namespace armtwin::sim
