#include "plot_parts.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace tslam::app::exports {

Rgb statusColour(MonitorStatus s) {
  switch (s) {
    case MonitorStatus::agrees: return {26, 150, 65};
    case MonitorStatus::suspect: return {240, 180, 0};
    case MonitorStatus::disagrees: return {215, 25, 28};
    case MonitorStatus::not_surveyed: return kGrey;
  }
  return kGrey;
}

// A sequential blue-to-red colour scale, f in [0, 1].
Rgb colourScale(double f) {
  static const Rgb stops[] = {{49, 54, 149},   {69, 117, 180}, {116, 173, 209},
                              {254, 224, 144}, {244, 109, 67}, {165, 0, 38}};
  const double x = std::clamp(f, 0.0, 1.0) * 5.0;
  const int i = std::min(4, static_cast<int>(x));
  const double u = x - i;
  auto mix = [u](std::uint8_t a, std::uint8_t b) { return static_cast<std::uint8_t>(std::lround(a + u * (b - a))); };
  return {mix(stops[i].r, stops[i + 1].r), mix(stops[i].g, stops[i + 1].g), mix(stops[i].b, stops[i + 1].b)};
}

std::string format(double v, int precision) {
  std::ostringstream out;
  out << std::setprecision(precision) << v;
  return out.str();
}

std::vector<double> linearTicks(double a, double b) {
  const double raw = (b - a) / 6.0;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  const double step = decade * (raw / decade < 2 ? 2 : raw / decade < 5 ? 5 : 10);
  std::vector<double> ticks;
  for (double t = std::ceil(a / step) * step; t <= b + 1e-9 * step; t += step)
    ticks.push_back(std::abs(t) < 1e-9 * step ? 0.0 : t);  // no "-0" label
  return ticks;
}

void drawAxes(Canvas& c, const Axes& ax, const std::string& x_label, const std::string& y_label) {
  c.rect(ax.corner, ax.size, {250, 250, 250});
  for (double t : linearTicks(ax.x0, ax.x1)) {
    const Vec2 p = ax.at(t, ax.y0);
    c.line({p.x(), ax.corner.y()}, {p.x(), ax.corner.y() + ax.size.y()}, kLightGrey, 1);
    c.text({p.x(), ax.corner.y() + ax.size.y() + 16}, format(t, 6), 12, kBlack, Anchor::middle);
  }
  std::vector<double> y_ticks;
  if (ax.log_y)
    for (double d = std::ceil(std::log10(ax.y0) - 1e-9); d <= std::log10(ax.y1) + 1e-9; d += 1)
      y_ticks.push_back(std::pow(10.0, d));
  else
    y_ticks = linearTicks(ax.y0, ax.y1);
  for (double t : y_ticks) {
    const Vec2 p = ax.at(ax.x0, t);
    c.line({ax.corner.x(), p.y()}, {ax.corner.x() + ax.size.x(), p.y()}, kLightGrey, 1);
    c.text({ax.corner.x() - 6, p.y() + 4}, format(t), 12, kBlack, Anchor::end);
  }
  const Vec2 bottom_left = ax.corner + Vec2(0, ax.size.y());
  c.line(bottom_left, ax.corner + ax.size, kBlack, 1);
  c.line(bottom_left, ax.corner, kBlack, 1);
  c.text({ax.corner.x() + ax.size.x() / 2, ax.corner.y() + ax.size.y() + 36}, x_label, 14, kBlack, Anchor::middle);
  c.text({ax.corner.x(), ax.corner.y() - 10}, y_label, 14, kBlack, Anchor::start);
}

void marker(Canvas& c, const Vec2& p, MonitorStatus status) {
  const Rgb fill = statusColour(status);
  switch (status) {
    case MonitorStatus::agrees: c.circle(p, 6, fill, kBlack); break;
    case MonitorStatus::suspect: c.polygon({p + Vec2(0, -8), p + Vec2(7, 5), p + Vec2(-7, 5)}, fill, kBlack); break;
    case MonitorStatus::disagrees:
      c.polygon({p + Vec2(0, -8), p + Vec2(8, 0), p + Vec2(0, 8), p + Vec2(-8, 0)}, fill, kBlack);
      break;
    case MonitorStatus::not_surveyed: c.circle(p, 5, kWhite, kGrey); break;
  }
}

void legend(Canvas& c, Vec2 at, const std::vector<LegendEntry>& entries) {
  for (const auto& e : entries) {
    if (e.status)
      marker(c, at + Vec2(10, -4), *e.status);
    else
      c.line(at + Vec2(0, -4), at + Vec2(20, -4), e.colour, 3, e.label.rfind("door", 0) == 0);
    c.text(at + Vec2(28, 0), e.label, 12, kBlack, Anchor::start);
    at.x() += 40 + 7.0 * static_cast<double>(e.label.size());
  }
}

}  // namespace tslam::app::exports
