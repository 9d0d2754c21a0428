// The `estimation` section: wheel kinematics, the EKF and visual odometry.
#include <array>

#include "tslam/app/config.hpp"

namespace tslam::app {

namespace est = tslam::estimation;

namespace {

void describe(ConfigVisitor& v, est::KinematicsConfig& c) {
  std::string platform = est::toString(c.platform);
  v.choice("platform", platform, {"mecanum", "differential"},
           "wheel layout: mecanum (4 wheels fl, fr, rl, rr) or differential (2 wheels l, r, or 4 skid-steer)");
  c.platform = platform == "mecanum" ? est::Platform::mecanum : est::Platform::differential;
  v.field("wheel_radius_m", c.wheel_radius_m, "rolling radius of every wheel", Range::positive());
  v.field("track_width_m", c.track_width_m, "distance between left and right wheel centres", Range::positive());
  v.field("wheelbase_m", c.wheelbase_m, "distance between front and rear axles (mecanum, skid steer)",
          Range::positive());
  v.field("ticks_per_revolution", c.ticks_per_revolution, "encoder counts per wheel revolution", Range::positive());
  v.field("velocity_sigma_m_s", c.velocity_sigma_m_s, "floor of the wheel velocity noise (vx, vy)", Range::positive());
  v.field("velocity_sigma_per_m_s", c.velocity_sigma_per_m_s, "wheel velocity noise growth per m/s of speed",
          Range::atLeast(0));
  v.field("yaw_rate_sigma_rad_s", c.yaw_rate_sigma_rad_s, "floor of the wheel yaw-rate noise", Range::positive());
  v.field("yaw_rate_sigma_per_rad_s", c.yaw_rate_sigma_per_rad_s, "wheel yaw-rate noise growth per rad/s",
          Range::atLeast(0));
  v.field("constraint_sigma_m_s", c.constraint_sigma_m_s, "doubt on vz = 0 (and vy = 0 for differential platforms)",
          Range::positive());
  v.field("tilt_rate_sigma_rad_s", c.tilt_rate_sigma_rad_s, "doubt on roll and pitch rates being zero",
          Range::positive());
  v.field("slip_threshold_m_s", c.slip_threshold_m_s, "wheel disagreement above which the wheels are slipping",
          Range::atLeast(0));
  v.field("slip_sigma_gain", c.slip_sigma_gain,
          "velocity sigma added, in units of the twist error one slipping wheel makes", Range::atLeast(0));
  v.field("slip_correlation_s", c.slip_correlation_s,
          "how long a slip's error persists (the sigma is scaled to cover it as a bias)", Range::positive());
  v.field(
      "correct_slip_speed", c.correct_slip_speed,
      "a slipping wheel over-spins: correct the forward speed by the error that makes (all wheels turning one way)");
  v.field("max_interval_s", c.max_interval_s, "longer encoder gaps restart the differencing", Range::positive());
}

void describe(ConfigVisitor& v, est::SensorUse& c) {
  v.field("enabled", c.enabled, "use this sensor");
  v.field("gate_chi2", c.gate_chi2, "squared Mahalanobis distance above which a measurement is rejected (0: no gate)",
          Range::atLeast(0));
  v.field("timeout_s", c.timeout_s, "silent this long: the sensor is reported stale", Range::positive());
}

void describe(ConfigVisitor& v, est::EkfConfig& c) {
  v.section("wheel", "wheel odometry: body velocity and yaw rate", [&] { describe(v, c.wheel); });
  v.section("gyro", "IMU angular rate", [&] { describe(v, c.gyro); });
  v.section("gravity", "IMU gravity direction (roll, pitch)", [&] { describe(v, c.gravity); });
  v.section("vo", "visual odometry increments (differential)", [&] { describe(v, c.vo); });
  v.section("odometry", "odometry-pose increments of a base controller (differential)",
            [&] { describe(v, c.odometry); });
  v.field("gyro_noise_rad_s", c.gyro_noise_rad_s, "gyro white noise per sample", Range::positive());
  v.field("gyro_bias_walk_rad_s2", c.gyro_bias_walk_rad_s2, "gyro bias random walk (rad/s per sqrt s)",
          Range::atLeast(0));
  v.field("gyro_bias_sigma_rad_s", c.gyro_bias_sigma_rad_s, "initial gyro bias uncertainty", Range::positive());
  v.field("gravity_m_s2", c.gravity_m_s2, "local gravity", Range::between(9.7, 9.9));
  v.field("accel_noise_m_s2", c.accel_noise_m_s2, "accelerometer white noise per sample", Range::positive());
  v.field("accel_bias_sigma_m_s2", c.accel_bias_sigma_m_s2, "initial accelerometer bias uncertainty",
          Range::positive());
  v.field("accel_bias_walk_m_s3", c.accel_bias_walk_m_s3, "accelerometer bias random walk (m/s^2 per sqrt s)",
          Range::atLeast(0));
  v.field("gravity_accel_tolerance_m_s2", c.gravity_accel_tolerance_m_s2,
          "gravity updates only when | |f| - g | is below this", Range::positive());
  v.field("gravity_unmodelled_accel_m_s2", c.gravity_unmodelled_accel_m_s2,
          "extra specific-force doubt for unmodelled accelerations", Range::atLeast(0));
  v.field("gravity_accel_window_s", c.gravity_accel_window_s,
          "window over which the robot's acceleration is differenced from its velocity and removed from the specific "
          "force",
          Range::between(0.01, 5));
  v.field("imu_rpy_robot_rad", c.imu_rpy_robot_rad, 3, "IMU orientation on the robot: roll, pitch, yaw (rad)");
  v.field("wheel_scale_sigma", c.wheel_scale_sigma, "initial doubt on the wheel speed scale (relative)",
          Range::positive());
  v.field("wheel_lateral_sigma", c.wheel_lateral_sigma, "initial doubt on sideways speed per forward speed",
          Range::positive());
  v.field("wheel_yaw_sigma_rad_m", c.wheel_yaw_sigma_rad_m, "initial doubt on yaw rate per forward speed (rad/m)",
          Range::positive());
  v.field("linear_accel_noise_m_s2", c.linear_accel_noise_m_s2, "motion model: white linear acceleration",
          Range::positive());
  v.field("angular_accel_noise_rad_s2", c.angular_accel_noise_rad_s2, "motion model: white angular acceleration",
          Range::positive());
  v.field("camera_xyz_rpy_robot", c.camera_xyz_rpy_robot, 6,
          "camera pose on the robot T_robot_camera: x, y, z (m), roll, pitch, yaw (rad)");
  v.field("vo_covariance_scale", c.vo_covariance_scale, "multiplies the visual-odometry covariance", Range::positive());
  v.section("vo_fuse", "which components of VO's mean body twist (robot frame) the filter fuses", [&] {
    static constexpr std::array<const char*, 6> kNames{"vx", "vy", "vz", "wx", "wy", "wz"};
    for (std::size_t i = 0; i < kNames.size(); ++i) v.field(kNames[i], c.vo_fuse[i], "fuse this component");
  });
  v.field("vo_bias_translation_sigma", c.vo_bias_translation_sigma,
          "initial doubt on VO's translation bias per metre driven forward (relative; 0 with its walk: no bias)",
          Range::atLeast(0));
  v.field("vo_bias_rotation_sigma_rad_m", c.vo_bias_rotation_sigma_rad_m,
          "initial doubt on VO's rotation bias per metre driven forward (rad/m)", Range::atLeast(0));
  v.field("vo_bias_translation_walk", c.vo_bias_translation_walk,
          "random walk of VO's translation bias per sqrt(metre driven)", Range::atLeast(0));
  v.field("vo_bias_rotation_walk_rad_m", c.vo_bias_rotation_walk_rad_m,
          "random walk of VO's rotation bias per sqrt(metre driven) (rad/m)", Range::atLeast(0));
  v.field("initial_attitude_sigma_rad", c.initial_attitude_sigma_rad, "initial roll/pitch uncertainty",
          Range::positive());
  v.field("initial_velocity_sigma_m_s", c.initial_velocity_sigma_m_s, "initial velocity uncertainty",
          Range::positive());
  v.field("reorder_window_s", c.reorder_window_s, "how late a measurement may arrive and still be used in place",
          Range::between(0, 10));
  v.field("pose_window_s", c.pose_window_s, "how far back pose queries are answered", Range::between(0, 60));
  int stream = static_cast<int>(c.pose_stream_capacity);
  v.field("pose_stream_capacity", stream, "IMU-rate posteriors kept for the pose stream (0: no stream)",
          Range::between(0, 1000000));
  c.pose_stream_capacity = static_cast<std::size_t>(stream);
  v.field("max_extrapolation_s", c.max_extrapolation_s, "how far past the newest measurement poses are predicted",
          Range::between(0, 1));
  v.field("max_predict_step_s", c.max_predict_step_s, "prediction sub-step", Range::between(1e-4, 0.1));
}

void describe(ConfigVisitor& v, est::VoConfig& c) {
  v.field("max_features", c.max_features, "ORB key points per frame", Range::between(50, 20000));
  v.field("pyramid_levels", c.pyramid_levels, "ORB pyramid levels", Range::between(1, 12));
  v.field("fast_threshold", c.fast_threshold, "ORB FAST corner threshold", Range::between(1, 255));
  v.field("ratio_test", c.ratio_test, "Lowe ratio: best / second-best descriptor distance", Range::between(0.1, 1));
  v.field("min_depth_m", c.min_depth_m, "nearest depth used for 3D points", Range::atLeast(0));
  v.field("max_depth_m", c.max_depth_m, "farthest depth used for 3D points", Range::positive());
  v.field("ransac_reprojection_px", c.ransac_reprojection_px, "PnP RANSAC inlier threshold", Range::positive());
  v.field("ransac_iterations", c.ransac_iterations, "PnP RANSAC iterations", Range::between(1, 100000));
  v.field("ransac_confidence", c.ransac_confidence, "PnP RANSAC confidence", Range::between(0.5, 0.999999));
  v.field("track_window_px", c.track_window_px,
          "side of the patch tracked to refine each match in the current frame (0: off)", Range::between(0, 63));
  v.field("track_max_shift_px", c.track_max_shift_px, "how far the patch tracking may move a detection",
          Range::positive());
  v.field("error_filter_px", c.error_filter_px, "after RANSAC, drop correspondences with a larger reprojection error",
          Range::positive());
  v.field("min_features", c.min_features, "fewer key points: texture-poor, no estimate", Range::atLeast(6));
  v.field("min_inliers", c.min_inliers, "fewer surviving correspondences: no estimate", Range::atLeast(6));
  v.field("pixel_sigma_floor_px", c.pixel_sigma_floor_px, "lower bound of the pixel noise in the covariance",
          Range::positive());
  v.field("covariance_inflation", c.covariance_inflation, "covariance factor for depth noise not in the PnP model",
          Range::atLeast(1));
}

void describe(ConfigVisitor& v, est::OdometryPoseConfig& c) {
  v.field("translation_sigma_m", c.translation_sigma_m, "floor of an increment's x, y noise", Range::positive());
  v.field("translation_sigma_per_m", c.translation_sigma_per_m, "x, y noise per metre driven", Range::atLeast(0));
  v.field("rotation_sigma_rad", c.rotation_sigma_rad, "floor of an increment's yaw noise", Range::positive());
  v.field("rotation_sigma_per_rad", c.rotation_sigma_per_rad, "yaw noise per radian turned", Range::atLeast(0));
  v.field("rotation_sigma_rad_per_m", c.rotation_sigma_rad_per_m, "yaw noise per metre driven", Range::atLeast(0));
  v.field("out_of_plane_sigma_m", c.out_of_plane_sigma_m, "doubt on an increment's z being what the odometry says",
          Range::positive());
  v.field("out_of_plane_sigma_rad", c.out_of_plane_sigma_rad,
          "doubt on an increment's roll and pitch being what the odometry says", Range::positive());
  v.field("max_interval_s", c.max_interval_s, "longer gaps between odometry poses restart the differencing",
          Range::positive());
}

}  // namespace

void describe(ConfigVisitor& v, est::EstimationConfig& c) {
  v.section("kinematics", "encoder ticks to body velocity", [&] { describe(v, c.kinematics); });
  v.section("ekf", "the filter: sensors used, noises, gates, timeouts, windows", [&] { describe(v, c.ekf); });
  v.section("vo", "visual odometry on RGB-D frames", [&] { describe(v, c.vo); });
  v.section("odometry_pose", "odometry poses of a base controller (CARMEN ODOM) to increments",
            [&] { describe(v, c.odometry_pose); });
}

}  // namespace tslam::app
