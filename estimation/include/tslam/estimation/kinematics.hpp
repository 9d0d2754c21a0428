#pragma once
// Wheel odometry: cumulative encoder ticks -> body velocity of the robot,
// for a 4-wheel mecanum (omnidirectional) or a differential platform.
//
// Wheel order in hal::EncoderTicks::position_ticks:
//   mecanum (4 wheels):      front-left, front-right, rear-left, rear-right
//   differential (2 wheels): left, right
//   differential (4 wheels, skid steer): front-left, front-right, rear-left, rear-right
// Positive ticks drive the robot forward (+x).
//
// Slip: whenever the wheels over-determine the motion (mecanum: 4 speeds for
// 3 degrees of freedom; skid steer: two wheels per side) the part of the wheel
// speeds no rigid motion explains is the slip residual; it raises the
// measurement covariance, so the filter leans on the other sensors, and
// corrects the forward speed (correct_slip_speed).
#include <Eigen/Core>
#include <optional>
#include <string>

#include "tslam/geometry/lie.hpp"
#include "tslam/hal/messages.hpp"

namespace tslam::estimation {

// The geometry core's 6-vector types, the only ones the estimation module uses.
using geometry::Matrix6d;
using geometry::Vector6d;

enum class Platform { mecanum, differential };

struct KinematicsConfig {
  Platform platform = Platform::mecanum;
  double wheel_radius_m = 0.1;          // rolling radius of every wheel
  double track_width_m = 0.5;           // lateral distance between left and right wheel centres
  double wheelbase_m = 0.5;             // longitudinal distance between front and rear axles (mecanum, skid steer)
  double ticks_per_revolution = 4096.;  // encoder counts per wheel revolution (after gearing)
  // Measurement noise of the body velocity, per unit of speed plus a floor.
  double velocity_sigma_m_s = 0.01;        // floor, each of vx, vy
  double velocity_sigma_per_m_s = 0.005;   // grows with |v| (vibration, wheel contact; radius errors are EKF states)
  double yaw_rate_sigma_rad_s = 0.01;      // floor of wz
  double yaw_rate_sigma_per_rad_s = 0.03;  // grows with |wz|
  // Differential platforms cannot move sideways or vertically: this sigma is
  // the (small) doubt on vy = 0; every platform uses it for vz = 0.
  double constraint_sigma_m_s = 0.02;
  // Doubt on roll and pitch rates being zero (floor slope changes are slow).
  double tilt_rate_sigma_rad_s = 0.05;
  // Slip residual (m/s) up to which wheels count as consistent. Above it the
  // velocity sigmas grow by slip_sigma_gain times the twist error the residual
  // means when one wheel slips (slipTwistError). That error persists while
  // the wheel slips, for about slip_correlation_s, but the filter takes each
  // interval's noise as independent: the yaw-rate sigma is scaled by
  // sqrt(slip_correlation_s / interval), so that its white noise integrates
  // to the heading error of a bias over the episode. (The speed error of a
  // slip, a few centimetres over an episode, is left unscaled.)
  double slip_threshold_m_s = 0.02;
  double slip_sigma_gain = 1.0;
  double slip_correlation_s = 1.0;
  // A slipping wheel spins faster than it rolls (traction lost under drive
  // torque). One over-spinning wheel puts the same forward-speed error into
  // the solution whichever wheel it is (slipTwistError), so while all wheels
  // turn the same way a slipping interval's vx is corrected by it. Its
  // sideways speed and yaw rate depend on which wheel slips and are left to
  // the raised covariance. (A wheel locked under braking would under-spin:
  // this correction then doubles its error; turn it off on such a platform.)
  bool correct_slip_speed = true;
  // Intervals longer than this are not turned into a velocity (a gap in the
  // encoder stream, not a mean speed).
  double max_interval_s = 0.5;
};

// Body velocity (robot frame) measured by the wheels over an interval.
struct WheelVelocity {
  hal::Time stamp{};                                  // end of the interval: the measurement's time
  hal::Duration interval{};                           // length of the interval the velocity is averaged over
  Eigen::Vector3d v_robot = Eigen::Vector3d::Zero();  // m/s, x forward, y left, z up
  double yaw_rate_rad_s = 0.0;                        // about the robot's z axis
  // Covariance of (vx, vy, vz, wx, wy, wz): the wheels also say the robot
  // neither lifts off (vz = 0) nor rolls or pitches fast (wx = wy = 0).
  Matrix6d covariance = Matrix6d::Identity();
  double slip_residual_m_s = 0.0;  // 0 when the wheels agree (or cannot disagree)
  bool slipping = false;           // residual above the configured threshold
};

// Rigid body velocity (vx, vy, wz) from wheel rim speeds (m/s, ordered as
// above) and the slip residual. Pure function of the geometry.
struct PlanarTwist {
  double vx = 0.0, vy = 0.0, wz = 0.0;
  double slip_residual_m_s = 0.0;
};
PlanarTwist mecanumForward(const KinematicsConfig& config, const Eigen::Vector4d& rim_speeds_m_s);
PlanarTwist differentialForward(const KinematicsConfig& config, const Eigen::VectorXd& rim_speeds_m_s);
// The body-velocity error (m/s, rad/s) of one wheel slipping with this slip
// residual: mecanum (residual, residual / (half wheelbase + half track)),
// skid steer (residual / 2, residual / track).
struct SlipTwistError {
  double speed_m_s = 0.0, yaw_rate_rad_s = 0.0;
};
SlipTwistError slipTwistError(const KinematicsConfig& config, double slip_residual_m_s);
// Inverse kinematics (used by tests and the simulator side): body twist -> rim speeds.
Eigen::Vector4d mecanumInverse(const KinematicsConfig& config, double vx, double vy, double wz);

// Result of feeding one encoder message: a velocity, or a reason there is none.
struct WheelOdometryResult {
  std::optional<WheelVelocity> velocity;  // empty on the first message or a rejection
  std::string rejection;                  // empty unless the message was rejected
};

// Turns consecutive cumulative tick messages into velocities.
class WheelOdometry {
 public:
  explicit WheelOdometry(KinematicsConfig config);
  // Rejects (with a reason) a wrong wheel count, a stamp not after the
  // previous one (zero-length interval or time going backwards) and an
  // interval longer than max_interval_s (which restarts the differencing).
  WheelOdometryResult update(const hal::EncoderTicks& ticks);
  const KinematicsConfig& config() const noexcept { return config_; }
  std::size_t expectedWheelCount() const noexcept;

 private:
  KinematicsConfig config_;
  std::optional<hal::EncoderTicks> previous_;
};

std::string toString(Platform platform);

}  // namespace tslam::estimation
