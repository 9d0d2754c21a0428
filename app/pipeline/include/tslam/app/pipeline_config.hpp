#pragma once
// Configuration of the SLAM pipeline (the paper's 14-step flow and its
// fault-tolerance rules). Mapped to the `pipeline` YAML section in
// app/config/src/config_pipeline.cpp; the stages' own configs live beside them.
#include <string>
#include <vector>

#include "tslam/app/keyframe_selector.hpp"
#include "tslam/registration/scan_to_map.hpp"

namespace tslam::app {

// A calibrated extrinsic T_robot_sensor: translation and roll/pitch/yaw
// (Z-Y-X, degrees).
struct ExtrinsicConfig {
  std::vector<double> xyz_m{0.0, 0.0, 0.0};
  std::vector<double> rpy_deg{0.0, 0.0, 0.0};
};

// The paper's fault-tolerance rules (a)-(g), each switchable.
struct FaultToleranceConfig {
  // (a) an SMS increment that disagrees with the EKF increment by more than
  // this is dropped (the EKF increment is used instead)...
  bool check_ekf_agreement = true;
  double max_ekf_disagreement_m = 0.5;
  double max_ekf_disagreement_deg = 5.0;
  // ...or farther from it than the increment's own uncertainty allows: the
  // squared Mahalanobis distance (6 dof) under the odometry sigmas of
  // `degeneracy` for that step. The absolute limits alone are sized for long
  // steps: on a short step in a turn they let through an ICP slide along a
  // wall that is many sigmas off an EKF good to a centimetre there.
  double max_ekf_disagreement_chi2 = 22.5;
  // (b) floor removal before matching.
  bool remove_floor = false;
  // (c) range filter (near/far), metres.
  bool range_filter = true;
  double near_m = 0.5;
  double far_m = 40.0;
  // (d) a ground robot cannot roll or pitch by itself: an SMS increment whose
  // roll/pitch differs from the EKF's (which sees gravity) by more than this
  // is dropped.
  bool check_planar_motion = true;
  double max_out_of_plane_deg = 2.0;
  // (e) matches with fitness (the overlap, RegistrationResult::fitness) below
  // this are dropped.
  bool check_fitness = true;
  double min_fitness = 0.3;
  // (f) the edge information is the ICP information scaled by the fitness.
  bool fitness_weighting = true;
  // ICP's information assumes independent residuals and is overconfident:
  // no match is trusted to better than this (metres, strongest direction).
  double edge_sigma_floor_m = 0.05;
  // (g) cubic smoothing spline over the output trajectory (0: off).
  double spline_smoothing = 0.0;
};

// Degenerate directions (a featureless corridor's axis): keep the EKF there.
struct DegeneracyConfig {
  bool handle = true;  // off: trust ICP in every direction, as the paper does
  // The EKF increment's standard deviation, used as the prior of every match
  // and as the odometry edge's information in degenerate directions:
  // sigma = base + per_metre * distance travelled.
  double odom_sigma_base_m = 0.01;
  double odom_sigma_per_m = 0.02;
  double odom_sigma_base_deg = 0.1;
  double odom_sigma_deg_per_m = 0.2;
};

// Recognising a section door in the cloud and anchoring the graph there.
struct DoorConfig {
  bool enabled = true;
  double min_range_m = 3.0;   // look for a wall across the tunnel this far ahead...
  double max_range_m = 15.0;  // ...and no farther
  double half_width_m = 1.6;  // half the lateral band searched (robot frame)
  double min_height_m = 0.3;  // vertical band searched, above the robot base
  double max_height_m = 2.9;
  double bin_m = 0.1;          // depth histogram bin
  double min_coverage = 0.55;  // fraction of the lateral band the wall must cover
  int min_points = 40;         // points on the wall
  // Predicted vs known door position; the nearest door must also be
  // unambiguous (the next one at least twice as far). Wide, because the
  // drift since the last door (tens of metres over a kilometre) must fit.
  double association_gate_m = 150.0;
  double track_tolerance_m = 0.5;  // consecutive detections must agree this well
  int confirmations = 2;           // consecutive consistent detections before anchoring
  double sigma_along_m = 0.05;     // anchor's standard deviations
  double sigma_across_m = 0.15;
  // The door's frame sits on the floor, as the robot's does: its surveyed
  // height is the robot's there, known to centimetres, so each door
  // holds the graph's height (a loose height let it drift between doors).
  double sigma_vertical_m = 0.05;
  // The heading of a door wall fitted over the tunnel's ~4 m width: good to a
  // fraction of a degree, so each door fixes the heading the drift after it
  // starts from (the drift past a door is heading error times distance).
  double sigma_yaw_deg = 0.3;
  double sigma_tilt_deg = 5.0;
};

struct NeighbourMatchConfig {
  double min_fitness = 0.5;       // stricter than odometry: a wrong edge is worse than none
  double max_correction_m = 2.0;  // a match moving the pose more than this vs the graph is dropped
  double max_correction_deg = 10.0;
};

// Feature registration (ISS + FPFH + RANSAC, refined by ICP) where the
// guess is poor, gated against the guess (app/pipeline/src/feature_fallback.cpp,
// docs/pipeline.md "Feature fallback").
struct FeatureFallbackConfig {
  bool enabled = false;
  // A guess is poor when its standard deviation (degeneracy.odom_sigma_*
  // over the path between the two keyframes) times this exceeds ICP's
  // correspondence distance (its basin): features are then tried first.
  double basin_sigmas = 3.0;
  // Also try features when ICP from the guess failed or was rejected.
  bool on_icp_rejected = false;
  // The refined result is kept only when its squared Mahalanobis distance
  // from the guess (6 DoF) is below this (chi-square, 6 dof, 99%: 16.8);
  // otherwise it is an aliased solution (a lattice period off) and dropped.
  double gate_chi2 = 16.8;
  // The guess's standard deviations in the gate are never below these.
  double gate_sigma_floor_m = 0.1;
  double gate_sigma_floor_deg = 1.0;
};

// Loop closure where the graph has drifted beyond the neighbours' reach (the
// ring's return to the start after a lap): earlier keyframes inside the
// current keyframe's uncertainty, registered from a place hypothesis, kept
// inside the same gate (app/pipeline/src/loop_closure.cpp, docs/pipeline.md "Loop
// closure beyond the neighbours").
struct LoopClosureConfig {
  bool enabled = true;
  // Candidates are at least this far back along the path (the recent track
  // is the neighbours' and the odometry's).
  double min_path_m = 100.0;
  // Pre-selection by Euclidean distance from the estimate; the gate decides.
  double search_radius_m = 60.0;
  // The gate's covariance: the graph's marginal position covariance times
  // covariance_scale (its edges' information assumes independent residuals),
  // plus a drift model over the travel since the last anchor, for the
  // systematic drift the marginal does not see (a heading bias shared by
  // every match, e.g. the ICP's yaw bias in a tunnel, turns the track and
  // grows sideways with the square of the distance since the last anchor).
  // Drift model, robot frame: along and vertical sigma drift_along_per_m *
  // d; across, a heading error of drift_heading_deg_per_m * d carried over
  // d: sigma drift_heading_deg_per_m * d^2 / 2 (in radians).
  double covariance_scale = 4.0;
  double drift_along_per_m = 0.005;
  double drift_heading_deg_per_m = 0.006;
  double sigma_floor_m = 0.3;      // the gate's sigma in any direction is never below this
  double gate_chi2 = 11.34;        // position gate, chi-square 3 dof 99 %
  double max_rotation_deg = 10.0;  // a closure turning the estimate more than this is refused
  int max_candidates = 8;          // registered per search, nearest in the gate first
  int every_keyframes = 3;         // at most one search per this many keyframes
  // The coarse ICP's correspondence distance: the place hypothesis is off by
  // up to half the keyframe spacing along the path, plus the lane wander.
  double coarse_correspondence_m = 1.5;
  double min_fitness = 0.5;
  // How a candidate is found: "hypothesis" (the place hypothesis, then the
  // coarse ICP: needs the robot within coarse_correspondence_m of the
  // keyframe's place) or "correlative" (planar scans: a branch-and-bound
  // search over x, y and yaw of the candidate's submap, as wide as the gate,
  // up to max_window_m and max_rotation_deg; then the fine ICP).
  std::string matcher = "hypothesis";
  double max_window_m = 10.0;
  double correlative_resolution_m = 0.05;
  double correlative_min_score = 0.55;  // mean cell probability: below, no reliable match
  int submap_keyframes = 5;             // the candidate and its neighbours along the path on either side
};

// Step 5's target: the previous keyframe's cloud alone, as in the paper, or
// the local map of the last tens of metres built from the SMS chain's own
// keyframes (registration::ScanToMap, the KISS-ICP idea). With the map, a
// match the fault-tolerance rules reject is tried again against the previous
// keyframe (and the feature fallback there) before the EKF increment is used.
// ICP only: with registration.method feature the target is the keyframe.
// The map is not the default: on the simulated tunnel it has not yet made the
// SMS chain better than the previous keyframe (docs/benchmarks.md, Tunnel).
//
// The chain's roll and pitch: the matches' own integrate a tiny tilt bias per
// match into degrees (the simulated ring: 31 deg of roll after 1.2 km, and
// with it metres of height), while the EKF's, levelled on gravity by the IMU,
// stay within a fraction of a degree. With tilt "ekf" each SMS pose takes the
// EKF's roll and pitch and keeps the matches' heading and position.
struct SmsConfig {
  std::string target = "previous_keyframe";  // previous_keyframe | local_map
  std::string tilt = "ekf";                  // ekf | matches
  registration::ScanToMapConfig local_map;
};

struct OptimisationConfig {
  int every_keyframes = 10;  // incremental optimisation every N keyframes (and at each anchor)
};

struct PipelineConfig {
  std::string cloud_source = "lidar";  // lidar | camera
  // Where keyframe increments, deskewing, scan merging and the SMS guess take
  // the robot's motion from: "ekf" (the filter's twist integrated,
  // ContinuousOdometry) or "odometry" (the base controller's odometry poses
  // as they are, interpolated between messages). The filter gates the
  // odometry's jumps (mit-csail's stalls, then 0.9 m in 0.2 s) and is the
  // default; "odometry" holds where the stamps are wrong but the poses right.
  std::string motion = "ekf";
  bool deskew = true;  // undo motion during the LIDAR sweep with the EKF poses
  ExtrinsicConfig lidar_extrinsic{{0.25, 0.0, 0.75}, {0.0, 0.0, -90.0}};
  ExtrinsicConfig camera_extrinsic{{0.35, 0.0, 0.55}, {-90.0, 0.0, -90.0}};
  // Back-project every Nth pixel of the depth image; the voxel sampling then
  // keeps the candidate nearest each voxel's centroid, so a denser stride
  // makes the sampled cloud depend less on the pixel lattice (which moves
  // with the camera); its cost is small next to the cloud stages, and every
  // pixel was no better than every 2nd (docs/benchmarks.md, Pipeline).
  int camera_pixel_stride = 2;
  // A keyframe's LIDAR cloud merges its own scan with up to this many - 1
  // scans taken since the previous keyframe, placed by the EKF increments.
  // A single VLP-16 sweep is 16 rings: far from the sensor the rings are
  // lines, whose normals are arbitrary and bias point-to-plane ICP; the
  // robot's motion between sweeps fills the gaps between rings. 1: one scan.
  int accumulate_scans = 8;
  KeyframeConfig keyframes;
  SmsConfig sms;
  FaultToleranceConfig fault_tolerance;
  DegeneracyConfig degeneracy;
  DoorConfig doors;
  NeighbourMatchConfig neighbours;
  FeatureFallbackConfig feature_fallback;
  LoopClosureConfig loop_closure;
  OptimisationConfig optimisation;
  // Scale the EKF increments by the odometry scale the door anchors measure:
  // the graph's path length since the start over the EKF's, at each anchor.
  // Along a featureless tunnel ICP cannot see the axis, so the wheels' scale
  // error (the simulator's 0.5 % per wheel) is what drifts past the last door.
  bool calibrate_odometry_scale = true;
  // Each keyframe's roll/pitch tied to the EKF's (which sees gravity).
  bool gravity_prior = true;
  double gravity_prior_sigma_floor_deg = 0.1;
  std::size_t cloud_cache = 64;  // keyframe clouds kept in memory; the rest on disk
};

}  // namespace tslam::app
