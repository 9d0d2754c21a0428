#pragma once
// Visual odometry on consecutive RGB-D frames (OpenCV): ORB features,
// brute-force Hamming matching with Lowe's ratio test, each match's position
// in the current frame refined by tracking the previous key point's patch
// (Lucas-Kanade), the previous frame's depth lifting its key points to 3D,
// PnP with RANSAC, then an error filter
// dropping correspondences whose reprojection error exceeds a threshold and a
// final least-squares refinement on the survivors. The covariance comes from
// the refinement's Jacobian and its residuals. Scenes with too few features,
// matches or inliers give "no estimate" with the reason, never a guess.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>

#include "tslam/estimation/ekf.hpp"
#include "tslam/geometry/lie.hpp"
#include "tslam/hal/messages.hpp"

namespace tslam::estimation {

struct VoConfig {
  int max_features = 1000;   // ORB key points per frame
  int pyramid_levels = 4;    // few: frame-to-frame scale change is small, and fine levels locate points better
  int fast_threshold = 20;   // ORB FAST threshold (lower: more points on weak texture)
  double ratio_test = 0.8;   // best / second-best Hamming distance
  double min_depth_m = 0.2;  // depth returns used for 3D points
  double max_depth_m = 8.0;
  double ransac_reprojection_px = 2.0;  // RANSAC inlier threshold
  int ransac_iterations = 200;
  double ransac_confidence = 0.999;
  // Each match's position in the current frame is refined by tracking the
  // previous key point's patch (Lucas-Kanade, translation only): window side
  // in pixels (0: off) and how far the refinement may move the detection.
  int track_window_px = 11;
  double track_max_shift_px = 2.0;
  double error_filter_px = 1.5;       // after RANSAC: drop correspondences above this reprojection error
  int min_features = 50;              // fewer key points in a frame: texture-poor, no estimate
  int min_inliers = 30;               // fewer surviving correspondences: no estimate
  double pixel_sigma_floor_px = 0.5;  // lower bound of the per-pixel noise used for the covariance
  double covariance_inflation = 1.5;  // depth noise of the 3D points is not in the PnP model; mildly conservative
};

struct VoResult {
  std::optional<VoIncrement> increment;  // empty: no estimate
  std::string reason;                    // why there is no estimate
  int features = 0;                      // key points in the current frame
  int matches = 0;                       // after the ratio test with depth
  int inliers = 0;                       // after RANSAC and the error filter
  double rms_error_px = 0.0;             // of the inliers after refinement
};

class VisualOdometry {
 public:
  explicit VisualOdometry(VoConfig config);
  ~VisualOdometry();
  VisualOdometry(VisualOdometry&&) noexcept;
  VisualOdometry& operator=(VisualOdometry&&) noexcept;
  // Motion from the previous frame to this one. The first frame (or one
  // after an invalid frame) only becomes the reference.
  VoResult process(const hal::RgbdFrame& frame);
  void reset();
  const VoConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tslam::estimation
