#include "tslam/app/export/monitor_check.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "csv_table.hpp"

namespace tslam::app::exports {

namespace {

// uSv/h per (count/s): the probe's calibration, recovered from the readings.
double dosePerCountRate(const RadiationMap& map) {
  std::vector<double> factors;
  for (const auto& p : map.readings)
    if (p.reading.counts > 0) factors.push_back(p.reading.dose_uSv_h * p.reading.interval_s / p.reading.counts);
  if (factors.empty()) return 0.0;
  std::nth_element(factors.begin(), factors.begin() + static_cast<std::ptrdiff_t>(factors.size() / 2), factors.end());
  return factors[factors.size() / 2];
}

double distance(const MonitorVerdict& v, const PlacedReading& r, const ChainageModel& chainage, Placement placement) {
  const Eigen::Vector3d& p = placement == Placement::ggo ? r.p_world : r.p_world_ekf;
  if (v.monitor.p_world) return (p - *v.monitor.p_world).head<2>().norm();
  return chainage.separation(placement == Placement::ggo ? r.chainage_m : r.chainage_ekf_m, v.chainage_m);
}

// The nearest readings: all within min_radius_m, then up to radius_m until they hold
// target_counts and min_counting_s.
std::vector<const PlacedReading*> nearestReadings(const MonitorVerdict& v, const RadiationMap& map,
                                                  const ChainageModel& chainage, const MonitorCriterion& criterion,
                                                  Placement placement) {
  std::vector<std::pair<double, const PlacedReading*>> by_distance;
  for (const PlacedReading& r : map.readings) {
    const double d = distance(v, r, chainage, placement);
    if (d <= criterion.radius_m) by_distance.emplace_back(d, &r);
  }
  std::sort(by_distance.begin(), by_distance.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<const PlacedReading*> used;
  std::uint64_t counts = 0;
  double counting_s = 0.0;
  for (const auto& [d, r] : by_distance) {
    if (d > criterion.min_radius_m && counts >= criterion.target_counts && counting_s >= criterion.min_counting_s)
      break;
    used.push_back(r);
    counts += r->reading.counts;
    counting_s += r->reading.interval_s;
  }
  return used;
}

// E, its counting sigma and the field's spread beyond counting noise.
void estimate(MonitorVerdict& v, const std::vector<const PlacedReading*>& used, double k) {
  for (const PlacedReading* r : used) {
    v.counts += r->reading.counts;
    v.counting_s += r->reading.interval_s;
  }
  v.readings = used.size();
  v.expected_uSv_h = k * static_cast<double>(v.counts) / v.counting_s;
  v.sigma_counting_uSv_h = k * std::sqrt(std::max<double>(static_cast<double>(v.counts), 1.0)) / v.counting_s;
  if (used.size() < 2) return;
  double spread2 = 0.0, poisson2 = 0.0;
  for (const PlacedReading* r : used) {
    const double dose = k * r->reading.counts / r->reading.interval_s;
    spread2 += (dose - v.expected_uSv_h) * (dose - v.expected_uSv_h);
    poisson2 += k * v.expected_uSv_h / r->reading.interval_s;  // variance of one reading at rate E
  }
  const double n = static_cast<double>(used.size());
  v.sigma_field_uSv_h = std::sqrt(std::max(0.0, spread2 / (n - 1) - poisson2 / n));
}

MonitorStatus classify(double z, const MonitorCriterion& c) {
  const double magnitude = std::abs(z);
  if (magnitude < c.suspect_z) return MonitorStatus::agrees;
  return magnitude < c.disagree_z ? MonitorStatus::suspect : MonitorStatus::disagrees;
}

}  // namespace

const char* toString(MonitorStatus status) noexcept {
  switch (status) {
    case MonitorStatus::agrees: return "agrees";
    case MonitorStatus::suspect: return "suspect";
    case MonitorStatus::disagrees: return "disagrees";
    case MonitorStatus::not_surveyed: return "not_surveyed";
  }
  return "?";
}

int severityRank(MonitorStatus status) noexcept {
  switch (status) {
    case MonitorStatus::disagrees: return 0;
    case MonitorStatus::suspect: return 1;
    case MonitorStatus::agrees: return 2;
    case MonitorStatus::not_surveyed: return 3;
  }
  return 4;
}

std::vector<MonitorVerdict> judgeMonitors(const std::vector<MonitorRow>& monitors, const RadiationMap& map,
                                          const ChainageModel& chainage, const MonitorCriterion& criterion,
                                          Placement placement) {
  const double k = dosePerCountRate(map);
  std::vector<MonitorVerdict> verdicts;
  for (const MonitorRow& m : monitors) {
    MonitorVerdict v;
    v.monitor = m;
    v.chainage_m = m.chainage_m ? *m.chainage_m : chainage.chainage(*m.p_world);
    const std::vector<const PlacedReading*> used = nearestReadings(v, map, chainage, criterion, placement);
    double counting_s = 0.0;
    for (const PlacedReading* r : used) counting_s += r->reading.interval_s;
    if (counting_s >= criterion.min_counting_s) {
      if (k <= 0) throw ExportError("monitor " + m.id + ": no probe reading has counts; the dose per count is unknown");
      estimate(v, used, k);
      const double tolerance = criterion.relative_tolerance * v.expected_uSv_h;
      v.sigma_uSv_h = std::sqrt(v.sigma_counting_uSv_h * v.sigma_counting_uSv_h +
                                v.sigma_field_uSv_h * v.sigma_field_uSv_h + tolerance * tolerance);
      v.z = (m.reading_uSv_h - v.expected_uSv_h) / v.sigma_uSv_h;
      v.status = classify(v.z, criterion);
    }
    verdicts.push_back(std::move(v));
  }
  return verdicts;
}

void writeVerdictsCsv(const std::filesystem::path& path, const std::vector<MonitorVerdict>& verdicts,
                      const std::vector<MonitorVerdict>& verdicts_ekf) {
  std::ofstream out(path);
  if (!out) throw ExportError(path.string() + ": cannot write");
  out << "id,status,chainage_m,reading_uSv_h,expected_uSv_h,sigma_uSv_h,sigma_counting_uSv_h,sigma_field_uSv_h,z,"
         "readings,counting_s,counts,status_ekf\n";
  for (std::size_t i = 0; i < verdicts.size(); ++i) {
    const MonitorVerdict& v = verdicts[i];
    out << v.monitor.id << "," << toString(v.status);
    for (double x : {v.chainage_m, v.monitor.reading_uSv_h, v.expected_uSv_h, v.sigma_uSv_h, v.sigma_counting_uSv_h,
                     v.sigma_field_uSv_h, v.z})
      out << "," << formatNumber(x);
    out << "," << v.readings << "," << formatNumber(v.counting_s) << "," << v.counts << ","
        << (i < verdicts_ekf.size() ? toString(verdicts_ekf[i].status) : "") << "\n";
  }
  out.flush();
  if (!out) throw ExportError(path.string() + ": write failed");
}

}  // namespace tslam::app::exports
