// Steps 3-4 of the paper: the keyframe's cloud, deskewed, in the robot frame
// (the calibrated extrinsic), merged with the scans since the previous
// keyframe.
#include "pipeline_internal.hpp"
#include "tslam/app/pipeline.hpp"
#include "tslam/app/scan_to_cloud.hpp"
#include "tslam/registration/filters.hpp"

namespace tslam::app {

using detail::StopWatch;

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

}  // namespace tslam::app
