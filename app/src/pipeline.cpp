// The paper's flow, one keyframe at a time. Each numbered step below is one
// of the 14 steps of the method (docs/pipeline.md).
#include "tslam/app/pipeline.hpp"

#include <chrono>
#include <cmath>
#include <numbers>

#include "tslam/app/door_detector.hpp"
#include "tslam/app/scan_to_cloud.hpp"
#include "tslam/registration/filters.hpp"
#include "tslam/registration/se3.hpp"

namespace tslam::app {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
// Pending clouds are processed anyway once this many wait for EKF data (a
// source without IMU/encoders must not stall the pipeline).
constexpr std::size_t kMaxPendingClouds = 8;
// Wheel radii are known to well within this (relative).
constexpr double kMaxOdometryScaleError = 0.05;

class StopWatch {
 public:
  explicit StopWatch(double& total_ms) : total_ms_(total_ms), start_(std::chrono::steady_clock::now()) {}
  ~StopWatch() {
    total_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }
  StopWatch(const StopWatch&) = delete;
  StopWatch& operator=(const StopWatch&) = delete;

 private:
  double& total_ms_;
  std::chrono::steady_clock::time_point start_;
};

// g2o's rotation error is the quaternion's vector part, half the angle; the
// registration's tangent uses the full angle.
Matrix6d tangentToG2o(const Matrix6d& information_tangent) {
  Eigen::Matrix<double, 6, 1> m;
  m << 1, 1, 1, 2, 2, 2;
  return m.asDiagonal() * information_tangent * m.asDiagonal();
}

// The information of an isotropic guess (tangent convention).
Matrix6d priorInformation(const GuessUncertainty& guess) {
  Matrix6d information = Matrix6d::Zero();
  information.diagonal().head<3>().setConstant(1 / (guess.sigma_m * guess.sigma_m));
  information.diagonal().tail<3>().setConstant(1 / (guess.sigma_rad * guess.sigma_rad));
  return information;
}

}  // namespace

Eigen::Isometry3d toIsometry(const ExtrinsicConfig& e) {
  if (e.xyz_m.size() != 3 || e.rpy_deg.size() != 3)
    throw std::invalid_argument("extrinsic: xyz_m and rpy_deg need exactly 3 values each");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(e.xyz_m[0], e.xyz_m[1], e.xyz_m[2]);
  T.linear() = (Eigen::AngleAxisd(e.rpy_deg[2] * kDegToRad, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(e.rpy_deg[1] * kDegToRad, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(e.rpy_deg[0] * kDegToRad, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

namespace {

// `pose` with its heading kept and its roll and pitch replaced by those of
// `attitude` (R = Rz(yaw) Ry(pitch) Rx(roll)).
Eigen::Isometry3d withTiltOf(const Eigen::Isometry3d& pose, const Eigen::Isometry3d& attitude) {
  const auto yaw = [](const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); };
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(-yaw(attitude.linear()), Eigen::Vector3d::UnitZ()) * attitude.linear();
  Eigen::Isometry3d out = pose;
  out.linear() = Eigen::AngleAxisd(yaw(pose.linear()), Eigen::Vector3d::UnitZ()) * tilt;
  return out;
}

// (b), (c): floor removal and the range filter are the sampler's.
registration::SamplingConfig samplingFor(const PipelineSetup& setup) {
  registration::SamplingConfig sampling = setup.registration.sampling;
  const auto& ft = setup.pipeline.fault_tolerance;
  sampling.remove_floor = ft.remove_floor;
  sampling.near_m = ft.range_filter ? ft.near_m : 0.0;
  sampling.far_m = ft.range_filter ? ft.far_m : std::numeric_limits<double>::infinity();
  return sampling;
}

// Normals face the sensor that saw the points.
registration::NormalConfig normalsFacing(registration::NormalConfig normals, const Eigen::Isometry3d& T_robot_sensor) {
  normals.viewpoint = T_robot_sensor.translation().cast<float>();
  return normals;
}

}  // namespace

Pipeline::Pipeline(PipelineSetup setup)
    : setup_(std::move(setup)),
      T_robot_lidar_(toIsometry(setup_.pipeline.lidar_extrinsic)),
      T_robot_camera_(toIsometry(setup_.pipeline.camera_extrinsic)),
      odometry_(setup_.estimation),
      motion_from_odometry_(setup_.pipeline.motion == "odometry"),
      registration_(registration::makeRegistration(setup_.registration)),
      sampling_(samplingFor(setup_)),
      normals_(normalsFacing(setup_.registration.normals,
                             setup_.pipeline.cloud_source == "camera" ? T_robot_camera_ : T_robot_lidar_)),
      selector_(setup_.pipeline.keyframes),
      store_(setup_.keyframe_folder, setup_.pipeline.cloud_cache, normals_),
      graph_(graph::Dimension::kSE3),
      distant_loops_(setup_.pipeline.loop_closure, setup_.registration.icp, *registration_),
      doors_(setup_.doors, setup_.pipeline.doors) {
  if (setup_.pipeline.feature_fallback.enabled)
    fallback_.emplace(setup_.pipeline.feature_fallback, setup_.registration.features, setup_.registration.icp);
  applyOdometryScale(setup_.odometry_scale_before);
}

Pipeline::~Pipeline() = default;

PipelineStats Pipeline::stats() const {
  PipelineStats out = stats_;
  out.odometry_scale = odometry_scale_sums_.scale();
  if (fallback_) out.feature_fallback = fallback_->stats();
  out.distant_loops = distant_loops_.stats();
  return out;
}

std::optional<Eigen::Isometry3d> Pipeline::ekfPoseWorld(hal::Time t) const {
  const auto pose = odometry_.poseAt(t);
  if (!pose) return std::nullopt;
  return setup_.T_world_start * pose->T_odom_robot;
}

void Pipeline::process(const hal::SensorMessage& message) {
  ++stats_.messages;
  const bool lidar_source = setup_.pipeline.cloud_source == "lidar";
  if (const auto* reading = std::get_if<hal::RadiationReading>(&message)) {
    radiation_.push_back(*reading);
  } else if (const auto* scan = std::get_if<hal::LidarScan>(&message)) {
    if (lidar_source) pending_.push_back(Cloud{scan->stamp, sweepEnd(*scan), *scan, std::nullopt});
  } else {
    {
      StopWatch watch(timing_.ekf_ms);
      const bool used = odometry_.process(message).used;
      if (motion_from_odometry_) {
        if (const auto* pose = std::get_if<hal::OdometryPose>(&message))
          motion_.addPose(pose->stamp, pose->T_odom_robot);
      } else if (const auto latest = odometry_.ekf().latestPoseTwist(); used && latest) {
        motion_.add(*latest);
      }
    }
    if (const auto* frame = std::get_if<hal::RgbdFrame>(&message); frame && !lidar_source)
      pending_.push_back(Cloud{frame->stamp, frame->stamp, std::nullopt, *frame});
  }
  processReadyClouds(false);
}

void Pipeline::processReadyClouds(bool flush) {
  while (!pending_.empty()) {
    const auto newest = odometry_.ekf().newestTime();
    const bool ready = newest && *newest >= pending_.front().ready;
    if (!ready && !flush && pending_.size() < kMaxPendingClouds) return;
    const Cloud cloud = std::move(pending_.front());
    pending_.pop_front();
    processCloud(cloud);
  }
}

void Pipeline::processCloud(const Cloud& cloud) {
  ++stats_.clouds;
  // Step 1: the EKF pose at the cloud's time; a keyframe if it moved enough.
  const auto ekf = odometry_.poseAt(cloud.stamp);
  const auto T_motion_robot = motion_.poseAt(cloud.stamp);
  if (!ekf || !T_motion_robot) {
    ++stats_.clouds_without_pose;
    return;
  }
  if (!selector_.isKeyframe(cloud.stamp, *T_motion_robot)) {
    keepForAccumulation(cloud, *T_motion_robot);
    return;
  }
  selector_.accept(cloud.stamp, *T_motion_robot);
  addKeyframe(cloud, *ekf, *T_motion_robot);
}

registration::PointCloud Pipeline::toRobotFrame(const Cloud& cloud) {
  StopWatch watch(timing_.deskew_ms);
  if (cloud.frame) return rgbdToRobot(*cloud.frame, T_robot_camera_, setup_.pipeline.camera_pixel_stride);
  PoseLookup lookup;
  if (setup_.pipeline.deskew) lookup = [this](hal::Time t) { return motion_.poseAt(t); };
  return lidarToRobot(*cloud.scan, T_robot_lidar_, lookup);
}

void Pipeline::keepForAccumulation(const Cloud& cloud, const Eigen::Isometry3d& T_motion_robot) {
  const auto keep = static_cast<std::size_t>(setup_.pipeline.accumulate_scans - 1);
  if (!cloud.scan || keep == 0) return;
  // Sampled now (range filter, voxels) so that the merge stays cheap.
  recent_scans_.push_back({T_motion_robot, registration::sampleCloud(toRobotFrame(cloud), sampling_)});
  while (recent_scans_.size() > keep) recent_scans_.pop_front();
}

// The keyframe's own scan and the scans kept since the previous keyframe,
// all in the keyframe's robot frame (EKF increments: mm over a second).
registration::PointCloud Pipeline::withRecentScans(const registration::PointCloud& cloud_robot,
                                                   const Eigen::Isometry3d& T_motion_robot) {
  StopWatch watch(timing_.deskew_ms);
  registration::PointCloud merged = cloud_robot;
  const Eigen::Isometry3d T_robot_motion = T_motion_robot.inverse();
  for (const auto& recent : recent_scans_) {
    const Eigen::Isometry3f T_keyframe_scan = (T_robot_motion * recent.T_motion_robot).cast<float>();
    for (const auto& p : recent.cloud_robot.positions) merged.positions.push_back(T_keyframe_scan * p);
    merged.intensities.insert(merged.intensities.end(), recent.cloud_robot.intensities.begin(),
                              recent.cloud_robot.intensities.end());
  }
  if (!recent_scans_.empty()) merged.times.clear();  // per-point times are per scan: meaningless merged
  recent_scans_.clear();
  return merged;
}

// The odometry's information over the path, and the ICP prior it makes
// when degeneracy handling is on.
std::optional<registration::MotionPrior> Pipeline::odometryPrior(Match& match,
                                                                 const Eigen::Isometry3d& T_target_source_guess,
                                                                 double path_distance_m) const {
  match.prior_information = priorInformation(odometryUncertainty(setup_.pipeline.degeneracy, path_distance_m));
  if (!setup_.pipeline.degeneracy.handle) return std::nullopt;
  return registration::MotionPrior{T_target_source_guess, match.prior_information};
}

Pipeline::Match Pipeline::matchWithPrior(const registration::PreparedCloud& source,
                                         const registration::PreparedCloud& target,
                                         const Eigen::Isometry3d& T_target_source_guess, double path_distance_m) const {
  Match match;
  const auto prior = odometryPrior(match, T_target_source_guess, path_distance_m);
  match.result = registration_->align(source, target, T_target_source_guess, prior);
  return match;
}

Pipeline::Match Pipeline::matchGuarded(graph::VertexId source_id, const registration::PreparedCloud& source,
                                       graph::VertexId target_id, const registration::PreparedCloud& target,
                                       const Eigen::Isometry3d& T_target_source_guess, double path_distance_m,
                                       const GuessUncertainty& guess,
                                       const std::function<bool(const Match&)>& acceptable) {
  const auto features = [&](bool poor) {
    return matchFeatures(source_id, source, target_id, target, T_target_source_guess, path_distance_m, guess, poor);
  };
  const bool poor =
      fallback_ && guessIsPoor(guess, setup_.registration.icp.max_correspondence_distance_m, fallback_->config());
  if (poor)
    if (auto match = features(true)) return *match;
  Match icp = matchWithPrior(source, target, T_target_source_guess, path_distance_m);
  if (!fallback_ || poor || !fallback_->config().on_icp_rejected || acceptable(icp)) return icp;
  if (auto match = features(false)) return *match;
  return icp;
}

std::optional<Pipeline::Match> Pipeline::matchFeatures(
    graph::VertexId source_id, const registration::PreparedCloud& source, graph::VertexId target_id,
    const registration::PreparedCloud& target, const Eigen::Isometry3d& T_target_source_guess, double path_distance_m,
    const GuessUncertainty& guess, bool poor_guess) {
  Match match;
  const auto prior = odometryPrior(match, T_target_source_guess, path_distance_m);
  const auto outcome =
      fallback_->align(source_id, source, target_id, target, T_target_source_guess, guess, prior, poor_guess);
  if (outcome.verdict != FallbackVerdict::accepted) return std::nullopt;
  match.result = outcome.result;
  match.from_features = true;
  return match;
}

SmsVerdict Pipeline::judgeSms(const Match& match, const Eigen::Isometry3d& T_prev_cur_ekf) const {
  return judgeSmsIncrement(match.result, T_prev_cur_ekf, match.prior_information, match.from_features,
                           setup_.pipeline.fault_tolerance);
}

Matrix6d Pipeline::edgeInformation(const Match& match, bool use_match, const Matrix6d& information_degenerate) const {
  if (!use_match) return tangentToG2o(match.prior_information);
  return tangentToG2o(matchInformation(match.result, setup_.pipeline.fault_tolerance, setup_.pipeline.degeneracy.handle,
                                       information_degenerate));
}

void Pipeline::addKeyframe(const Cloud& cloud, const estimation::PoseEstimate& ekf,
                           const Eigen::Isometry3d& T_motion_robot) {
  const auto id = static_cast<graph::VertexId>(keyframes_.size());
  const bool first = keyframes_.empty();
  KeyframeRecord record;
  record.id = id;
  record.stamp = cloud.stamp;
  record.T_world_robot_ekf = setup_.T_world_start * ekf.T_odom_robot;
  record.ekf_covariance = ekf.covariance;

  // Step 2: frame change: the EKF increment since the last keyframe (on its
  // continuous path), its length calibrated by the anchors so far, applied
  // onto the SMS pose.
  Eigen::Isometry3d T_prev_cur_ekf = T_motion_previous_.inverse() * T_motion_robot;
  T_motion_previous_ = T_motion_robot;
  const double odometry_step_m = T_prev_cur_ekf.translation().norm();
  T_prev_cur_ekf.translation() *= odometry_scale_sums_.scale();
  const double step_m = T_prev_cur_ekf.translation().norm();
  if (!first) {
    record.odometry_distance_m = keyframes_.back().odometry_distance_m + odometry_step_m;
    record.distance_m = keyframes_.back().distance_m + step_m;
    record.distance_since_anchor_m = keyframes_.back().distance_since_anchor_m + step_m;
  }

  // Steps 3-4: acquire the cloud, deskewed, in the robot frame (calibrated
  // extrinsic), with the scans since the previous keyframe.
  const registration::PointCloud cloud_robot = toRobotFrame(cloud);
  const registration::PointCloud keyframe_cloud = withRecentScans(cloud_robot, T_motion_robot);
  std::shared_ptr<const registration::PreparedCloud> prepared;
  {
    StopWatch watch(timing_.prepare_ms);
    prepared = std::make_shared<const registration::PreparedCloud>(
        registration::PreparedCloud::build(keyframe_cloud, sampling_, normals_));
  }

  // Step 5: SMS against the previous keyframe, the EKF increment as the guess.
  Eigen::Isometry3d T_prev_cur = T_prev_cur_ekf;
  Match sms;
  if (!first) {
    {
      StopWatch watch(timing_.sms_ms);
      sms = matchGuarded(id, *prepared, id - 1, *previous_cloud_, T_prev_cur_ekf, step_m,
                         odometryUncertainty(setup_.pipeline.degeneracy, step_m),
                         [&](const Match& m) { return judgeSms(m, T_prev_cur_ekf) == SmsVerdict::accepted; });
    }
    record.sms = judgeSms(sms, T_prev_cur_ekf);
    record.degenerate = sms.result.ok() && sms.result.degenerate();
    stats_.degenerate_matches += record.degenerate;
    switch (record.sms) {
      case SmsVerdict::accepted: T_prev_cur = sms.result.T_target_source; break;
      case SmsVerdict::failed: ++stats_.sms_rejected_failed; break;
      case SmsVerdict::ekf_disagreement: ++stats_.sms_rejected_ekf; break;
      case SmsVerdict::out_of_plane: ++stats_.sms_rejected_plane; break;
      case SmsVerdict::low_fitness: ++stats_.sms_rejected_fitness; break;
      case SmsVerdict::first_keyframe: break;
    }
  }
  record.T_world_robot_sms = first ? record.T_world_robot_ekf : keyframes_.back().T_world_robot_sms * T_prev_cur;

  // Step 6: frame change into GGO coordinates (the optimised previous pose).
  // The start's tilt is the charging station's, which is known: at the first
  // instant the EKF has not yet levelled on gravity, and a tilted first vertex
  // tilts every match from it and with them the whole graph.
  const Eigen::Isometry3d T_world_cur =
      first ? withTiltOf(record.T_world_robot_ekf, setup_.T_world_start) : graph_.estimate(id - 1) * T_prev_cur;

  // Step 7: the vertex with its cloud. The first keyframe is the start (charging
  // station), a known pose: step 10 fixes it.
  graph_.addVertex(id, T_world_cur, first);
  {
    StopWatch watch(timing_.store_ms);
    store_.add(id, prepared);
  }
  keyframes_.push_back(record);
  addGravityPrior(id, record.T_world_robot_ekf, ekf.covariance);
  if (!first) {
    // Step 11 (odometry edge), weighted by match quality.
    graph::Edge edge;
    edge.from = id - 1;
    edge.to = id;
    edge.T_from_to = T_prev_cur;
    edge.information = edgeInformation(sms, record.sms == SmsVerdict::accepted, sms.prior_information);
    edge.kernel = setup_.graph.odometry_kernel.kernel();
    edge.kind = graph::EdgeKind::kOdometry;
    graph_.addEdge(edge);
  }

  // Steps 8-9 (and 11): neighbours from the k-d tree, registered, each accepted match an edge.
  int loop_closures = 0;
  {
    StopWatch watch(timing_.neighbours_ms);
    loop_closures = matchNeighbours(id, prepared);
  }
  // Step 9b: where the graph has drifted beyond the neighbours' reach, a loop
  // closure searched within the keyframe's own uncertainty.
  bool closed_distant_loop = false;
  if (loop_closures == 0 && setup_.pipeline.loop_closure.enabled) {
    StopWatch watch(timing_.loop_closure_ms);
    closed_distant_loop = closeDistantLoop(id, *prepared);
  }

  // Step 10: anchor at a recognised section door.
  bool anchored = false;
  if (setup_.pipeline.doors.enabled) {
    StopWatch watch(timing_.doors_ms);
    const auto observation = detectDoor(cloud_robot.positions, setup_.pipeline.doors);
    if (const auto anchor = doors_.update(observation, graph_.estimate(id))) {
      graph::Prior prior;
      prior.vertex = id;
      prior.T_world_vertex = anchor->T_world_robot;
      prior.information = anchor->information;
      prior.kernel = setup_.graph.prior_kernel.kernel();
      graph_.addPrior(prior);
      keyframes_.back().door_id = anchor->door_id;
      keyframes_.back().distance_since_anchor_m = 0.0;
      anchored = true;
    }
  }

  // Steps 12-13: optimise (fully after an anchor or a distant loop closure: it
  // corrects the stretch since the last one) and rebuild the k-d tree of vertex
  // positions; otherwise just index it.
  if (anchored || closed_distant_loop) {
    optimise(setup_.graph.batch);
    if (anchored) calibrateOdometryScale(id);
  } else if (++keyframes_since_optimisation_ >= setup_.pipeline.optimisation.every_keyframes) {
    optimise(setup_.graph.incremental);
  } else {
    index_.add(id, graph_.estimate(id).translation());
  }
  previous_cloud_ = std::move(prepared);
  // Step 14 (log results) is the results writer's, over keyframes() and graph().
}

// The EKF increments' scale from the anchored graph: its path length since the
// start (and before it, a resumed survey's) over the EKF's own.
void Pipeline::calibrateOdometryScale(graph::VertexId anchored) {
  if (!setup_.pipeline.calibrate_odometry_scale) return;
  const double odometry_m = keyframes_[static_cast<std::size_t>(anchored)].odometry_distance_m;
  if (odometry_m <= 0.0) return;
  double graph_m = 0.0;
  for (graph::VertexId i = 1; i <= anchored; ++i)
    graph_m += (graph_.estimate(i).translation() - graph_.estimate(i - 1).translation()).norm();
  const OdometryScaleSums& before = setup_.odometry_scale_before;
  applyOdometryScale({before.graph_m + graph_m, before.odometry_m + odometry_m});
}

// A ratio off by more than kMaxOdometryScaleError is not a wheel calibration
// (a wrong anchor, a long slip): it is not applied.
void Pipeline::applyOdometryScale(const OdometryScaleSums& sums) {
  if (!setup_.pipeline.calibrate_odometry_scale || sums.odometry_m <= 0.0) return;
  if (std::abs(sums.scale() - 1.0) > kMaxOdometryScaleError) return;
  odometry_scale_sums_ = sums;
}

graph::Prior gravityPrior(graph::VertexId id, const Eigen::Isometry3d& T_world_vertex,
                          const Eigen::Isometry3d& T_world_robot_ekf, const Matrix6d& ekf_covariance,
                          double sigma_floor_rad) {
  graph::Prior prior;
  prior.vertex = id;
  // The prior's error is the rotation between it and the vertex; with the
  // EKF's own heading in it, a heading difference d (the EKF's drift over a
  // long run) turns about the tilted z axis and puts d * tilt into roll and
  // pitch, which after a lap is of the order of the prior's sigma floor.
  prior.T_world_vertex = withTiltOf(T_world_vertex, T_world_robot_ekf);
  prior.information = Matrix6d::Zero();
  for (int axis = 3; axis < 5; ++axis) {  // roll, pitch (robot frame)
    const double sigma = std::max(std::sqrt(std::max(ekf_covariance(axis, axis), 0.0)), sigma_floor_rad);
    prior.information(axis, axis) = 4.0 / (sigma * sigma);  // g2o: quaternion vector = half angle
  }
  return prior;
}

// The IMU sees gravity, so the EKF's roll and pitch do not drift; scan
// matching's do (a tiny tilt per match grows into metres of height over a
// kilometre).
void Pipeline::addGravityPrior(graph::VertexId id, const Eigen::Isometry3d& T_world_robot_ekf,
                               const Matrix6d& ekf_covariance) {
  if (!setup_.pipeline.gravity_prior) return;
  graph_.addPrior(gravityPrior(id, graph_.estimate(id), T_world_robot_ekf, ekf_covariance,
                               setup_.pipeline.gravity_prior_sigma_floor_deg * kDegToRad));
}

int Pipeline::matchNeighbours(graph::VertexId id, const std::shared_ptr<const registration::PreparedCloud>& cloud) {
  const auto& nc = setup_.graph.neighbours;
  std::unordered_set<graph::VertexId> exclude;
  for (int i = 1; i <= std::max(1, nc.exclude_predecessors); ++i) exclude.insert(id - i);
  const Eigen::Vector3d p_world = graph_.estimate(id).translation();
  const auto neighbours = nc.radius_m > 0
                              ? index_.withinRadius(p_world, nc.radius_m, static_cast<std::size_t>(nc.k), exclude)
                              : index_.nearest(p_world, static_cast<std::size_t>(nc.k), exclude);
  const auto& limits = setup_.pipeline.neighbours;
  int loop_closures = 0;
  for (const auto& neighbour : neighbours) {
    ++stats_.neighbour_attempts;
    const auto target = store_.get(neighbour.id);
    const Eigen::Isometry3d guess = graph_.estimate(neighbour.id).inverse() * graph_.estimate(id);
    const auto& earlier = keyframes_[static_cast<std::size_t>(neighbour.id)];
    const double path_m = keyframes_.back().distance_m - earlier.distance_m;
    // The guess's drift: over the path between them, or since their anchors.
    const double drift_path_m =
        std::min(std::abs(path_m), keyframes_.back().distance_since_anchor_m + earlier.distance_since_anchor_m);
    // The feature fallback's gate replaces the correction limits.
    const auto acceptable = [&](const Match& m) {
      const auto& r = m.result;
      const registration::PoseError correction = registration::poseError(r.T_target_source, guess);
      return r.ok() && r.fitness >= limits.min_fitness &&
             (m.from_features || (correction.translation_m <= limits.max_correction_m &&
                                  correction.rotation_deg <= limits.max_correction_deg));
    };
    const Match match = matchGuarded(id, *cloud, neighbour.id, *target, guess, std::abs(path_m),
                                     odometryUncertainty(setup_.pipeline.degeneracy, drift_path_m), acceptable);
    if (!acceptable(match)) {
      ++stats_.neighbour_rejected;
      continue;
    }
    const auto& r = match.result;
    // A neighbour far back along the path is a loop closure: it may be false,
    // so it gets the loop-closure kernel.
    const bool loop_closure = std::abs(path_m) > 3.0 * std::max(neighbour.distance_m, 5.0);
    graph::Edge edge;
    edge.from = neighbour.id;
    edge.to = id;
    edge.T_from_to = r.T_target_source;
    edge.information = edgeInformation(match, true, Matrix6d::Zero());
    edge.kind = loop_closure ? graph::EdgeKind::kLoopClosure : graph::EdgeKind::kOther;
    edge.kernel = loop_closure ? setup_.graph.loop_closure_kernel.kernel() : setup_.graph.odometry_kernel.kernel();
    graph_.addEdge(edge);
    ++stats_.neighbour_edges;
    stats_.loop_closures += loop_closure;
    loop_closures += loop_closure;
    if (loop_closure) tieToEarlier(neighbour.id);
    ++keyframes_.back().neighbour_edges;
  }
  return loop_closures;
}

// A loop closure ties the current keyframe to an earlier one: its drift since
// an anchor is at most that one's.
void Pipeline::tieToEarlier(graph::VertexId earlier) {
  auto& current = keyframes_.back();
  current.distance_since_anchor_m =
      std::min(current.distance_since_anchor_m, keyframes_[static_cast<std::size_t>(earlier)].distance_since_anchor_m);
}

// Earlier keyframes near the estimate (search_radius_m) and far back along
// the path (min_path_m): where a loop could close.
std::vector<LoopCandidate> Pipeline::earlierKeyframesInReach(graph::VertexId id) const {
  const auto& config = setup_.pipeline.loop_closure;
  const auto near = index_.withinRadius(graph_.estimate(id).translation(), config.search_radius_m, keyframes_.size());
  std::vector<LoopCandidate> earlier;
  for (const auto& n : near)
    if (keyframes_.back().distance_m - keyframes_[static_cast<std::size_t>(n.id)].distance_m >= config.min_path_m)
      earlier.push_back({n.id, graph_.estimate(n.id), 0.0});
  return earlier;
}

bool Pipeline::closeDistantLoop(graph::VertexId id, const registration::PreparedCloud& cloud) {
  const auto& config = setup_.pipeline.loop_closure;
  // Only a long stretch without an anchor or a loop closure drifts beyond the
  // neighbours' reach (and elsewhere the marginal covariance is not worth its
  // factorisation).
  if (id < next_loop_search_ || keyframes_.back().distance_since_anchor_m < config.min_path_m) return false;
  const auto earlier = earlierKeyframesInReach(id);
  if (earlier.empty()) return false;
  next_loop_search_ = id + config.every_keyframes;
  // The graph's marginal covariance of this keyframe (relative to the fixed
  // start and the anchors): one factorisation, only where a loop could close.
  Eigen::Matrix3d marginal_world;
  try {
    marginal_world = graph_.positionCovariancesWorld({id}).front();
  } catch (const std::runtime_error&) {
    distant_loops_.countCovarianceFailure();
    return false;
  }
  const Eigen::Isometry3d& T_world_current = graph_.estimate(id);
  auto& current = keyframes_.back();
  const Eigen::Matrix3d gate = gateCovariance(marginal_world, T_world_current, current.distance_since_anchor_m, config);
  if (!beyondNeighbourReach(gate, setup_.registration.icp.max_correspondence_distance_m, config)) return false;
  const auto candidates = gateCandidates(T_world_current, gate, earlier, config);
  const auto closure = distant_loops_.search(T_world_current, gate, cloud, candidates,
                                             [this](graph::VertexId k) { return store_.get(k); });
  if (!closure) return false;
  tieToEarlier(closure->target);
  graph::Edge edge;
  edge.from = closure->target;
  edge.to = id;
  edge.T_from_to = closure->result.T_target_source;
  // In degenerate directions no information: the place hypothesis is held there.
  edge.information = edgeInformation(Match{closure->result, Matrix6d::Zero(), false}, true, Matrix6d::Zero());
  edge.kind = graph::EdgeKind::kLoopClosure;
  // Plain least squares: its outlier rejection is the gate. A robust kernel
  // on the edge's own sigma would refuse the very correction it is for (DCS
  // at 10 m against 5 cm: weight 5e-5).
  edge.kernel = graph::RobustKernel{};
  graph_.addEdge(edge);
  ++stats_.loop_closures;
  return true;
}

void Pipeline::optimise(const graph::LmOptions& options) {
  StopWatch watch(timing_.optimise_ms);
  graph_.optimize(options);
  ++stats_.optimisations;
  keyframes_since_optimisation_ = 0;
  index_.rebuild(graph_);
}

void Pipeline::finish() {
  processReadyClouds(true);
  if (graph_.vertices().size() > 1) optimise(setup_.graph.batch);
}

}  // namespace tslam::app
