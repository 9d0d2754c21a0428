#pragma once
// The first stage: an error-state Extended Kalman Filter fusing wheel
// odometry, the IMU (angular rate, gravity direction) and visual odometry
// into the pose of the robot in the open-chain `odom` frame.
//
// State (nominal / 27-dim error):
//   p_odom_robot (3)   position, odom frame          error: (rho, dtheta) together
//   R_odom_robot (3)   orientation                   an SE(3) right perturbation
//                      T_odom_robot Exp(rho, dtheta), rho in the robot frame
//   v_robot      (3)   linear velocity, robot frame  error: additive
//   w_robot      (3)   angular velocity, robot frame error: additive
//   b_gyro       (3)   gyro bias, robot frame        error: additive
//   b_accel      (3)   accelerometer bias, robot frame
//   wheel_calib  (3)   wheel calibration errors proportional to forward
//                      speed: (vx scale, vy per vx, wz per vx). Per-wheel
//                      radius errors are systematic; as states they make the
//                      wheel-only covariance grow with distance as the error
//                      does, instead of an overconfident square root.
//   vo_bias      (6)   visual odometry's bias per metre driven forward:
//                      VO measures (v, w) + vo_bias vx. VO's increments carry
//                      a bias (scale, direction, pitch) that white noise
//                      cannot represent; a random walk over the distance.
// Motion model: constant body twist driven by white acceleration noise,
// random-walk biases, constant wheel calibration, VO bias a random walk
// over the distance driven. The odom frame is gravity-aligned (z up) with its
// origin at the start pose.
//
// Measurements (each counted, gated and timed out per sensor):
//   wheel   -> v_robot, w_robot, wheel_calib      (kinematics.hpp)
//   gyro    -> w_robot + b_gyro                   (IMU angular rate)
//   gravity -> R_odom_robot roll/pitch, b_accel   (IMU specific force, |f| near g,
//              minus the robot's acceleration differenced from v_robot)
//   vo      -> v_robot, w_robot, vo_bias          (differential: the relative
//              pose between two frames, divided by their interval, is the
//              mean body twist over it — robot_localization's "differential")
//   odometry -> v_robot, w_robot                  (differential, as vo: the
//              increment between two poses a base controller integrated,
//              CARMEN ODOM or nav_msgs/Odometry; odometry_pose.hpp)
// Without an IMU (a logged 2D laser robot) the filter runs on wheel or
// odometry-pose measurements alone: the prediction needs no IMU, and roll
// and pitch are then held by the platform's "no tilt rate" measurements.
//
// Out of order: every processed measurement and the posterior after it are
// kept for max(reorder_window_s, pose_window_s); a measurement older than
// the newest one (by at most reorder_window_s) is inserted at its time and
// everything after it is re-filtered.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "tslam/estimation/kinematics.hpp"
#include "tslam/geometry/lie.hpp"
#include "tslam/hal/messages.hpp"
#include "tslam/hal/time.hpp"

namespace tslam::estimation {

// One sensor's use by the filter.
struct SensorUse {
  bool enabled = true;
  // Squared Mahalanobis distance above which a measurement is rejected;
  // 0 disables the gate. Defaults are chi-square 0.999 quantiles of the
  // measurement's dimension.
  double gate_chi2 = 0.0;
  // No accepted measurement for this long (filter time): the sensor is stale.
  double timeout_s = 0.5;
};

struct EkfConfig {
  SensorUse wheel{true, 22.46, 0.5};     // dim 6
  SensorUse gyro{true, 16.27, 0.1};      // dim 3
  SensorUse gravity{true, 16.27, 0.5};   // dim 3
  SensorUse vo{true, 22.46, 2.0};        // dim 6
  SensorUse odometry{true, 22.46, 0.5};  // dim 6 (pose increments of a base controller)

  // IMU noise (the IMU's data sheet): white noise densities.
  double gyro_noise_rad_s = 0.005;      // per sample, each axis
  double gyro_bias_walk_rad_s2 = 1e-4;  // bias random walk, rad/s per sqrt(s)
  double gyro_bias_sigma_rad_s = 0.01;  // initial bias uncertainty
  // Gravity direction from the accelerometer: the sample is used only when
  // | |f| - g | is below this (the robot is not accelerating hard).
  double gravity_m_s2 = 9.80665;
  double accel_noise_m_s2 = 0.05;       // per sample, each axis
  double accel_bias_sigma_m_s2 = 0.03;  // initial bias uncertainty (sets the roll/pitch floor: sigma / g)
  double accel_bias_walk_m_s3 = 3e-4;   // bias random walk, m/s^2 per sqrt(s)
  double gravity_accel_tolerance_m_s2 = 0.5;
  // Extra specific-force doubt for unmodelled accelerations (m/s^2).
  double gravity_unmodelled_accel_m_s2 = 0.3;
  // The robot's own acceleration, differenced from the velocity estimate
  // over this window, is removed from the specific force (s).
  double gravity_accel_window_s = 0.2;
  // Orientation of the IMU on the robot (roll, pitch, yaw in rad, applied
  // as R = Rz(yaw) Ry(pitch) Rx(roll)): R_robot_imu.
  std::vector<double> imu_rpy_robot_rad{0.0, 0.0, 0.0};

  // Initial uncertainty of the wheel calibration states. For a mecanum
  // platform with independent per-wheel radius errors of sigma e: vx scale
  // and vy-per-vx e/2, wz-per-vx e/(wheelbase + track). Default: e = 0.5 %.
  double wheel_scale_sigma = 0.0025;
  double wheel_lateral_sigma = 0.0025;
  double wheel_yaw_sigma_rad_m = 0.005;

  // Motion model: white-noise accelerations driving the body twist.
  double linear_accel_noise_m_s2 = 1.0;     // per sqrt(s), each axis
  double angular_accel_noise_rad_s2 = 1.0;  // per sqrt(s), each axis

  // Visual odometry: camera pose on the robot, T_robot_camera as x, y, z
  // (m), roll, pitch, yaw (rad). Default: 0.35 m ahead, 0.55 m up, looking
  // forward (camera z = robot x, camera x = -robot y, camera y = -robot z).
  std::vector<double> camera_xyz_rpy_robot{0.35, 0.0, 0.55, -1.5707963267948966, 0.0, -1.5707963267948966};
  double vo_covariance_scale = 1.0;  // multiplies the VO covariance (trust knob)
  // Which components of VO's mean body twist (vx, vy, vz, wx, wy, wz in the
  // robot frame) the filter fuses, as robot_localization's per-sensor
  // booleans; the others are dropped from the update (their rows, not just
  // their weight). The gate applies to the fused rows. Yaw rate is not fused
  // by default: VO's yaw error is correlated over tens of metres along PnP's
  // rotation-translation ambiguity, which the bias states cannot hold, and
  // over a long run it misleads the gyro bias (figures with and without it:
  // docs/benchmarks.md, Estimation).
  std::array<bool, 6> vo_fuse{true, true, true, true, true, false};
  // VO bias per metre driven forward, (translation, rotation): VO measures
  // the mean twist (v, w) + vo_bias * vx. Initial sigmas, and a random walk
  // per square root of the distance driven (the bias follows the scene).
  // Measured on the simulator: docs/estimation.md. All four 0: a white VO.
  double vo_bias_translation_sigma = 0.01;      // relative (m per m), each axis
  double vo_bias_rotation_sigma_rad_m = 0.003;  // rad per m, each axis
  double vo_bias_translation_walk = 1e-3;       // per sqrt(m driven)
  double vo_bias_rotation_walk_rad_m = 3e-4;    // rad/m per sqrt(m driven)

  // Initial uncertainty at the start pose (odom origin): roll/pitch are
  // learned from gravity, position and yaw are defined as zero.
  double initial_attitude_sigma_rad = 0.05;
  double initial_velocity_sigma_m_s = 1.0;  // the robot may already be moving

  double reorder_window_s = 0.3;  // how late a measurement may arrive
  double pose_window_s = 5.0;     // how far back poseAt() answers
  // Posteriors after IMU samples kept for takeNewPoses() (the IMU-rate pose
  // stream), oldest dropped first; 0: no stream (poseAt() still answers).
  std::size_t pose_stream_capacity = 0;
  double max_extrapolation_s = 0.1;  // how far past the newest measurement poseAt() predicts
  double max_predict_step_s = 0.01;  // prediction sub-step
};

// The filter's pose and body twist at a time, without the covariance.
struct PoseTwist {
  hal::Time stamp{};
  Eigen::Isometry3d T_odom_robot = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_robot = Eigen::Vector3d::Zero();  // m/s, robot frame
  Eigen::Vector3d w_robot = Eigen::Vector3d::Zero();  // rad/s, robot frame
};

// A pose out of the filter. covariance is of the right perturbation
// T_odom_robot * Exp(xi), xi = (translation, rotation), both in the robot frame.
struct PoseEstimate : PoseTwist {
  Matrix6d covariance = Matrix6d::Zero();
};

// Relative motion of the robot between two odometry poses of its base
// controller (robot frame); odometry_pose.hpp makes these from hal::OdometryPose.
struct OdometryIncrement {
  hal::Time stamp_from{};
  hal::Time stamp{};                                                  // the later pose: the measurement's time
  Eigen::Isometry3d T_from_to_robot = Eigen::Isometry3d::Identity();  // robot(from) <- robot(to)
  Matrix6d covariance = Matrix6d::Identity();                         // right perturbation, (translation, rotation)
};

// Relative motion from visual odometry between two camera frames.
struct VoIncrement {
  hal::Time stamp_from{};
  hal::Time stamp{};                                                   // the later frame: the measurement's time
  Eigen::Isometry3d T_from_to_camera = Eigen::Isometry3d::Identity();  // camera(from) <- camera(to)
  Matrix6d covariance = Matrix6d::Identity();                          // right perturbation, (translation, rotation)
};

enum class SensorId : std::uint8_t { wheel, gyro, gravity, vo, odometry };
inline constexpr std::size_t kSensorCount = 5;
const char* toString(SensorId id) noexcept;

enum class Outcome : std::uint8_t {
  accepted,
  gated,           // Mahalanobis distance above the gate
  disabled,        // sensor switched off in the configuration
  skipped,         // not applicable now (e.g. accelerating: no gravity update)
  invalid,         // NaN/Inf, zero-length or negative interval
  time_backwards,  // not after the previous message of the same stream
  too_old,         // older than the reorder window
};
const char* toString(Outcome outcome) noexcept;

struct UpdateResult {
  Outcome outcome = Outcome::accepted;
  std::string reason;       // why, for anything but accepted
  double mahalanobis2 = 0;  // squared Mahalanobis distance (when computed)
  bool ok() const noexcept { return outcome == Outcome::accepted; }
};

struct SensorStatus {
  SensorId id = SensorId::wheel;
  bool enabled = true;
  bool stale = false;  // enabled and no accepted measurement within timeout_s
  std::optional<hal::Time> last_accepted;
  std::uint64_t accepted = 0;
  std::uint64_t gated = 0;     // gate rejections (net of re-filtering)
  std::uint64_t rejected = 0;  // invalid / time_backwards / too_old
  std::string last_rejection;
};

class Ekf {
 public:
  explicit Ekf(EkfConfig config, Eigen::Isometry3d T_odom_robot_start = Eigen::Isometry3d::Identity());
  ~Ekf();
  Ekf(Ekf&&) noexcept;
  Ekf& operator=(Ekf&&) noexcept;

  UpdateResult addWheel(const WheelVelocity& wheel);
  UpdateResult addImu(const hal::ImuSample& imu);  // gyro, then gravity
  UpdateResult addVo(const VoIncrement& vo);
  UpdateResult addOdometry(const OdometryIncrement& odometry);

  // Pose at any time in [oldestTime(), newestTime() + max_extrapolation_s],
  // interpolated between posteriors (or predicted past the newest).
  std::optional<PoseEstimate> poseAt(hal::Time t) const;
  std::optional<PoseEstimate> latest() const;
  // The newest posterior's pose and twist only: no covariance is formed
  // (cheap enough for every message).
  std::optional<PoseTwist> latestPoseTwist() const;
  std::optional<hal::Time> oldestTime() const;
  std::optional<hal::Time> newestTime() const;

  // The pose stream at the IMU rate: the posterior after each IMU sample
  // processed since the last call (in time order), at most
  // pose_stream_capacity of the newest; always empty when that is 0.
  std::vector<PoseEstimate> takeNewPoses();

  // Per sensor; stale judged at the filter's newest time.
  std::array<SensorStatus, kSensorCount> status() const;
  std::uint64_t refilteredMeasurements() const noexcept;
  // Full error-state covariance (27x27, order as above) and the biases and
  // wheel calibration (for diagnostics).
  Eigen::MatrixXd stateCovariance() const;
  Eigen::Vector3d gyroBias() const;
  Eigen::Vector3d accelBias() const;
  Eigen::Vector3d wheelCalibration() const;
  Vector6d voBias() const;  // (translation, rotation) per metre driven forward
  const EkfConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tslam::estimation
