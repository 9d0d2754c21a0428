#pragma once
// The survey's figures, each as SVG and PNG with the same content: dose rate
// against chainage with the EKF and GGO placements overlaid and the monitors
// and doors marked (the paper's figure 10), a top view of the tunnel with the
// trajectory coloured by dose rate, and the error against distance travelled.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "tslam/app/evaluation.hpp"
#include "tslam/app/export/monitor_check.hpp"
#include "tslam/app/export/radiation_map.hpp"
#include "tslam/app/map_image.hpp"

namespace tslam::app::exports {

struct DoorMark {
  std::string id;
  double chainage_m = 0.0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  bool anchored = false;  // the graph was anchored at it on this run
};

struct Plot {
  std::string svg;  // a complete <svg> document (no XML declaration)
  cv::Mat bgr;      // the same picture, rasterised
};

Plot plotDoseVsChainage(const RadiationMap& map, const std::vector<MonitorVerdict>& verdicts,
                        const std::vector<DoorMark>& doors);
// background: the keyframe clouds rendered from above (MapImageBuilder).
Plot plotTopView(const MapImage& background, const RadiationMap& map, const std::vector<MonitorVerdict>& verdicts,
                 const std::vector<DoorMark>& doors);
// The tunnel straightened along the chainage, wrapped in rows like lines of
// text (readable at any ring size): the dose rate as a colour band (GGO
// placement, log scale), the monitors above it coloured by verdict, the doors
// across it. length_m: the route's length (0: the readings' span).
Plot plotStraightenedTunnel(const RadiationMap& map, const std::vector<MonitorVerdict>& verdicts,
                            const std::vector<DoorMark>& doors, double length_m);

// A trajectory's positions, for the top view of the stages against the truth.
struct StagePath {
  std::string name;
  std::vector<Eigen::Vector3d> p_world;
};
// The paper's figure 6: each stage's path from above, equal scale on both
// axes, with a scale bar; the first path is drawn black (the truth).
Plot plotTrajectories(const std::vector<StagePath>& paths);

// A keyframe's position error against the distance travelled since the last
// door the graph was anchored at (before the first door: since the start).
struct SinceDoorSample {
  double since_door_m = 0.0;
  double error_m = 0.0;
};
// Per stage, one sample per keyframe: stage positions against the truth at
// the keyframes' stamps; keyframes and stage poses pair by index.
std::vector<SinceDoorSample> errorSinceDoor(const eval::Trajectory& truth, const eval::Trajectory& stage,
                                            const std::vector<KeyframeRow>& keyframes);
// The RMS of those samples per bin_m of distance since the door, one curve per stage.
Plot plotErrorSinceDoor(const std::vector<std::pair<std::string, std::vector<SinceDoorSample>>>& stages, double bin_m);

// One curve per stage: the RMS position error per bin of distance travelled.
Plot plotErrorVsDistance(const std::vector<std::pair<std::string, std::vector<eval::DistanceBin>>>& stages);

// Writes <stem>.svg and <stem>.png.
void writePlot(const std::filesystem::path& stem, const Plot& plot);

}  // namespace tslam::app::exports
