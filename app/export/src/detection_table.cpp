#include "tslam/app/export/detection_table.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

namespace tslam::app::exports {

namespace {

constexpr Placement kPlacements[] = {Placement::ggo, Placement::ekf, Placement::sms};

double wilsonCentre(const Proportion& p, double z) {
  const double n = p.n, z2 = z * z;
  return (p.rate() + z2 / (2 * n)) / (1 + z2 / n);
}

double wilsonHalfWidth(const Proportion& p, double z) {
  const double n = p.n, z2 = z * z, r = p.rate();
  return z / (1 + z2 / n) * std::sqrt(r * (1 - r) / n + z2 / (4 * n * n));
}

std::string percent(double rate) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << 100 * rate;
  return out.str();
}

std::string withInterval(const Proportion& p) {
  if (p.n == 0) return "-";
  return percent(p.rate()) + " % [" + percent(p.lower()) + ", " + percent(p.upper()) + "] (" + std::to_string(p.k) +
         "/" + std::to_string(p.n) + ")";
}

}  // namespace

double Proportion::lower(double z) const noexcept {
  return n > 0 ? std::max(0.0, wilsonCentre(*this, z) - wilsonHalfWidth(*this, z)) : 0.0;
}
double Proportion::upper(double z) const noexcept {
  return n > 0 ? std::min(1.0, wilsonCentre(*this, z) + wilsonHalfWidth(*this, z)) : 1.0;
}

void DetectionTable::add(Placement placement, const std::vector<MonitorVerdict>& verdicts,
                         const std::vector<MonitorTruth>& truth, const std::string& truth_source) {
  auto& by_kind = tallies_[placement];
  for (const MonitorVerdict& v : verdicts) {
    const auto t =
        std::find_if(truth.begin(), truth.end(), [&](const MonitorTruth& m) { return m.id == v.monitor.id; });
    if (t == truth.end()) throw ExportError(truth_source + ": no row for monitor '" + v.monitor.id + "'");
    KindTally& tally = by_kind[t->faulty ? t->fault : "none"];
    if (v.status == MonitorStatus::not_surveyed) {
      ++tally.not_surveyed;
      continue;
    }
    ++tally.flagged.n;
    if (v.flagged()) ++tally.flagged.k;
  }
}

const std::map<std::string, KindTally>& DetectionTable::tallies(Placement placement) const {
  static const std::map<std::string, KindTally> kEmpty;
  const auto it = tallies_.find(placement);
  return it == tallies_.end() ? kEmpty : it->second;
}

std::string DetectionTable::json() const {
  nlohmann::json doc = nlohmann::json::object();
  for (Placement placement : kPlacements) {
    const auto& by_kind = tallies(placement);
    if (by_kind.empty()) continue;
    const auto healthy_it = by_kind.find("none");
    const Proportion healthy = healthy_it == by_kind.end() ? Proportion{} : healthy_it->second.flagged;
    nlohmann::json kinds = nlohmann::json::object();
    for (const auto& [kind, tally] : by_kind) {
      if (kind == "none") continue;
      const Proportion& p = tally.flagged;
      kinds[kind] = {{"detection_rate", p.rate()},
                     {"detection_ci95", {p.lower(), p.upper()}},
                     {"faulty_surveyed", p.n},
                     {"faulty_not_surveyed", tally.not_surveyed},
                     {"false_alarm_rate", healthy.rate()},
                     {"false_alarm_ci95", {healthy.lower(), healthy.upper()}},
                     {"healthy_surveyed", healthy.n}};
    }
    doc[toString(placement)] = kinds;
  }
  return doc.dump(2);
}

std::string DetectionTable::text() const {
  std::ostringstream out;
  out << std::left << std::setw(10) << "placement" << std::setw(15) << "fault kind" << std::setw(36)
      << "flagged [95 % Wilson] (k/n)"
      << "not surveyed\n";
  for (Placement placement : kPlacements)
    for (const auto& [kind, tally] : tallies(placement))
      out << std::setw(10) << toString(placement) << std::setw(15) << (kind == "none" ? "healthy" : kind)
          << std::setw(36) << withInterval(tally.flagged) << tally.not_surveyed << "\n";
  out << "(healthy: the false-alarm rate; every other row: the detection rate)\n";
  return out.str();
}

}  // namespace tslam::app::exports
