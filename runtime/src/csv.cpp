#include "hil/runtime/csv.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include "hil/runtime/toml_reader.hpp"

namespace hil::runtime {
namespace csv_detail {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream s(line);
  while (std::getline(s, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

void bad_cell(const std::filesystem::path& path, int line, const std::string& column, const std::string& cell,
              const char* what) {
  throw ConfigError(path.string() + ":" + std::to_string(line) + ": " + column + " = \"" + cell + "\" is " + what);
}

double parse_number(const std::string& c, const std::filesystem::path& path, int line, const std::string& column) {
  double v = 0.0;
  const auto res = std::from_chars(c.data(), c.data() + c.size(), v);
  if (res.ec != std::errc() || res.ptr != c.data() + c.size() || !std::isfinite(v)) {
    bad_cell(path, line, column, c, "not a number");
  }
  return v;
}

std::string header_line(std::span<const char* const> names) {
  std::string h;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i != 0) h.push_back(',');
    h += names[i];
  }
  h.push_back('\n');
  return h;
}

void append_cell(std::string& row, double v) {
  char b[32];
  const int n = std::snprintf(b, sizeof b, "%.17g", v);
  row.append(b, static_cast<std::size_t>(n));
}

void append_cell(std::string& row, std::int64_t v) { row += std::to_string(v); }

struct Reader::Impl {
  std::ifstream in;
};

Reader::Reader(const std::filesystem::path& p, std::span<const char* const> names)
    : path(p), impl(std::make_shared<Impl>()) {
  impl->in.open(path);
  if (!impl->in) throw ConfigError(path.string() + ": cannot open");
  std::string header;
  if (!std::getline(impl->in, header)) throw ConfigError(path.string() + ": empty file, expected a header");
  line = 1;
  const auto cells = split(header);
  width = cells.size();
  for (const char* name : names) {
    std::size_t i = 0;
    while (i < cells.size() && cells[i] != name) ++i;
    if (i == cells.size()) throw ConfigError(path.string() + ":1: no column \"" + name + "\" in the header");
    index.push_back(i);
  }
}

bool Reader::next(std::vector<std::string>& cells) {
  std::string text;
  while (std::getline(impl->in, text)) {
    ++line;
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    cells = split(text);
    if (cells.size() != width) {
      throw ConfigError(path.string() + ":" + std::to_string(line) + ": expected " + std::to_string(width) +
                        " cells, got " + std::to_string(cells.size()));
    }
    return true;
  }
  return false;
}

}  // namespace csv_detail

void read_csv_series(const std::filesystem::path& path, const std::string& column, std::vector<double>& t_s,
                     std::vector<double>& value) {
  const char* names[] = {"t_s", column.c_str()};
  csv_detail::Reader in(path, names);
  t_s.clear();
  value.clear();
  std::vector<std::string> cells;
  while (in.next(cells)) {
    const double t = csv_detail::parse_number(cells[in.index[0]], path, in.line, "t_s");
    if (!t_s.empty() && t <= t_s.back()) {
      throw ConfigError(path.string() + ":" + std::to_string(in.line) + ": t_s = " + cells[in.index[0]] +
                        " is not after the previous row");
    }
    t_s.push_back(t);
    value.push_back(csv_detail::parse_number(cells[in.index[1]], path, in.line, column));
  }
  if (t_s.empty()) throw ConfigError(path.string() + ": no data rows");
}

}  // namespace hil::runtime
