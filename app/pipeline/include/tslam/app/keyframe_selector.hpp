#pragma once
// Step 1 of the flow: a new keyframe when the EKF moved more than a
// distance, an angle or a time threshold since the last keyframe.
#include <Eigen/Geometry>
#include <optional>

#include "tslam/hal/time.hpp"

namespace tslam::app {

struct KeyframeConfig {
  double distance_m = 1.0;  // translation since the last keyframe
  double angle_deg = 10.0;  // rotation since the last keyframe
  double interval_s = 5.0;  // time since the last keyframe (0: never by time)
};

class KeyframeSelector {
 public:
  explicit KeyframeSelector(const KeyframeConfig& config) : config_(config) {}

  // True when a keyframe should be taken at (stamp, T_odom_robot); the first
  // call is always a keyframe. Does not remember the pose: call accept().
  bool isKeyframe(hal::Time stamp, const Eigen::Isometry3d& T_odom_robot) const;
  void accept(hal::Time stamp, const Eigen::Isometry3d& T_odom_robot);

 private:
  KeyframeConfig config_;
  std::optional<hal::Time> last_stamp_;
  Eigen::Isometry3d T_odom_last_ = Eigen::Isometry3d::Identity();
};

}  // namespace tslam::app
