// CSV files of records, with one column table per record type: the same table writes and reads,
// so a series read back is the series written (doubles at round-trip precision, %.17g). And the
// reader of user time series (scenario tables, valve profiles): a t_s column and a value column.
// Both readers are strict: a malformed row is a ConfigError naming the file, the line and the
// cell. Configure-time / end-of-run code (allocates, throws).
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "hil/runtime/output.hpp"

namespace hil::runtime {

// One column: its header name and the record member it holds.
template <class Record>
struct CsvColumn {
  const char* name;
  std::variant<double Record::*, float Record::*, std::int64_t Record::*, std::int32_t Record::*, std::int8_t Record::*>
      field;
};

template <class Record>
using CsvTable = std::span<const CsvColumn<Record>>;

namespace csv_detail {
// Splits a CSV line at commas, trimming blanks (no quoting: the bench's files hold numbers).
std::vector<std::string> split(const std::string& line);
// Parses a finite number; throws ConfigError "<file>:<line>: <column> = "<cell>" is not a number".
double parse_number(const std::string& cell, const std::filesystem::path& path, int line, const std::string& column);
// Throws ConfigError "<file>:<line>: <column> = "<cell>" is <what>".
[[noreturn]] void bad_cell(const std::filesystem::path& path, int line, const std::string& column,
                           const std::string& cell, const char* what);
// `v` as a record member of type T: an integer member takes a whole number in its range, a float
// member a number within float's range; anything else is a ConfigError (a cast would be undefined).
template <class T>
T narrow_cell(double v, const std::string& cell, const std::filesystem::path& path, int line, const char* column) {
  if constexpr (std::is_integral_v<T>) {
    const double lo = static_cast<double>(std::numeric_limits<T>::min());  // -2^(bits-1), exact
    if (!(v >= lo && v < -lo && std::floor(v) == v)) bad_cell(path, line, column, cell, "not a whole number in range");
  } else if constexpr (std::is_same_v<T, float>) {
    if (!(std::fabs(v) <= static_cast<double>(std::numeric_limits<float>::max()))) {
      bad_cell(path, line, column, cell, "outside the range of a float");
    }
  }
  return static_cast<T>(v);
}
std::string header_line(std::span<const char* const> names);
void append_cell(std::string& row, double v);
void append_cell(std::string& row, std::int64_t v);
// Opens `path`, checks that its header names every column of `names`; gives each name's index.
struct Reader {
  Reader(const std::filesystem::path& path, std::span<const char* const> names);
  // Next data row (blank lines skipped); false at the end. Throws on a wrong cell count.
  bool next(std::vector<std::string>& cells);
  std::filesystem::path path;
  std::vector<std::size_t> index;  // per name: the cell index
  int line = 0;
  std::size_t width = 0;
  struct Impl;
  std::shared_ptr<Impl> impl;
};
}  // namespace csv_detail

template <class Record>
void write_csv(const std::filesystem::path& path, CsvTable<Record> table, std::span<const Record> rows) {
  std::vector<const char*> names;
  names.reserve(table.size());
  for (const auto& c : table) names.push_back(c.name);
  OutputFile f(path);
  f.write(csv_detail::header_line(names));
  std::string row;
  for (const Record& r : rows) {
    row.clear();
    for (std::size_t i = 0; i < table.size(); ++i) {
      if (i != 0) row.push_back(',');
      std::visit(
          [&](auto member) {
            const auto v = r.*member;
            if constexpr (std::is_floating_point_v<decltype(v)>) {
              csv_detail::append_cell(row, static_cast<double>(v));
            } else {
              csv_detail::append_cell(row, static_cast<std::int64_t>(v));
            }
          },
          table[i].field);
    }
    row.push_back('\n');
    f.write(row);
  }
  f.close();
}

template <class Record>
std::vector<Record> read_csv(const std::filesystem::path& path, CsvTable<Record> table) {
  std::vector<const char*> names;
  names.reserve(table.size());
  for (const auto& c : table) names.push_back(c.name);
  csv_detail::Reader in(path, names);
  std::vector<Record> out;
  std::vector<std::string> cells;
  while (in.next(cells)) {
    Record r{};
    for (std::size_t i = 0; i < table.size(); ++i) {
      const std::string& cell = cells[in.index[i]];
      const double v = csv_detail::parse_number(cell, path, in.line, table[i].name);
      std::visit(
          [&](auto member) {
            using T = std::remove_reference_t<decltype(r.*member)>;
            r.*member = csv_detail::narrow_cell<T>(v, cell, path, in.line, table[i].name);
          },
          table[i].field);
    }
    out.push_back(r);
  }
  return out;
}

// Reads a CSV with a header; returns the times (column "t_s", strictly increasing) and the named
// column. Throws ConfigError naming file, line and value.
void read_csv_series(const std::filesystem::path& path, const std::string& column, std::vector<double>& t_s,
                     std::vector<double>& value);

}  // namespace hil::runtime
