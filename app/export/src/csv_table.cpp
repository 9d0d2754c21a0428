#include "csv_table.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "tslam/app/export/run_folder.hpp"

namespace tslam::app::exports {

namespace {

std::vector<std::string> splitFields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    const auto first = field.find_first_not_of(" \t");
    const auto last = field.find_last_not_of(" \t\r");
    fields.push_back(first == std::string::npos ? std::string() : field.substr(first, last - first + 1));
  }
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

bool blank(const std::string& line) { return line.find_first_not_of(" \t\r") == std::string::npos; }

}  // namespace

CsvTable CsvTable::read(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ExportError(path.string() + ": cannot open");
  std::stringstream text;
  text << in.rdbuf();
  return parse(text.str(), path.string());
}

CsvTable CsvTable::parse(const std::string& text, const std::string& source) {
  CsvTable table;
  table.source_ = source;
  std::istringstream in(text);
  std::string line;
  std::size_t number = 0, width = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++number;
    if (blank(line) || line[line.find_first_not_of(" \t")] == '#') continue;
    std::vector<std::string> fields = splitFields(line);
    if (!have_header) {
      for (std::size_t i = 0; i < fields.size(); ++i) table.columns_[fields[i]] = i;
      width = fields.size();
      have_header = true;
      continue;
    }
    if (fields.size() != width)
      throw ExportError(source + ":" + std::to_string(number) + ": " + std::to_string(fields.size()) +
                        " fields, the header has " + std::to_string(width));
    table.rows_.push_back({number, std::move(fields)});
  }
  if (!have_header) throw ExportError(source + ": empty file (no header line)");
  return table;
}

void CsvTable::require(const std::vector<std::string>& columns) const {
  std::string missing;
  for (const auto& c : columns)
    if (!has(c)) missing += (missing.empty() ? "'" : ", '") + c + "'";
  if (!missing.empty()) throw ExportError(source_ + ":1: header lacks column " + missing);
}

const std::string& CsvTable::text(const Row& row, const std::string& column) const {
  return row.fields.at(columns_.at(column));
}

void CsvTable::fail(const Row& row, const std::string& column, const std::string& what) const {
  throw ExportError(source_ + ":" + std::to_string(row.line) + ": column '" + column + "': " + what);
}

double CsvTable::number(const Row& row, const std::string& column) const {
  const std::string& field = text(row, column);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (field.empty() || ec != std::errc{} || end != field.data() + field.size() || !std::isfinite(value))
    fail(row, column, "'" + field + "' is not a finite number");
  return value;
}

std::optional<double> CsvTable::optionalNumber(const Row& row, const std::string& column) const {
  if (!has(column) || text(row, column).empty()) return std::nullopt;
  return number(row, column);
}

std::int64_t CsvTable::integer(const Row& row, const std::string& column) const {
  const std::string& field = text(row, column);
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (field.empty() || ec != std::errc{} || end != field.data() + field.size())
    fail(row, column, "'" + field + "' is not an integer");
  return value;
}

std::string formatNumber(double value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return ec == std::errc{} ? std::string(buffer, end) : std::string("nan");
}

}  // namespace tslam::app::exports
