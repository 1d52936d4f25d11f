#pragma once

/// @file
/// Strict numeric CSV: a header line of column names, then rows of finite
/// numbers. Errors name the file and the line. Writing goes through
/// util::AtomicFile, so a reader never sees a half-written file under the
/// final name.

#include <fstream>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace armtwin::sim {

/// A malformed CSV file; the message starts with "path:line:".
/// What a CSV file may hold: its size in bytes and its data rows.
inline constexpr std::uintmax_t kMaxCsvBytes = std::uintmax_t{256} << 20;
inline constexpr long kMaxCsvRows = 1000000;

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

}  // namespace armtwin::sim
