#include "tslam/registration/synthetic.hpp"

#include <cmath>
#include <random>
#include <vector>

namespace tslam::registration::synthetic {

namespace {

// A rectangle: corner + two edge vectors.
struct Patch {
  Eigen::Vector3d corner, u, v;
};

// The six faces of an axis-aligned box.
std::vector<Patch> boxFaces(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d d = hi - lo;
  const Eigen::Vector3d ex(d.x(), 0, 0), ey(0, d.y(), 0), ez(0, 0, d.z());
  return {{lo, ex, ey}, {lo + ez, ex, ey}, {lo, ex, ez}, {lo + ey, ex, ez}, {lo, ey, ez}, {lo + ex, ey, ez}};
}

class Sampler {
 public:
  Sampler(const Eigen::Isometry3d& T_world_sensor, const ScanConfig& config)
      : T_sensor_world_(T_world_sensor.inverse()), config_(config), rng_(config.seed) {}

  void add(const Patch& patch) {
    const double area = patch.u.cross(patch.v).norm();
    const auto n = static_cast<std::size_t>(area / (config_.spacing_m * config_.spacing_m));
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::normal_distribution<double> noise(0.0, config_.noise_m);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p_world = patch.corner + unit(rng_) * patch.u + unit(rng_) * patch.v;
      const Eigen::Vector3d p_sensor =
          T_sensor_world_ * p_world + Eigen::Vector3d(noise(rng_), noise(rng_), noise(rng_));
      if (p_sensor.norm() <= config_.range_m) cloud_.positions.push_back(p_sensor.cast<float>());
    }
  }
  void add(const std::vector<Patch>& patches) {
    for (const auto& p : patches) add(p);
  }
  PointCloud take() { return std::move(cloud_); }

 private:
  Eigen::Isometry3d T_sensor_world_;
  ScanConfig config_;
  std::mt19937_64 rng_;
  PointCloud cloud_;
};

}  // namespace

PointCloud roomScan(const Eigen::Vector3d& size_m, const Eigen::Isometry3d& T_world_sensor, const ScanConfig& config) {
  Sampler sampler(T_world_sensor, config);
  const Eigen::Vector3d half = size_m / 2.0;
  sampler.add(boxFaces(Eigen::Vector3d(-half.x(), -half.y(), 0), Eigen::Vector3d(half.x(), half.y(), size_m.z())));
  sampler.add(boxFaces(Eigen::Vector3d(0.3 * half.x(), 0.2 * half.y(), 0),
                       Eigen::Vector3d(0.3 * half.x() + 0.4, 0.2 * half.y() + 0.4, size_m.z())));  // pillar
  sampler.add(boxFaces(Eigen::Vector3d(-0.5 * half.x(), -0.4 * half.y(), 0),
                       Eigen::Vector3d(-0.5 * half.x() + 1.2, -0.4 * half.y() + 0.8, 0.75)));  // table
  return sampler.take();
}

PointCloud corridorScan(double length_m, double width_m, double height_m, bool with_features,
                        const Eigen::Isometry3d& T_world_sensor, const ScanConfig& config) {
  Sampler sampler(T_world_sensor, config);
  const double x0 = -length_m / 2.0, y0 = -width_m / 2.0;
  const Eigen::Vector3d along(length_m, 0, 0);
  sampler.add({{Eigen::Vector3d(x0, y0, 0), along, Eigen::Vector3d(0, width_m, 0)},
               {Eigen::Vector3d(x0, y0, height_m), along, Eigen::Vector3d(0, width_m, 0)},
               {Eigen::Vector3d(x0, y0, 0), along, Eigen::Vector3d(0, 0, height_m)},
               {Eigen::Vector3d(x0, -y0, 0), along, Eigen::Vector3d(0, 0, height_m)}});
  if (!with_features) return sampler.take();
  // Irregularly spaced wall boxes (cabinets, monitors) and door-frame posts.
  const double positions[] = {-15.2, -11.3, -8.4, -6.8, -2.9, 1.7, 4.4, 6.9, 9.1, 13.6, 16.2};
  for (std::size_t k = 0; k < std::size(positions); ++k) {
    const double x = positions[k];
    const double side = (k % 2 == 0) ? y0 : -y0 - 0.5;
    sampler.add(boxFaces(Eigen::Vector3d(x, side, 0.4), Eigen::Vector3d(x + 0.6 + 0.1 * k, side + 0.5, 1.8)));
    if (k % 3 == 0) {
      sampler.add(boxFaces(Eigen::Vector3d(x + 2.0, y0, 0), Eigen::Vector3d(x + 2.3, y0 + 0.4, height_m)));
      sampler.add(boxFaces(Eigen::Vector3d(x + 2.0, -y0 - 0.4, 0), Eigen::Vector3d(x + 2.3, -y0, height_m)));
    }
  }
  return sampler.take();
}

}  // namespace tslam::registration::synthetic
