// KITTI velodyne scans: a headerless array of float32 x y z reflectance.
#include <ostream>

#include "io_common.hpp"

namespace tslam::registration::detail {

namespace {
constexpr std::size_t kRecordSize = 4 * sizeof(float);
}

CloudFile readKitti(const std::filesystem::path& path, const std::string& bytes) {
  if (bytes.size() % kRecordSize != 0)
    fail(path, "size " + std::to_string(bytes.size()) +
                   " bytes is not a multiple of 16 (float32 x y z intensity): "
                   "truncated or not a KITTI scan");
  const std::size_t points = bytes.size() / kRecordSize;
  CloudBuilder builder(path, {Slot::X, Slot::Y, Slot::Z, Slot::Intensity}, points);
  for (std::size_t i = 0; i < points; ++i) {
    PointValues values;
    for (int k = 0; k < 4; ++k)
      values.set(
          static_cast<Slot>(k == 3 ? static_cast<int>(Slot::Intensity) : k),
          readScalar(bytes.data() + i * kRecordSize + static_cast<std::size_t>(k) * sizeof(float), Scalar::Float32));
    builder.add(values);
  }
  return builder.finish(points);
}

void writeKitti(std::ostream& out, const PointCloud& c) {
  std::string record;
  for (std::size_t i = 0; i < c.size(); ++i) {
    record.clear();
    for (int k = 0; k < 3; ++k) putFloat(record, c.positions[i][k]);
    putFloat(record, c.hasIntensities() ? c.intensities[i] : 0.0f);
    out.write(record.data(), static_cast<std::streamsize>(record.size()));
  }
}

}  // namespace tslam::registration::detail
