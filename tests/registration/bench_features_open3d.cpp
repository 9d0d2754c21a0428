// Open3D peer of the feature registration benchmark (compiled only when found).
#include <omp.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/CorrespondenceChecker.h>
#include <open3d/pipelines/registration/Feature.h>
#include <open3d/pipelines/registration/Registration.h>

#include "bench_features_peers.hpp"

namespace tslam::registration::bench {

namespace {
namespace o3d = open3d;
namespace o3r = open3d::pipelines::registration;

o3d::geometry::PointCloud withNormals(const PointCloud& cloud, const Eigen::Vector3f& viewpoint, int k) {
  o3d::geometry::PointCloud out;
  for (const auto& p : cloud.positions) out.points_.push_back(p.cast<double>());
  out.EstimateNormals(o3d::geometry::KDTreeSearchParamKNN(k), false);
  out.OrientNormalsTowardsCameraLocation(viewpoint.cast<double>());
  return out;
}

}  // namespace

Eigen::Isometry3d open3dGlobal(const GlobalInput& input, const GlobalParams& params) {
  omp_set_num_threads(1);
  const auto source = withNormals(*input.source, input.viewpoint_source, params.normal_neighbours);
  const auto target = withNormals(*input.target, input.viewpoint_target, params.normal_neighbours);
  const o3d::geometry::KDTreeSearchParamRadius search(params.fpfh_radius_m);
  const auto source_fpfh = o3r::ComputeFPFHFeature(source, search);
  const auto target_fpfh = o3r::ComputeFPFHFeature(target, search);
  const o3r::CorrespondenceCheckerBasedOnEdgeLength edges(params.edge_similarity);
  const o3r::CorrespondenceCheckerBasedOnDistance distance(params.inlier_distance_m);
  const auto result = o3r::RegistrationRANSACBasedOnFeatureMatching(
      source, target, *source_fpfh, *target_fpfh, false, params.inlier_distance_m,
      o3r::TransformationEstimationPointToPoint(false), 3, {edges, distance},
      o3r::RANSACConvergenceCriteria(params.iterations, 0.999));
  return Eigen::Isometry3d(result.transformation_);
}

}  // namespace tslam::registration::bench
