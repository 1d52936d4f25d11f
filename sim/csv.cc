#include "sim/csv.h"

#include <filesystem>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <charconv>
#include <sstream>

namespace armtwin::sim {
namespace {

std::string Trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(Trim(field));
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

[[noreturn]] void Fail(const std::string& path, int line, const std::string& what) {
  throw CsvError(path + ":" + std::to_string(line) + ": " + what);
}

}  // namespace

Eigen::MatrixXd ReadCsvColumns(const std::string& path,
                               const std::vector<std::string>& columns,
                               std::vector<int>* line_numbers) {
  if (line_numbers != nullptr) line_numbers->clear();
  std::ifstream in(path);
  if (!in) throw CsvError(path + ":0: cannot open file");
  // Bounded before anything is read into memory (a row a control period:
  // a million rows is hours of data).
  std::error_code size_error;
  if (const std::uintmax_t bytes = std::filesystem::file_size(path, size_error);
      !size_error && bytes > kMaxCsvBytes) {
    Fail(path, 0, std::to_string(bytes) + " bytes, beyond the " + std::to_string(kMaxCsvBytes) + " a CSV may have");
  }
  std::string line;
  int line_number = 0;
  // The header is the first non-blank line.
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_number;
    if (!Trim(line).empty()) {
      header = SplitFields(line);
      break;
    }
  }
  if (header.empty()) Fail(path, line_number, "empty file: expected a header line");
  std::vector<int> index;
  for (const auto& name : columns) {
    int found = -1;
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) found = static_cast<int>(i);
    }
    if (found < 0) Fail(path, line_number, "missing column '" + name + "' in header");
    index.push_back(found);
  }

  std::vector<double> values;
  long rows = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (Trim(line).empty()) continue;
    const auto fields = SplitFields(line);
    if (fields.size() != header.size()) {
      Fail(path, line_number,
           "expected " + std::to_string(header.size()) + " fields, got " + std::to_string(fields.size()));
    }
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const std::string& text = fields[static_cast<std::size_t>(index[c])];
      // from_chars takes no leading '+', which people do write.
      const char* begin = text.data();
      if (text.size() > 1 && text[0] == '+' && text[1] != '-') ++begin;
      double value = 0.0;
      const char* end = text.data() + text.size();
      const auto [ptr, ec] = std::from_chars(begin, end, value);
      if (text.empty() || ec != std::errc() || ptr != end) {
        Fail(path, line_number, "column '" + columns[c] + "': '" + text + "' is not a number");
      }
      if (!std::isfinite(value)) {
        Fail(path, line_number, "column '" + columns[c] + "': '" + text + "' is not finite");
      }
      values.push_back(value);
    }
    if (line_numbers != nullptr) line_numbers->push_back(line_number);
    if (++rows > kMaxCsvRows) Fail(path, line_number, "more than " + std::to_string(kMaxCsvRows) + " rows");
  }
  if (in.bad()) Fail(path, line_number, "read error");
  Eigen::MatrixXd table(rows, static_cast<Eigen::Index>(columns.size()));
  for (long r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      table(r, static_cast<Eigen::Index>(c)) =
          values[static_cast<std::size_t>(r) * columns.size() + c];
    }
  }
  return table;
}

}  // namespace armtwin::sim
