#pragma once
// Forming hand-eye motion pairs from stamped samples with a reference robot
// pose each: a sample is paired with the next one the reference moved far
// enough from, and the pair carries the reference's motion over it. The one
// home of the pairing rule for `tunnelslam calibrate`, its simulator bench
// and the tests; also the per-axis pose noise the bench and the tests give
// their reference.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "tslam/estimation/calibration/hand_eye.hpp"
#include "tslam/geometry/lie.hpp"

namespace tslam::estimation::calibration {

// A pair's rotation error tilts the solution by error / angle: pairs that
// turn more give roll and pitch better (the defaults' effect:
// docs/calibration.md).
struct PairGap {
  double min_m = 0.6;     // a pair spans at least this much motion of the reference...
  double min_deg = 15.0;  // ...or this much rotation
};

inline bool movedEnough(const Eigen::Isometry3d& T_robot0_robot1, const PairGap& gap) {
  return T_robot0_robot1.translation().norm() >= gap.min_m ||
         Eigen::AngleAxisd(T_robot0_robot1.linear()).angle() >= gap.min_deg * std::numbers::pi / 180.0;
}

// Index pairs (i, j), j > i, chained: each sample is paired with the next
// one that moved enough from it, which starts the next pair.
inline std::vector<std::pair<std::size_t, std::size_t>> pairByMotion(
    const std::vector<Eigen::Isometry3d>& T_world_robot, const PairGap& gap) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::size_t anchor = 0;
  for (std::size_t j = 1; j < T_world_robot.size(); ++j) {
    if (!movedEnough(T_world_robot[anchor].inverse() * T_world_robot[j], gap)) continue;
    pairs.emplace_back(anchor, j);
    anchor = j;
  }
  return pairs;
}

// The pair [t0, t1] with the reference's motion Tr; the sensor motion is
// filled in by the caller.
inline MotionPair referenceMotion(hal::Time t0, const Eigen::Isometry3d& T_world_robot0, hal::Time t1,
                                  const Eigen::Isometry3d& T_world_robot1) {
  MotionPair p;
  p.t0 = t0;
  p.t1 = t1;
  p.T_robot0_robot1 = T_world_robot0.inverse() * T_world_robot1;
  return p;
}

// T measured with independent zero-mean Gaussian noise per axis, in its own
// frame (T * Exp([rho; phi])): a reference pose or a sensor motion.
inline Eigen::Isometry3d withPoseNoise(const Eigen::Isometry3d& T, double sigma_m, double sigma_deg,
                                       std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Vector6d xi;
  for (int k = 0; k < 3; ++k) xi[k] = sigma_m * g(rng);
  for (int k = 3; k < 6; ++k) xi[k] = sigma_deg * std::numbers::pi / 180.0 * g(rng);
  return T * geometry::expSE3(xi);
}

}  // namespace tslam::estimation::calibration
