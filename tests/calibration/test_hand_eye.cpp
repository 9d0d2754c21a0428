// Hand-eye calibration (Tr * M = M * Ts) on synthetic motion pairs with a
// known extrinsic: varied 3D motion, planar motion (vertical offset not
// excited), wrong matches, and inputs that cannot be calibrated.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "tslam/geometry/rotation.hpp"
#include "tslam/estimation/calibration/hand_eye.hpp"
#include "tslam/estimation/calibration/motion_pairs.hpp"
#include "tslam/estimation/ekf.hpp"
#include "tslam/geometry/lie.hpp"

using namespace tslam;
using namespace tslam::estimation::calibration;
using Catch::Contains;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Isometry3d pose(double x, double y, double z, double roll, double pitch, double yaw) {
  return tslam::geometry::poseFromXyzRpy({x, y, z, roll, pitch, yaw});
}

// The simulator's LIDAR mounting, slightly tilted so no angle is trivially 0.
Eigen::Isometry3d trueExtrinsic() { return pose(0.25, -0.02, 0.75, 1.5 * kDeg, -0.8 * kDeg, -90.0 * kDeg); }
// What the configuration says before calibration: 4 cm and 2-3 deg off.
Eigen::Isometry3d configuredExtrinsic() { return pose(0.28, 0.01, 0.72, 0.0, 0.0, -87.0 * kDeg); }

struct Noise {
  double sigma_m = 0.002;
  double sigma_deg = 0.03;
};

Eigen::Isometry3d noisy(const Eigen::Isometry3d& T, const Noise& n, std::mt19937& rng) {
  return withPoseNoise(T, n.sigma_m, n.sigma_deg, rng);
}

// Consecutive motions of a robot that turns and drives (planar: yaw only on
// a flat floor; otherwise it also rolls, pitches and climbs: varied motion a
// ground robot only gets on ramps and bumps). Each pair's motions carry
// independent noise on the reference and on the sensor side.
std::vector<MotionPair> syntheticPairs(std::size_t n, bool planar, unsigned seed, const Noise& noise = {}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Isometry3d M = trueExtrinsic();
  std::vector<MotionPair> pairs;
  for (std::size_t i = 0; i < n; ++i) {
    const double tilt = planar ? 0.0 : 20.0 * kDeg;
    const Eigen::Isometry3d Tr = pose(0.6 + 0.4 * u(rng), 0.1 * u(rng), planar ? 0.0 : 0.1 * u(rng), tilt * u(rng),
                                      tilt * u(rng), 35.0 * kDeg * u(rng));
    MotionPair p;
    p.t0 = hal::timeFromSeconds(static_cast<double>(i));
    p.t1 = hal::timeFromSeconds(static_cast<double>(i) + 1.0);
    p.T_robot0_robot1 = noisy(Tr, noise, rng);
    p.T_sensor0_sensor1 = noisy(M.inverse() * Tr * M, noise, rng);
    pairs.push_back(p);
  }
  return pairs;
}

HandEyeConfig configFor(const Noise& noise) {
  HandEyeConfig c;
  c.pair_sigma_m = std::sqrt(2.0) * noise.sigma_m;  // reference and sensor both add noise
  c.pair_sigma_deg = std::sqrt(2.0) * noise.sigma_deg;
  return c;
}

double translationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}
double rotationErrorDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() / kDeg;
}

// The error of `estimate` in the result's perturbation (t += rho, R = Exp(phi) R).
tslam::geometry::Vector6d perturbationError(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth) {
  tslam::geometry::Vector6d e;
  e.head<3>() = estimate.translation() - truth.translation();
  e.tail<3>() = tslam::geometry::logSO3(estimate.linear() * truth.linear().transpose());
  return e;
}

}  // namespace

TEST_CASE("hand-eye recovers the extrinsic from varied 3D motion") {
  const Noise noise;
  const auto pairs = syntheticPairs(200, false, 1, noise);
  const HandEyeResult r = calibrateHandEye(pairs, configuredExtrinsic(), configFor(noise));
  CHECK(r.unexcited.empty());
  CHECK_FALSE(r.single_rotation_axis);
  CHECK(r.rejected.empty());
  CHECK(r.residuals.size() == 200);
  const tslam::geometry::Vector6d error = perturbationError(r.T_robot_sensor, trueExtrinsic());
  const tslam::geometry::Vector6d sd = r.covariance.diagonal().cwiseSqrt();
  INFO("error " << error.transpose() << "\nsd " << sd.transpose());
  for (int k = 0; k < 6; ++k) CHECK(std::abs(error[k]) < 3.5 * sd[k]);
  CHECK(translationError(r.T_robot_sensor, trueExtrinsic()) < 0.002);
  CHECK(rotationErrorDeg(r.T_robot_sensor, trueExtrinsic()) < 0.02);
  // The closed form alone is already close (the refinement starts there).
  CHECK(translationError(r.T_robot_sensor_closed_form, trueExtrinsic()) < 0.01);
  CHECK(rotationErrorDeg(r.T_robot_sensor_closed_form, trueExtrinsic()) < 0.1);
  // Residuals at the noise level: a pair's translation error is ~ sqrt(3) * pair sigma.
  CHECK(r.rms_translation_m < 3.0 * std::sqrt(3.0) * configFor(noise).pair_sigma_m);
  CHECK(r.variance_factor == Approx(1.0).margin(0.3));
}

TEST_CASE("hand-eye covariance matches the actual errors over many trials") {
  const Noise noise;
  double nees = 0.0;
  const int trials = 20;
  for (int trial = 0; trial < trials; ++trial) {
    const auto pairs = syntheticPairs(60, false, 100 + static_cast<unsigned>(trial), noise);
    const HandEyeResult r = calibrateHandEye(pairs, configuredExtrinsic(), configFor(noise));
    const tslam::geometry::Vector6d e = perturbationError(r.T_robot_sensor, trueExtrinsic());
    nees += e.dot(r.covariance.ldlt().solve(e));
  }
  nees /= trials;
  // chi^2 with 6 degrees of freedom: mean 6.
  CHECK(nees > 3.0);
  CHECK(nees < 10.0);
}

TEST_CASE("planar motion does not excite the vertical offset: it keeps the configured value") {
  const Noise noise;
  const auto pairs = syntheticPairs(200, true, 2, noise);
  const HandEyeResult r = calibrateHandEye(pairs, configuredExtrinsic(), configFor(noise));
  CHECK(r.single_rotation_axis);
  REQUIRE(r.unexcited.size() == 1);
  CHECK(std::abs(r.unexcited[0].direction[2]) > 0.99);
  CHECK_THAT(r.unexcited[0].description, Contains("vertical offset"));
  CHECK(r.unexcited[0].predicted_sigma > configFor(noise).max_excited_sigma);
  CHECK(r.T_robot_sensor.translation().z() == Approx(configuredExtrinsic().translation().z()).margin(1e-9));
  // Everything else, including roll and pitch of the mounting and its yaw
  // (found from the translations), is recovered.
  CHECK(std::abs(r.T_robot_sensor.translation().x() - trueExtrinsic().translation().x()) < 0.002);
  CHECK(std::abs(r.T_robot_sensor.translation().y() - trueExtrinsic().translation().y()) < 0.002);
  CHECK(rotationErrorDeg(r.T_robot_sensor, trueExtrinsic()) < 0.05);
  // The kept value carries the configured uncertainty, not a made-up precision.
  CHECK(std::sqrt(r.covariance(2, 2)) == Approx(configFor(noise).configured_sigma).epsilon(0.01));
}

TEST_CASE("wrong matches are down-weighted by the robust kernel and reported as outliers") {
  const Noise noise;
  auto pairs = syntheticPairs(150, false, 3, noise);
  std::mt19937 rng(7);
  for (std::size_t i = 0; i < pairs.size(); i += 10)  // 10 % wrong matches: 30 cm and 4 deg off
    pairs[i].T_sensor0_sensor1 = pairs[i].T_sensor0_sensor1 * pose(0.3, -0.2, 0.1, 4 * kDeg, 0.0, 2 * kDeg);
  HandEyeConfig robust = configFor(noise);
  const HandEyeResult r = calibrateHandEye(pairs, configuredExtrinsic(), robust);
  CHECK(r.outliers >= 15);
  CHECK(translationError(r.T_robot_sensor, trueExtrinsic()) < 0.003);
  CHECK(rotationErrorDeg(r.T_robot_sensor, trueExtrinsic()) < 0.05);
  for (const PairResidual& pr : r.residuals)
    if (pr.pair % 10 == 0) CHECK(pr.outlier);

  HandEyeConfig plain = robust;
  plain.kernel = RobustKernel::none;
  const HandEyeResult least_squares = calibrateHandEye(pairs, configuredExtrinsic(), plain);
  CHECK(translationError(least_squares.T_robot_sensor, trueExtrinsic()) >
        3.0 * translationError(r.T_robot_sensor, trueExtrinsic()));
}

TEST_CASE("failed matches and pairs that barely move are rejected with a reason") {
  auto pairs = syntheticPairs(40, false, 4);
  pairs[3].sensor_valid = false;
  pairs[3].failure = "fitness 0.12 below 0.3";
  pairs[5].T_robot0_robot1 = pose(0.01, 0.0, 0.0, 0.0, 0.0, 0.3 * kDeg);
  const HandEyeResult r = calibrateHandEye(pairs, configuredExtrinsic(), configFor({}));
  REQUIRE(r.rejected.size() == 2);
  CHECK(r.rejected[0].pair == 3);
  CHECK_THAT(r.rejected[0].reason, Contains("fitness 0.12"));
  CHECK(r.rejected[1].pair == 5);
  CHECK_THAT(r.rejected[1].reason, Contains("too small"));
  CHECK(r.residuals.size() == 38);
}

TEST_CASE("too few usable pairs is an error that says how many") {
  auto pairs = syntheticPairs(12, false, 5);
  for (std::size_t i = 0; i < 4; ++i) pairs[i].sensor_valid = false;
  CHECK_THROWS_WITH(calibrateHandEye(pairs, configuredExtrinsic(), configFor({})),
                    Contains("only 8 usable motion pair(s) of 12") && Contains("at least 10"));
  CHECK_THROWS_AS(calibrateHandEye({}, configuredExtrinsic(), configFor({})), CalibrationError);
}

TEST_CASE("driving straight without turning cannot give the rotation") {
  std::vector<MotionPair> pairs;
  const Eigen::Isometry3d M = trueExtrinsic();
  for (int i = 0; i < 30; ++i) {
    MotionPair p;
    p.T_robot0_robot1 = pose(0.5, 0.0, 0.0, 0.0, 0.0, 0.0);
    p.T_sensor0_sensor1 = M.inverse() * p.T_robot0_robot1 * M;
    pairs.push_back(p);
  }
  CHECK_THROWS_WITH(calibrateHandEye(pairs, configuredExtrinsic(), configFor({})), Contains("drive turns"));
}

TEST_CASE("directions are described in robot-frame words") {
  tslam::geometry::Vector6d d = tslam::geometry::Vector6d::Zero();
  d[2] = -1.0;
  CHECK(describeDirection(d) == "translation along robot z (vertical offset)");
  d.setZero();
  d[5] = 1.0;
  CHECK(describeDirection(d) == "rotation about robot z (yaw)");
  d << 0.7071, 0, 0, 0, 0.7071, 0;
  CHECK_THAT(describeDirection(d), Contains("tx") && Contains("ry"));
}

TEST_CASE("samples are paired with the next one the reference moved enough from") {
  // 0.1 m steps forward, then turning on the spot in 2 deg steps.
  std::vector<Eigen::Isometry3d> T_world_robot;
  for (int i = 0; i <= 7; ++i) T_world_robot.push_back(pose(0.1 * i, 0, 0, 0, 0, 0));
  for (int i = 1; i <= 6; ++i) T_world_robot.push_back(pose(0.7, 0, 0, 0, 0, 2.0 * i * kDeg));
  const auto pairs = pairByMotion(T_world_robot, PairGap{0.25, 5.0});
  using P = std::pair<std::size_t, std::size_t>;
  // 0.3 m (0->3, 3->6), then 6->10: 0.1 m and 6 deg, then 10->13: 6 deg.
  CHECK(pairs == std::vector<P>{{0, 3}, {3, 6}, {6, 10}, {10, 13}});
  const MotionPair p =
      referenceMotion(hal::timeFromSeconds(1.0), T_world_robot[3], hal::timeFromSeconds(2.0), T_world_robot[6]);
  CHECK((p.T_robot0_robot1.translation() - Eigen::Vector3d(0.3, 0, 0)).norm() < 1e-12);
  CHECK(p.t1 - p.t0 == hal::fromSeconds(1.0));
  CHECK(pairByMotion({}, PairGap{}).empty());
}

TEST_CASE("pose noise is zero-mean with the given per-axis sigma") {
  std::mt19937 rng(11);
  double sum_x = 0, sum_x2 = 0, sum_yaw2 = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d T = withPoseNoise(Eigen::Isometry3d::Identity(), 0.003, 0.05, rng);
    sum_x += T.translation().x();
    sum_x2 += T.translation().x() * T.translation().x();
    const double yaw = tslam::geometry::logSO3(T.linear()).z() / kDeg;
    sum_yaw2 += yaw * yaw;
  }
  CHECK(std::abs(sum_x / n) < 3 * 0.003 / std::sqrt(n));
  CHECK(std::sqrt(sum_x2 / n) == Approx(0.003).epsilon(0.05));
  CHECK(std::sqrt(sum_yaw2 / n) == Approx(0.05).epsilon(0.05));
}
