#include "tslam/app/bag_survey.hpp"

#include "tslam/app/carmen_survey.hpp"
#include "tslam/app/field_log.hpp"
#include "tslam/app/pipeline.hpp"  // toIsometry, toExtrinsic
#include "tslam/geometry/rotation.hpp"

namespace tslam::app {

namespace {

using hal::ros2::TopicKind;

std::optional<Eigen::Isometry3d> mounting(const hal::ros2::BagLayout& layout, TopicKind kind) {
  const auto it = layout.T_base_sensor.find(kind);
  if (it == layout.T_base_sensor.end()) return std::nullopt;
  return it->second;
}

// The site (start pose, doors), when the bag carries a tslam.site record.
SurveyInput bagInput(hal::ros2::BagSource& source, const std::filesystem::path& bag) {
  SurveyInput input;
  input.name = "bag:" + bag.string();
  input.source = &source;
  input.site = readSite(source.reader());
  if (input.site) input.site_source = "recorded in " + bag.string();
  const auto& stats = source.reader().statistics();
  input.expected_duration_s = static_cast<double>(stats.message_end_time - stats.message_start_time) * 1e-9;
  return input;
}

}  // namespace

Config bagConfig(const Config& config, const hal::ros2::BagLayout& layout, const BagRunOptions& options) {
  if (layout.used.count(TopicKind::laser)) {
    const Eigen::Isometry3d T_robot_laser =
        mounting(layout, TopicKind::laser).value_or(toIsometry(config.pipeline.lidar_extrinsic));
    Config planar = planarDefaults(config, T_robot_laser);
    if (!options.config_file.empty()) {
      planar = loadConfig(options.config_file, std::move(planar));
      planar.run = config.run;  // with the command line's overrides, which the file does not know
      planar.sim = config.sim;
    }
    return planar;
  }
  Config out = config;
  if (const auto T = mounting(layout, TopicKind::lidar)) out.pipeline.lidar_extrinsic = toExtrinsic(*T);
  auto T_base_camera = mounting(layout, TopicKind::rgbd);
  if (!T_base_camera) T_base_camera = mounting(layout, TopicKind::colour);
  if (T_base_camera) out.pipeline.camera_extrinsic = toExtrinsic(*T_base_camera);
  // A camera-only bag (no LIDAR): the depth images are the clouds.
  if (!layout.used.count(TopicKind::lidar)) out.pipeline.cloud_source = "camera";
  if (const auto T = mounting(layout, TopicKind::imu)) {
    const Eigen::Vector3d rpy_rad = geometry::rpyFromRotation(T->linear());
    out.estimation.ekf.imu_rpy_robot_rad = {rpy_rad[0], rpy_rad[1], rpy_rad[2]};
  }
  return out;
}

SurveySummary runBagSurvey(const Config& config, const std::filesystem::path& bag, const SurveyOptions& options,
                           const BagRunOptions& run, std::string* layout_text) {
  hal::ros2::BagSource source(bag, run.bag);
  const auto& layout = source.layout();
  if (!layout.used.count(TopicKind::odometry) && !layout.used.count(TopicKind::imu))
    throw hal::ros2::BagError(bag.string() +
                              ": no nav_msgs/msg/Odometry or sensor_msgs/msg/Imu topic: the EKF needs one of them");
  if (layout_text) *layout_text = hal::ros2::describeLayout(layout);
  SurveyInput input = bagInput(source, bag);
  input.ground_truth = run.ground_truth;
  SurveySummary summary = runSurvey(bagConfig(config, layout, run), input, options);
  if (!source.error().empty())
    throw hal::log::LogError(source.error() + " (the run ended there; its outputs hold what came before, in " +
                             options.out_dir.string() + ")");
  return summary;
}

}  // namespace tslam::app
