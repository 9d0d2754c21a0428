// The PCL peer of the registration benchmark (compiled only when found).
#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include "bench_common.hpp"

namespace tslam::registration::bench {

namespace {
pcl::PointCloud<pcl::PointNormal>::Ptr toPcl(const reg::PointCloud& cloud) {
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  for (const auto& p : cloud.positions) {
    pcl::PointNormal q;
    q.x = p.x(), q.y = p.y(), q.z = p.z();
    out->push_back(q);
  }
  return out;
}

void pclNormals(pcl::PointCloud<pcl::PointNormal>::Ptr cloud) {
  pcl::NormalEstimation<pcl::PointNormal, pcl::PointNormal> estimation;
  estimation.setInputCloud(cloud);
  estimation.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointNormal>>());
  estimation.setKSearch(kNeighbours);
  estimation.setViewPoint(0, 0, 0);
  estimation.compute(*cloud);
}

}  // namespace

void benchPcl(benchmark::State& state, const Pair& pair) {
  auto source = toPcl(pair.source);
  pclNormals(source);
  runTimed(
      state, pair, "pcl",
      [&] {
        auto target = toPcl(pair.target);
        pclNormals(target);
        return target;
      },
      [&](pcl::PointCloud<pcl::PointNormal>::Ptr target) {
        pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp;
        icp.setInputSource(source);
        icp.setInputTarget(target);
        icp.setMaxCorrespondenceDistance(kMaxDistance);
        icp.setMaximumIterations(kMaxIterations);
        icp.setTransformationEpsilon(1e-8);
        icp.setEuclideanFitnessEpsilon(1e-6);
        pcl::PointCloud<pcl::PointNormal> aligned;
        icp.align(aligned, pair.T_guess.matrix().cast<float>());
        Eigen::Isometry3d T(icp.getFinalTransformation().cast<double>());
        return std::pair{T, icp.nr_iterations_};
      });
}

}  // namespace tslam::registration::bench
