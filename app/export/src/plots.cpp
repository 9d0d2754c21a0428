#include "tslam/app/export/plots.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>

#include "canvas.hpp"
#include "plot_parts.hpp"

namespace tslam::app::exports {

namespace {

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
    drawAxes(c, ax, "chainage [m]", "dose rate [\xC2\xB5Sv/h]");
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

namespace {

// Metre ticks along the top view's left and bottom edges, and a scale bar.
void topViewFrame(Canvas& c, const MapImage& background, int margin) {
  const double res = background.resolution_m, w = background.bgr.cols, h = background.bgr.rows;
  const double x0 = background.origin_x_m, x1 = x0 + w * res, y1 = background.origin_y_m, y0 = y1 - h * res;
  const Vec2 corner(margin, margin);
  c.line(corner + Vec2(0, h), corner + Vec2(w, h), kBlack, 1);
  c.line(corner, corner + Vec2(0, h), kBlack, 1);
  for (double t : linearTicks(x0, x1)) {
    const double px = margin + (t - x0) / res;
    c.line({px, margin + h}, {px, margin + h + 5}, kBlack, 1);
    c.text({px, margin + h + 18}, format(t, 6), 11, kBlack, Anchor::middle);
  }
  for (double t : linearTicks(y0, y1)) {
    const double py = margin + (y1 - t) / res;
    c.line({margin - 5.0, py}, {double(margin), py}, kBlack, 1);
    c.text({margin - 7.0, py + 4}, format(t, 6), 11, kBlack, Anchor::end);
  }
  c.text({margin + w / 2, margin + h + 34}, "x [m] (world frame)", 12, kBlack, Anchor::middle);
  c.text({4.0, margin - 8.0}, "y [m]", 12, kBlack, Anchor::start);
  const double raw_m = (x1 - x0) / 6, decade = std::pow(10.0, std::floor(std::log10(raw_m)));
  const double bar_m = decade * (raw_m / decade < 2 ? 1 : raw_m / decade < 5 ? 2 : 5);
  const Vec2 bar = corner + Vec2(16, h - 16);
  c.rect(bar - Vec2(6, 20), {bar_m / res + 12, 28}, kWhite);
  c.line(bar, bar + Vec2(bar_m / res, 0), kBlack, 4);
  c.text(bar + Vec2(bar_m / res / 2, -6), format(bar_m, 6) + " m", 12, kBlack, Anchor::middle);
}

}  // namespace

Plot plotTopView(const MapImage& background, const RadiationMap& map, const std::vector<MonitorVerdict>& verdicts,
                 const std::vector<DoorMark>& doors) {
  constexpr int kMargin = 60, kBar = 90;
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
    topViewFrame(c, background, kMargin);
    const double bar_x = width - kBar + 10, bar_top = kMargin, bar_h = height - 2.0 * kMargin;
    for (int i = 0; i < 100; ++i)
      c.rect({bar_x, bar_top + bar_h * (99 - i) / 100.0}, {16, bar_h / 100.0 + 1}, colourScale((i + 0.5) / 100.0));
    for (double d = log_lo; d <= log_hi + 1e-9; d += 1)
      c.text({bar_x + 20, bar_top + bar_h * (1.0 - (d - log_lo) / (log_hi - log_lo)) + 4}, format(std::pow(10.0, d)),
             11, kBlack, Anchor::start);
    c.text({bar_x - 6, bar_top - 12}, "\xC2\xB5Sv/h", 12, kBlack, Anchor::start);
    c.text({kMargin, kMargin - 24}, "squares: doors (black: anchored); markers: monitors by verdict", 12, kBlack,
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
