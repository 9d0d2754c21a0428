// YAML schema of the `pipeline` section (PipelineConfig).
#include "tslam/app/config.hpp"

namespace tslam::app {

namespace {

void describe(ConfigVisitor& v, ExtrinsicConfig& c) {
  v.field("xyz_m", c.xyz_m, 3, "translation of the sensor in the robot frame, metres");
  v.field("rpy_deg", c.rpy_deg, 3, "roll, pitch, yaw of the sensor in the robot frame (Z-Y-X), degrees");
}

void describe(ConfigVisitor& v, KeyframeConfig& c) {
  v.field("distance_m", c.distance_m, "new keyframe after this much translation", Range::positive());
  v.field("angle_deg", c.angle_deg, "new keyframe after this much rotation", Range::positive());
  v.field("interval_s", c.interval_s, "new keyframe after this long (0: never by time)", Range::atLeast(0));
}

void describe(ConfigVisitor& v, FaultToleranceConfig& c) {
  v.field("check_ekf_agreement", c.check_ekf_agreement, "(a) drop SMS increments that disagree with the EKF's");
  v.field("max_ekf_disagreement_m", c.max_ekf_disagreement_m, "(a) translation threshold", Range::positive());
  v.field("max_ekf_disagreement_deg", c.max_ekf_disagreement_deg, "(a) rotation threshold", Range::positive());
  v.field("max_ekf_disagreement_chi2", c.max_ekf_disagreement_chi2,
          "(a) threshold relative to the step's odometry sigmas (degeneracy.odom_sigma_*): squared Mahalanobis "
          "distance, 6 dof",
          Range::positive());
  v.field("remove_floor", c.remove_floor, "(b) remove the floor (RANSAC plane) before matching");
  v.field("range_filter", c.range_filter, "(c) keep only returns between near_m and far_m");
  v.field("near_m", c.near_m, "(c) near limit", Range::atLeast(0));
  v.field("far_m", c.far_m, "(c) far limit", Range::positive());
  v.field("check_planar_motion", c.check_planar_motion, "(d) drop SMS increments that tilt unlike the EKF's");
  v.field("max_out_of_plane_deg", c.max_out_of_plane_deg, "(d) tilt threshold", Range::positive());
  v.field("check_fitness", c.check_fitness, "(e) drop matches whose fitness is below min_fitness");
  v.field("min_fitness", c.min_fitness, "(e) fitness (overlap: source points with a target within reach) threshold",
          Range::between(0, 1));
  v.field("fitness_weighting", c.fitness_weighting, "(f) scale edge information by the match fitness");
  v.field("edge_sigma_floor_m", c.edge_sigma_floor_m, "no match is trusted to better than this", Range::positive());
  v.field("spline_smoothing", c.spline_smoothing,
          "(g) cubic smoothing spline over the output trajectory: smoothing weight (0: off)", Range::atLeast(0));
}

void describe(ConfigVisitor& v, DegeneracyConfig& c) {
  v.field("handle", c.handle, "keep the EKF in directions the match does not constrain");
  v.field("odom_sigma_base_m", c.odom_sigma_base_m, "EKF increment sigma: constant part, metres", Range::positive());
  v.field("odom_sigma_per_m", c.odom_sigma_per_m, "EKF increment sigma: per metre travelled", Range::atLeast(0));
  v.field("odom_sigma_base_deg", c.odom_sigma_base_deg, "EKF increment rotation sigma: constant part",
          Range::positive());
  v.field("odom_sigma_deg_per_m", c.odom_sigma_deg_per_m, "EKF increment rotation sigma: per metre", Range::atLeast(0));
}

void describe(ConfigVisitor& v, DoorConfig& c) {
  v.field("enabled", c.enabled, "recognise section doors in the cloud and anchor the graph there");
  v.field("min_range_m", c.min_range_m, "nearest door wall searched ahead", Range::positive());
  v.field("max_range_m", c.max_range_m, "farthest door wall searched ahead", Range::positive());
  v.field("half_width_m", c.half_width_m, "half width of the searched lateral band", Range::positive());
  v.field("min_height_m", c.min_height_m, "bottom of the searched band above the robot base", Range());
  v.field("max_height_m", c.max_height_m, "top of the searched band", Range());
  v.field("bin_m", c.bin_m, "depth histogram bin", Range::positive());
  v.field("min_coverage", c.min_coverage, "fraction of the band a door wall covers", Range::between(0, 1));
  v.field("min_points", c.min_points, "points on a door wall", Range::atLeast(1));
  v.field("association_gate_m", c.association_gate_m,
          "predicted vs known door position gate (metres); the nearest door must also be unambiguous",
          Range::positive());
  v.field("track_tolerance_m", c.track_tolerance_m, "consecutive detections must agree this well", Range::positive());
  v.field("confirmations", c.confirmations, "consecutive consistent detections before anchoring", Range::atLeast(1));
  v.field("sigma_along_m", c.sigma_along_m, "anchor sigma along the tunnel", Range::positive());
  v.field("sigma_across_m", c.sigma_across_m, "anchor sigma across the tunnel", Range::positive());
  v.field("sigma_vertical_m", c.sigma_vertical_m, "anchor sigma vertically", Range::positive());
  v.field("sigma_yaw_deg", c.sigma_yaw_deg, "anchor sigma of the heading", Range::positive());
  v.field("sigma_tilt_deg", c.sigma_tilt_deg, "anchor sigma of roll and pitch", Range::positive());
}

void describe(ConfigVisitor& v, NeighbourMatchConfig& c) {
  v.field("min_fitness", c.min_fitness, "neighbour matches below this fitness are dropped", Range::between(0, 1));
  v.field("max_correction_m", c.max_correction_m, "drop matches moving the pose more than this vs the graph",
          Range::positive());
  v.field("max_correction_deg", c.max_correction_deg, "same, rotation", Range::positive());
}

void describe(ConfigVisitor& v, FeatureFallbackConfig& c) {
  v.field("enabled", c.enabled, "feature registration (then ICP) where the guess is poor, gated against the guess");
  v.field("basin_sigmas", c.basin_sigmas,
          "a guess is poor when this many of its odometry sigmas exceed ICP's correspondence distance",
          Range::positive());
  v.field("on_icp_rejected", c.on_icp_rejected, "also try features when ICP from the guess failed or was rejected");
  v.field("gate_chi2", c.gate_chi2,
          "squared Mahalanobis distance from the guess (6 DoF) beyond which a feature match is aliased",
          Range::positive());
  v.field("gate_sigma_floor_m", c.gate_sigma_floor_m, "the gate's translation sigma is never below this",
          Range::positive());
  v.field("gate_sigma_floor_deg", c.gate_sigma_floor_deg, "the gate's rotation sigma is never below this",
          Range::positive());
}

void describe(ConfigVisitor& v, LoopClosureConfig& c) {
  v.field("enabled", c.enabled, "search loop closures within the keyframe's uncertainty beyond the neighbours' reach");
  v.field("min_path_m", c.min_path_m, "candidates are at least this far back along the path", Range::positive());
  v.field("search_radius_m", c.search_radius_m, "pre-selection: earlier keyframes within this of the estimate",
          Range::positive());
  v.field("covariance_scale", c.covariance_scale,
          "the graph's marginal position covariance times this (its edges are overconfident)", Range::positive());
  v.field("drift_along_per_m", c.drift_along_per_m,
          "gate's drift model: along-track and vertical sigma per metre since the last anchor", Range::atLeast(0));
  v.field("drift_heading_deg_per_m", c.drift_heading_deg_per_m,
          "gate's drift model: heading error per metre since the last anchor (across: its integral)",
          Range::atLeast(0));
  v.field("sigma_floor_m", c.sigma_floor_m, "the gate's sigma in any direction is never below this", Range::positive());
  v.field("gate_chi2", c.gate_chi2, "position gate, squared Mahalanobis distance (3 dof)", Range::positive());
  v.field("max_rotation_deg", c.max_rotation_deg, "a closure turning the estimate more than this is refused",
          Range::positive());
  v.field("max_candidates", c.max_candidates, "candidates registered per search, nearest in the gate first",
          Range::atLeast(1));
  v.field("every_keyframes", c.every_keyframes, "at most one search per this many keyframes", Range::atLeast(1));
  v.field("coarse_correspondence_m", c.coarse_correspondence_m,
          "correspondence distance of the coarse ICP from the place hypothesis", Range::positive());
  v.field("min_fitness", c.min_fitness, "closures below this fitness are dropped", Range::between(0, 1));
  v.choice("matcher", c.matcher, {"hypothesis", "correlative"},
           "hypothesis: the place hypothesis and the coarse ICP; correlative: branch-and-bound search over the gate "
           "(planar scans)");
  v.field("max_window_m", c.max_window_m, "correlative: the search window's half-width at most (the gate's extent)",
          Range::positive());
  v.field("correlative_resolution_m", c.correlative_resolution_m, "correlative: the finest grid cell",
          Range::positive());
  v.field("correlative_min_score", c.correlative_min_score,
          "correlative: a best pose whose mean cell probability is below this is no reliable match",
          Range::between(0, 1));
  v.field("submap_keyframes", c.submap_keyframes,
          "correlative: keyframes on either side of the candidate along the path in its submap", Range::atLeast(0));
}

void describe(ConfigVisitor& v, registration::LocalMapConfig& c) {
  v.field("voxel_m", c.voxel_m, "edge of a voxel of the map's hash", Range::positive());
  v.field("max_points_per_voxel", c.max_points_per_voxel, "a voxel keeps its first this many points",
          Range::atLeast(1));
  v.field("max_distance_m", c.max_distance_m, "voxels farther than this from the newest keyframe are dropped",
          Range::positive());
}

void describe(ConfigVisitor& v, registration::AdaptiveThresholdConfig& c) {
  v.field("initial_m", c.initial_m, "correspondence distance before any deviation was measured", Range::positive());
  v.field("min_m", c.min_m, "the correspondence distance is never below this", Range::positive());
  v.field("max_m", c.max_m, "...nor above this (at least min_m)", Range::positive());
  v.field("max_range_m", c.max_range_m, "a rotation's deviation counts as the displacement it makes at this range",
          Range::positive());
  v.field("min_motion_m", c.min_motion_m, "increments shorter than this do not update the threshold",
          Range::atLeast(0));
}

void describe(ConfigVisitor& v, SmsConfig& c) {
  v.choice("target", c.target, {"previous_keyframe", "local_map"},
           "match each keyframe against the previous keyframe (the paper) or the local map of the last tens of metres");
  v.choice("tilt", c.tilt, {"ekf", "matches"},
           "the SMS chain's roll and pitch: the EKF's (its IMU sees gravity; with the EKF's gravity updates enabled), "
           "or the matches' own (an open chain; the LIDAR-only runs' default)");
  v.section("local_map", "the voxel-hashed local map (target local_map)", [&] { describe(v, c.local_map.map); });
  v.section("threshold", "the adaptive correspondence distance (3 sigma of the matches' deviation from the EKF)",
            [&] { describe(v, c.local_map.threshold); });
}

}  // namespace

void describe(ConfigVisitor& v, PipelineConfig& c) {
  v.choice("cloud_source", c.cloud_source, {"lidar", "camera"}, "which sensor's clouds are matched");
  v.choice("motion", c.motion, {"ekf", "odometry"},
           "keyframe increments, deskew and the SMS guess from the EKF's twist or the odometry poses as they are");
  v.field("deskew", c.deskew, "undo the robot's motion during a LIDAR sweep with the EKF poses");
  v.section("lidar_extrinsic", "T_robot_lidar, the calibrated LIDAR mounting", [&] { describe(v, c.lidar_extrinsic); });
  v.section("camera_extrinsic", "T_robot_camera, the calibrated camera mounting (optical frame)",
            [&] { describe(v, c.camera_extrinsic); });
  v.field("camera_pixel_stride", c.camera_pixel_stride, "back-project every Nth depth pixel", Range::atLeast(1));
  v.field("accumulate_scans", c.accumulate_scans,
          "LIDAR: a keyframe cloud merges up to this many scans since the previous keyframe (1: its own only)",
          Range::atLeast(1));
  v.section("keyframes", "when a new keyframe is taken (step 1)", [&] { describe(v, c.keyframes); });
  v.section("sms", "what step 5 matches each keyframe against", [&] { describe(v, c.sms); });
  v.section("fault_tolerance", "the paper's rules (a)-(g)", [&] { describe(v, c.fault_tolerance); });
  v.section("degeneracy", "directions ICP cannot observe (a featureless corridor's axis)",
            [&] { describe(v, c.degeneracy); });
  v.section("doors", "section door recognition and anchoring (step 10)", [&] { describe(v, c.doors); });
  v.section("neighbours", "acceptance of matches against graph neighbours (step 9)",
            [&] { describe(v, c.neighbours); });
  v.section("feature_fallback", "descriptor registration where ICP's guess is poor (steps 5 and 9)",
            [&] { describe(v, c.feature_fallback); });
  v.section("loop_closure", "loop closure beyond the neighbours' reach, within the keyframe's uncertainty (step 9b)",
            [&] { describe(v, c.loop_closure); });
  v.field("optimise_every_keyframes", c.optimisation.every_keyframes,
          "incremental optimisation every N keyframes (and at each anchor)", Range::atLeast(1));
  v.field("calibrate_odometry_scale", c.calibrate_odometry_scale,
          "scale the EKF increments by the graph's path length over the EKF's, measured at each door anchor");
  v.field("gravity_prior", c.gravity_prior,
          "a roll/pitch factor on each keyframe: the world's up as the EKF sees it (its IMU sees gravity)");
  v.field("gravity_prior_sigma_floor_deg", c.gravity_prior_sigma_floor_deg,
          "added in quadrature to the EKF's roll/pitch sigma in that factor", Range::positive());
  int cache = static_cast<int>(c.cloud_cache);
  v.field("cloud_cache", cache, "keyframe clouds kept in memory (the rest are on disk)", Range::atLeast(2));
  c.cloud_cache = static_cast<std::size_t>(cache);
}

}  // namespace tslam::app
