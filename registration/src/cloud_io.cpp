#include "tslam/registration/cloud_io.hpp"

#include <fstream>

#include "io_common.hpp"

namespace tslam::registration {

CloudFile readCloud(const std::filesystem::path& path) {
  const std::string bytes = detail::readWholeFile(path);
  if (bytes.rfind("ply", 0) == 0) return detail::readPly(path, bytes);
  const std::string ext = path.extension().string();
  if (ext == ".pcd" || bytes.rfind("# .PCD", 0) == 0 || bytes.rfind("VERSION", 0) == 0)
    return detail::readPcd(path, bytes);
  if (ext == ".bin") return detail::readKitti(path, bytes);
  detail::fail(path, "unknown cloud format (expected PLY, PCD or a KITTI .bin)");
}

namespace {

// A cut file would read as a smaller cloud, or fail later far from here.
void removeIncomplete(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) std::filesystem::remove(path, ec);  // never a device
}

void writeFormat(std::ostream& out, const std::filesystem::path& path, const PointCloud& cloud, CloudFormat format) {
  switch (format) {
    case CloudFormat::PlyAscii: detail::writePly(out, cloud, false); break;
    case CloudFormat::PlyBinary: detail::writePly(out, cloud, true); break;
    case CloudFormat::PcdAscii: detail::writePcd(out, cloud, detail::PcdData::Ascii, path); break;
    case CloudFormat::PcdBinary: detail::writePcd(out, cloud, detail::PcdData::Binary, path); break;
    case CloudFormat::PcdBinaryCompressed: detail::writePcd(out, cloud, detail::PcdData::BinaryCompressed, path); break;
    case CloudFormat::KittiBin: detail::writeKitti(out, cloud); break;
  }
}

}  // namespace

void writeCloud(const std::filesystem::path& path, const PointCloud& cloud, CloudFormat format) {
  cloud.checkConsistent();
  std::ofstream out(path, std::ios::binary);
  if (!out) detail::fail(path, "cannot open for writing");
  try {
    writeFormat(out, path, cloud, format);
  } catch (const CloudFileError&) {
    out.close();
    removeIncomplete(path);
    throw;
  }
  out.close();
  if (!out) {
    removeIncomplete(path);
    detail::fail(path, "write failed (disk full?); an incomplete file is removed");
  }
}

}  // namespace tslam::registration
