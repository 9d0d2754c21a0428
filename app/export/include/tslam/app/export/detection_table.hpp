#pragma once
// How well the monitor verdicts find the faulty monitors, scored against the
// simulator's truth (sim/monitors_truth.csv): per placement (GGO, EKF, SMS)
// and per fault kind, the share of faulty monitors flagged (detection rate)
// and of healthy ones flagged (false-alarm rate), with Wilson score
// intervals. `tunnelslam bench monitors` fills one over many seeds.
#include <map>
#include <string>
#include <vector>

#include "tslam/app/export/monitor_check.hpp"

namespace tslam::app::exports {

// k successes in n trials: the Wilson score interval at z (1.96: 95 %).
struct Proportion {
  int k = 0, n = 0;
  double rate() const noexcept { return n > 0 ? static_cast<double>(k) / n : 0.0; }
  double lower(double z = 1.96) const noexcept;
  double upper(double z = 1.96) const noexcept;
};

struct KindTally {
  Proportion flagged;    // of the surveyed monitors of this kind
  int not_surveyed = 0;  // of this kind, too far from every placed reading
};

class DetectionTable {
 public:
  // Adds one survey's verdicts for a placement; every verdict's monitor must
  // have a truth row (else ExportError naming truth_source).
  void add(Placement placement, const std::vector<MonitorVerdict>& verdicts, const std::vector<MonitorTruth>& truth,
           const std::string& truth_source);
  // Fault kind ("none" for the healthy ones) -> tally, for a placement.
  const std::map<std::string, KindTally>& tallies(Placement placement) const;
  // {"GGO": {"dead": {"detection_rate": .., "detection_ci95": [lo, hi], "n": ..,
  //  "false_alarm_rate": .., "false_alarm_ci95": [..], "healthy": ..}, ...}, ...}:
  // the false-alarm figures (from the healthy monitors) repeat under each kind.
  std::string json() const;
  // The same as an aligned text table, one row per placement and kind.
  std::string text() const;

 private:
  std::map<Placement, std::map<std::string, KindTally>> tallies_;
};

}  // namespace tslam::app::exports
