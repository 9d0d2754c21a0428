#include "tslam/app/export/monitor_check.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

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

const Eigen::Vector3d& positionOf(const PlacedReading& r, Placement placement) {
  switch (placement) {
    case Placement::ekf: return r.p_world_ekf;
    case Placement::sms: return r.p_world_sms;
    case Placement::ggo: break;
  }
  return r.p_world;
}

double chainageOf(const PlacedReading& r, Placement placement) {
  switch (placement) {
    case Placement::ekf: return r.chainage_ekf_m;
    case Placement::sms: return r.chainage_sms_m;
    case Placement::ggo: break;
  }
  return r.chainage_m;
}

double distance(const MonitorVerdict& v, const PlacedReading& r, const ChainageModel& chainage, Placement placement) {
  if (v.monitor.p_world) return (positionOf(r, placement) - *v.monitor.p_world).head<2>().norm();
  return chainage.separation(chainageOf(r, placement), v.chainage_m);
}

// Signed chainage from the monitor to the reading, the short way round on a closed line.
double signedOffset(double reading_m, double monitor_m, const ChainageModel& chainage) {
  double d = reading_m - monitor_m;
  const double length = chainage.closedLength();
  if (length > 0) d = std::remainder(d, length);
  return d;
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

// The evidence (each used reading's offset and dose), the field's slope along
// the chainage over it (least squares) and the placement's share of sigma:
// a reading placed sigma_s off samples the field |slope| * sigma_s off. The
// open-chain placements (EKF, SMS) have no marginals: their share is 0.
void placementEvidence(MonitorVerdict& v, const std::vector<const PlacedReading*>& used, double k,
                       const ChainageModel& chainage, Placement placement) {
  double sum_s = 0, sum_d = 0, sum_ss = 0, sum_sd = 0, sum_sigma = 0;
  for (const PlacedReading* r : used) {
    EvidenceReading e;
    e.offset_m = signedOffset(chainageOf(*r, placement), v.chainage_m, chainage);
    e.dose_uSv_h = k * r->reading.counts / r->reading.interval_s;
    e.sigma_chainage_m = placement == Placement::ggo ? r->sigma_chainage_m : 0.0;
    sum_s += e.offset_m, sum_d += e.dose_uSv_h, sum_ss += e.offset_m * e.offset_m;
    sum_sd += e.offset_m * e.dose_uSv_h, sum_sigma += e.sigma_chainage_m;
    v.evidence.push_back(e);
  }
  const double n = static_cast<double>(used.size());
  const double var_s = sum_ss / n - (sum_s / n) * (sum_s / n);
  v.slope_uSv_h_per_m = var_s > 1e-6 ? (sum_sd / n - sum_s * sum_d / (n * n)) / var_s : 0.0;
  v.sigma_chainage_m = sum_sigma / n;
  v.sigma_placement_uSv_h = std::abs(v.slope_uSv_h_per_m) * v.sigma_chainage_m;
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
  if (magnitude < zThreshold(c.false_alarm_rate)) return MonitorStatus::agrees;
  return magnitude < zThreshold(c.false_alarm_rate / 100) ? MonitorStatus::suspect : MonitorStatus::disagrees;
}

// The standard normal's quantile (Acklam's rational approximation, relative error < 1.2e-9).
double normalQuantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  auto tail = [&](double q) {
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  };
  if (p < 0.02425) return tail(std::sqrt(-2 * std::log(p)));
  if (p > 1 - 0.02425) return -tail(std::sqrt(-2 * std::log(1 - p)));
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

}  // namespace

double zThreshold(double rate) {
  if (!(rate > 0 && rate < 1))
    throw std::invalid_argument("false-alarm rate must be in (0, 1), got " + formatNumber(rate));
  return normalQuantile(1 - rate / 2);
}

const char* toString(Placement placement) noexcept {
  switch (placement) {
    case Placement::ggo: return "GGO";
    case Placement::ekf: return "EKF";
    case Placement::sms: return "SMS";
  }
  return "?";
}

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
  const double z_threshold = zThreshold(criterion.false_alarm_rate);
  std::vector<MonitorVerdict> verdicts;
  for (const MonitorRow& m : monitors) {
    MonitorVerdict v;
    v.monitor = m;
    v.z_threshold = z_threshold;
    v.chainage_m = m.chainage_m ? *m.chainage_m : chainage.chainage(*m.p_world);
    const std::vector<const PlacedReading*> used = nearestReadings(v, map, chainage, criterion, placement);
    double counting_s = 0.0;
    for (const PlacedReading* r : used) counting_s += r->reading.interval_s;
    if (counting_s >= criterion.min_counting_s) {
      if (k <= 0) throw ExportError("monitor " + m.id + ": no probe reading has counts; the dose per count is unknown");
      estimate(v, used, k);
      placementEvidence(v, used, k, chainage, placement);
      const double tolerance = criterion.relative_tolerance * v.expected_uSv_h;
      v.sigma_uSv_h =
          std::sqrt(v.sigma_counting_uSv_h * v.sigma_counting_uSv_h + v.sigma_field_uSv_h * v.sigma_field_uSv_h +
                    v.sigma_placement_uSv_h * v.sigma_placement_uSv_h + tolerance * tolerance);
      v.z = (m.reading_uSv_h - v.expected_uSv_h) / v.sigma_uSv_h;
      v.margin = std::abs(v.z) - z_threshold;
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
  out << "id,status,chainage_m,reading_uSv_h,expected_uSv_h,sigma_uSv_h,sigma_counting_uSv_h,sigma_field_uSv_h,"
         "sigma_placement_uSv_h,z,z_threshold,margin,readings,counting_s,counts,status_ekf\n";
  for (std::size_t i = 0; i < verdicts.size(); ++i) {
    const MonitorVerdict& v = verdicts[i];
    out << v.monitor.id << "," << toString(v.status);
    for (double x : {v.chainage_m, v.monitor.reading_uSv_h, v.expected_uSv_h, v.sigma_uSv_h, v.sigma_counting_uSv_h,
                     v.sigma_field_uSv_h, v.sigma_placement_uSv_h, v.z, v.z_threshold, v.margin})
      out << "," << formatNumber(x);
    out << "," << v.readings << "," << formatNumber(v.counting_s) << "," << v.counts << ","
        << (i < verdicts_ekf.size() ? toString(verdicts_ekf[i].status) : "") << "\n";
  }
  out.flush();
  if (!out) throw ExportError(path.string() + ": write failed");
}

void writeEvidenceCsv(const std::filesystem::path& path, const std::vector<MonitorVerdict>& verdicts) {
  std::ofstream out(path);
  if (!out) throw ExportError(path.string() + ": cannot write");
  out << "id,offset_m,dose_uSv_h,sigma_chainage_m\n";
  for (const MonitorVerdict& v : verdicts)
    for (const EvidenceReading& e : v.evidence)
      out << v.monitor.id << "," << formatNumber(e.offset_m) << "," << formatNumber(e.dose_uSv_h) << ","
          << formatNumber(e.sigma_chainage_m) << "\n";
  out.flush();
  if (!out) throw ExportError(path.string() + ": write failed");
}

}  // namespace tslam::app::exports
