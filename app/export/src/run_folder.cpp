#include "tslam/app/export/run_folder.hpp"

#include <Eigen/Eigenvalues>
#include <fstream>
#include <limits>

#include "csv_table.hpp"

namespace tslam::app::exports {

namespace {

std::ofstream openForWriting(const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw ExportError(path.string() + ": cannot write");
  return out;
}

void finish(std::ofstream& out, const std::filesystem::path& path) {
  out.flush();
  if (!out) throw ExportError(path.string() + ": write failed");
}

const char* const kKeyframeColumns[] = {"id",     "t",      "x",      "y",     "z",     "cov_xx", "cov_xy", "cov_xz",
                                        "cov_yy", "cov_yz", "cov_zz", "ekf_x", "ekf_y", "ekf_z",  "door_id"};

Eigen::Vector3d vectorOf(const CsvTable& table, const CsvTable::Row& row, const char* x, const char* y, const char* z) {
  return {table.number(row, x), table.number(row, y), table.number(row, z)};
}

// The covariance's six entries; it must be symmetric positive semi-definite.
Eigen::Matrix3d covarianceOf(const CsvTable& table, const CsvTable::Row& row) {
  Eigen::Matrix3d C;
  C << table.number(row, "cov_xx"), table.number(row, "cov_xy"), table.number(row, "cov_xz"),  //
      0, table.number(row, "cov_yy"), table.number(row, "cov_yz"),                             //
      0, 0, table.number(row, "cov_zz");
  C(1, 0) = C(0, 1);
  C(2, 0) = C(0, 2);
  C(2, 1) = C(1, 2);
  const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(C, Eigen::EigenvaluesOnly).eigenvalues()(0);
  if (smallest < -1e-9 * std::max(1.0, C.trace()))
    table.fail(row, "cov_xx", "covariance is not positive semi-definite");
  return C;
}

}  // namespace

std::vector<KeyframeRow> readKeyframes(const std::filesystem::path& path) {
  const CsvTable table = CsvTable::read(path);
  table.require(std::vector<std::string>(std::begin(kKeyframeColumns), std::end(kKeyframeColumns)));
  std::vector<KeyframeRow> rows;
  for (const auto& row : table.rows()) {
    KeyframeRow k;
    k.id = table.integer(row, "id");
    k.t_s = table.number(row, "t");
    k.p_world = vectorOf(table, row, "x", "y", "z");
    k.covariance_world = covarianceOf(table, row);
    k.p_world_ekf = vectorOf(table, row, "ekf_x", "ekf_y", "ekf_z");
    k.door_id = table.text(row, "door_id");
    if (!rows.empty() && k.t_s <= rows.back().t_s) table.fail(row, "t", "time does not increase");
    rows.push_back(std::move(k));
  }
  if (rows.empty()) throw ExportError(path.string() + ": no keyframes");
  return rows;
}

std::vector<ReadingRow> readReadings(const std::filesystem::path& path) {
  const CsvTable table = CsvTable::read(path);
  table.require({"t", "counts", "interval_s", "dose_rate_uSv_h"});
  std::vector<ReadingRow> rows;
  for (const auto& row : table.rows()) {
    ReadingRow r;
    r.line = row.line;
    r.t_s = table.number(row, "t");
    const std::int64_t counts = table.integer(row, "counts");
    if (counts < 0 || counts > std::numeric_limits<std::uint32_t>::max()) table.fail(row, "counts", "out of range");
    r.counts = static_cast<std::uint32_t>(counts);
    r.interval_s = table.number(row, "interval_s");
    if (!(r.interval_s > 0)) table.fail(row, "interval_s", "must be > 0");
    r.dose_uSv_h = table.number(row, "dose_rate_uSv_h");
    if (r.dose_uSv_h < 0) table.fail(row, "dose_rate_uSv_h", "must be >= 0");
    rows.push_back(r);
  }
  return rows;
}

std::vector<MonitorRow> readMonitors(const std::filesystem::path& path) {
  const CsvTable table = CsvTable::read(path);
  table.require({"id", "reading_uSv_h"});
  const bool has_position = table.has("x") && table.has("y") && table.has("z");
  if (!has_position && !table.has("chainage_m"))
    throw ExportError(path.string() + ":1: header lacks the monitors' place: columns 'x', 'y', 'z' or 'chainage_m'");
  std::vector<MonitorRow> rows;
  for (const auto& row : table.rows()) {
    MonitorRow m;
    m.line = row.line;
    m.id = table.text(row, "id");
    if (m.id.empty()) table.fail(row, "id", "empty");
    if (has_position) m.p_world = vectorOf(table, row, "x", "y", "z");
    m.chainage_m = table.optionalNumber(row, "chainage_m");
    if (!m.p_world && !m.chainage_m) table.fail(row, "chainage_m", "empty (and no x, y, z)");
    m.reading_uSv_h = table.number(row, "reading_uSv_h");
    if (m.reading_uSv_h < 0) table.fail(row, "reading_uSv_h", "must be >= 0");
    rows.push_back(std::move(m));
  }
  return rows;
}

std::vector<MonitorTruth> readMonitorTruth(const std::filesystem::path& path) {
  const CsvTable table = CsvTable::read(path);
  table.require({"id", "faulty"});
  std::vector<MonitorTruth> rows;
  for (const auto& row : table.rows()) {
    MonitorTruth t;
    t.id = table.text(row, "id");
    const std::int64_t faulty = table.integer(row, "faulty");
    if (faulty != 0 && faulty != 1) table.fail(row, "faulty", "must be 0 or 1");
    t.faulty = faulty == 1;
    t.fault = table.has("fault_kind") ? table.text(row, "fault_kind") : (t.faulty ? "faulty" : "none");
    rows.push_back(std::move(t));
  }
  return rows;
}

void writeKeyframes(const std::filesystem::path& path, const std::vector<KeyframeRow>& rows) {
  auto out = openForWriting(path);
  for (std::size_t i = 0; i < std::size(kKeyframeColumns); ++i) out << (i ? "," : "") << kKeyframeColumns[i];
  out << "\n";
  for (const auto& k : rows) {
    const Eigen::Matrix3d& C = k.covariance_world;
    out << k.id << "," << formatNumber(k.t_s);
    for (double v : {k.p_world.x(), k.p_world.y(), k.p_world.z(), C(0, 0), C(0, 1), C(0, 2), C(1, 1), C(1, 2), C(2, 2),
                     k.p_world_ekf.x(), k.p_world_ekf.y(), k.p_world_ekf.z()})
      out << "," << formatNumber(v);
    out << "," << k.door_id << "\n";
  }
  finish(out, path);
}

void writeReadings(const std::filesystem::path& path, const std::vector<ReadingRow>& rows) {
  auto out = openForWriting(path);
  out << "t,counts,interval_s,dose_rate_uSv_h\n";
  for (const auto& r : rows)
    out << formatNumber(r.t_s) << "," << r.counts << "," << formatNumber(r.interval_s) << ","
        << formatNumber(r.dose_uSv_h) << "\n";
  finish(out, path);
}

void writeMonitors(const std::filesystem::path& path, const std::vector<MonitorRow>& rows) {
  auto out = openForWriting(path);
  out << "id,x,y,z,chainage_m,reading_uSv_h\n";
  for (const auto& m : rows) {
    out << m.id;
    for (int i = 0; i < 3; ++i) out << "," << (m.p_world ? formatNumber((*m.p_world)(i)) : "");
    out << "," << (m.chainage_m ? formatNumber(*m.chainage_m) : "") << "," << formatNumber(m.reading_uSv_h) << "\n";
  }
  finish(out, path);
}

void writeMonitorTruth(const std::filesystem::path& path, const std::vector<MonitorTruth>& rows) {
  auto out = openForWriting(path);
  out << "id,faulty,fault_kind\n";
  for (const auto& t : rows) out << t.id << "," << (t.faulty ? 1 : 0) << "," << t.fault << "\n";
  finish(out, path);
}

}  // namespace tslam::app::exports
