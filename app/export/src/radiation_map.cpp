#include "tslam/app/export/radiation_map.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include "csv_table.hpp"
#include "tslam/hal/sim/world.hpp"

namespace tslam::app::exports {

namespace {

struct NearestOnPolyline {
  double arc_m = 0.0;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
};

// The point of the polyline nearest to p: its arc length and the segment's direction.
NearestOnPolyline nearestOnPolyline(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& arc,
                                    const Eigen::Vector3d& p) {
  NearestOnPolyline best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const Eigen::Vector3d segment = points[i + 1] - points[i];
    const double length2 = segment.squaredNorm();
    if (length2 <= 0) continue;
    const double f = std::clamp((p - points[i]).dot(segment) / length2, 0.0, 1.0);
    const double d2 = (points[i] + f * segment - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = {arc[i] + f * std::sqrt(length2), segment.normalized()};
    }
  }
  return best;
}

hal::Time stampOf(double t_s) { return hal::timeFromNanoseconds(std::llround(t_s * 1e9)); }

Eigen::Vector3d positionAt(const eval::Trajectory& trajectory, double t_s, double max_gap_s, bool& in_gap) {
  const eval::LookupOptions lookup{1e-6, true, max_gap_s};
  const auto T = eval::poseAt(trajectory, stampOf(t_s), lookup);
  in_gap = !T;
  return T ? Eigen::Vector3d(T->translation()) : Eigen::Vector3d::Zero();
}

double alongDirectionSigma(const Eigen::Matrix3d& C, const Eigen::Vector3d& direction) {
  return std::sqrt(std::max(0.0, direction.dot(C * direction)));
}

}  // namespace

ChainageModel ChainageModel::ofWorld(const hal::sim::World& world) {
  ChainageModel m;
  m.chainage_ = [&world](const Eigen::Vector3d& p) { return world.chainage(p); };
  m.direction_ = [&world](const Eigen::Vector3d& p) {
    return Eigen::Vector3d(world.T_world_reference(world.chainage(p)).linear().col(0));
  };
  m.closed_length_m_ = world.referenceClosed() ? world.referenceLength() : 0.0;
  m.description_ = "the simulated world's reference line";
  return m;
}

ChainageModel ChainageModel::alongTrajectory(const eval::Trajectory& trajectory) {
  auto points = std::make_shared<std::vector<Eigen::Vector3d>>();
  auto arc = std::make_shared<std::vector<double>>();
  for (const auto& pose : trajectory) {
    const Eigen::Vector3d p = pose.T_world_robot.translation();
    arc->push_back(points->empty() ? 0.0 : arc->back() + (p - points->back()).norm());
    points->push_back(p);
  }
  if (points->size() < 2) throw ExportError("chainage: the trajectory needs at least 2 poses");
  ChainageModel m;
  m.chainage_ = [points, arc](const Eigen::Vector3d& p) { return nearestOnPolyline(*points, *arc, p).arc_m; };
  m.direction_ = [points, arc](const Eigen::Vector3d& p) { return nearestOnPolyline(*points, *arc, p).direction; };
  m.description_ = "distance along the optimised trajectory (no world description)";
  return m;
}

double ChainageModel::separation(double a_m, double b_m) const {
  const double d = std::abs(a_m - b_m);
  if (closed_length_m_ <= 0) return d;
  const double wrapped = std::fmod(d, closed_length_m_);
  return std::min(wrapped, closed_length_m_ - wrapped);
}

Eigen::Matrix3d covarianceAt(const std::vector<KeyframeRow>& keyframes, double t_s) {
  if (keyframes.empty()) throw ExportError("covarianceAt: no keyframes");
  if (t_s <= keyframes.front().t_s) return keyframes.front().covariance_world;
  if (t_s >= keyframes.back().t_s) return keyframes.back().covariance_world;
  const auto after = std::upper_bound(keyframes.begin(), keyframes.end(), t_s,
                                      [](double t, const KeyframeRow& k) { return t < k.t_s; });
  const auto before = after - 1;
  const double f = (t_s - before->t_s) / (after->t_s - before->t_s);
  return (1.0 - f) * before->covariance_world + f * after->covariance_world;
}

RadiationMap placeReadings(const std::vector<ReadingRow>& readings, const std::string& readings_source,
                           const eval::Trajectory& ggo, const eval::Trajectory& ekf, const eval::Trajectory& sms,
                           const std::vector<KeyframeRow>& keyframes, const ChainageModel& chainage,
                           const PlacementOptions& options) {
  if (ggo.empty() || ekf.empty() || sms.empty()) throw ExportError("placing readings: empty trajectory");
  const double first_s = std::max(hal::toSeconds(ggo.front().stamp), hal::toSeconds(ekf.front().stamp));
  const double last_s = std::min(hal::toSeconds(ggo.back().stamp), hal::toSeconds(ekf.back().stamp));
  RadiationMap map;
  for (const ReadingRow& r : readings) {
    const double t = options.at_interval_middle ? r.t_s - 0.5 * r.interval_s : r.t_s;
    if (t < first_s - options.span_tolerance_s || t > last_s + options.span_tolerance_s)
      throw ExportError(readings_source + ":" + std::to_string(r.line) + ": reading at t=" + formatNumber(r.t_s) +
                        " s is outside the run's time span [" + formatNumber(first_s) + ", " + formatNumber(last_s) +
                        "] s (keyframes)");
    PlacedReading placed;
    placed.reading = r;
    placed.t_placed_s = std::clamp(t, first_s, last_s);
    bool gap_ggo = false, gap_ekf = false, gap_sms = false;
    placed.p_world = positionAt(ggo, placed.t_placed_s, options.max_keyframe_gap_s, gap_ggo);
    placed.p_world_ekf = positionAt(ekf, placed.t_placed_s, options.max_keyframe_gap_s, gap_ekf);
    placed.p_world_sms = positionAt(sms, placed.t_placed_s, options.max_keyframe_gap_s, gap_sms);
    if (gap_ggo || gap_ekf || gap_sms) {
      ++map.unplaced;
      continue;
    }
    const Eigen::Matrix3d C = covarianceAt(keyframes, placed.t_placed_s);
    placed.sigma_m = std::sqrt(std::max(0.0, C.trace()));
    placed.sigma_chainage_m = alongDirectionSigma(C, chainage.direction(placed.p_world));
    placed.chainage_m = chainage.chainage(placed.p_world);
    placed.chainage_ekf_m = chainage.chainage(placed.p_world_ekf);
    placed.chainage_sms_m = chainage.chainage(placed.p_world_sms);
    map.readings.push_back(placed);
  }
  return map;
}

void writeRadiationCsv(const std::filesystem::path& path, const RadiationMap& map) {
  std::ofstream out(path);
  if (!out) throw ExportError(path.string() + ": cannot write");
  out << "t,x,y,z,chainage_m,dose_rate_uSv_h,counts,interval_s,sigma_m,sigma_chainage_m,ekf_x,ekf_y,ekf_z,"
         "ekf_chainage_m\n";
  for (const PlacedReading& p : map.readings) {
    out << formatNumber(p.reading.t_s);
    for (double v : {p.p_world.x(), p.p_world.y(), p.p_world.z(), p.chainage_m, p.reading.dose_uSv_h})
      out << "," << formatNumber(v);
    out << "," << p.reading.counts;
    for (double v : {p.reading.interval_s, p.sigma_m, p.sigma_chainage_m, p.p_world_ekf.x(), p.p_world_ekf.y(),
                     p.p_world_ekf.z(), p.chainage_ekf_m})
      out << "," << formatNumber(v);
    out << "\n";
  }
  out.flush();
  if (!out) throw ExportError(path.string() + ": write failed");
}

}  // namespace tslam::app::exports
