#pragma once
// The anchors' calibration of the EKF increments' length: the graph's path
// over the EKF's own from the start to the last door anchor. Kept as the two
// sums, not the ratio, so that a resumed survey goes on adding to them.

namespace tslam::app {

struct OdometryScaleSums {
  double graph_m = 0.0;     // path of the anchored graph
  double odometry_m = 0.0;  // path of the EKF's unscaled increments over the same keyframes
  // 1 while nothing is calibrated.
  double scale() const { return odometry_m > 0.0 ? graph_m / odometry_m : 1.0; }
};

}  // namespace tslam::app
