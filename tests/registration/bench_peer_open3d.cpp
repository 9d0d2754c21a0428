// The Open3D peer of the registration benchmark (compiled only when found).
#include <omp.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/RobustKernel.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>

#include "bench_common.hpp"

namespace tslam::registration::bench {

namespace {
namespace o3d = open3d;

o3d::geometry::PointCloud toOpen3d(const reg::PointCloud& cloud) {
  o3d::geometry::PointCloud out;
  for (const auto& p : cloud.positions) out.points_.push_back(p.cast<double>());
  return out;
}

void open3dNormals(o3d::geometry::PointCloud& cloud) {
  cloud.EstimateNormals(o3d::geometry::KDTreeSearchParamKNN(kNeighbours), false);
  cloud.OrientNormalsTowardsCameraLocation(Eigen::Vector3d::Zero());
}

}  // namespace

void benchOpen3d(benchmark::State& state, const Pair& pair) {
  omp_set_num_threads(1);
  auto source = toOpen3d(pair.source);
  open3dNormals(source);
  namespace o3r = o3d::pipelines::registration;
  runTimed(
      state, pair, "open3d",
      [&] {
        auto target = toOpen3d(pair.target);
        open3dNormals(target);
        return target;
      },
      [&](const o3d::geometry::PointCloud& target) {
        const reg::IcpConfig c = icpConfig();
        const o3r::TransformationEstimationPointToPlane estimation(std::make_shared<o3r::HuberLoss>(c.kernel_scale_m));
        const auto result = o3r::RegistrationICP(source, target, kMaxDistance, pair.T_guess.matrix(), estimation,
                                                 o3r::ICPConvergenceCriteria(1e-6, 1e-6, kMaxIterations));
        // Open3D does not report its iteration count.
        return std::pair{Eigen::Isometry3d(result.transformation_), -1};
      });
}

}  // namespace tslam::registration::bench
