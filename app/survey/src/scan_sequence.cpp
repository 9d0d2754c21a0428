#include "tslam/app/scan_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "tslam/registration/cloud_io.hpp"

namespace tslam::app {

namespace {

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw SequenceError(path.string() + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::filesystem::path> filesIn(const std::filesystem::path& dir, std::initializer_list<const char*> exts) {
  if (!std::filesystem::is_directory(dir)) throw SequenceError(dir.string() + ": not a folder");
  std::vector<std::filesystem::path> out;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    for (const char* ext : exts)
      if (entry.is_regular_file() && entry.path().extension() == ext) out.push_back(entry.path());
  std::sort(out.begin(), out.end());
  if (out.empty()) throw SequenceError(dir.string() + ": no scans (.ply, .pcd or .bin)");
  return out;
}

std::vector<hal::Time> stampsFromTimes(const std::filesystem::path& times, std::size_t scans) {
  const std::vector<double> t = readTimes(times);
  if (t.size() != scans)
    throw SequenceError(times.string() + ": " + std::to_string(t.size()) + " times for " + std::to_string(scans) +
                        " scans");
  std::vector<hal::Time> out;
  for (const double s : t) out.push_back(hal::timeFromSeconds(s));
  return out;
}

// A file name's stem as a stamp: seconds, or integer nanoseconds above 1e14.
std::optional<hal::Time> stampOfName(const std::filesystem::path& file) {
  const std::string stem = file.stem().string();
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(stem, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != stem.size() || !std::isfinite(value) || value < 0) return std::nullopt;
  if (value > 1e14 && stem.find('.') == std::string::npos)
    return hal::timeFromNanoseconds(static_cast<std::int64_t>(std::stoll(stem)));
  return hal::timeFromSeconds(value);
}

}  // namespace

std::vector<double> readTimes(const std::filesystem::path& path) {
  std::istringstream in(slurp(path));
  std::vector<double> times;
  std::size_t line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream field(line);
    double t = 0.0;
    if (!(field >> t) || !std::isfinite(t))
      throw SequenceError(path.string() + ":" + std::to_string(line_no) + ": not a time in seconds");
    if (!times.empty() && t < times.back())
      throw SequenceError(path.string() + ":" + std::to_string(line_no) + ": time goes backwards");
    times.push_back(t);
  }
  return times;
}

Eigen::Isometry3d readCalibTr(const std::filesystem::path& path) {
  std::istringstream in(slurp(path));
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Tr:", 0) != 0) continue;
    std::istringstream fields(line.substr(3));
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int k = 0; k < 12; ++k)
      if (!(fields >> T.matrix()(k / 4, k % 4)))
        throw SequenceError(path.string() + ": the Tr line needs 12 numbers (3x4 row-major), has " +
                            std::to_string(k));
    return T;
  }
  throw SequenceError(path.string() + ": no 'Tr:' line (T_cam0_velo)");
}

ScanSequence kittiScans(const std::filesystem::path& dir) {
  ScanSequence s;
  s.dir = dir;
  s.scans = filesIn(dir / "velodyne", {".bin"});
  s.stamps = stampsFromTimes(dir / "times.txt", s.scans.size());
  return s;
}

ScanSequence folderScans(const std::filesystem::path& dir) {
  ScanSequence s;
  s.dir = dir;
  s.scans = filesIn(dir, {".ply", ".pcd", ".bin"});
  if (std::filesystem::exists(dir / "times.txt")) {
    s.stamps = stampsFromTimes(dir / "times.txt", s.scans.size());
    return s;
  }
  for (const auto& file : s.scans) {
    const auto stamp = stampOfName(file);
    if (!stamp)
      throw SequenceError(file.string() + ": no times.txt in " + dir.string() +
                          " and the file name is not a time (seconds, or integer nanoseconds)");
    if (!s.stamps.empty() && *stamp < s.stamps.back())
      throw SequenceError(file.string() + ": its time is before the previous scan's");
    s.stamps.push_back(*stamp);
  }
  return s;
}

std::optional<hal::SensorMessage> ScanSequenceSource::next() {
  if (next_ >= sequence_.scans.size()) {
    health_.state = hal::HealthState::disconnected;
    health_.reason = "end of sequence";
    return std::nullopt;
  }
  const std::size_t i = next_++;
  registration::CloudFile file;
  try {
    file = registration::readCloud(sequence_.scans[i]);
  } catch (const registration::CloudFileError& e) {
    throw SequenceError(e.what());
  }
  const registration::PointCloud& c = file.cloud;
  hal::LidarScan scan;
  scan.stamp = sequence_.stamps[i];
  scan.points.resize(c.size());
  for (std::size_t k = 0; k < c.size(); ++k) {
    hal::LidarPoint& p = scan.points[k];
    p.x = c.positions[k].x(), p.y = c.positions[k].y(), p.z = c.positions[k].z();
    if (c.hasIntensities()) p.intensity = c.intensities[k];
    if (c.hasRings()) p.ring = c.rings[k];
    if (c.hasTimes()) p.time_offset_s = c.times[k];
  }
  ++health_.messages;
  health_.last_data = scan.stamp;
  return scan;
}

std::vector<hal::StreamHealth> ScanSequenceSource::health() const { return {{"lidar", health_}}; }

}  // namespace tslam::app
