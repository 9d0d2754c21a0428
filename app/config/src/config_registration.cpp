// The `registration` section: sampling, normals and the ICP of the scan
// matching stage (tslam::registration::RegistrationConfig).
#include "tslam/app/config.hpp"

namespace tslam::app {

namespace r = tslam::registration;

namespace {

std::string kernelName(r::RobustKernel k) {
  return k == r::RobustKernel::Huber ? "huber" : k == r::RobustKernel::Cauchy ? "cauchy" : "none";
}
r::RobustKernel kernelFromName(const std::string& name) {
  return name == "huber" ? r::RobustKernel::Huber : name == "cauchy" ? r::RobustKernel::Cauchy : r::RobustKernel::None;
}

std::string metricName(r::IcpMetric m) {
  return m == r::IcpMetric::PointToPoint ? "point_to_point"
         : m == r::IcpMetric::Symmetric  ? "symmetric"
                                         : "point_to_plane";
}
r::IcpMetric metricFromName(const std::string& name) {
  return name == "point_to_point" ? r::IcpMetric::PointToPoint
         : name == "symmetric"    ? r::IcpMetric::Symmetric
                                  : r::IcpMetric::PointToPlane;
}

void describe(ConfigVisitor& v, r::FloorConfig& c) {
  v.field("ransac_iterations", c.ransac_iterations, "plane hypotheses drawn", Range::atLeast(1));
  v.field("distance_m", c.distance_m, "a point this close to the plane is floor", Range::positive());
  v.field("max_tilt_deg", c.max_tilt_deg, "the floor's normal is at most this far from up", Range::between(0, 90));
  v.field("min_sensor_height_m", c.min_sensor_height_m, "the sensor is at least this far above the floor",
          Range::atLeast(0));
}

void describe(ConfigVisitor& v, r::SamplingConfig& c) {
  v.field("near_m", c.near_m, "drop returns closer than this to the sensor", Range::atLeast(0));
  v.field("far_m", c.far_m, "drop returns farther than this from the sensor", Range::positive());
  v.field("remove_floor", c.remove_floor, "remove the floor plane (RANSAC) before sampling");
  v.section("floor", "RANSAC floor removal", [&] { describe(v, c.floor); });
  v.field("voxel_m", c.voxel_m, "uniform sampling: one point per voxel of this edge; 0 disables", Range::atLeast(0));
  v.field("max_points", c.max_points, "then random sampling down to this many points; 0 disables");
  v.field("seed", c.seed, "seed of the random sampling and of RANSAC");
}

void describe(ConfigVisitor& v, r::NormalConfig& c) {
  v.field("k_neighbours", c.k_neighbours, "PCA over this many nearest neighbours", Range::atLeast(3));
  v.field("radius_m", c.radius_m, "if > 0, only neighbours within this radius (at most k_neighbours)",
          Range::atLeast(0));
  v.field("min_neighbours", c.min_neighbours, "fewer neighbours: no normal, never a point-to-plane target",
          Range::atLeast(3));
  std::vector<double> viewpoint{c.viewpoint.x(), c.viewpoint.y(), c.viewpoint.z()};
  v.field("viewpoint", viewpoint, 3, "normals are flipped to face this point of the cloud's frame (the sensor)");
  c.viewpoint = Eigen::Vector3d(viewpoint[0], viewpoint[1], viewpoint[2]).cast<float>();
  v.field("threads", c.threads, "worker threads (the result does not depend on it)", Range::atLeast(1));
  v.field("planar", c.planar,
          "a planar scanner's cloud (points in the frame's x-y plane): normals from the 2D line of the neighbours");
}

void describe(ConfigVisitor& v, r::IcpConfig& c) {
  std::string metric = metricName(c.metric);
  v.choice("metric", metric, {"point_to_plane", "point_to_point", "symmetric"},
           "ICP error metric (symmetric: along the mean of both normals, unbiased on curved walls)");
  c.metric = metricFromName(metric);
  v.field("max_correspondence_distance_m", c.max_correspondence_distance_m,
          "nearest target point farther than this: no correspondence", Range::positive());
  v.field("max_normal_angle_deg", c.max_normal_angle_deg,
          "reject pairs whose normals differ by more than this; 180 disables", Range::between(0, 180));
  v.field("min_target_planarity", c.min_target_planarity, "reject targets less planar than this (0..1)",
          Range::between(0, 1));
  v.field("min_source_planarity", c.min_source_planarity,
          "symmetric metric: reject source points less planar than this (0..1)", Range::between(0, 1));
  std::string kernel = kernelName(c.kernel);
  v.choice("kernel", kernel, {"none", "huber", "cauchy"}, "robust kernel on the residuals");
  c.kernel = kernelFromName(kernel);
  v.field("kernel_scale_m", c.kernel_scale_m, "residual where the kernel starts down-weighting", Range::positive());
  v.field("max_iterations", c.max_iterations, "Gauss-Newton iteration cap", Range::atLeast(1));
  v.field("translation_epsilon_m", c.translation_epsilon_m, "converged when the step is below this...",
          Range::positive());
  v.field("rotation_epsilon_rad", c.rotation_epsilon_rad, "...and its rotation below this", Range::positive());
  v.field("relative_error_epsilon", c.relative_error_epsilon, "or when the error changes relatively less than this",
          Range::positive());
  v.field("min_points", c.min_points, "fewer points or correspondences: a failed registration", Range::atLeast(3));
  v.field("degeneracy_threshold", c.degeneracy_threshold,
          "conditioning eigenvalue below which a direction is degenerate (then the prior or the guess holds it)",
          Range::atLeast(0));
  v.field("residual_sigma_m", c.residual_sigma_m, "residual standard deviation: data weight against the prior",
          Range::positive());
  v.field("threads", c.threads, "worker threads (the result does not depend on it)", Range::atLeast(1));
}

void describe(ConfigVisitor& v, r::IssConfig& c) {
  v.field("salient_radius_m", c.salient_radius_m, "key point covariance over the neighbours within this radius",
          Range::positive());
  v.field("non_max_radius_m", c.non_max_radius_m, "a key point is the most salient within this radius",
          Range::positive());
  v.field("gamma_21", c.gamma_21, "keep a point if l1 / l0 is below this", Range::between(0, 1));
  v.field("gamma_32", c.gamma_32, "...and l2 / l1 below this", Range::between(0, 1));
  v.field("min_neighbours", c.min_neighbours, "fewer neighbours: not a key point", Range::atLeast(3));
  v.field("max_keypoints", c.max_keypoints, "keep only this many most salient key points; 0 keeps all");
  v.field("threads", c.threads, "worker threads (the result does not depend on it)", Range::atLeast(1));
}

void describe(ConfigVisitor& v, r::FpfhConfig& c, r::PersistenceConfig& p) {
  v.field("radius_m", c.radius_m, "FPFH support radius", Range::positive());
  v.field("min_neighbours", c.min_neighbours, "fewer neighbours with normals: no descriptor", Range::atLeast(1));
  v.field("threads", c.threads, "worker threads (the result does not depend on it)", Range::atLeast(1));
  v.field("persistence", p.enabled, "keep only descriptors distinctive at two consecutive scales");
  v.field("persistence_scales", p.scales, 0, "support radii as multiples of radius_m, ascending, containing 1");
  v.field("persistence_beta", p.beta, "distinctive: L1 distance to the mean above mean + beta * stddev",
          Range::between(-3, 3));
}

void describe(ConfigVisitor& v, r::RansacConfig& c) {
  v.field("iterations", c.iterations, "hypotheses drawn", Range::atLeast(1));
  v.field("inlier_distance_m", c.inlier_distance_m, "a correspondence this close to the hypothesis is an inlier",
          Range::positive());
  v.field("edge_tolerance_m", c.edge_tolerance_m, "edge lengths agreeing within this are consistent",
          Range::positive());
  v.field("min_edge_m", c.min_edge_m, "sample points closer than this are not drawn together", Range::atLeast(0));
  v.field("distinct_translation_m", c.distinct_translation_m,
          "a hypothesis this far from the best is a runner-up (an alias)", Range::positive());
  v.field("distinct_rotation_deg", c.distinct_rotation_deg, "...or this far in rotation", Range::positive());
  v.field("seed", c.seed, "seed of the sampling (same seed, same result)");
}

void describe(ConfigVisitor& v, r::FeatureConfig& c) {
  v.section("iss", "ISS key points", [&] { describe(v, c.iss); });
  v.section("fpfh", "FPFH descriptors and their persistence over scales", [&] { describe(v, c.fpfh, c.persistence); });
  v.field("mutual", c.mutual, "keep only mutual nearest neighbours in descriptor space");
  v.section("ransac", "graph-guided RANSAC over the correspondences", [&] { describe(v, c.ransac); });
  v.field("min_inliers", c.min_inliers, "fewer inliers: no reliable match", Range::atLeast(3));
  v.field("min_inlier_ratio", c.min_inlier_ratio, "inliers / correspondences below this: no reliable match",
          Range::between(0, 1));
  v.field("min_confidence", c.min_confidence,
          "1 - runner-up inliers / inliers below this (ambiguous, aliased): both refined by ICP", Range::between(0, 1));
  v.field("ambiguity_fitness_margin", c.ambiguity_fitness_margin,
          "an ambiguous match is kept when one refined fitness beats the other's by this; else no reliable match",
          Range::between(0, 1));
  v.field("min_refined_fitness", c.min_refined_fitness, "ICP refinement fitness below this: no reliable match",
          Range::between(0, 1));
  v.field("reject_degenerate", c.reject_degenerate, "a degenerate ICP refinement: no reliable match");
  v.field("refine", c.refine, "refine the feature match with ICP");
}

}  // namespace

r::RegistrationConfig surveyRegistrationDefaults() {
  r::RegistrationConfig c;
  // The EKF increment is a good guess (cm over a keyframe), so the
  // correspondence search can be tight; far outliers then cannot pull.
  c.icp.max_correspondence_distance_m = 0.5;
  // Far from a VLP-16 its rings are lines: a normal fitted to a line is
  // arbitrary and biases point-to-plane ICP, in roll and height, the same way
  // in every match. Such targets are skipped.
  c.icp.min_target_planarity = 0.3;
  // The tunnel's axis is weak rather than absent (pipes, magnets, normal
  // noise give it 0.01..0.05): flag it, so that the EKF holds it.
  c.icp.degeneracy_threshold = 0.05;
  // The tunnel's vault is curved: point-to-plane against the target's tangent
  // planes is pulled off it, always to the same side (a source point s along
  // the surface from its partner is ~s^2 / 2R off the plane), a height and
  // pitch bias that an open chain integrates; the symmetric metric is zero
  // for two points on a common circle (icp.hpp).
  c.icp.metric = r::IcpMetric::Symmetric;
  // A point of one wall must not be matched to the next wall round a corner:
  // where two views overlap only in part, the points beyond one view take
  // their nearest partners there and pull the match along the wall. Their
  // normals differ by the corner's angle, a wall's own pairs by the normals'
  // scatter.
  c.icp.max_normal_angle_deg = 30.0;
  return c;
}

void describe(ConfigVisitor& v, r::RegistrationConfig& c) {
  v.choice("method", c.method, {"icp", "feature"},
           "registration method: icp, or feature (ISS + FPFH + RANSAC, then icp; ignores the initial guess)");
  v.section("sampling", "range filter, floor removal, uniform then random sampling", [&] { describe(v, c.sampling); });
  v.section("normals", "normals and planarity by PCA over neighbours", [&] { describe(v, c.normals); });
  v.section("icp", "point-to-plane ICP", [&] { describe(v, c.icp); });
  v.section("features", "descriptor-based registration (method feature)", [&] { describe(v, c.features); });
}

}  // namespace tslam::app
