#include "tslam/app/export/reconstruction.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>

#include "tslam/app/export/run_folder.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/registration/filters.hpp"

namespace tslam::app::exports {

namespace {

static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian host");

void append(registration::PointCloud& into, const registration::PointCloud& from) {
  into.positions.insert(into.positions.end(), from.positions.begin(), from.positions.end());
  if (from.hasIntensities())
    into.intensities.insert(into.intensities.end(), from.intensities.begin(), from.intensities.end());
  else
    into.intensities.resize(into.positions.size(), 0.0f);
}

// Points on a small sphere (and its centre) around a pose.
void addPoseMarker(std::vector<Eigen::Vector3f>& out, const Eigen::Vector3d& centre, double radius) {
  out.push_back(centre.cast<float>());
  for (int lat = -1; lat <= 1; ++lat)
    for (int lon = 0; lon < 8; ++lon) {
      const double a = lon * std::numbers::pi / 4, b = lat * std::numbers::pi / 4;
      const Eigen::Vector3d d(std::cos(a) * std::cos(b), std::sin(a) * std::cos(b), std::sin(b));
      out.push_back((centre + radius * d).cast<float>());
    }
  out.push_back((centre + Eigen::Vector3d(0, 0, radius)).cast<float>());
  out.push_back((centre - Eigen::Vector3d(0, 0, radius)).cast<float>());
}

std::vector<Eigen::Vector3f> topViewBand(const registration::PointCloud& cloud_robot,
                                         const ReconstructionOptions& options) {
  std::vector<Eigen::Vector3f> band;
  for (const auto& p : cloud_robot.positions)
    if (p.z() >= options.top_view_min_z_m && p.z() <= options.top_view_max_z_m) band.push_back(p);
  return band;
}

template <class T>
void put(std::string& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes.append(raw, sizeof(T));
}

void putVertex(std::string& bytes, const Eigen::Vector3f& p, std::uint8_t r, std::uint8_t g, std::uint8_t b,
               float intensity) {
  put(bytes, p.x());
  put(bytes, p.y());
  put(bytes, p.z());
  put(bytes, r);
  put(bytes, g);
  put(bytes, b);
  put(bytes, intensity);
}

}  // namespace

Reconstruction mergeKeyframeClouds(const std::vector<std::filesystem::path>& cloud_files,
                                   const eval::Trajectory& T_world_robot, const ReconstructionOptions& options,
                                   MapImageBuilder* top_view) {
  if (cloud_files.size() != T_world_robot.size())
    throw ExportError("reconstruction: " + std::to_string(cloud_files.size()) + " keyframe clouds for " +
                      std::to_string(T_world_robot.size()) + " poses");
  Reconstruction r;
  registration::PointCloud batch;
  for (std::size_t i = 0; i < cloud_files.size(); ++i) {
    if (!std::filesystem::exists(cloud_files[i]))
      throw ExportError(cloud_files[i].string() + ": keyframe cloud missing");
    registration::CloudFile file;
    try {
      file = registration::readCloud(cloud_files[i]);
    } catch (const registration::CloudFileError& e) {
      throw ExportError(e.what());
    }
    const Eigen::Isometry3d& T = T_world_robot[i].T_world_robot;
    append(batch, file.cloud.transformed(T));
    if (top_view) top_view->addScan(T, topViewBand(file.cloud, options));
    addPoseMarker(r.pose_points, T.translation(), options.pose_marker_radius_m);
    r.points_read += file.cloud.size();
    ++r.keyframes;
    if (r.keyframes % options.merge_batch == 0) {
      append(r.cloud, registration::voxelDownsample(batch, options.voxel_m));
      batch = {};
    }
  }
  append(r.cloud, batch);
  r.cloud = registration::voxelDownsample(r.cloud, options.voxel_m);
  return r;
}

void writeReconstructionPly(const std::filesystem::path& path, const Reconstruction& rec) {
  const registration::PointCloud& cloud = rec.cloud;
  float max_intensity = 0.0f;
  for (float v : cloud.intensities) max_intensity = std::max(max_intensity, v);
  std::string bytes;
  bytes +=
      "ply\nformat binary_little_endian 1.0\ncomment tunnelslam reconstruction: keyframe clouds at their "
      "optimised poses; red points: robot poses\n";
  bytes += "element vertex " + std::to_string(cloud.size() + rec.pose_points.size()) + "\n";
  bytes +=
      "property float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nproperty float intensity\nend_header\n";
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float intensity = cloud.hasIntensities() ? cloud.intensities[i] : 0.0f;
    const double f = max_intensity > 0 ? intensity / max_intensity : 0.5;
    const auto grey = static_cast<std::uint8_t>(std::lround(90 + 150 * std::clamp(f, 0.0, 1.0)));
    putVertex(bytes, cloud.positions[i], grey, grey, grey, intensity);
  }
  for (const auto& p : rec.pose_points) putVertex(bytes, p, 255, 0, 0, 0.0f);
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.flush();
  if (!out) throw ExportError(path.string() + ": cannot write");
}

}  // namespace tslam::app::exports
