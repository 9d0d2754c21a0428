#include "tslam/app/log_results.hpp"

#include "tslam/app/survey_map.hpp"
#include "tslam/hal/log/viewer_channels.hpp"

namespace tslam::app {

namespace {

constexpr const char* kWorldFrame = "world";
// The map a viewer loads: coarser than map.ply, one message for the whole survey.
constexpr double kMapVoxel_m = 0.2;

struct ResultChannels {
  hal::log::Recorder::ChannelHandle tf, ekf, optimised, trajectory, graph, map;
};

ResultChannels addChannels(hal::log::Recorder& recorder) {
  namespace lg = hal::log;
  return {recorder.addChannel(lg::transformsChannelSpec("/tf")),
          recorder.addChannel(lg::poseChannelSpec("/pose/ekf")),
          recorder.addChannel(lg::poseChannelSpec("/pose/optimised")),
          recorder.addChannel(lg::posesChannelSpec("/trajectory/optimised")),
          recorder.addChannel(lg::sceneChannelSpec("/graph")), recorder.addChannel(lg::mapChannelSpec("/map"))};
}

// world -> robot at the keyframe (its optimised pose as it stands), robot ->
// the sensors' frames (the configured extrinsics; the sensor channels'
// frame_ids "lidar" and "camera").
std::vector<hal::log::FrameTransform> keyframeTransforms(const Pipeline& pipeline, const KeyframeRecord& kf) {
  const PipelineConfig& p = pipeline.setup().pipeline;
  return {{kWorldFrame, "robot", pipeline.graph().estimate(kf.id)},
          {"robot", "lidar", toIsometry(p.lidar_extrinsic)},
          {"robot", "camera", toIsometry(p.camera_extrinsic)}};
}

void logKeyframe(hal::log::Recorder& recorder, const ResultChannels& c, const Pipeline& pipeline,
                 const KeyframeRecord& kf) {
  recorder.record(c.tf, kf.stamp, hal::log::transformsJson(kf.stamp, keyframeTransforms(pipeline, kf)));
  recorder.record(c.ekf, kf.stamp, hal::log::poseJson(kf.stamp, kf.T_world_robot_ekf, kWorldFrame, "robot"));
  recorder.record(c.optimised, kf.stamp,
                  hal::log::poseJson(kf.stamp, pipeline.graph().estimate(kf.id), kWorldFrame, "robot"));
}

std::vector<hal::log::SceneLines> graphLines(const graph::PoseGraph& graph) {
  hal::log::SceneLines odometry{"graph/odometry", {}, {0.2, 0.6, 1.0, 1.0}};
  hal::log::SceneLines loops{"graph/loop_closures", {}, {1.0, 0.3, 0.2, 1.0}};
  hal::log::SceneLines anchors{"graph/door_anchors", {}, {0.1, 0.9, 0.3, 1.0}};
  for (const graph::Edge& e : graph.edges())
    (e.kind == graph::EdgeKind::kLoopClosure ? loops : odometry)
        .segments.emplace_back(graph.estimate(e.from).translation(), graph.estimate(e.to).translation());
  for (const graph::Prior& p : graph.priors())
    anchors.segments.emplace_back(graph.estimate(p.vertex).translation(), p.T_world_vertex.translation());
  return {odometry, loops, anchors};
}

void logFinalResults(hal::log::Recorder& recorder, const ResultChannels& c, const Pipeline& pipeline) {
  const hal::Time end = pipeline.keyframes().back().stamp;
  std::vector<Eigen::Isometry3d> poses;
  for (const KeyframeRecord& kf : pipeline.keyframes()) poses.push_back(pipeline.graph().estimate(kf.id));
  recorder.record(c.trajectory, end, hal::log::posesJson(end, kWorldFrame, poses));
  recorder.record(c.graph, end, hal::log::sceneJson(end, kWorldFrame, graphLines(pipeline.graph())));
  recorder.record(c.map, end, hal::log::mapCdr(end, kWorldFrame, surveyMap(pipeline, kMapVoxel_m)));
}

}  // namespace

std::function<void(const Pipeline&, bool finished)> logResults(std::shared_ptr<hal::log::Recorder> recorder) {
  const ResultChannels channels = addChannels(*recorder);
  // The final optimisation may add the last keyframes (clouds still pending).
  return [recorder = std::move(recorder), channels, logged = std::size_t{0}](const Pipeline& pipeline,
                                                                            bool finished) mutable {
    for (; logged < pipeline.keyframes().size(); ++logged)
      logKeyframe(*recorder, channels, pipeline, pipeline.keyframes()[logged]);
    if (finished && !pipeline.keyframes().empty()) logFinalResults(*recorder, channels, pipeline);
  };
}

}  // namespace tslam::app
