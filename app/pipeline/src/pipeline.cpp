// The paper's flow, one keyframe at a time. Each numbered step below is one
// of the 14 steps of the method (docs/pipeline.md).
#include "tslam/app/pipeline.hpp"

#include <cmath>
#include <numbers>

#include "pipeline_internal.hpp"
#include "tslam/app/door_detector.hpp"
#include "tslam/app/scan_to_cloud.hpp"
#include "tslam/geometry/lie.hpp"
#include "tslam/geometry/rotation.hpp"
#include "tslam/graph/loop_consistency.hpp"
#include "tslam/graph/residuals.hpp"

namespace tslam::app {

using detail::StopWatch;

namespace {

using geometry::kDegToRad;
// Pending clouds are processed anyway once this many wait for EKF data (a
// source without IMU/encoders must not stall the pipeline).
constexpr std::size_t kMaxPendingClouds = 8;
// Wheel radii are known to well within this (relative).
constexpr double kMaxOdometryScaleError = 0.05;

}  // namespace

Eigen::Isometry3d toIsometry(const ExtrinsicConfig& e) {
  if (e.xyz_m.size() != 3 || e.rpy_deg.size() != 3)
    throw std::invalid_argument("extrinsic: xyz_m and rpy_deg need exactly 3 values each");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(e.xyz_m[0], e.xyz_m[1], e.xyz_m[2]);
  T.linear() = geometry::rotationFromRpy(e.rpy_deg[0] * kDegToRad, e.rpy_deg[1] * kDegToRad, e.rpy_deg[2] * kDegToRad);
  return T;
}

ExtrinsicConfig toExtrinsic(const Eigen::Isometry3d& T_robot_sensor) {
  const Eigen::Vector3d rpy_rad = geometry::rpyFromRotation(T_robot_sensor.linear());
  const Eigen::Vector3d& t = T_robot_sensor.translation();
  ExtrinsicConfig e;
  e.xyz_m = {t.x(), t.y(), t.z()};
  e.rpy_deg = {geometry::radToDeg(rpy_rad[0]), geometry::radToDeg(rpy_rad[1]), geometry::radToDeg(rpy_rad[2])};
  return e;
}

namespace {

// `pose` with its heading kept and its roll and pitch replaced by those of
// `attitude` (R = Rz(yaw) Ry(pitch) Rx(roll)).
Eigen::Isometry3d withTiltOf(const Eigen::Isometry3d& pose, const Eigen::Isometry3d& attitude) {
  const Eigen::Matrix3d tilt = geometry::rotationZ(-geometry::yawOf(attitude.linear())) * attitude.linear();
  Eigen::Isometry3d out = pose;
  out.linear() = geometry::rotationZ(geometry::yawOf(pose.linear())) * tilt;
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
  if (setup_.pipeline.sms.target == "local_map" && setup_.registration.method == "icp") {
    try {
      scan_to_map_.emplace(setup_.pipeline.sms.local_map, setup_.registration.icp, normals_);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("pipeline.sms: ") + e.what());
    }
  }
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

// Steps 2-13 of the paper for one keyframe; step 1 (the EKF pose, the
// keyframe decision) is processCloud's, step 14 (log results) the results
// writer's, over keyframes() and graph().
void Pipeline::addKeyframe(const Cloud& cloud, const estimation::PoseEstimate& ekf,
                           const Eigen::Isometry3d& T_motion_robot) {
  KeyframeRecord record = newKeyframeRecord(cloud.stamp, ekf);
  const Eigen::Isometry3d T_prev_cur_ekf = ekfIncrement(record, T_motion_robot);  // step 2
  const registration::PointCloud cloud_robot = toRobotFrame(cloud);               // steps 3-4
  auto prepared = prepareKeyframeCloud(cloud_robot, T_motion_robot);
  const Match sms = matchPrevious(record, *prepared, T_prev_cur_ekf);  // step 5
  const Eigen::Isometry3d T_prev_cur =
      record.sms == SmsVerdict::accepted ? sms.result.T_target_source : T_prev_cur_ekf;
  addVertex(record, prepared, T_prev_cur, ekf.covariance);  // steps 6-7
  updateLocalMap(*prepared, keyframes_.back(), T_prev_cur_ekf, T_prev_cur);
  const graph::VertexId id = record.id;
  if (id > 0) addOdometryEdge(id, T_prev_cur, sms);       // step 11, the odometry edge
  const bool closed_distant_loop = findLoops(id, prepared);  // steps 8-9 (and 11), 9b
  const bool anchored = anchorAtDoor(id, cloud_robot);       // step 10
  optimiseAfterKeyframe(id, anchored, closed_distant_loop);  // steps 12-13
  previous_cloud_ = std::move(prepared);
}

KeyframeRecord Pipeline::newKeyframeRecord(hal::Time stamp, const estimation::PoseEstimate& ekf) const {
  KeyframeRecord record;
  record.id = static_cast<graph::VertexId>(keyframes_.size());
  record.stamp = stamp;
  record.T_world_robot_ekf = setup_.T_world_start * ekf.T_odom_robot;
  record.ekf_covariance = ekf.covariance;
  return record;
}

// Step 2: frame change: the EKF increment since the last keyframe (on its
// continuous path), its length calibrated by the anchors so far, to be
// applied onto the SMS pose; the path lengths go into the record.
Eigen::Isometry3d Pipeline::ekfIncrement(KeyframeRecord& record, const Eigen::Isometry3d& T_motion_robot) {
  Eigen::Isometry3d T_prev_cur_ekf = T_motion_previous_.inverse() * T_motion_robot;
  T_motion_previous_ = T_motion_robot;
  const double odometry_step_m = T_prev_cur_ekf.translation().norm();
  T_prev_cur_ekf.translation() *= odometry_scale_sums_.scale();
  const double step_m = T_prev_cur_ekf.translation().norm();
  if (!keyframes_.empty()) {
    record.odometry_distance_m = keyframes_.back().odometry_distance_m + odometry_step_m;
    record.distance_m = keyframes_.back().distance_m + step_m;
    record.distance_since_anchor_m = keyframes_.back().distance_since_anchor_m + step_m;
  }
  return T_prev_cur_ekf;
}

// Steps 3-4, end: the merged cloud sampled, with normals and its k-d tree.
std::shared_ptr<const registration::PreparedCloud> Pipeline::prepareKeyframeCloud(
    const registration::PointCloud& cloud_robot, const Eigen::Isometry3d& T_motion_robot) {
  const registration::PointCloud keyframe_cloud = withRecentScans(cloud_robot, T_motion_robot);
  StopWatch watch(timing_.prepare_ms);
  return std::make_shared<const registration::PreparedCloud>(
      registration::PreparedCloud::build(keyframe_cloud, sampling_, normals_));
}

// Steps 6-7: frame change into GGO coordinates (the optimised previous pose)
// and the vertex with its cloud. The first keyframe is the start (charging
// station), a known pose: fixed, with the station's tilt, since at the first
// instant the EKF has not yet levelled on gravity, and a tilted first vertex
// tilts every match from it and with them the whole graph.
void Pipeline::addVertex(KeyframeRecord& record, const std::shared_ptr<const registration::PreparedCloud>& prepared,
                         const Eigen::Isometry3d& T_prev_cur, const Matrix6d& ekf_covariance) {
  const bool first = record.id == 0;
  // The SMS chain starts where the graph does, at the station's tilt.
  record.T_world_robot_sms = first ? withTiltOf(record.T_world_robot_ekf, setup_.T_world_start)
                                   : keyframes_.back().T_world_robot_sms * T_prev_cur;
  if (!first && setup_.pipeline.sms.tilt == "ekf" && setup_.estimation.ekf.gravity.enabled)
    record.T_world_robot_sms = withTiltOf(record.T_world_robot_sms, record.T_world_robot_ekf);
  const Eigen::Isometry3d T_world_cur =
      first ? withTiltOf(record.T_world_robot_ekf, setup_.T_world_start) : graph_.estimate(record.id - 1) * T_prev_cur;
  graph_.addVertex(record.id, T_world_cur, first);
  {
    StopWatch watch(timing_.store_ms);
    store_.add(record.id, prepared);
  }
  keyframes_.push_back(record);
  addGravityPrior(record.id, record.T_world_robot_ekf, ekf_covariance);
}

// Step 11 for the previous keyframe: the SMS increment, or the EKF's where
// the SMS was rejected, weighted by the match quality.
void Pipeline::addOdometryEdge(graph::VertexId id, const Eigen::Isometry3d& T_prev_cur, const Match& sms) {
  graph::Edge edge;
  edge.from = id - 1;
  edge.to = id;
  edge.T_from_to = T_prev_cur;
  edge.information = edgeInformation(sms, keyframes_.back().sms == SmsVerdict::accepted, sms.prior_information);
  edge.kernel = setup_.graph.odometry_kernel.kernel();
  edge.kind = graph::EdgeKind::kOdometry;
  graph_.addEdge(edge);
}

// Steps 8-9: neighbours from the k-d tree, registered, each accepted match an
// edge; 9b: where the graph has drifted beyond the neighbours' reach, a loop
// closure searched within the keyframe's own uncertainty. True when 9b closed one.
bool Pipeline::findLoops(graph::VertexId id, const std::shared_ptr<const registration::PreparedCloud>& prepared) {
  int loop_closures = 0;
  {
    StopWatch watch(timing_.neighbours_ms);
    loop_closures = matchNeighbours(id, prepared);
  }
  if (loop_closures > 0 || !setup_.pipeline.loop_closure.enabled) return false;
  StopWatch watch(timing_.loop_closure_ms);
  return closeDistantLoop(id, *prepared);
}

// Step 10: anchor at a recognised section door (a pose prior on the vertex).
bool Pipeline::anchorAtDoor(graph::VertexId id, const registration::PointCloud& cloud_robot) {
  if (!setup_.pipeline.doors.enabled) return false;
  StopWatch watch(timing_.doors_ms);
  const auto observation = detectDoor(cloud_robot.positions, setup_.pipeline.doors);
  const auto anchor = doors_.update(observation, graph_.estimate(id));
  if (!anchor) return false;
  graph::Prior prior;
  prior.vertex = id;
  prior.T_world_vertex = anchor->T_world_robot;
  prior.information = anchor->information;
  prior.kernel = setup_.graph.prior_kernel.kernel();
  graph_.addPrior(prior);
  keyframes_.back().door_id = anchor->door_id;
  keyframes_.back().distance_since_anchor_m = 0.0;
  return true;
}

// Steps 12-13: optimise (fully after an anchor or a distant loop closure: it
// corrects the stretch since the last one) and rebuild the k-d tree of vertex
// positions; otherwise just index the new vertex.
void Pipeline::optimiseAfterKeyframe(graph::VertexId id, bool anchored, bool closed_distant_loop) {
  if (anchored || closed_distant_loop) {
    optimiseBatch();
    if (anchored) calibrateOdometryScale(id);
  } else if (++keyframes_since_optimisation_ >= setup_.pipeline.optimisation.every_keyframes) {
    optimise(setup_.graph.incremental);
  } else {
    index_.add(id, graph_.estimate(id).translation());
  }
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

graph::AttitudePrior gravityPrior(graph::VertexId id, const Eigen::Isometry3d& T_world_robot_ekf,
                                  const Matrix6d& ekf_covariance, double sigma_floor_rad) {
  graph::AttitudePrior prior;
  prior.vertex = id;
  // The world's up in the robot frame, as the EKF (its accelerometers) sees
  // it: the factor's error is on the vertex's own tilt, whatever its heading,
  // so the EKF's heading drift cannot leak into roll and pitch.
  prior.up_vertex = T_world_robot_ekf.linear().transpose() * Eigen::Vector3d::UnitZ();
  // The EKF's attitude covariance (robot frame, right perturbation: d up =
  // [up]x dphi) carried onto the factor's two components across up.
  const Eigen::Matrix<double, 2, 3> J = graph::acrossBasis(prior.up_vertex).transpose() * geometry::skew(prior.up_vertex);
  const Eigen::Matrix3d attitude_covariance = ekf_covariance.bottomRightCorner<3, 3>();
  const Eigen::Matrix2d covariance =
      J * attitude_covariance * J.transpose() + sigma_floor_rad * sigma_floor_rad * Eigen::Matrix2d::Identity();
  prior.information = covariance.inverse();
  return prior;
}

// The IMU sees gravity, so the EKF's roll and pitch do not drift; scan
// matching's do (a tiny tilt per match grows into metres of height over a
// kilometre).
void Pipeline::addGravityPrior(graph::VertexId id, const Eigen::Isometry3d& T_world_robot_ekf,
                               const Matrix6d& ekf_covariance) {
  if (!setup_.pipeline.gravity_prior) return;
  graph_.addAttitudePrior(
      gravityPrior(id, T_world_robot_ekf, ekf_covariance, setup_.pipeline.gravity_prior_sigma_floor_deg * kDegToRad));
}

void Pipeline::optimise(const graph::LmOptions& options) {
  StopWatch watch(timing_.optimise_ms);
  graph_.optimize(options);
  afterOptimisation();
}

// A full solve moves the map most: false closures are switched off first,
// and DCS is graduated (loop_consistency.hpp: from a drifted start DCS at its
// own Phi would refuse the true closures too).
void Pipeline::optimiseBatch() {
  const auto& g = setup_.graph;
  if (!g.check_loop_consistency && !g.graduate_dcs) return optimise(g.batch);
  StopWatch watch(timing_.optimise_ms);
  if (g.check_loop_consistency)
    stats_.loop_closures_refused += graph::switchOffInconsistentLoopClosures(graph_, g.loop_consistency).rejected.size();
  if (g.graduate_dcs)
    graph::optimizeGraduated(graph_, g.batch);
  else
    graph_.optimize(g.batch);
  afterOptimisation();
}

void Pipeline::afterOptimisation() {
  ++stats_.optimisations;
  keyframes_since_optimisation_ = 0;
  index_.rebuild(graph_);
}

void Pipeline::finish() {
  processReadyClouds(true);
  if (graph_.vertices().size() > 1) optimiseBatch();
}

}  // namespace tslam::app
