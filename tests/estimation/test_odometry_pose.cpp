// Odometry poses (hal::OdometryPose, a CARMEN ODOM stream) as the EKF's only
// input: no IMU, no encoders. A robot drives a constant twist in the plane;
// the base controller's poses are sampled at 10 Hz with small noise.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "tslam/estimation/odometry.hpp"
#include "tslam/estimation/odometry_pose.hpp"

using namespace tslam;
using namespace tslam::estimation;
using Catch::Contains;

namespace {

Eigen::Isometry3d planarPose(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0.0);
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

// The log's odometry frame is not the filter's: the base started at (5, -2, 1 rad).
const Eigen::Isometry3d kT_log_start = planarPose(5.0, -2.0, 1.0);

// 0.5 m/s forward turning at 0.2 rad/s: an arc, in the filter's odom frame.
Eigen::Isometry3d truthAt(double t) {
  Vector6d twist;
  twist << 0.5, 0.0, 0.0, 0.0, 0.0, 0.2;
  return geometry::expSE3(twist * t);
}

hal::OdometryPose odometryAt(double t, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Isometry3d T = truthAt(t);
  hal::OdometryPose pose;
  pose.stamp = hal::timeFromSeconds(t);
  const double yaw = std::atan2(T.linear()(1, 0), T.linear()(0, 0));
  pose.T_odom_robot =
      kT_log_start * planarPose(T.translation().x() + 5e-4 * n(rng), T.translation().y() + 5e-4 * n(rng), yaw);
  return pose;
}

}  // namespace

TEST_CASE("odometry poses alone drive the EKF: pose follows the increments, level, sensors without IMU") {
  EstimationConfig config;
  Odometry odometry(config);
  std::mt19937 rng(3);
  ProcessResult first = odometry.process(hal::SensorMessage{odometryAt(0.0, rng)});
  CHECK_FALSE(first.used);
  CHECK(first.stream == "odometry");
  CHECK_THAT(first.reason, Contains("reference"));
  CHECK_FALSE(odometry.poseAt(hal::timeFromSeconds(0.0)));  // nothing measured yet
  for (int i = 1; i <= 300; ++i) {
    const auto r = odometry.process(hal::SensorMessage{odometryAt(0.1 * i, rng)});
    INFO("message " << i << ": " << r.reason);
    REQUIRE(r.used);
  }
  // 30 s, 15 m of arc. The filter integrates the mean twist of each
  // interval, so it trails by at most one interval (5 cm) plus noise.
  const auto pose = odometry.poseAt(hal::timeFromSeconds(30.0));
  REQUIRE(pose);
  const Eigen::Isometry3d error = truthAt(30.0).inverse() * pose->T_odom_robot;
  CHECK(error.translation().norm() < 0.08);
  CHECK(Eigen::AngleAxisd(error.linear()).angle() < 0.03);
  CHECK(std::abs(pose->T_odom_robot.translation().z()) < 1e-3);
  CHECK(pose->T_odom_robot.linear().col(2).z() > std::cos(1e-3));
  CHECK(pose->v_robot.x() == Approx(0.5).margin(0.02));
  CHECK(pose->w_robot.z() == Approx(0.2).margin(0.02));
  // Poses between odometry messages are interpolated.
  CHECK(odometry.poseAt(hal::timeFromSeconds(27.05)));  // within the pose window

  const auto status = odometry.ekf().status();
  const auto& odo = status[static_cast<std::size_t>(SensorId::odometry)];
  CHECK(odo.accepted == 300);
  CHECK(odo.gated == 0);
  CHECK_FALSE(odo.stale);
  CHECK(status[static_cast<std::size_t>(SensorId::gyro)].stale);  // enabled, never heard from: reported, harmless
  CHECK(status[static_cast<std::size_t>(SensorId::gyro)].accepted == 0);
}

TEST_CASE("odometry pose differencing: noise grows with the increment, gaps restart, bad poses are refused") {
  OdometryPoseDifferencer differ;
  const auto sigma = [&](const Eigen::Isometry3d& T, int axis) {
    return std::sqrt(differ.incrementCovariance(T)(axis, axis));
  };
  CHECK(sigma(planarPose(0, 0, 0), 0) == Approx(0.002));
  CHECK(sigma(planarPose(1.0, 0, 0), 0) == Approx(0.052));
  CHECK(sigma(planarPose(0, 0, 0.5), 5) == Approx(0.002 + 0.025));
  CHECK(sigma(planarPose(1.0, 0, 0), 2) == Approx(0.002));  // out of plane: fixed

  hal::OdometryPose pose;
  pose.stamp = hal::timeFromSeconds(1.0);
  CHECK_FALSE(differ.update(pose).increment);
  pose.stamp = hal::timeFromSeconds(1.1);
  pose.T_odom_robot = planarPose(0.05, 0.0, 0.01);
  const auto step = differ.update(pose);
  REQUIRE(step.increment);
  CHECK(hal::toSeconds(step.increment->stamp - step.increment->stamp_from) == Approx(0.1));
  CHECK(step.increment->T_from_to_robot.translation().x() == Approx(0.05));

  CHECK_THAT(differ.update(pose).rejection, Contains("same stamp"));
  pose.stamp = hal::timeFromSeconds(3.0);  // 1.9 s later: a lost stream
  CHECK_THAT(differ.update(pose).rejection, Contains("gap"));
  pose.stamp = hal::timeFromSeconds(3.1);
  CHECK(differ.update(pose).increment);  // restarted from the pose after the gap
  pose.stamp = hal::timeFromSeconds(3.2);
  pose.T_odom_robot.translation().x() = std::nan("");
  CHECK_THAT(differ.update(pose).rejection, Contains("NaN"));
}

TEST_CASE("EKF refuses bad odometry increments and gates a jump") {
  Ekf ekf(EkfConfig{});
  OdometryIncrement m;
  m.stamp_from = hal::timeFromSeconds(1.0);
  m.stamp = hal::timeFromSeconds(1.0);
  CHECK(ekf.addOdometry(m).outcome == Outcome::invalid);
  m.stamp = hal::timeFromSeconds(1.1);
  m.covariance(0, 0) = 0.0;
  CHECK(ekf.addOdometry(m).outcome == Outcome::invalid);
  m.covariance = Matrix6d::Identity() * 1e-6;
  for (int i = 1; i <= 20; ++i) {  // standing still for 2 s
    m.stamp_from = hal::timeFromSeconds(0.1 * i);
    m.stamp = hal::timeFromSeconds(0.1 * (i + 1));
    REQUIRE(ekf.addOdometry(m).ok());
  }
  m.stamp_from = m.stamp;
  m.stamp = m.stamp + hal::fromSeconds(0.1);
  m.T_from_to_robot.translation().x() = 2.0;  // 20 m/s out of nowhere
  const auto jump = ekf.addOdometry(m);
  CHECK(jump.outcome == Outcome::gated);
  CHECK(ekf.status()[static_cast<std::size_t>(SensorId::odometry)].gated == 1);
  CHECK(ekf.latest()->T_odom_robot.translation().norm() < 0.01);
}
