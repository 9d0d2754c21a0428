#include "tslam/app/kitti_metric.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace tslam::app::kitti {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// Path length from frame 0 to each frame.
std::vector<double> distances(const std::vector<Eigen::Isometry3d>& poses) {
  std::vector<double> d(poses.size(), 0.0);
  for (std::size_t i = 1; i < poses.size(); ++i)
    d[i] = d[i - 1] + (poses[i].translation() - poses[i - 1].translation()).norm();
  return d;
}

// The first frame more than length_m along the path from `first`; size() if none.
std::size_t lastFrame(const std::vector<double>& d, std::size_t first, double length_m) {
  for (std::size_t i = first; i < d.size(); ++i)
    if (d[i] > d[first] + length_m) return i;
  return d.size();
}

double rotationAngle(const Eigen::Matrix3d& R) {
  return std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0));
}

}  // namespace

std::vector<Eigen::Isometry3d> parsePoses(const std::string& text, const std::string& source) {
  std::vector<Eigen::Isometry3d> poses;
  std::istringstream in(text);
  std::size_t line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream fields(line);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int k = 0; k < 12; ++k)
      if (!(fields >> T.matrix()(k / 4, k % 4)))
        throw std::runtime_error(source + ":" + std::to_string(line_no) +
                                 ": a KITTI pose is 12 numbers (3x4 row-major [R|t]), got " + std::to_string(k));
    std::string extra;
    if (fields >> extra)
      throw std::runtime_error(source + ":" + std::to_string(line_no) + ": more than 12 numbers ('" + extra + "')");
    poses.push_back(T);
  }
  return poses;
}

std::vector<Eigen::Isometry3d> readPoses(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return parsePoses(text.str(), path.string());
}

void writePoses(const std::filesystem::path& path, const std::vector<Eigen::Isometry3d>& poses) {
  std::ofstream out(path);
  out << std::setprecision(9);
  for (const auto& T : poses)
    for (int k = 0; k < 12; ++k) out << T.matrix()(k / 4, k % 4) << (k == 11 ? "\n" : " ");
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

Metric metric(const std::vector<Eigen::Isometry3d>& truth, const std::vector<Eigen::Isometry3d>& estimate,
              const std::vector<double>& lengths_m, std::size_t frame_step) {
  if (truth.size() != estimate.size())
    throw std::invalid_argument("KITTI metric: " + std::to_string(truth.size()) + " ground-truth poses, " +
                                std::to_string(estimate.size()) + " estimated: one per frame each");
  const std::vector<double> d = distances(truth);
  Metric m;
  for (const double length : lengths_m) {
    LengthError e;
    e.length_m = length;
    for (std::size_t first = 0; first < truth.size(); first += std::max<std::size_t>(frame_step, 1)) {
      const std::size_t last = lastFrame(d, first, length);
      if (last == truth.size()) continue;
      const Eigen::Isometry3d delta_truth = truth[first].inverse() * truth[last];
      const Eigen::Isometry3d delta_estimate = estimate[first].inverse() * estimate[last];
      const Eigen::Isometry3d error = delta_estimate.inverse() * delta_truth;
      e.translation_percent += error.translation().norm() / length * 100.0;
      e.rotation_deg_per_100m += rotationAngle(error.linear()) / length * kRadToDeg * 100.0;
      ++e.segments;
    }
    if (e.segments == 0) continue;
    m.translation_percent += e.translation_percent;
    m.rotation_deg_per_100m += e.rotation_deg_per_100m;
    m.segments += e.segments;
    e.translation_percent /= static_cast<double>(e.segments);
    e.rotation_deg_per_100m /= static_cast<double>(e.segments);
    m.by_length.push_back(e);
  }
  if (m.segments > 0) {
    m.translation_percent /= static_cast<double>(m.segments);
    m.rotation_deg_per_100m /= static_cast<double>(m.segments);
  }
  return m;
}

std::string formatMetric(const Metric& m) {
  std::ostringstream o;
  if (m.segments == 0) return "KITTI metric: no segment (the path is shorter than the shortest length)\n";
  o << std::fixed << std::setprecision(3) << "KITTI metric: translation " << m.translation_percent
    << " %, rotation " << std::setprecision(4) << m.rotation_deg_per_100m << " deg/100 m over " << m.segments
    << " segments\n";
  for (const auto& e : m.by_length)
    o << std::setprecision(0) << "  " << std::setw(4) << e.length_m << " m: " << std::setprecision(3)
      << e.translation_percent << " %, " << std::setprecision(4) << e.rotation_deg_per_100m << " deg/100 m ("
      << e.segments << ")\n";
  return o.str();
}

}  // namespace tslam::app::kitti
