#pragma once
// Comparing the fixed radiation monitors with what the robot measured near
// them (docs/operator-guide.md, "The monitor criterion"). For each monitor,
// the robot's readings placed nearest to it give an expected dose rate E
// (total counts over total counting time) with three uncertainties: Poisson
// counting (sqrt N), the field's own variation over the window (the spread
// of the readings beyond counting noise) and a relative tolerance (monitor
// calibration, the wall-to-lane offset). z = (reading - E) / sigma decides.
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
  // |z| below this: agrees; up to disagree_z: suspect; above: disagrees.
  double suspect_z = 3.0;
  double disagree_z = 5.0;
};

enum class MonitorStatus { agrees, suspect, disagrees, not_surveyed };
const char* toString(MonitorStatus status) noexcept;
// Faulty first: disagrees, suspect, agrees, not_surveyed.
int severityRank(MonitorStatus status) noexcept;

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
  double sigma_uSv_h = 0.0;  // total
  double z = 0.0;            // (reading - E) / sigma
};

// Placement used: the GGO (optimised) one, or the EKF-only one for comparison.
enum class Placement { ggo, ekf };

// One verdict per monitor, in input order. Throws ExportError when readings
// are used but none has counts (the dose per count cannot be known).
std::vector<MonitorVerdict> judgeMonitors(const std::vector<MonitorRow>& monitors, const RadiationMap& map,
                                          const ChainageModel& chainage, const MonitorCriterion& criterion,
                                          Placement placement = Placement::ggo);

// monitors.csv: id,status,chainage_m,reading_uSv_h,expected_uSv_h,sigma_uSv_h,
// sigma_counting_uSv_h,sigma_field_uSv_h,z,readings,counting_s,counts,status_ekf
// (status_ekf: the verdict with the EKF-only placement; may be empty).
void writeVerdictsCsv(const std::filesystem::path& path, const std::vector<MonitorVerdict>& verdicts,
                      const std::vector<MonitorVerdict>& verdicts_ekf);

}  // namespace tslam::app::exports
