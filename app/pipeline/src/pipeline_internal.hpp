#pragma once
// Helpers shared by the pipeline's source files (pipeline.cpp: the flow and
// its steps; pipeline_matching.cpp: steps 5, 8-9; pipeline_clouds.cpp: steps
// 3-4). Private to the pipeline library.
#include <chrono>

#include "tslam/app/fault_tolerance.hpp"
#include "tslam/app/feature_fallback.hpp"
#include "tslam/geometry/lie.hpp"

namespace tslam::app::detail {

using geometry::Matrix6d;

// Adds the time of its scope to a stage's total (PipelineStats::timing).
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
inline Matrix6d tangentToG2o(const Matrix6d& information_tangent) {
  Eigen::Matrix<double, 6, 1> m;
  m << 1, 1, 1, 2, 2, 2;
  return m.asDiagonal() * information_tangent * m.asDiagonal();
}

// The information of an isotropic guess (tangent convention).
inline Matrix6d priorInformation(const GuessUncertainty& guess) {
  Matrix6d information = Matrix6d::Zero();
  information.diagonal().head<3>().setConstant(1 / (guess.sigma_m * guess.sigma_m));
  information.diagonal().tail<3>().setConstant(1 / (guess.sigma_rad * guess.sigma_rad));
  return information;
}

}  // namespace tslam::app::detail
