// The pipeline library on its own: a few hundred synthetic messages (odometry
// poses and LIDAR scans of a room made here), no simulator, no YAML, no files.
// The suite links tslam::pipeline alone, so it also shows the library needs
// none of the shells (configuration, exports, CLI).
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "tslam/app/pipeline.hpp"
#include "tslam/geometry/rotation.hpp"
#include "tslam/hal/time.hpp"

using namespace tslam;

namespace {

constexpr double kScanRate_hz = 10.0, kOdometryRate_hz = 50.0, kSpeed_m_s = 1.0;
constexpr double kSensorHeight_m = 1.0, kMaxRange_m = 12.0;

// A room 36 m x 6 m x 3 m with boxes along both walls: surfaces that fix
// every direction of a scan match, sampled every 0.2 m.
std::vector<Eigen::Vector3d> roomPoints() {
  std::vector<Eigen::Vector3d> points;
  const double step = 0.2;
  for (double x = -4.0; x <= 32.0; x += step)
    for (double s = 0.0; s <= 3.0; s += step) {
      points.emplace_back(x, -3.0, s);      // right wall
      points.emplace_back(x, 3.0, s);       // left wall
      points.emplace_back(x, s - 3.0, 0.0);  // floor
      points.emplace_back(x, s, 0.0);
      points.emplace_back(x, s - 3.0, 3.0);  // ceiling
      points.emplace_back(x, s, 3.0);
    }
  // Boxes 1 m deep every 4 m, alternating sides, with different heights.
  for (int i = 0; i < 8; ++i) {
    const double x0 = 4.0 * i + (i % 3) * 0.7, side = i % 2 ? 1.0 : -1.0, height = 0.8 + 0.3 * (i % 4);
    for (double a = 0.0; a <= 1.0; a += step)
      for (double z = 0.0; z <= height; z += step) {
        points.emplace_back(x0, side * (3.0 - a), z);        // front face
        points.emplace_back(x0 + 1.0, side * (3.0 - a), z);  // back face
        points.emplace_back(x0 + a, side * 2.0, z);          // face towards the aisle
      }
  }
  return points;
}

// The truth: along the room with a gentle weave.
Eigen::Isometry3d truthAt(double t_s) {
  const double x = kSpeed_m_s * t_s, y = 0.6 * std::sin(0.25 * x);
  const double yaw = std::atan(0.6 * 0.25 * std::cos(0.25 * x));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0.0);
  T.linear() = geometry::rotationZ(yaw);
  return T;
}

// The odometry's view of the truth: 5 % too long and turning 0.5 deg per metre.
Eigen::Isometry3d odometryAt(double t_s) {
  const Eigen::Isometry3d T = truthAt(t_s);
  const double driven_m = kSpeed_m_s * t_s;
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = geometry::rotationZ(geometry::degToRad(0.5) * driven_m) * T.linear();
  out.translation() = geometry::rotationZ(geometry::degToRad(0.5) * driven_m) * (1.05 * T.translation());
  return out;
}

hal::LidarScan scanAt(double t_s, const std::vector<Eigen::Vector3d>& room) {
  Eigen::Isometry3d T_world_lidar = truthAt(t_s);
  T_world_lidar.translation().z() += kSensorHeight_m;
  const Eigen::Isometry3d T_lidar_world = T_world_lidar.inverse();
  hal::LidarScan scan;
  scan.stamp = hal::timeFromSeconds(t_s);
  for (const auto& p_world : room) {
    const Eigen::Vector3d p = T_lidar_world * p_world;
    if (p.norm() > kMaxRange_m) continue;
    scan.points.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
  }
  return scan;
}

app::PipelineSetup roomSetup() {
  app::PipelineSetup setup;
  setup.T_world_start = truthAt(0.0);  // the known start (the EKF's odometry frame begins there)
  auto& p = setup.pipeline;
  p.motion = "odometry";
  p.deskew = false;  // the scans here are instantaneous
  p.accumulate_scans = 1;
  p.doors.enabled = false;
  p.lidar_extrinsic = {{0.0, 0.0, kSensorHeight_m}, {0.0, 0.0, 0.0}};  // the scans below are made level, facing forward
  p.keyframes = {0.5, 10.0, 0.0};
  // What the odometry's increments are worth: 5 % of the distance, 1 deg per metre.
  p.degeneracy.odom_sigma_per_m = 0.05;
  p.degeneracy.odom_sigma_deg_per_m = 1.0;
  auto& e = setup.estimation;  // no IMU: a level start, kept level by the planar odometry
  e.ekf.initial_attitude_sigma_rad = 1e-4;
  e.odometry_pose.out_of_plane_sigma_m = 1e-4;
  e.odometry_pose.out_of_plane_sigma_rad = 1e-5;
  return setup;
}

struct RunResult {
  std::size_t keyframes = 0;
  std::uint64_t sms_rejected = 0;
  app::PipelineStats stats;
  double ggo_max_error_m = 0.0, ekf_max_error_m = 0.0;
};

RunResult runRoom(double duration_s) {
  const auto room = roomPoints();
  app::Pipeline pipeline(roomSetup());
  const int odometry_per_scan = static_cast<int>(kOdometryRate_hz / kScanRate_hz);
  for (int i = 0; i * (1.0 / kOdometryRate_hz) <= duration_s; ++i) {
    const double t = i / kOdometryRate_hz;
    hal::OdometryPose pose;
    pose.stamp = hal::timeFromSeconds(t);
    pose.T_odom_robot = odometryAt(t);
    pipeline.process(pose);
    if (i % odometry_per_scan == 0) pipeline.process(scanAt(t, room));
  }
  pipeline.finish();
  RunResult out;
  out.keyframes = pipeline.keyframes().size();
  const auto stats = pipeline.stats();
  out.stats = stats;
  out.sms_rejected = stats.sms_rejected_failed + stats.sms_rejected_ekf + stats.sms_rejected_plane +
                     stats.sms_rejected_fitness;
  for (const auto& k : pipeline.keyframes()) {
    const Eigen::Vector3d truth = truthAt(hal::toSeconds(k.stamp)).translation();
    out.ggo_max_error_m = std::max(out.ggo_max_error_m, (pipeline.graph().estimate(k.id).translation() - truth).norm());
    out.ekf_max_error_m = std::max(out.ekf_max_error_m, (k.T_world_robot_ekf.translation() - truth).norm());
  }
  return out;
}

}  // namespace

TEST_CASE("the pipeline library maps a room from synthetic messages, correcting an odometry 5 % long") {
  const RunResult run = runRoom(20.0);
  CHECK(run.keyframes >= 30);  // a keyframe each 0.5 m of the odometry's 21 m
  INFO("SMS rejected: failed " << run.stats.sms_rejected_failed << ", EKF " << run.stats.sms_rejected_ekf
                                << ", plane " << run.stats.sms_rejected_plane << ", fitness "
                                << run.stats.sms_rejected_fitness);
  CHECK(run.sms_rejected == 0);
  // The odometry is a metre off at the end; the graph of scan matches is a
  // fraction of that (the room's long axis is weakly held by its boxes alone).
  INFO("EKF max " << run.ekf_max_error_m << " m, GGO max " << run.ggo_max_error_m << " m");
  CHECK(run.ekf_max_error_m > 0.8);
  CHECK(run.ggo_max_error_m < 0.25);
  CHECK(run.ggo_max_error_m < 0.2 * run.ekf_max_error_m);
}
