#pragma once
// The VO record of `bench estimation` (--vo-record / --vo-replay) and the
// statistics of VO's error against the simulator's truth.
#include <deque>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "tslam/estimation/visual_odometry.hpp"
#include "tslam/geometry/lie.hpp"

namespace tslam::app::cli {

// VO's error per increment against the truth, in the robot frame as the
// filter uses it (T_vo = T_true Exp(e)): what the filter's VO noise model
// has to represent. Moving increments are also grouped in blocks of
// kVoBlock: were the error white, the block means would scatter by
// sd / sqrt(kVoBlock); a bias shows as a mean, a slowly varying one as a
// larger scatter of the block means.
class VoErrorStats {
 public:
  static constexpr std::size_t kVoBlock = 100;
  void add(const geometry::Vector6d& error, const geometry::Matrix6d& covariance_robot, double distance_m) {
    if (distance_m < kStillM) {
      ++still_;
      still_sum_ += error;
      still_sq_ += error.cwiseAbs2();
      return;
    }
    if (distance_m < kMovingM) return;  // starting or stopping
    ++moving_;
    sum_ += error;
    sq_ += error.cwiseAbs2();
    driven_m_ += distance_m;
    nees_sum_ += error.dot(covariance_robot.ldlt().solve(error));
    block_sum_ += error;
    if (++block_count_ == kVoBlock) {
      blocks_.push_back(block_sum_ / static_cast<double>(kVoBlock));
      block_sum_.setZero();
      block_count_ = 0;
    }
  }
  nlohmann::json toJson() const {
    nlohmann::json j;
    j["moving_increments"] = moving_;
    j["still_increments"] = still_;
    j["order"] = "x, y, z (m), roll, pitch, yaw (rad), robot frame";
    if (moving_ > 0) {
      const double n = static_cast<double>(moving_);
      const geometry::Vector6d mean = sum_ / n;
      j["moving_mean_per_increment"] = vec(mean);
      j["moving_sd_per_increment"] = vec((sq_ / n - mean.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt());
      j["moving_mean_distance_m"] = driven_m_ / n;
      j["bias_per_metre"] = vec(sum_ / driven_m_);
      j["nees_mean"] = nees_sum_ / n;
    }
    if (blocks_.size() > 1) {
      geometry::Vector6d m = geometry::Vector6d::Zero(), q = geometry::Vector6d::Zero();
      for (const auto& b : blocks_) m += b;
      m /= static_cast<double>(blocks_.size());
      for (const auto& b : blocks_) q += (b - m).cwiseAbs2();
      j["blocks"] = blocks_.size();
      j["block_means_sd"] = vec((q / static_cast<double>(blocks_.size() - 1)).cwiseSqrt());
    }
    if (still_ > 0) {
      const double n = static_cast<double>(still_);
      const geometry::Vector6d mean = still_sum_ / n;
      j["still_mean_per_increment"] = vec(mean);
      j["still_sd_per_increment"] = vec((still_sq_ / n - mean.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt());
    }
    return j;
  }

 private:
  static constexpr double kStillM = 1e-4, kMovingM = 0.1;  // per increment (cruise at 10 Hz: 0.15 m)
  static std::vector<double> vec(const geometry::Vector6d& v) { return {v.data(), v.data() + 6}; }
  std::size_t moving_ = 0, still_ = 0, block_count_ = 0;
  geometry::Vector6d sum_ = geometry::Vector6d::Zero(), sq_ = geometry::Vector6d::Zero(), block_sum_ = geometry::Vector6d::Zero();
  geometry::Vector6d still_sum_ = geometry::Vector6d::Zero(), still_sq_ = geometry::Vector6d::Zero();
  double driven_m_ = 0, nees_sum_ = 0;
  std::vector<geometry::Vector6d> blocks_;
};

// Recorded VO increments (--vo-record), one CSV line each: stamp_from_ns,
// stamp_ns, T_from_to_camera as x y z qw qx qy qz, the 36 covariance
// entries row by row, then (for analysis, not read back) the error against
// the truth in the robot frame and the true distance. VO never reads the
// filter, so a replay (--vo-replay) feeds the filter what a live camera
// pass would, without rendering.
inline constexpr const char* kVoRecordHeader =
    "stamp_from_ns,stamp_ns,x,y,z,qw,qx,qy,qz,covariance_row_major_36,error_x,error_y,error_z,error_roll,error_pitch,"
    "error_yaw,true_distance_m\n";

void writeVoIncrement(std::ostream& out, const estimation::VoIncrement& vo, const geometry::Vector6d& error,
                      double distance_m);
// CommandFailure naming the file and line on a malformed record.
std::deque<estimation::VoIncrement> readVoIncrements(const std::string& path);

}  // namespace tslam::app::cli
