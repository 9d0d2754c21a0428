// The figures an operator reads the tunnel by: the straightened tunnel with
// its dose band and monitors, the stages' paths against the truth, and the
// error against the distance since the last door.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "plot_parts.hpp"
#include "tslam/app/export/plots.hpp"

namespace tslam::app::exports {

namespace {

// 1, 2 or 5 times a power of ten, at least x.
double niceCeil(double x) {
  const double decade = std::pow(10.0, std::floor(std::log10(std::max(x, 1e-9))));
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (f * decade >= x - 1e-9 * decade) return f * decade;
  return 10 * decade;
}

struct DoseScale {
  double log_lo = -2, log_hi = 0;
  double fraction(double dose) const {
    return (std::log10(std::max(dose, std::pow(10.0, log_lo))) - log_lo) / (log_hi - log_lo);
  }
};

DoseScale doseScaleOf(const RadiationMap& map) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (const auto& r : map.readings)
    if (r.reading.dose_uSv_h > 0) lo = std::min(lo, r.reading.dose_uSv_h), hi = std::max(hi, r.reading.dose_uSv_h);
  if (!(hi > 0)) return {};
  return {std::floor(std::log10(lo)), std::max(std::floor(std::log10(lo)) + 1, std::ceil(std::log10(hi) - 1e-9))};
}

void colourBar(Canvas& c, const DoseScale& scale, Vec2 at, double width) {
  for (int i = 0; i < 100; ++i)
    c.rect(at + Vec2(width * i / 100.0, 0), {width / 100.0 + 0.5, 12}, colourScale((i + 0.5) / 100.0));
  for (double d = scale.log_lo; d <= scale.log_hi + 1e-9; d += 1)
    c.text(at + Vec2(width * (d - scale.log_lo) / (scale.log_hi - scale.log_lo), 26), format(std::pow(10.0, d)), 11,
           kBlack, Anchor::middle);
  c.text(at + Vec2(width + 8, 11), "dose rate [\xC2\xB5Sv/h] (GGO placement)", 12, kBlack, Anchor::start);
}

// Mean dose rate per metre of chainage (GGO placement); NaN where no reading fell.
std::vector<double> doseProfile(const RadiationMap& map, double length_m) {
  const auto bins = static_cast<std::size_t>(std::ceil(length_m));
  std::vector<double> sum(bins, 0.0), n(bins, 0.0);
  for (const auto& r : map.readings) {
    const auto i = static_cast<std::size_t>(std::clamp(r.chainage_m, 0.0, length_m - 1e-9));
    if (i < bins) sum[i] += r.reading.dose_uSv_h, n[i] += 1;
  }
  for (std::size_t i = 0; i < bins; ++i) sum[i] = n[i] > 0 ? sum[i] / n[i] : std::numeric_limits<double>::quiet_NaN();
  return sum;
}

}  // namespace

Plot plotStraightenedTunnel(const RadiationMap& map, const std::vector<MonitorVerdict>& verdicts,
                            const std::vector<DoorMark>& doors, double length_m) {
  if (!(length_m > 0))
    for (const auto& r : map.readings) length_m = std::max(length_m, r.chainage_m + 1);
  length_m = std::max(length_m, 10.0);
  constexpr int kWidth = 1400, kLeft = 70, kRight = 30, kTop = 70, kRowHeight = 92, kBand = 26;
  const double row_m = std::max(100.0, niceCeil(length_m / 8));
  const int rows = static_cast<int>(std::ceil(length_m / row_m));
  const double px_per_m = (kWidth - kLeft - kRight) / row_m;
  const DoseScale scale = doseScaleOf(map);
  const std::vector<double> profile = doseProfile(map, length_m);
  auto where = [&](double s, double dy) {
    const int row = std::clamp(static_cast<int>(s / row_m), 0, rows - 1);
    return Vec2(kLeft + (s - row * row_m) * px_per_m, kTop + row * kRowHeight + dy);
  };
  return render(kWidth, kTop + rows * kRowHeight + 20, "The tunnel straightened along the chainage", [&](Canvas& c) {
    colourBar(c, scale, {kLeft, 14}, 300);
    legend(c, {kLeft + 720, 26},
           {{"agrees", kBlack, MonitorStatus::agrees},
            {"suspect", kBlack, MonitorStatus::suspect},
            {"disagrees", kBlack, MonitorStatus::disagrees},
            {"not surveyed", kBlack, MonitorStatus::not_surveyed}});
    for (int row = 0; row < rows; ++row) {
      const double s0 = row * row_m, y = kTop + row * kRowHeight + 30;
      c.rect({kLeft, y}, {std::min(row_m, length_m - s0) * px_per_m, kBand}, kLightGrey);
      for (std::size_t i = static_cast<std::size_t>(s0); i < profile.size() && i < s0 + row_m; ++i)
        if (!std::isnan(profile[i]))
          c.rect(where(static_cast<double>(i), 30), {px_per_m + 0.5, kBand}, colourScale(scale.fraction(profile[i])));
      for (double t : linearTicks(0, row_m))
        if (s0 + t <= length_m + 1e-9) {
          const Vec2 tick(kLeft + t * px_per_m, y + kBand);
          c.line(tick, tick + Vec2(0, 4), kBlack, 1);
          c.text(tick + Vec2(0, 17), format(s0 + t, 6), 11, kBlack, Anchor::middle);
        }
      c.text({kLeft - 8, y + kBand - 8}, "row " + std::to_string(row + 1), 11, kGrey, Anchor::end);
    }
    for (const auto& d : doors) {
      if (d.chainage_m < 0 || d.chainage_m > length_m) continue;
      c.line(where(d.chainage_m, 26), where(d.chainage_m, 30 + kBand + 2), d.anchored ? kBlack : kGrey, 2.5);
      c.text(where(d.chainage_m, 30 + kBand + 30), d.id, 10, {90, 90, 90}, Anchor::middle);
    }
    for (const auto& v : verdicts) {
      if (v.chainage_m < 0 || v.chainage_m > length_m) continue;
      marker(c, where(v.chainage_m, 16), v.status);
      if (v.flagged()) c.text(where(v.chainage_m, 2), v.monitor.id, 11, kBlack, Anchor::middle);
    }
    c.text({kLeft, kTop + rows * kRowHeight + 12},
           "chainage [m], " + format(row_m, 6) +
               " m per row; markers: monitors at their listed chainage "
               "(labelled when flagged); black ticks: doors anchored on this run",
           11, kBlack, Anchor::start);
  });
}

Plot plotTrajectories(const std::vector<StagePath>& paths) {
  constexpr int kWidth = 900, kHeight = 900, kMargin = 70;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& path : paths)
    for (const auto& p : path.p_world)
      x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x()), y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
  if (!(x1 > x0)) x0 = -1, x1 = 1;
  if (!(y1 > y0)) y0 = -1, y1 = 1;
  const double side_m = 1.04 * std::max(x1 - x0, y1 - y0), cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  Axes ax;  // equal scale: a square of side_m metres
  ax.corner = {kMargin, 50};
  ax.size = {kWidth - kMargin - 30.0, kHeight - 130.0};
  const double px_per_m = std::min(ax.size.x(), ax.size.y()) / side_m;
  ax.size = {side_m * px_per_m, side_m * px_per_m};
  ax.x0 = cx - side_m / 2, ax.x1 = cx + side_m / 2, ax.y0 = cy - side_m / 2, ax.y1 = cy + side_m / 2;
  return render(kWidth, kHeight, "Trajectories from above: EKF, SMS and GGO against the truth", [&](Canvas& c) {
    drawAxes(c, ax, "x [m] (world frame)", "y [m]");
    std::vector<LegendEntry> entries;
    for (std::size_t i = 0; i < paths.size(); ++i) {
      const Rgb colour = i == 0 ? kBlack : kStageColours[(i - 1) % std::size(kStageColours)];
      std::vector<Vec2> points;
      for (const auto& p : paths[i].p_world) points.push_back(ax.at(p.x(), p.y()));
      if (points.size() > 1) c.polyline(points, colour, i == 0 ? 3.0 : 1.6);
      entries.push_back({paths[i].name, colour, {}});
    }
    legend(c, {ax.corner.x() + 60, 24}, entries);
    const double bar_m = niceCeil(side_m / 8);
    const Vec2 bar = ax.corner + Vec2(20, ax.size.y() - 20);
    c.line(bar, bar + Vec2(bar_m * px_per_m, 0), kBlack, 4);
    c.text(bar + Vec2(bar_m * px_per_m / 2, -8), format(bar_m, 6) + " m", 12, kBlack, Anchor::middle);
  });
}

std::vector<SinceDoorSample> errorSinceDoor(const eval::Trajectory& truth, const eval::Trajectory& stage,
                                            const std::vector<KeyframeRow>& keyframes) {
  std::vector<SinceDoorSample> samples;
  double since_m = 0.0;
  const eval::LookupOptions lookup{1e-6, true, 1e9};
  for (std::size_t i = 0; i < keyframes.size() && i < stage.size(); ++i) {
    if (i > 0) since_m += (keyframes[i].p_world - keyframes[i - 1].p_world).norm();
    if (!keyframes[i].door_id.empty()) since_m = 0.0;
    const auto T_true = eval::poseAt(truth, stage[i].stamp, lookup);
    if (!T_true) continue;
    samples.push_back({since_m, (stage[i].T_world_robot.translation() - T_true->translation()).norm()});
  }
  return samples;
}

Plot plotErrorSinceDoor(const std::vector<std::pair<std::string, std::vector<SinceDoorSample>>>& stages, double bin_m) {
  constexpr int kWidth = 900, kHeight = 420;
  Axes ax;
  ax.corner = {80, 50};
  ax.size = {kWidth - 110.0, kHeight - 130.0};
  ax.x1 = bin_m;
  ax.y1 = 1e-3;
  std::vector<std::pair<std::string, std::map<int, std::pair<double, int>>>> binned;
  for (const auto& [name, samples] : stages) {
    std::map<int, std::pair<double, int>> bins;  // bin -> (sum of squares, count)
    for (const auto& s : samples) {
      auto& b = bins[static_cast<int>(s.since_door_m / bin_m)];
      b.first += s.error_m * s.error_m, ++b.second;
      ax.x1 = std::max(ax.x1, (std::floor(s.since_door_m / bin_m) + 1) * bin_m);
    }
    for (const auto& [i, b] : bins) ax.y1 = std::max(ax.y1, 1.1 * std::sqrt(b.first / b.second));
    binned.emplace_back(name, bins);
  }
  return render(kWidth, kHeight, "Position error against the distance since the last door", [&](Canvas& c) {
    drawAxes(c, ax, "distance since the last anchored door [m]", "RMS position error [m]");
    std::vector<LegendEntry> entries;
    for (std::size_t s = 0; s < binned.size(); ++s) {
      const Rgb colour = kStageColours[s % std::size(kStageColours)];
      std::vector<Vec2> points;
      for (const auto& [i, b] : binned[s].second)
        points.push_back(ax.at((i + 0.5) * bin_m, std::sqrt(b.first / b.second)));
      if (points.size() > 1) c.polyline(points, colour, 2);
      for (const Vec2& p : points) c.circle(p, 2.5, colour, colour);
      entries.push_back({binned[s].first, colour, {}});
    }
    legend(c, {ax.corner.x() + 250, 24}, entries);
  });
}

}  // namespace tslam::app::exports
