// PCL peer of the feature registration benchmark (compiled only when found).
#include <pcl/features/fpfh.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>
#include <pcl/registration/sample_consensus_prerejective.h>

#include "bench_features_peers.hpp"

namespace tslam::registration::bench {

namespace {

using PclCloud = pcl::PointCloud<pcl::PointNormal>;
using PclFeatures = pcl::PointCloud<pcl::FPFHSignature33>;

PclCloud::Ptr withNormals(const PointCloud& cloud, const Eigen::Vector3f& viewpoint, int k) {
  auto out = std::make_shared<PclCloud>();
  for (const auto& p : cloud.positions) {
    pcl::PointNormal q;
    q.x = p.x(), q.y = p.y(), q.z = p.z();
    out->push_back(q);
  }
  pcl::NormalEstimation<pcl::PointNormal, pcl::PointNormal> estimation;
  estimation.setInputCloud(out);
  estimation.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointNormal>>());
  estimation.setKSearch(k);
  estimation.setViewPoint(viewpoint.x(), viewpoint.y(), viewpoint.z());
  estimation.compute(*out);
  return out;
}

PclFeatures::Ptr fpfh(const PclCloud::Ptr& cloud, double radius) {
  pcl::FPFHEstimation<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33> estimation;
  estimation.setInputCloud(cloud);
  estimation.setInputNormals(cloud);
  estimation.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointNormal>>());
  estimation.setRadiusSearch(radius);
  auto out = std::make_shared<PclFeatures>();
  estimation.compute(*out);
  return out;
}

}  // namespace

Eigen::Isometry3d pclGlobal(const GlobalInput& input, const GlobalParams& params) {
  const auto source = withNormals(*input.source, input.viewpoint_source, params.normal_neighbours);
  const auto target = withNormals(*input.target, input.viewpoint_target, params.normal_neighbours);
  pcl::SampleConsensusPrerejective<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33> align;
  align.setInputSource(source);
  align.setSourceFeatures(fpfh(source, params.fpfh_radius_m));
  align.setInputTarget(target);
  align.setTargetFeatures(fpfh(target, params.fpfh_radius_m));
  align.setMaximumIterations(params.iterations);
  align.setNumberOfSamples(3);
  align.setCorrespondenceRandomness(1);  // the nearest descriptor, like ours
  align.setSimilarityThreshold(static_cast<float>(params.edge_similarity));
  align.setMaxCorrespondenceDistance(params.inlier_distance_m);
  align.setInlierFraction(0.1f);
  PclCloud aligned;
  align.align(aligned);
  return Eigen::Isometry3d(align.getFinalTransformation().cast<double>());
}

}  // namespace tslam::registration::bench
