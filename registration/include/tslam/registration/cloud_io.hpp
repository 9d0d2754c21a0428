#pragma once
// Reading and writing point cloud files: PLY (ascii, binary little-endian),
// PCD (ascii, binary, binary_compressed: PCL's LZF form) and KITTI velodyne .bin (float32 x y z intensity).
// Points with a non-finite coordinate are dropped on reading and counted.
#include <filesystem>
#include <stdexcept>
#include <string>

#include "tslam/registration/point_cloud.hpp"

namespace tslam::registration {

enum class CloudFormat { PlyAscii, PlyBinary, PcdAscii, PcdBinary, PcdBinaryCompressed, KittiBin };

// A file that cannot be read or written; the message names the file and what
// is wrong with it (and the line or byte offset where that applies).
class CloudFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CloudFile {
  PointCloud cloud;
  std::size_t points_in_file = 0;      // as declared/stored in the file
  std::size_t dropped_non_finite = 0;  // points with a NaN/inf coordinate, not in `cloud`
};

// Format chosen by content (PLY/PCD magic) and extension (.bin for KITTI).
CloudFile readCloud(const std::filesystem::path& path);
// Writes positions and whichever attributes the cloud has (KITTI .bin keeps
// positions and intensity only; missing intensity is written as 0).
void writeCloud(const std::filesystem::path& path, const PointCloud& cloud, CloudFormat format);

}  // namespace tslam::registration
