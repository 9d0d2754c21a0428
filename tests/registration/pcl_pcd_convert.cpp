// Fixture generator for the binary_compressed tests: PCL's own PCD reader
// and writer, so the tests read files PCL wrote and check that PCL reads
// ours, rather than only our writer against our reader. Built only where PCL
// (a benchmark peer: toolchains/install-deps.sh --peers) is found.
//   tslam_pcl_pcd_convert MODE IN OUT
// MODE xyz, xyzi, xyzinormal: IN loaded as pcl::PointXYZ / PointXYZI /
//        PointXYZINormal, OUT saved by pcl::io::savePCDFileBinaryCompressed;
//      cloud2: IN loaded with every field (pcl::PCLPointCloud2), OUT saved
//        by pcl::PCDWriter::writeBinaryCompressed;
//      binary: IN (any DATA) loaded with every field, OUT saved as DATA binary.
// Exit 0 on success, 1 when PCL refuses IN or cannot write OUT, 2 on usage.
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <iostream>
#include <string>

namespace {

template <typename PointT>
int convertTyped(const std::string& in, const std::string& out) {
  pcl::PointCloud<PointT> cloud;
  if (pcl::io::loadPCDFile<PointT>(in, cloud) != 0) return 1;
  return pcl::io::savePCDFileBinaryCompressed(out, cloud) == 0 ? 0 : 1;
}

int convertAllFields(const std::string& in, const std::string& out, bool compressed) {
  pcl::PCLPointCloud2 cloud;
  if (pcl::io::loadPCDFile(in, cloud) != 0) return 1;
  pcl::PCDWriter writer;
  const int status = compressed ? writer.writeBinaryCompressed(out, cloud) : writer.writeBinary(out, cloud);
  return status == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: tslam_pcl_pcd_convert xyz|xyzi|xyzinormal|cloud2|binary IN OUT\n";
    return 2;
  }
  const std::string mode = argv[1], in = argv[2], out = argv[3];
  if (mode == "xyz") return convertTyped<pcl::PointXYZ>(in, out);
  if (mode == "xyzi") return convertTyped<pcl::PointXYZI>(in, out);
  if (mode == "xyzinormal") return convertTyped<pcl::PointXYZINormal>(in, out);
  if (mode == "cloud2") return convertAllFields(in, out, true);
  if (mode == "binary") return convertAllFields(in, out, false);
  std::cerr << "tslam_pcl_pcd_convert: unknown mode '" << mode << "'\n";
  return 2;
}
