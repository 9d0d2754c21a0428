#pragma once
// Comparing the fixed radiation monitors with what the robot measured near
// them (docs/operator-guide.md, "The monitor criterion"). For each monitor,
// the robot's readings placed nearest to it give an expected dose rate E
// (total counts over total counting time) with four uncertainties: Poisson
// counting (sqrt N), the field's own variation over the window (the spread
// of the readings beyond counting noise), the placement along the tunnel
// (the graph's marginal sigma along the chainage times the field's slope
// there) and a relative tolerance (monitor calibration, the wall-to-lane
// offset). z = (reading - E) / sigma decides against a threshold set by the
// false-alarm rate the operator accepts per healthy monitor.
// The readings used: all within min_radius_m, then farther ones until they
// hold target_counts, never beyond radius_m, so that a strong field is judged
// on a short stretch and a weak one on a long one.
#include <string>
#include <vector>


#include "tslam/app/export/radiation_map.hpp"
#include "tslam/app/export/run_folder.hpp"

namespace tslam::app::exports {

struct MonitorCriterion {
  // Distances of the readings' placements from the monitor (horizontal,
  // metres; along the chainage when the monitor has no position): all within
  // min_radius_m are used, farther ones up to radius_m until target_counts
  // and min_counting_s are reached.
  double min_radius_m = 5.0;
  double radius_m = 20.0;
  std::uint64_t target_counts = 400;  // 5 % counting uncertainty
  // Less counting time than this within the radius: the monitor is not judged.
  double min_counting_s = 5.0;
  // Relative tolerance: monitor calibration and the probe-to-monitor offset
  // in a locally uniform field.
  double relative_tolerance = 0.15;
  // Probability that a healthy monitor is flagged (two-sided, z Gaussian):
  // flagged (suspect) beyond zThreshold(false_alarm_rate), disagrees beyond
  // zThreshold(false_alarm_rate / 100).
  double false_alarm_rate = 0.01;
};

// The |z| beyond which a healthy monitor is flagged with probability `rate`:
// the (1 - rate / 2) quantile of the standard normal. Throws
// std::invalid_argument outside (0, 1).
double zThreshold(double rate);

enum class MonitorStatus { agrees, suspect, disagrees, not_surveyed };
const char* toString(MonitorStatus status) noexcept;
// Faulty first: disagrees, suspect, agrees, not_surveyed.
int severityRank(MonitorStatus status) noexcept;

// One reading used for a monitor, as evidence: where (signed, along the
// chainage from the monitor) and what.
struct EvidenceReading {
  double offset_m = 0.0;  // reading's chainage - monitor's chainage
  double dose_uSv_h = 0.0;
  double sigma_chainage_m = 0.0;  // its placement's marginal sigma along the tunnel (0: EKF, SMS)
};

struct MonitorVerdict {
  MonitorRow monitor;
  double chainage_m = 0.0;  // the given one, or the model's at its position
  MonitorStatus status = MonitorStatus::not_surveyed;
  std::size_t readings = 0;  // used
  double counting_s = 0.0;
  std::uint64_t counts = 0;
  double expected_uSv_h = 0.0;  // E
  double sigma_counting_uSv_h = 0.0;
  double sigma_field_uSv_h = 0.0;
  double sigma_placement_uSv_h = 0.0;  // |dE/ds| x the readings' mean sigma along the chainage
  double slope_uSv_h_per_m = 0.0;      // the field's slope along the chainage over the window
  double sigma_chainage_m = 0.0;       // the readings' mean placement sigma along the chainage
  double sigma_uSv_h = 0.0;            // total
  double z = 0.0;                      // (reading - E) / sigma
  double z_threshold = 0.0;            // |z| at which it is flagged
  double margin = 0.0;                 // |z| - z_threshold: > 0 flagged, by how many sigma
  std::vector<EvidenceReading> evidence;
  bool flagged() const noexcept { return status == MonitorStatus::suspect || status == MonitorStatus::disagrees; }
};

// Placement used: the GGO (optimised) one, or the EKF-only or SMS-only one for comparison.
enum class Placement { ggo, ekf, sms };
const char* toString(Placement placement) noexcept;

// One verdict per monitor, in input order. Throws ExportError when readings
// are used but none has counts (the dose per count cannot be known).
std::vector<MonitorVerdict> judgeMonitors(const std::vector<MonitorRow>& monitors, const RadiationMap& map,
                                          const ChainageModel& chainage, const MonitorCriterion& criterion,
                                          Placement placement = Placement::ggo);

// monitors.csv: id,status,chainage_m,reading_uSv_h,expected_uSv_h,sigma_uSv_h,
// sigma_counting_uSv_h,sigma_field_uSv_h,sigma_placement_uSv_h,z,z_threshold,margin,
// readings,counting_s,counts,status_ekf (status_ekf: the verdict with the
// EKF-only placement; may be empty).
void writeVerdictsCsv(const std::filesystem::path& path, const std::vector<MonitorVerdict>& verdicts,
                      const std::vector<MonitorVerdict>& verdicts_ekf);
// monitor_evidence.csv: id,offset_m,dose_uSv_h,sigma_chainage_m: every reading each verdict used.
void writeEvidenceCsv(const std::filesystem::path& path, const std::vector<MonitorVerdict>& verdicts);

}  // namespace tslam::app::exports
