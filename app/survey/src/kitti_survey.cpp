#include "tslam/app/kitti_survey.hpp"

#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>

#include "tslam/app/carmen_survey.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/lidar_odometry.hpp"
#include "tslam/app/pipeline.hpp"
#include "tslam/app/scan_sequence.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/hal/sim/simulator.hpp"

namespace tslam::app {

namespace {

// KITTI's camera axes in its velodyne frame: x right, y down, z forward.
Eigen::Isometry3d cameraAxes() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  return T;
}

// Robot poses relative to the first <-> KITTI camera poses relative to the first.
Eigen::Isometry3d cameraPose(const Eigen::Isometry3d& T_r0_r, const Eigen::Isometry3d& T_robot_velo,
                             const Eigen::Isometry3d& T_cam_velo) {
  const Eigen::Isometry3d T_robot_cam = T_robot_velo * T_cam_velo.inverse();
  return T_robot_cam.inverse() * T_r0_r * T_robot_cam;
}
Eigen::Isometry3d robotPose(const Eigen::Isometry3d& T_c0_c, const Eigen::Isometry3d& T_robot_velo,
                            const Eigen::Isometry3d& T_cam_velo) {
  const Eigen::Isometry3d T_robot_cam = T_robot_velo * T_cam_velo.inverse();
  return T_robot_cam * T_c0_c * T_robot_cam.inverse();
}

// Every scan's pose: its odometry pose carried by the nearest keyframe at or before it.
std::vector<Eigen::Isometry3d> everyScan(const std::vector<hal::OdometryPose>& odometry,
                                         const eval::Trajectory& keyframes) {
  std::vector<Eigen::Isometry3d> out;
  std::size_t k = 0, o = 0;
  for (const hal::OdometryPose& scan : odometry) {
    while (k + 1 < keyframes.size() && keyframes[k + 1].stamp <= scan.stamp) ++k;
    while (o + 1 < odometry.size() && odometry[o].stamp < keyframes[k].stamp) ++o;
    const Eigen::Isometry3d T_world_odom = keyframes[k].T_world_robot * odometry[o].T_odom_robot.inverse();
    out.push_back(T_world_odom * scan.T_odom_robot);
  }
  return out;
}

// The odometry poses the pipeline was served, one per scan.
class Tap final : public hal::MessageSource {
 public:
  explicit Tap(hal::MessageSource& inner) : inner_(inner) {}
  std::optional<hal::SensorMessage> next() override {
    auto m = inner_.next();
    if (m)
      if (const auto* pose = std::get_if<hal::OdometryPose>(&*m)) poses.push_back(*pose);
    return m;
  }
  std::vector<hal::StreamHealth> health() const override { return inner_.health(); }
  std::vector<hal::OdometryPose> poses;

 private:
  hal::MessageSource& inner_;
};

void writeMetric(const std::filesystem::path& path, const kitti::Metric& m) {
  nlohmann::json j{{"segments", m.segments},
                   {"translation_percent", m.translation_percent},
                   {"rotation_deg_per_100m", m.rotation_deg_per_100m}};
  std::ofstream(path) << std::setw(2) << j << "\n";
}

}  // namespace

Config lidarOnlyDefaults(Config config) {
  auto& p = config.pipeline;
  p.cloud_source = "lidar";
  p.lidar_extrinsic = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  p.deskew = false;
  p.motion = "odometry";
  p.sms.tilt = "matches";  // no IMU: nothing sees gravity
  p.doors.enabled = false;
  return config;
}

Config kittiDefaults(Config config) {
  config = lidarOnlyDefaults(std::move(config));
  config.pipeline.lidar_extrinsic.xyz_m = {0.0, 0.0, 1.73};
  return config;
}

namespace {

Config withConfigFile(Config defaults, const Config& config, const std::filesystem::path& file) {
  if (file.empty()) return defaults;
  defaults = loadConfig(file, std::move(defaults));
  defaults.run = config.run;  // with the command line's overrides, which the file does not know
  defaults.sim = config.sim;
  return defaults;
}

struct LidarOnlyRun {
  SurveySummary summary;
  std::vector<Eigen::Isometry3d> T_world_robot;  // every scan's, from its odometry and the nearest keyframe
};

LidarOnlyRun runLidarOnly(const Config& config, ScanSequence sequence, SurveyInput input, const SurveyOptions& options) {
  ScanSequenceSource scans(std::move(sequence));
  LidarOdometrySource lidar_odometry(scans, {config.registration, toIsometry(config.pipeline.lidar_extrinsic)});
  Tap tap(lidar_odometry);
  input.source = &tap;
  const auto& stamps = scans.sequence().stamps;
  input.expected_duration_s = hal::toSeconds(stamps.back() - stamps.front());
  LidarOnlyRun run;
  run.summary = runSurvey(config, input, options);
  const auto keyframes = eval::readTumTrajectory(options.out_dir / "trajectory_ggo.tum");
  if (!keyframes.empty()) run.T_world_robot = everyScan(tap.poses, keyframes);
  return run;
}

}  // namespace

SurveySummary runKittiSurvey(const Config& config, const std::filesystem::path& dir, const SurveyOptions& options,
                             const KittiRunOptions& run, KittiOutputs* outputs) {
  ScanSequence sequence = kittiScans(dir);
  const Eigen::Isometry3d T_cam0_velo = readCalibTr(dir / "calib.txt");
  const Config kitti_config = withConfigFile(kittiDefaults(config), config, run.config_file);
  const Eigen::Isometry3d T_robot_velo = toIsometry(kitti_config.pipeline.lidar_extrinsic);
  std::vector<Eigen::Isometry3d> truth;
  std::optional<std::filesystem::path> truth_file = run.ground_truth;
  if (!truth_file && std::filesystem::exists(dir / "poses.txt")) truth_file = dir / "poses.txt";
  if (truth_file) {
    truth = kitti::readPoses(*truth_file);
    if (truth.size() != sequence.scans.size())
      throw SequenceError(truth_file->string() + ": " + std::to_string(truth.size()) + " poses for " +
                          std::to_string(sequence.scans.size()) + " scans");
  }
  SurveyInput input;
  input.name = "kitti:" + dir.string();
  const std::vector<hal::Time> stamps = sequence.stamps;
  if (!truth.empty())
    input.ground_truth = [&](hal::Time t) {
      const auto i = static_cast<std::size_t>(std::lower_bound(stamps.begin(), stamps.end(), t) - stamps.begin());
      return robotPose(truth[std::min(i, truth.size() - 1)], T_robot_velo, T_cam0_velo);
    };
  const LidarOnlyRun result = runLidarOnly(kitti_config, std::move(sequence), input, options);

  KittiOutputs out;
  out.poses = options.out_dir / "poses_kitti.txt";
  std::vector<Eigen::Isometry3d> estimate;
  if (!result.T_world_robot.empty()) {
    const Eigen::Isometry3d T_r0_world = result.T_world_robot.front().inverse();
    for (const auto& T : result.T_world_robot) estimate.push_back(cameraPose(T_r0_world * T, T_robot_velo, T_cam0_velo));
  }
  kitti::writePoses(out.poses, estimate);
  if (!truth.empty() && estimate.size() == truth.size()) {
    out.metric = kitti::metric(truth, estimate);
    writeMetric(options.out_dir / "kitti.json", *out.metric);
  }
  if (outputs) *outputs = out;
  return result.summary;
}

SurveySummary runScanFolderSurvey(const Config& config, const std::filesystem::path& dir,
                                  const SurveyOptions& options, const std::filesystem::path& config_file) {
  ScanSequence sequence = folderScans(dir);
  const std::vector<hal::Time> stamps = sequence.stamps;
  SurveyInput input;
  input.name = "scans:" + dir.string();
  const LidarOnlyRun result =
      runLidarOnly(withConfigFile(lidarOnlyDefaults(config), config, config_file), std::move(sequence), input, options);
  eval::Trajectory every;
  for (std::size_t i = 0; i < result.T_world_robot.size(); ++i) every.push_back({stamps[i], result.T_world_robot[i]});
  eval::writeTumTrajectory(options.out_dir / "trajectory_scans.tum", every);
  return result.summary;
}

std::size_t writeKittiSequence(const hal::sim::SimConfig& sim_config, const std::filesystem::path& dir) {
  hal::sim::Simulator sim(sim_config);
  std::filesystem::create_directories(dir / "velodyne");
  Eigen::Isometry3d T_robot_velo = Eigen::Isometry3d::Identity();
  T_robot_velo.translation() = sim.T_robot_lidar().translation();
  const Eigen::Isometry3f T_velo_lidar = (T_robot_velo.inverse() * sim.T_robot_lidar()).cast<float>();
  const Eigen::Isometry3d T_cam_velo = cameraAxes();
  std::ofstream times(dir / "times.txt");
  times << std::setprecision(12);
  std::vector<Eigen::Isometry3d> truth;
  std::optional<Eigen::Isometry3d> T_world_r0;
  std::size_t n = 0;
  while (const auto m = sim.next()) {
    const auto* scan = std::get_if<hal::LidarScan>(&*m);
    if (!scan) continue;
    registration::PointCloud velo;
    for (const auto& p : scan->points) {
      velo.positions.push_back(T_velo_lidar * Eigen::Vector3f(p.x, p.y, p.z));
      velo.intensities.push_back(p.intensity);
    }
    std::ostringstream name;
    name << std::setw(6) << std::setfill('0') << n++ << ".bin";
    registration::writeCloud(dir / "velodyne" / name.str(), velo, registration::CloudFormat::KittiBin);
    times << hal::toSeconds(scan->stamp) << "\n";
    const Eigen::Isometry3d T_world_r = sim.T_world_robot(scan->stamp);
    if (!T_world_r0) T_world_r0 = T_world_r;
    truth.push_back(cameraPose(T_world_r0->inverse() * T_world_r, T_robot_velo, T_cam_velo));
  }
  kitti::writePoses(dir / "poses.txt", truth);
  std::ofstream calib(dir / "calib.txt");
  calib << std::setprecision(12) << "Tr:";
  for (int k = 0; k < 12; ++k) calib << " " << T_cam_velo.matrix()(k / 4, k % 4);
  calib << "\n";
  return n;
}

}  // namespace tslam::app
