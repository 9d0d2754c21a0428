#pragma once
// A point cloud stored as parallel contiguous arrays (structure of arrays):
// positions always, the other attributes either empty or one per point.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tslam::registration {

struct PointCloud {
  std::vector<Eigen::Vector3f> positions;  // metres, in the cloud's own frame
  std::vector<Eigen::Vector3f> normals;    // unit vectors, or empty
  std::vector<float> intensities;          // sensor units, or empty
  std::vector<std::uint16_t> rings;        // laser ring index, or empty
  std::vector<float> times;                // seconds after the scan's stamp, or empty

  std::size_t size() const noexcept { return positions.size(); }
  bool empty() const noexcept { return positions.empty(); }
  bool hasNormals() const noexcept { return !normals.empty(); }
  bool hasIntensities() const noexcept { return !intensities.empty(); }
  bool hasRings() const noexcept { return !rings.empty(); }
  bool hasTimes() const noexcept { return !times.empty(); }

  // Throws std::invalid_argument if an attribute array is neither empty nor
  // of the size of `positions`.
  void checkConsistent() const;
  void reserve(std::size_t n);
  // The points at `indices`, in that order, with every attribute.
  PointCloud select(const std::vector<std::size_t>& indices) const;
  // Positions and normals mapped into another frame: p_to = T_to_from * p_from.
  PointCloud transformed(const Eigen::Isometry3d& T_to_from) const;
};

}  // namespace tslam::registration
