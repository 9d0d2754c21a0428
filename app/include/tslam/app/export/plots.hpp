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
// One curve per stage: the RMS position error per bin of distance travelled.
Plot plotErrorVsDistance(const std::vector<std::pair<std::string, std::vector<eval::DistanceBin>>>& stages);

// Writes <stem>.svg and <stem>.png.
void writePlot(const std::filesystem::path& stem, const Plot& plot);

}  // namespace tslam::app::exports
