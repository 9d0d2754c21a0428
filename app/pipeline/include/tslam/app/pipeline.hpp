#pragma once
// The SLAM pipeline: EKF -> SMS -> GGO, the paper's 14-step flow per
// keyframe (pipeline.cpp numbers each step), with its fault-tolerance rules,
// degenerate-direction handling and door anchoring.
#include <Eigen/Geometry>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tslam/app/continuous_odometry.hpp"
#include "tslam/app/door_anchoring.hpp"
#include "tslam/app/fault_tolerance.hpp"
#include "tslam/app/feature_fallback.hpp"
#include "tslam/app/keyframe_selector.hpp"
#include "tslam/app/keyframe_store.hpp"
#include "tslam/app/loop_closure.hpp"
#include "tslam/app/odometry_scale.hpp"
#include "tslam/app/pipeline_config.hpp"
#include "tslam/estimation/odometry.hpp"
#include "tslam/graph/graph_config.hpp"
#include "tslam/graph/neighbour_search.hpp"
#include "tslam/graph/pose_graph.hpp"
#include "tslam/hal/source.hpp"
#include "tslam/registration/registration.hpp"
#include "tslam/registration/registration_config.hpp"

namespace tslam::app {

// What a run is given besides the sensor streams.
struct PipelineSetup {
  PipelineConfig pipeline;
  estimation::EstimationConfig estimation;
  registration::RegistrationConfig registration;
  graph::GraphConfig graph;
  Eigen::Isometry3d T_world_start = Eigen::Isometry3d::Identity();  // the charging station: a fixed vertex
  std::vector<KnownDoor> doors;
  std::filesystem::path keyframe_folder;    // where keyframe clouds are kept
  OdometryScaleSums odometry_scale_before;  // a resumed survey's calibration so far (none: start at 1)
};

struct KeyframeRecord {
  graph::VertexId id = 0;
  hal::Time stamp{};
  Eigen::Isometry3d T_world_robot_ekf = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_robot_sms = Eigen::Isometry3d::Identity();
  Matrix6d ekf_covariance = Matrix6d::Zero();
  double distance_m = 0.0;           // travelled since the start (EKF, scaled by the odometry scale)
  double odometry_distance_m = 0.0;  // the same on the EKF's own, unscaled increments
  // Travelled since the start or the last door anchor; after a loop closure at
  // most the earlier keyframe's (it is tied to it).
  double distance_since_anchor_m = 0.0;
  SmsVerdict sms = SmsVerdict::first_keyframe;
  bool degenerate = false;  // the SMS match had unconstrained directions
  int neighbour_edges = 0;
  std::string door_id;  // anchored here, if any
};

// Milliseconds spent per stage.
struct StageTiming {
  double ekf_ms = 0, deskew_ms = 0, prepare_ms = 0, sms_ms = 0, neighbours_ms = 0, loop_closure_ms = 0, doors_ms = 0,
         optimise_ms = 0, store_ms = 0;
  double total() const {
    return ekf_ms + deskew_ms + prepare_ms + sms_ms + neighbours_ms + loop_closure_ms + doors_ms + optimise_ms +
           store_ms;
  }
};

struct PipelineStats {
  std::uint64_t messages = 0;
  std::uint64_t clouds = 0;               // clouds seen from the configured source
  std::uint64_t clouds_without_pose = 0;  // dropped: the EKF had no pose at their time
  std::uint64_t sms_rejected_failed = 0, sms_rejected_ekf = 0, sms_rejected_plane = 0, sms_rejected_fitness = 0;
  std::uint64_t degenerate_matches = 0;
  std::uint64_t sms_map_rejected = 0;  // local-map matches the rules rejected (then the previous keyframe was tried)
  double odometry_scale = 1.0;  // the anchors' calibration of the EKF increments (1: none yet)
  std::uint64_t neighbour_attempts = 0, neighbour_edges = 0, neighbour_rejected = 0, loop_closures = 0;
  std::uint64_t optimisations = 0;
  std::uint64_t loop_closures_refused = 0;  // switched off by the pairwise-consistency check (graph.check_loop_consistency)
  FeatureFallbackStats feature_fallback;
  LoopClosureStats distant_loops;  // loop closures beyond the neighbours' reach (also in loop_closures)
};

class Pipeline {
 public:
  explicit Pipeline(PipelineSetup setup);
  ~Pipeline();

  // Feeds one message (any stream, in stamp order).
  void process(const hal::SensorMessage& message);
  // Processes what is pending and runs the final batch optimisation.
  void finish();

  const graph::PoseGraph& graph() const noexcept { return graph_; }
  const std::vector<KeyframeRecord>& keyframes() const noexcept { return keyframes_; }
  const std::vector<hal::RadiationReading>& radiation() const noexcept { return radiation_; }
  PipelineStats stats() const;  // with the counts and the scale their owners keep
  const OdometryScaleSums& odometryScaleSums() const noexcept { return odometry_scale_sums_; }
  const DoorStats& doorStats() const noexcept { return doors_.stats(); }
  const StageTiming& timing() const noexcept { return timing_; }
  const estimation::Odometry& odometry() const noexcept { return odometry_; }
  const KeyframeStore& store() const noexcept { return store_; }
  const PipelineSetup& setup() const noexcept { return setup_; }
  // EKF pose in the world frame (T_world_start * T_odom_robot).
  std::optional<Eigen::Isometry3d> ekfPoseWorld(hal::Time t) const;

 private:
  struct Cloud {
    hal::Time stamp{};
    hal::Time ready{};  // EKF data up to here is needed before processing
    std::optional<hal::LidarScan> scan;
    std::optional<hal::RgbdFrame> frame;
  };
  // A deskewed scan in its robot frame, waiting to be merged into the next keyframe's cloud.
  struct RecentScan {
    Eigen::Isometry3d T_motion_robot;
    registration::PointCloud cloud_robot;
  };
  struct Match {
    registration::RegistrationResult result;
    Matrix6d prior_information = Matrix6d::Zero();
    bool from_features = false;  // the feature fallback's, accepted by its gate
  };

  void processReadyClouds(bool flush);
  void processCloud(const Cloud& cloud);
  // The paper's steps 2-13, one call each (pipeline.cpp).
  void addKeyframe(const Cloud& cloud, const estimation::PoseEstimate& ekf, const Eigen::Isometry3d& T_motion_robot);
  KeyframeRecord newKeyframeRecord(hal::Time stamp, const estimation::PoseEstimate& ekf) const;
  Eigen::Isometry3d ekfIncrement(KeyframeRecord& record, const Eigen::Isometry3d& T_motion_robot);
  std::shared_ptr<const registration::PreparedCloud> prepareKeyframeCloud(const registration::PointCloud& cloud_robot,
                                                                          const Eigen::Isometry3d& T_motion_robot);
  Match matchPrevious(KeyframeRecord& record, const registration::PreparedCloud& cloud,
                      const Eigen::Isometry3d& T_prev_cur_ekf);
  // Step 5's match: against the local map (pipeline.sms.target), and where
  // the rules reject that, against the previous keyframe.
  Match matchSms(graph::VertexId id, const registration::PreparedCloud& cloud, const Eigen::Isometry3d& T_prev_cur_ekf,
                 double step_m);
  // The keyframe joined to the local map at its SMS pose.
  void updateLocalMap(const registration::PreparedCloud& cloud, const KeyframeRecord& record,
                      const Eigen::Isometry3d& T_prev_cur_ekf, const Eigen::Isometry3d& T_prev_cur);
  void addVertex(KeyframeRecord& record, const std::shared_ptr<const registration::PreparedCloud>& prepared,
                 const Eigen::Isometry3d& T_prev_cur, const Matrix6d& ekf_covariance);
  void addOdometryEdge(graph::VertexId id, const Eigen::Isometry3d& T_prev_cur, const Match& sms);
  bool findLoops(graph::VertexId id, const std::shared_ptr<const registration::PreparedCloud>& prepared);
  bool anchorAtDoor(graph::VertexId id, const registration::PointCloud& cloud_robot);
  void optimiseAfterKeyframe(graph::VertexId id, bool anchored, bool closed_distant_loop);

  registration::PointCloud toRobotFrame(const Cloud& cloud);
  void keepForAccumulation(const Cloud& cloud, const Eigen::Isometry3d& T_motion_robot);
  registration::PointCloud withRecentScans(const registration::PointCloud& cloud_robot,
                                           const Eigen::Isometry3d& T_motion_robot);
  std::optional<registration::MotionPrior> odometryPrior(Match& match, const Eigen::Isometry3d& T_target_source_guess,
                                                         double path_distance_m) const;
  Match matchWithPrior(const registration::PreparedCloud& source, const registration::PreparedCloud& target,
                       const Eigen::Isometry3d& T_target_source_guess, double path_distance_m) const;
  // Features first where the guess is poor; ICP from the guess otherwise (or
  // when features give nothing usable); features again when that ICP is not
  // `acceptable` (feature_fallback.on_icp_rejected).
  Match matchGuarded(graph::VertexId source_id, const registration::PreparedCloud& source, graph::VertexId target_id,
                     const registration::PreparedCloud& target, const Eigen::Isometry3d& T_target_source_guess,
                     double path_distance_m, const GuessUncertainty& guess,
                     const std::function<bool(const Match&)>& acceptable);
  std::optional<Match> matchFeatures(graph::VertexId source_id, const registration::PreparedCloud& source,
                                     graph::VertexId target_id, const registration::PreparedCloud& target,
                                     const Eigen::Isometry3d& T_target_source_guess, double path_distance_m,
                                     const GuessUncertainty& guess, bool poor_guess);
  SmsVerdict judgeSms(const Match& match, const Eigen::Isometry3d& T_prev_cur_ekf) const;
  Matrix6d edgeInformation(const Match& match, bool use_match, const Matrix6d& information_degenerate) const;
  void calibrateOdometryScale(graph::VertexId anchored);
  void applyOdometryScale(const OdometryScaleSums& sums);
  void addGravityPrior(graph::VertexId id, const Eigen::Isometry3d& T_world_robot_ekf, const Matrix6d& ekf_covariance);
  // Returns the loop closures among the neighbour edges it added.
  int matchNeighbours(graph::VertexId id, const std::shared_ptr<const registration::PreparedCloud>& cloud);
  // Step 9b: a loop closure searched within the keyframe's own uncertainty
  // where that is beyond the neighbours' reach; true when one was added.
  bool closeDistantLoop(graph::VertexId id, const registration::PreparedCloud& cloud);
  std::vector<LoopCandidate> earlierKeyframesInReach(graph::VertexId id) const;
  void tieToEarlier(graph::VertexId earlier);
  // The candidate's and its path neighbours' points in its frame, x-y: the
  // correlative loop search's target.
  std::vector<Eigen::Vector2d> submapPoints(graph::VertexId centre);
  void optimise(const graph::LmOptions& options);
  // The consistency check, then the batch solve (DCS graduated), as configured.
  void optimiseBatch();
  void afterOptimisation();

  PipelineSetup setup_;
  Eigen::Isometry3d T_robot_lidar_;
  Eigen::Isometry3d T_robot_camera_;
  estimation::Odometry odometry_;
  // The robot's motion ("motion" frame): the EKF's without its posterior's
  // jumps, or the odometry poses as they are (pipeline.motion); every
  // increment (keyframes, deskew, merge, SMS guess) is taken on it.
  ContinuousOdometry motion_;
  bool motion_from_odometry_;
  std::unique_ptr<registration::Registration> registration_;
  std::optional<FeatureFallback> fallback_;  // when feature_fallback.enabled
  std::optional<registration::ScanToMap> scan_to_map_;  // when pipeline.sms.target is local_map (ICP)
  registration::SamplingConfig sampling_;
  registration::NormalConfig normals_;
  KeyframeSelector selector_;
  KeyframeStore store_;
  graph::PoseGraph graph_;
  graph::KeyframeIndex index_;
  LoopClosureSearch distant_loops_;
  DoorAnchoring doors_;

  std::deque<Cloud> pending_;
  std::deque<RecentScan> recent_scans_;
  std::vector<KeyframeRecord> keyframes_;
  std::vector<hal::RadiationReading> radiation_;
  std::shared_ptr<const registration::PreparedCloud> previous_cloud_;
  Eigen::Isometry3d T_motion_previous_ = Eigen::Isometry3d::Identity();
  int keyframes_since_optimisation_ = 0;
  graph::VertexId next_loop_search_ = 0;  // no distant loop search before this keyframe
  PipelineStats stats_;
  OdometryScaleSums odometry_scale_sums_;  // at the last calibration applied, over all segments
  StageTiming timing_;
};

// T_robot_sensor from a configured extrinsic (degrees, Z-Y-X).
Eigen::Isometry3d toIsometry(const ExtrinsicConfig& extrinsic);
// A mounting as a configured extrinsic: the inverse of toIsometry.
ExtrinsicConfig toExtrinsic(const Eigen::Isometry3d& T_robot_sensor);

// A keyframe's gravity factor: the EKF's roll and pitch as the world's up in
// the robot frame, with the EKF's attitude covariance (robot frame) plus
// sigma_floor_rad^2 in each component; no position, no heading.
graph::AttitudePrior gravityPrior(graph::VertexId id, const Eigen::Isometry3d& T_world_robot_ekf,
                                  const Matrix6d& ekf_covariance, double sigma_floor_rad);

}  // namespace tslam::app
