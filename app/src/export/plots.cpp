#include "tslam/app/export/plots.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>

#include "canvas.hpp"

namespace tslam::app::exports {

namespace {

const Rgb kBlack{0, 0, 0}, kGrey{150, 150, 150}, kLightGrey{225, 225, 225}, kWhite{255, 255, 255};
const Rgb kGgo{31, 119, 180}, kEkf{255, 127, 14};
const Rgb kStageColours[] = {{255, 127, 14}, {44, 160, 44}, {31, 119, 180}, {148, 103, 189}};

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

std::string format(double v, int precision = 3) {
  std::ostringstream out;
  out << std::setprecision(precision) << v;
  return out.str();
}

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

struct LegendEntry {
  std::string label;
  Rgb colour;
  std::optional<MonitorStatus> status;  // a monitor marker, else a line
};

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

template <class Draw>
Plot render(int width, int height, const std::string& title, Draw draw) {
  SvgCanvas svg(width, height, title);
  RasterCanvas raster(width, height);
  draw(static_cast<Canvas&>(svg));
  draw(static_cast<Canvas&>(raster));
  return {svg.document(), raster.bgr().clone()};
}

// The dose axis: whole decades around every positive value shown.
std::pair<double, double> doseRange(const RadiationMap& map, const std::vector<MonitorVerdict>& verdicts) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  auto include = [&](double v) {
    if (v > 0) lo = std::min(lo, v), hi = std::max(hi, v);
  };
  for (const auto& r : map.readings) include(r.reading.dose_uSv_h);
  for (const auto& v : verdicts) include(v.monitor.reading_uSv_h), include(v.expected_uSv_h);
  if (!(hi > 0)) return {0.01, 1.0};
  return {std::pow(10.0, std::floor(std::log10(lo))), std::pow(10.0, std::ceil(std::log10(hi) + 1e-9))};
}

std::pair<double, double> chainageRange(const RadiationMap& map) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& r : map.readings) {
    lo = std::min({lo, r.chainage_m, r.chainage_ekf_m});
    hi = std::max({hi, r.chainage_m, r.chainage_ekf_m});
  }
  if (!(hi > lo)) return {0.0, 1.0};
  const double margin = 0.02 * (hi - lo);
  return {lo - margin, hi + margin};
}

void doseCurve(Canvas& c, const Axes& ax, const RadiationMap& map, bool ekf, Rgb colour) {
  std::vector<Vec2> points;
  for (const auto& r : map.readings)
    points.push_back(ax.at(ekf ? r.chainage_ekf_m : r.chainage_m, r.reading.dose_uSv_h));
  // A wrap of the ring's chainage would draw a line across the whole plot: split there.
  std::vector<Vec2> piece;
  for (const Vec2& p : points) {
    if (!piece.empty() && std::abs(p.x() - piece.back().x()) > 0.5 * ax.size.x()) {
      c.polyline(piece, colour, 1.5);
      piece.clear();
    }
    piece.push_back(p);
  }
  if (piece.size() > 1) c.polyline(piece, colour, 1.5);
}

}  // namespace

Plot plotDoseVsChainage(const RadiationMap& map, const std::vector<MonitorVerdict>& verdicts,
                        const std::vector<DoorMark>& doors) {
  constexpr int kWidth = 1200, kHeight = 520;
  Axes ax;
  ax.corner = {80, 50};
  ax.size = {kWidth - 110.0, kHeight - 130.0};
  std::tie(ax.x0, ax.x1) = chainageRange(map);
  std::tie(ax.y0, ax.y1) = doseRange(map, verdicts);
  ax.log_y = true;
  auto inside = [&](double chainage) { return chainage >= ax.x0 && chainage <= ax.x1; };
  return render(kWidth, kHeight, "Dose rate against chainage", [&](Canvas& c) {
    drawAxes(c, ax, "chainage [m]", "dose rate [uSv/h]");
    for (const auto& d : doors) {
      if (!inside(d.chainage_m)) continue;
      const Vec2 top = ax.at(d.chainage_m, ax.y1), bottom = ax.at(d.chainage_m, ax.y0);
      c.line(top, bottom, d.anchored ? Rgb{90, 90, 90} : kGrey, 1.2, true);
      c.text(top + Vec2(3, 12), d.id, 11, {90, 90, 90}, Anchor::start);
    }
    doseCurve(c, ax, map, true, kEkf);
    doseCurve(c, ax, map, false, kGgo);
    for (const auto& v : verdicts) {
      if (!inside(v.chainage_m)) continue;
      if (v.status != MonitorStatus::not_surveyed) {  // the robot's expectation, +- its sigma
        const Vec2 lo = ax.at(v.chainage_m, std::max(v.expected_uSv_h - v.sigma_uSv_h, ax.y0));
        const Vec2 hi = ax.at(v.chainage_m, v.expected_uSv_h + v.sigma_uSv_h);
        c.line(lo, hi, kBlack, 1.5);
        const Vec2 e = ax.at(v.chainage_m, v.expected_uSv_h);
        c.line(e - Vec2(5, 0), e + Vec2(5, 0), kBlack, 1.5);
      }
      const Vec2 p = ax.at(v.chainage_m, v.monitor.reading_uSv_h);
      marker(c, p, v.status);
      c.text(p + Vec2(0, -11), v.monitor.id, 10, kBlack, Anchor::middle);
    }
    legend(c, {ax.corner.x() + 130, 24},
           {{"GGO placement", kGgo, {}},
            {"EKF placement", kEkf, {}},
            {"door", kGrey, {}},
            {"agrees", kBlack, MonitorStatus::agrees},
            {"suspect", kBlack, MonitorStatus::suspect},
            {"disagrees", kBlack, MonitorStatus::disagrees},
            {"not surveyed", kBlack, MonitorStatus::not_surveyed},
            {"robot: expected +- sigma", kBlack, {}}});
  });
}

Plot plotTopView(const MapImage& background, const RadiationMap& map, const std::vector<MonitorVerdict>& verdicts,
                 const std::vector<DoorMark>& doors) {
  constexpr int kMargin = 40, kBar = 90;
  const int width = background.bgr.cols + 2 * kMargin + kBar, height = background.bgr.rows + 2 * kMargin;
  auto [dose_lo, dose_hi] = doseRange(map, {});
  const double log_lo = std::log10(dose_lo), log_hi = std::log10(dose_hi);
  auto fraction = [&](double dose) { return (std::log10(std::max(dose, dose_lo)) - log_lo) / (log_hi - log_lo); };
  auto at = [&](const Eigen::Vector3d& p) {
    const cv::Point px = background.pixelOf(p.x(), p.y());
    return Vec2(px.x + kMargin + 0.5, px.y + kMargin + 0.5);
  };
  return render(width, height, "Top view, trajectory coloured by dose rate", [&](Canvas& c) {
    c.image(background.bgr, {kMargin, kMargin});
    for (std::size_t i = 1; i < map.readings.size(); ++i)
      c.line(at(map.readings[i - 1].p_world), at(map.readings[i].p_world),
             colourScale(fraction(map.readings[i].reading.dose_uSv_h)), 4);
    for (const auto& d : doors) {
      c.rect(at(d.p_world) - Vec2(4, 4), {8, 8}, d.anchored ? kBlack : kGrey);
      c.text(at(d.p_world) + Vec2(7, -6), d.id, 11, kBlack, Anchor::start);
    }
    for (const auto& v : verdicts)
      if (v.monitor.p_world) marker(c, at(*v.monitor.p_world), v.status);
    const double bar_x = width - kBar + 10, bar_top = kMargin, bar_h = height - 2.0 * kMargin;
    for (int i = 0; i < 100; ++i)
      c.rect({bar_x, bar_top + bar_h * (99 - i) / 100.0}, {16, bar_h / 100.0 + 1}, colourScale((i + 0.5) / 100.0));
    for (double d = log_lo; d <= log_hi + 1e-9; d += 1)
      c.text({bar_x + 20, bar_top + bar_h * (1.0 - (d - log_lo) / (log_hi - log_lo)) + 4}, format(std::pow(10.0, d)),
             11, kBlack, Anchor::start);
    c.text({bar_x - 6, bar_top - 12}, "uSv/h", 12, kBlack, Anchor::start);
    c.text({kMargin, kMargin - 14}, "x right, y up (world frame); squares: doors; markers: monitors", 12, kBlack,
           Anchor::start);
  });
}

Plot plotErrorVsDistance(const std::vector<std::pair<std::string, std::vector<eval::DistanceBin>>>& stages) {
  constexpr int kWidth = 900, kHeight = 420;
  Axes ax;
  ax.corner = {80, 50};
  ax.size = {kWidth - 110.0, kHeight - 130.0};
  ax.x1 = 1.0;
  ax.y1 = 1e-3;
  for (const auto& [name, bins] : stages)
    for (const auto& b : bins) ax.x1 = std::max(ax.x1, b.to_m), ax.y1 = std::max(ax.y1, b.translation_m.rmse * 1.1);
  return render(kWidth, kHeight, "Position error against distance travelled", [&](Canvas& c) {
    drawAxes(c, ax, "distance travelled [m]", "RMS position error [m]");
    std::vector<LegendEntry> entries;
    for (std::size_t s = 0; s < stages.size(); ++s) {
      const Rgb colour = kStageColours[s % std::size(kStageColours)];
      std::vector<Vec2> points;
      for (const auto& b : stages[s].second) points.push_back(ax.at(0.5 * (b.from_m + b.to_m), b.translation_m.rmse));
      if (points.size() > 1) c.polyline(points, colour, 2);
      for (const Vec2& p : points) c.circle(p, 2.5, colour, colour);
      entries.push_back({stages[s].first, colour, {}});
    }
    legend(c, {ax.corner.x() + 250, 24}, entries);
  });
}

void writePlot(const std::filesystem::path& stem, const Plot& plot) {
  writeText(std::filesystem::path(stem).replace_extension(".svg"),
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" + plot.svg);
  writePng(std::filesystem::path(stem).replace_extension(".png"), plot.bgr);
}

}  // namespace tslam::app::exports
