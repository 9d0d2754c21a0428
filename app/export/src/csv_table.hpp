#pragma once
// A comma-separated table with a header line, read so that every problem is
// reported as `file:line: column 'name': what`.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace tslam::app::exports {

class CsvTable {
 public:
  // Reads and splits the file; throws ExportError if it cannot be opened, has
  // no header, or a row's field count differs from the header's.
  static CsvTable read(const std::filesystem::path& path);
  static CsvTable parse(const std::string& text, const std::string& source);

  struct Row {
    std::size_t line = 0;
    std::vector<std::string> fields;
  };
  const std::vector<Row>& rows() const noexcept { return rows_; }
  const std::string& source() const noexcept { return source_; }
  bool has(const std::string& column) const { return columns_.count(column) != 0; }
  // Throws ExportError naming the file and the missing columns.
  void require(const std::vector<std::string>& columns) const;

  // A row's field by column name (the column must exist).
  const std::string& text(const Row& row, const std::string& column) const;
  // Finite number; throws ExportError naming file:line and column.
  double number(const Row& row, const std::string& column) const;
  std::optional<double> optionalNumber(const Row& row, const std::string& column) const;  // empty field: nullopt
  std::int64_t integer(const Row& row, const std::string& column) const;
  [[noreturn]] void fail(const Row& row, const std::string& column, const std::string& what) const;

 private:
  std::string source_;
  std::map<std::string, std::size_t> columns_;
  std::vector<Row> rows_;
};

// Numbers written so that they read back exactly (shortest round trip).
std::string formatNumber(double value);

}  // namespace tslam::app::exports
