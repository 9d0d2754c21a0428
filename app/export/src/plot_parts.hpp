#pragma once
// Drawing parts shared by the survey's figures (plots.cpp, plots_tunnel.cpp):
// colours, axes, monitor markers, legends and the SVG + PNG renderer.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "canvas.hpp"
#include "tslam/app/export/monitor_check.hpp"
#include "tslam/app/export/plots.hpp"

namespace tslam::app::exports {

inline const Rgb kBlack{0, 0, 0}, kGrey{150, 150, 150}, kLightGrey{225, 225, 225}, kWhite{255, 255, 255};
inline const Rgb kGgo{31, 119, 180}, kEkf{255, 127, 14}, kSms{44, 160, 44};
// ekf, sms, ggo, then any further stage.
inline const Rgb kStageColours[] = {{255, 127, 14}, {44, 160, 44}, {31, 119, 180}, {148, 103, 189}};

Rgb statusColour(MonitorStatus s);
// A sequential blue-to-red colour scale, f in [0, 1].
Rgb colourScale(double f);
std::string format(double v, int precision = 3);

// Maps data to pixels inside the plot area; y optionally logarithmic.
struct Axes {
  Vec2 corner, size;  // plot area, pixels (top-left corner)
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  bool log_y = false;
  double yValue(double y) const { return log_y ? std::log10(std::max(y, y0)) : y; }
  Vec2 at(double x, double y) const {
    const double fy0 = log_y ? std::log10(y0) : y0, fy1 = log_y ? std::log10(y1) : y1;
    const double fx = (x - x0) / (x1 - x0), fy = (yValue(y) - fy0) / (fy1 - fy0);
    return {corner.x() + fx * size.x(), corner.y() + (1.0 - std::clamp(fy, 0.0, 1.0)) * size.y()};
  }
};

std::vector<double> linearTicks(double a, double b);
void drawAxes(Canvas& c, const Axes& ax, const std::string& x_label, const std::string& y_label);
void marker(Canvas& c, const Vec2& p, MonitorStatus status);

struct LegendEntry {
  std::string label;
  Rgb colour;
  std::optional<MonitorStatus> status;  // a monitor marker, else a line
};

void legend(Canvas& c, Vec2 at, const std::vector<LegendEntry>& entries);

template <class Draw>
Plot render(int width, int height, const std::string& title, Draw draw) {
  SvgCanvas svg(width, height, title);
  RasterCanvas raster(width, height);
  draw(static_cast<Canvas&>(svg));
  draw(static_cast<Canvas&>(raster));
  return {svg.document(), raster.bgr().clone()};
}

}  // namespace tslam::app::exports
