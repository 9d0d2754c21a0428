#pragma once
// A run's results in its field log, for viewers (docs/foxglove-layout.json):
// at each new keyframe /pose/ekf and /pose/optimised (foxglove.PoseInFrame,
// world frame); after the final optimisation /trajectory/optimised
// (foxglove.PosesInFrame), /graph (foxglove.SceneUpdate: odometry edges,
// loop closures and door anchors as lines) and /map (sensor_msgs/msg/
// PointCloud2: the keyframe clouds at their optimised poses, downsampled).
#include <functional>
#include <memory>

#include "tslam/app/pipeline.hpp"
#include "tslam/hal/log/recorder.hpp"

namespace tslam::app {

std::function<void(const Pipeline&, bool finished)> logResults(std::shared_ptr<hal::log::Recorder> recorder);

}  // namespace tslam::app
