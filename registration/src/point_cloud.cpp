#include "tslam/registration/point_cloud.hpp"

#include <stdexcept>
#include <string>

namespace tslam::registration {

namespace {

template <typename T>
void checkSize(const std::vector<T>& attribute, std::size_t n, const char* name) {
  if (!attribute.empty() && attribute.size() != n)
    throw std::invalid_argument(std::string("point cloud: ") + name + " has " + std::to_string(attribute.size()) +
                                " entries for " + std::to_string(n) + " points");
}

template <typename T>
std::vector<T> pick(const std::vector<T>& attribute, const std::vector<std::size_t>& indices) {
  std::vector<T> out;
  if (attribute.empty()) return out;
  out.reserve(indices.size());
  for (std::size_t i : indices) out.push_back(attribute.at(i));
  return out;
}

}  // namespace

void PointCloud::checkConsistent() const {
  const std::size_t n = positions.size();
  checkSize(normals, n, "normals");
  checkSize(intensities, n, "intensities");
  checkSize(rings, n, "rings");
  checkSize(times, n, "times");
}

void PointCloud::reserve(std::size_t n) {
  positions.reserve(n);
  if (hasNormals()) normals.reserve(n);
  if (hasIntensities()) intensities.reserve(n);
  if (hasRings()) rings.reserve(n);
  if (hasTimes()) times.reserve(n);
}

PointCloud PointCloud::select(const std::vector<std::size_t>& indices) const {
  PointCloud out;
  out.positions = pick(positions, indices);
  out.normals = pick(normals, indices);
  out.intensities = pick(intensities, indices);
  out.rings = pick(rings, indices);
  out.times = pick(times, indices);
  return out;
}

PointCloud PointCloud::transformed(const Eigen::Isometry3d& T_to_from) const {
  PointCloud out = *this;
  const Eigen::Isometry3f T = T_to_from.cast<float>();
  for (auto& p : out.positions) p = T * p;
  for (auto& n : out.normals) n = T.linear() * n;
  return out;
}

}  // namespace tslam::registration
