// The filter on synthetic data with known truth: a robot driving a constant
// body twist (a circle) on a flat floor, started tilted, with a biased gyro.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "tslam/geometry/rotation.hpp"
#include "tslam/estimation/ekf.hpp"
#include "tslam/estimation/odometry.hpp"

using namespace tslam;
using namespace tslam::estimation;
using Catch::Contains;

namespace {

struct Truth {
  Eigen::Isometry3d T_odom_start = Eigen::Isometry3d::Identity();
  Vector6d twist;  // body (v, w), constant
  Eigen::Vector3d gyro_bias{0.004, -0.003, 0.002};
  Eigen::Isometry3d T_odom_robot(double t) const { return T_odom_start * geometry::expSE3(twist * t); }
};

Truth circleTruth() {
  Truth truth;
  truth.T_odom_start.linear() = geometry::rotationFromRpy(0.03, -0.02, 0.0);  // the filter starts believing 0, 0
  truth.twist << 1.0, 0.0, 0.0, 0.0, 0.0, 0.1;
  return truth;
}

// Interleaved 200 Hz IMU and 50 Hz wheel measurements from t = 0 to t_end.
struct Stream {
  std::vector<hal::ImuSample> imu;
  std::vector<WheelVelocity> wheel;
};

Stream synthesize(const Truth& truth, double t_end, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  // Returns a Vector3d, not the Eigen product expression: that would refer
  // to the temporary vector after it is destroyed.
  auto noise3 = [&](double sigma) -> Eigen::Vector3d { return Eigen::Vector3d(n(rng), n(rng), n(rng)) * sigma; };
  Stream s;
  const Eigen::Vector3d v = truth.twist.head<3>(), w = truth.twist.tail<3>();
  for (int i = 1; i * 0.005 <= t_end + 1e-9; ++i) {
    const double t = i * 0.005;
    hal::ImuSample imu;
    imu.stamp = hal::timeFromSeconds(t);
    imu.angular_velocity_rad_s = w + truth.gyro_bias + noise3(0.002);
    const Eigen::Matrix3d R = truth.T_odom_robot(t).linear();
    imu.linear_acceleration_m_s2 = R.transpose() * Eigen::Vector3d(0, 0, 9.80665) + w.cross(v) + noise3(0.03);
    s.imu.push_back(imu);
    if (i % 4 == 0) {
      WheelVelocity wv;
      wv.stamp = imu.stamp - hal::fromSeconds(0.0025);  // between IMU samples
      wv.interval = hal::fromSeconds(0.02);
      wv.covariance = Vector6d(1e-4, 1e-4, 4e-4, 1e-4, 1e-4, 1e-4).asDiagonal();
      wv.v_robot = v + Eigen::Vector3d(n(rng) * 0.01, n(rng) * 0.01, n(rng) * 0.02);
      wv.yaw_rate_rad_s = w.z() + n(rng) * 0.01;
      s.wheel.push_back(wv);
    }
  }
  return s;
}

// Feeds the stream in stamp order; wheel messages arrive `wheel_delay_s` late.
void feed(Ekf& ekf, const Stream& s, double wheel_delay_s = 0.0) {
  std::size_t k = 0;
  for (const auto& imu : s.imu) {
    while (k < s.wheel.size() && hal::toSeconds(s.wheel[k].stamp) + wheel_delay_s <= hal::toSeconds(imu.stamp) + 1e-9)
      REQUIRE(ekf.addWheel(s.wheel[k++]).outcome != Outcome::too_old);
    REQUIRE(ekf.addImu(imu).outcome != Outcome::too_old);
  }
  while (k < s.wheel.size()) ekf.addWheel(s.wheel[k++]);
}

Vector6d poseError(const PoseEstimate& estimate, const Eigen::Isometry3d& T_true) {
  return geometry::logSE3(T_true.inverse() * estimate.T_odom_robot);  // in the robot frame, as the covariance
}

double nees(const PoseEstimate& estimate, const Eigen::Isometry3d& T_true) {
  const Vector6d e = poseError(estimate, T_true);
  return e.dot(estimate.covariance.ldlt().solve(e));
}

EkfConfig testConfig() {
  EkfConfig c;
  c.gyro_noise_rad_s = 0.002;
  c.accel_noise_m_s2 = 0.03;
  c.gravity_unmodelled_accel_m_s2 = 0.05;
  c.accel_bias_sigma_m_s2 = 0.005;
  c.wheel_scale_sigma = c.wheel_lateral_sigma = c.wheel_yaw_sigma_rad_m = 1e-4;
  return c;
}

}  // namespace

TEST_CASE("EKF converges on synthetic data: tilt, gyro bias and a consistent pose") {
  const Truth truth = circleTruth();
  const Stream s = synthesize(truth, 30.0, 1);
  EkfConfig config = testConfig();
  config.pose_stream_capacity = s.imu.size();
  Ekf ekf(config);
  feed(ekf, s);
  const auto pose = ekf.latest();
  REQUIRE(pose);
  const Eigen::Isometry3d T_true = truth.T_odom_robot(30.0);
  const auto grav = ekf.status()[static_cast<std::size_t>(SensorId::gravity)];
  CHECK(grav.accepted > s.imu.size() / 2);
  CHECK(grav.gated == 0);
  CHECK(grav.rejected == 0);
  INFO(grav.last_rejection);
  // Roll and pitch learned from gravity (the start was 0.03 / -0.02 rad off).
  const Eigen::Vector3d up_est = pose->T_odom_robot.linear().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_true = T_true.linear().transpose() * Eigen::Vector3d::UnitZ();
  CHECK(std::acos(std::min(1.0, up_est.dot(up_true))) < 0.003);
  CHECK((ekf.gyroBias() - truth.gyro_bias).norm() < 1.5e-3);
  // The twist has converged without bias: its mean over the last 5 s. One
  // posterior alone carries the gyro's white noise (sigma ~0.002 rad/s here);
  // it must lie within 3 sigma of the filter's own covariance.
  const std::vector<PoseEstimate> poses = ekf.takeNewPoses();
  REQUIRE(poses.size() == s.imu.size());
  Eigen::Vector3d v_mean = Eigen::Vector3d::Zero(), w_mean = Eigen::Vector3d::Zero();
  const std::size_t last_5s = 1000;
  for (std::size_t i = poses.size() - last_5s; i < poses.size(); ++i) {
    v_mean += poses[i].v_robot / static_cast<double>(last_5s);
    w_mean += poses[i].w_robot / static_cast<double>(last_5s);
  }
  CHECK(v_mean.x() == Approx(1.0).margin(0.01));
  CHECK(w_mean.z() == Approx(0.1).margin(0.003));
  const Eigen::MatrixXd P = ekf.stateCovariance();
  CHECK(std::abs(pose->v_robot.x() - 1.0) < 3.0 * std::sqrt(P(6, 6)));
  CHECK(std::abs(pose->w_robot.z() - 0.1) < 3.0 * std::sqrt(P(11, 11)));
  // 30 m driven: the position error is small and the covariance honest.
  CHECK(poseError(*pose, T_true).head<3>().norm() < 0.5);
  CHECK(nees(*pose, T_true) < 22.46);  // chi-square(6) 0.999
  const auto status = ekf.status();
  CHECK(status[static_cast<std::size_t>(SensorId::wheel)].accepted == s.wheel.size());
  CHECK(status[static_cast<std::size_t>(SensorId::gyro)].accepted == s.imu.size());
}

TEST_CASE("EKF gate rejects an injected wheel outlier and counts it") {
  const Truth truth = circleTruth();
  const Stream s = synthesize(truth, 3.0, 2);
  Ekf ekf(testConfig());
  feed(ekf, s);
  const auto before = ekf.latest();
  WheelVelocity outlier = s.wheel.back();
  outlier.stamp += hal::fromSeconds(0.01);
  outlier.v_robot.x() = 3.0;  // the robot drives at 1 m/s
  const UpdateResult r = ekf.addWheel(outlier);
  CHECK(r.outcome == Outcome::gated);
  CHECK(r.mahalanobis2 > 22.46);
  CHECK_THAT(r.reason, Contains("Mahalanobis"));
  const auto wheel = ekf.status()[static_cast<std::size_t>(SensorId::wheel)];
  CHECK(wheel.gated == 1);
  CHECK_THAT(wheel.last_rejection, Contains("Mahalanobis"));
  CHECK(ekf.latest()->v_robot.x() == Approx(before->v_robot.x()).margin(0.01));
}

TEST_CASE("EKF marks a silent sensor stale, and fresh again when it resumes") {
  const Truth truth = circleTruth();
  const Stream s = synthesize(truth, 4.0, 3);
  Ekf ekf(testConfig());
  std::size_t k = 0;
  auto wheel_status = [&] { return ekf.status()[static_cast<std::size_t>(SensorId::wheel)]; };
  bool stale_seen = false;
  for (const auto& imu : s.imu) {
    const double t = hal::toSeconds(imu.stamp);
    const bool silent = t > 1.0 && t < 2.5;
    while (k < s.wheel.size() && s.wheel[k].stamp <= imu.stamp) {
      if (!silent) ekf.addWheel(s.wheel[k]);
      ++k;
    }
    ekf.addImu(imu);
    if (t > 1.0 + 0.5 + 0.05 && t < 2.5) stale_seen = stale_seen || wheel_status().stale;
    if (t > 0.1 && t < 1.0) REQUIRE_FALSE(wheel_status().stale);
  }
  CHECK(stale_seen);
  CHECK_FALSE(wheel_status().stale);
  CHECK(ekf.status()[static_cast<std::size_t>(SensorId::vo)].stale);  // enabled, never heard from
}

TEST_CASE("EKF: late measurements inside the window give the same result as in-order ones") {
  const Truth truth = circleTruth();
  const Stream s = synthesize(truth, 5.0, 4);
  Ekf in_order(testConfig()), late(testConfig());
  feed(in_order, s);
  feed(late, s, 0.12);  // every wheel message 120 ms late, re-filtered into place
  CHECK(late.refilteredMeasurements() > 0);
  const auto a = in_order.latest(), b = late.latest();
  REQUIRE(a);
  REQUIRE(b);
  CHECK((a->T_odom_robot.translation() - b->T_odom_robot.translation()).norm() < 1e-9);
  CHECK((a->covariance - b->covariance).norm() < 1e-12);
  // Counters are net of re-filtering.
  CHECK(late.status()[0].accepted == in_order.status()[0].accepted);
  // Older than the window: rejected, not applied at the wrong time.
  WheelVelocity stale = s.wheel[s.wheel.size() / 2];
  stale.stamp = s.imu.back().stamp - hal::fromSeconds(0.5);
  Ekf fresh(testConfig());
  for (const auto& imu : s.imu) fresh.addImu(imu);
  const UpdateResult r = fresh.addWheel(stale);
  CHECK(r.outcome == Outcome::too_old);
  CHECK_THAT(r.reason, Contains("reorder window"));
}

TEST_CASE("EKF rejects NaN, time going backwards and zero-length intervals with a reason") {
  Ekf ekf(testConfig());
  hal::ImuSample imu;
  imu.stamp = hal::timeFromSeconds(1.0);
  imu.linear_acceleration_m_s2 = {0, 0, 9.80665};
  REQUIRE(ekf.addImu(imu).ok());
  hal::ImuSample nan = imu;
  nan.stamp = hal::timeFromSeconds(1.005);
  nan.angular_velocity_rad_s.x() = std::numeric_limits<double>::quiet_NaN();
  UpdateResult r = ekf.addImu(nan);
  CHECK(r.outcome == Outcome::invalid);
  CHECK_THAT(r.reason, Contains("NaN"));
  hal::ImuSample back = imu;
  back.stamp = hal::timeFromSeconds(0.99);
  r = ekf.addImu(back);
  CHECK(r.outcome == Outcome::time_backwards);
  CHECK_THAT(r.reason, Contains("backwards"));
  r = ekf.addImu(imu);  // the same stamp again
  CHECK(r.outcome == Outcome::invalid);
  CHECK_THAT(r.reason, Contains("zero-length"));
  VoIncrement vo;
  vo.stamp_from = vo.stamp = hal::timeFromSeconds(1.0);
  r = ekf.addVo(vo);
  CHECK(r.outcome == Outcome::invalid);
  CHECK_THAT(r.reason, Contains("zero-length"));
  WheelVelocity wheel;
  wheel.stamp = hal::timeFromSeconds(1.01);
  wheel.covariance(2, 2) = std::numeric_limits<double>::infinity();
  r = ekf.addWheel(wheel);
  CHECK(r.outcome == Outcome::invalid);
  CHECK(ekf.status()[static_cast<std::size_t>(SensorId::gyro)].rejected == 3);
  CHECK(ekf.latest()->T_odom_robot.matrix().allFinite());
}

TEST_CASE("EKF pose stream at the IMU rate and queries at any time in the window") {
  const Truth truth = circleTruth();
  const Stream s = synthesize(truth, 2.0, 5);
  EkfConfig config = testConfig();
  config.pose_stream_capacity = 100;  // fewer than the 400 IMU samples: the newest are kept
  Ekf ekf(config);
  feed(ekf, s);
  const std::vector<PoseEstimate> stream = ekf.takeNewPoses();
  REQUIRE(stream.size() == 100);
  CHECK(stream.back().stamp == s.imu.back().stamp);
  CHECK(stream.front().stamp == s.imu[s.imu.size() - 100].stamp);
  CHECK(ekf.takeNewPoses().empty());
  // The cheap accessor is the latest posterior without its covariance.
  const auto cheap = ekf.latestPoseTwist();
  REQUIRE(cheap);
  CHECK(cheap->stamp == ekf.latest()->stamp);
  CHECK(cheap->T_odom_robot.isApprox(ekf.latest()->T_odom_robot, 1e-15));
  CHECK(cheap->w_robot == ekf.latest()->w_robot);
  // Without a capacity there is no stream at all.
  Ekf unstreamed(testConfig());
  feed(unstreamed, s);
  CHECK(unstreamed.takeNewPoses().empty());
  // Between two IMU samples: interpolated, close to the truth.
  const hal::Time t = hal::timeFromSeconds(1.0025);
  const auto mid = ekf.poseAt(t);
  REQUIRE(mid);
  CHECK(mid->stamp == t);
  const auto a = ekf.poseAt(hal::timeFromSeconds(1.0)), b = ekf.poseAt(hal::timeFromSeconds(1.005));
  const Eigen::Vector3d halfway = 0.5 * (a->T_odom_robot.translation() + b->T_odom_robot.translation());
  CHECK((mid->T_odom_robot.translation() - halfway).norm() < 1e-9);
  CHECK((mid->T_odom_robot.translation() - truth.T_odom_robot(1.0025).translation()).norm() < 0.05);
  // Slightly past the newest: predicted; far past or before the start: none.
  const auto ahead = ekf.poseAt(s.imu.back().stamp + hal::fromSeconds(0.05));
  REQUIRE(ahead);
  CHECK(ahead->T_odom_robot.translation().x() > ekf.latest()->T_odom_robot.translation().x());
  CHECK_FALSE(ekf.poseAt(s.imu.back().stamp + hal::fromSeconds(1.0)));
  CHECK_FALSE(ekf.poseAt(hal::timeFromSeconds(0.0)));
}

TEST_CASE("Odometry front end: encoder ticks and IMU messages drive the filter") {
  EstimationConfig config;
  config.kinematics.ticks_per_revolution = 1000;
  Odometry odometry(config);
  hal::EncoderTicks ticks;
  ticks.wheel_count = 4;
  double t = 0.0;
  std::int64_t count = 0;
  for (int i = 0; i <= 100; ++i, t += 0.02, count += 16) {  // 16 ticks / 20 ms ~ 0.5 m/s
    ticks.stamp = hal::timeFromSeconds(t);
    ticks.position_ticks.fill(count);
    const ProcessResult r = odometry.process(ticks);
    if (i == 0) CHECK_THAT(r.reason, Contains("first encoder message"));
    hal::ImuSample imu;
    imu.stamp = ticks.stamp + hal::fromSeconds(0.001);
    imu.linear_acceleration_m_s2 = {0, 0, 9.80665};
    CHECK(odometry.process(imu).used);
  }
  const auto pose = odometry.poseAt(hal::timeFromSeconds(2.0));
  REQUIRE(pose);
  const double speed = 16 * 2 * 3.14159265358979 * 0.1 / 1000 / 0.02;
  CHECK(pose->T_odom_robot.translation().x() == Approx(2.0 * speed).epsilon(0.05));
  ticks.stamp = hal::timeFromSeconds(t - 0.02);  // same stamp as the last one
  CHECK_THAT(odometry.process(ticks).reason, Contains("zero-length interval"));
  CHECK(odometry.process(hal::RadiationReading{}).reason == "not an odometry stream");
}

namespace {

// VO increments at 10 Hz along the truth with a bias per metre driven (the
// simulator's VO has one: docs/estimation.md) and white noise matching the
// covariance they report.
std::vector<VoIncrement> biasedVo(const Truth& truth, const EkfConfig& config, const Vector6d& bias_per_m, double t_end,
                                  std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Isometry3d T_robot_camera = geometry::poseFromXyzRpy(config.camera_xyz_rpy_robot);
  const Vector6d sigma_robot(0.001, 0.001, 0.001, 2e-4, 2e-4, 2e-4);  // per 0.1 s increment
  const Matrix6d Ad_camera_robot = geometry::adjointSE3(T_robot_camera.inverse());
  const Matrix6d covariance_camera =
      Ad_camera_robot * Matrix6d(sigma_robot.cwiseAbs2().asDiagonal()) * Ad_camera_robot.transpose();
  const double dt = 0.1, forward_m_s = truth.twist.x();
  std::vector<VoIncrement> out;
  for (int i = 1; i * dt <= t_end + 1e-9; ++i) {
    Vector6d noise;
    for (int k = 0; k < 6; ++k) noise(k) = n(rng) * sigma_robot(k);
    const Eigen::Isometry3d T_r1_r2 = geometry::expSE3((truth.twist + bias_per_m * forward_m_s) * dt) * geometry::expSE3(noise);
    VoIncrement vo;
    vo.stamp_from = hal::timeFromSeconds((i - 1) * dt + 0.001);
    vo.stamp = hal::timeFromSeconds(i * dt + 0.001);
    vo.T_from_to_camera = T_robot_camera.inverse() * T_r1_r2 * T_robot_camera;
    vo.covariance = covariance_camera;
    out.push_back(vo);
  }
  return out;
}

// Feeds wheel, VO and IMU messages in stamp order; after_imu(t) runs after
// each IMU sample. Returns how many VO increments were accepted.
template <typename AfterImu>
std::size_t feedWithVo(Ekf& ekf, const Stream& s, const std::vector<VoIncrement>& vo, AfterImu after_imu) {
  std::size_t w = 0, v = 0, accepted = 0;
  for (const auto& imu : s.imu) {
    while (w < s.wheel.size() && s.wheel[w].stamp <= imu.stamp) ekf.addWheel(s.wheel[w++]);
    while (v < vo.size() && vo[v].stamp <= imu.stamp) accepted += ekf.addVo(vo[v++]).outcome == Outcome::accepted;
    ekf.addImu(imu);
    after_imu(hal::toSeconds(imu.stamp));
  }
  return accepted;
}

// Mean pose NEES at 1 Hz after 10 s of wheel, IMU and biased VO (200 m).
double meanNeesWithBiasedVo(const EkfConfig& config) {
  const Truth truth = circleTruth();
  const double t_end = 200.0;
  const Stream s = synthesize(truth, t_end, 7);
  Vector6d bias_per_m;
  // Scale, direction, pitch and yaw (0.34 deg/m: what makes a white model overconfident).
  bias_per_m << -0.01, 0.01, -0.01, 0.0, -0.002, 0.006;
  const std::vector<VoIncrement> vo = biasedVo(truth, config, bias_per_m, t_end, 8);
  Ekf ekf(config);
  double sum = 0;
  int samples = 0;
  feedWithVo(ekf, s, vo, [&](double t) {
    if (t > 10.0 && std::abs(t - std::round(t)) < 1e-6) {
      sum += nees(*ekf.latest(), truth.T_odom_robot(t));
      ++samples;
    }
  });
  return sum / samples;
}

}  // namespace

TEST_CASE("EKF with VO bias states stays consistent on biased VO, a white VO model is overconfident") {
  EkfConfig config = testConfig();
  // Wheels calibrated as the simulator's (0.5 % per wheel): they cannot
  // contradict VO's scale and direction.
  config.wheel_scale_sigma = config.wheel_lateral_sigma = 0.0025;
  config.wheel_yaw_sigma_rad_m = 0.005;
  config.vo_fuse.fill(true);  // the yaw bias is the one a white model is most overconfident in
  const double with_bias_states = meanNeesWithBiasedVo(config);
  config.vo_bias_translation_sigma = config.vo_bias_rotation_sigma_rad_m = 0.0;
  config.vo_bias_translation_walk = config.vo_bias_rotation_walk_rad_m = 0.0;
  const double white = meanNeesWithBiasedVo(config);
  INFO("mean NEES with VO bias states " << with_bias_states << ", white VO " << white);
  CHECK(with_bias_states < 14.449);  // chi-square(6) 95 % upper bound
  CHECK(white > 3 * 14.449);
}

namespace {

// Final pose of wheel + IMU + VO over 60 s of the circle, VO with a yaw-rate
// bias of `vo_yaw_bias_rad_m` per metre driven.
PoseEstimate finalPoseWithVoYawBias(const EkfConfig& config, double vo_yaw_bias_rad_m) {
  const Truth truth = circleTruth();
  const double t_end = 60.0;
  const Stream s = synthesize(truth, t_end, 7);
  Vector6d bias_per_m = Vector6d::Zero();
  bias_per_m(5) = vo_yaw_bias_rad_m;
  // Ending one frame early: every increment is fed before the last IMU sample.
  const std::vector<VoIncrement> vo = biasedVo(truth, config, bias_per_m, t_end - 0.1, 8);
  Ekf ekf(config);
  REQUIRE(feedWithVo(ekf, s, vo, [](double) {}) == vo.size());  // none gated: the gap is the fusion's, not the gate's
  return *ekf.latest();
}

}  // namespace

TEST_CASE("EKF fuses only the VO twist components vo_fuse selects") {
  EkfConfig config = testConfig();
  config.vo_bias_translation_sigma = config.vo_bias_rotation_sigma_rad_m = 0.0;  // white VO: its yaw pulls hardest
  config.vo_bias_translation_walk = config.vo_bias_rotation_walk_rad_m = 0.0;
  config.vo_fuse.fill(true);
  const double bias_rad_m = 0.003;  // 0.17 deg per metre
  auto yawGap = [&] {
    const Eigen::Isometry3d unbiased = finalPoseWithVoYawBias(config, 0.0).T_odom_robot;
    const Eigen::Isometry3d biased = finalPoseWithVoYawBias(config, bias_rad_m).T_odom_robot;
    return std::abs(geometry::logSO3(unbiased.linear().transpose() * biased.linear()).z());
  };
  const double fused = yawGap();
  config.vo_fuse = {true, true, true, true, true, false};
  const double dropped = yawGap();
  INFO("final yaw moved by VO's yaw bias: " << fused << " rad fused, " << dropped << " rad with wz dropped");
  CHECK(fused > 0.01);
  CHECK(dropped < 1e-4);
  config.vo_fuse.fill(false);
  const Truth truth = circleTruth();
  Ekf ekf(config);
  const VoIncrement vo = biasedVo(truth, config, Vector6d::Zero(), 0.1, 1).front();
  CHECK_THAT(ekf.addVo(vo).reason, Contains("no twist component fused"));
}
