#pragma once
// Trajectory evaluation the way the field scores SLAM: TUM trajectory files,
// association by timestamp (with interpolation), absolute trajectory error
// after an optional alignment, relative pose error over a distance or time,
// error against distance travelled, and the relation metric of Kümmerle et
// al. 2009 ("On measuring the accuracy of SLAM algorithms", Auton. Robots).
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tslam/hal/time.hpp"

namespace tslam::app::eval {

struct StampedPose {
  hal::Time stamp{};
  Eigen::Isometry3d T_world_robot = Eigen::Isometry3d::Identity();
};
// Strictly increasing stamps.
using Trajectory = std::vector<StampedPose>;

// A file that cannot be read or has a bad line; the message names file:line.
class EvaluationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// TUM format: `timestamp tx ty tz qx qy qz qw` per line, '#' comments.
// Quaternions are normalised (rejected if far from unit length); stamps must
// increase strictly.
Trajectory readTumTrajectory(const std::filesystem::path& path);
Trajectory parseTumTrajectory(const std::string& text, const std::string& source);
void writeTumTrajectory(const std::filesystem::path& path, const Trajectory& trajectory);
std::string formatTumTrajectory(const Trajectory& trajectory);
// A stamp as seconds with all nine decimals, whatever the epoch (a log's
// Unix stamps would lose them in a double's 16 digits).
std::string formatStamp(hal::Time stamp);

// How a pose is looked up at a stamp: the nearest pose within
// max_time_difference_s, else (if interpolate) the interpolation between the
// poses either side when they are at most max_interpolation_gap_s apart.
struct LookupOptions {
  double max_time_difference_s = 0.001;
  bool interpolate = true;
  double max_interpolation_gap_s = 0.5;
};
std::optional<Eigen::Isometry3d> poseAt(const Trajectory& trajectory, hal::Time stamp, const LookupOptions& options);
// Translation linear, rotation by slerp; fraction in [0, 1].
Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double fraction);

// One estimated pose with the ground truth at its stamp.
struct PosePair {
  hal::Time stamp{};
  Eigen::Isometry3d T_world_truth = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_estimate = Eigen::Isometry3d::Identity();
};
// For every estimated pose, the ground truth at its stamp (poseAt); poses
// without one are left out and counted in `unmatched`.
struct Association {
  std::vector<PosePair> pairs;
  std::size_t unmatched = 0;
};
Association associate(const Trajectory& truth, const Trajectory& estimate, const LookupOptions& options);

// none: as given; origin: first estimate onto first truth; se2: rotation about
// z and x-y translation; se3: rigid (Horn/Umeyama); sim3: rigid and scale.
enum class Alignment { none, origin, se2, se3, sim3 };
std::optional<Alignment> parseAlignment(const std::string& name);
const char* toString(Alignment alignment) noexcept;

// The transform (and scale, 1 unless sim3) taking estimate positions onto the
// truth: p_truth ≈ scale * R * p_estimate + t, least squares over all pairs.
struct AlignmentResult {
  Eigen::Isometry3d T_truth_estimate = Eigen::Isometry3d::Identity();
  double scale = 1.0;
};
AlignmentResult align(const std::vector<PosePair>& pairs, Alignment alignment);

struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0.0, mean = 0.0, median = 0.0, std_dev = 0.0, min = 0.0, max = 0.0;
};
ErrorStats statsOf(std::vector<double> values);

// Absolute trajectory error after alignment, per pose and in summary.
struct AteSample {
  hal::Time stamp{};
  double distance_travelled_m = 0.0;  // along the truth, from its first matched pose
  double translation_error_m = 0.0;
  double rotation_error_deg = 0.0;
};
struct AteResult {
  Alignment alignment = Alignment::none;
  AlignmentResult transform;
  std::size_t unmatched = 0;
  ErrorStats translation_m;
  ErrorStats rotation_deg;
  std::vector<AteSample> samples;
};
// Throws EvaluationError when fewer than 2 poses (3 for se3/sim3) associate.
AteResult computeAte(const Trajectory& truth, const Trajectory& estimate, Alignment alignment,
                     const LookupOptions& lookup = {});

// The ATE in bins of distance travelled: how the error grows along the run.
struct DistanceBin {
  double from_m = 0.0, to_m = 0.0;
  ErrorStats translation_m;
};
std::vector<DistanceBin> errorVersusDistance(const AteResult& ate, double bin_m);

// Relative pose error between pose i and the first pose j after it that is
// `delta` further along (metres travelled on the truth, seconds, or frames).
enum class DeltaUnit { metres, seconds, frames };
std::optional<DeltaUnit> parseDeltaUnit(const std::string& name);
const char* toString(DeltaUnit unit) noexcept;
struct RpeResult {
  double delta = 0.0;
  DeltaUnit unit = DeltaUnit::metres;
  std::size_t unmatched = 0;
  ErrorStats translation_m;
  ErrorStats rotation_deg;
  // metres: mean translation error / delta, in percent (KITTI-style drift).
  std::optional<double> drift_percent;
};
// Throws EvaluationError when no pair of poses is `delta` apart.
RpeResult computeRpe(const Trajectory& truth, const Trajectory& estimate, double delta, DeltaUnit unit,
                     const LookupOptions& lookup = {});

// A reference relation (Freiburg relations file: `t1 t2 x y z roll pitch yaw`):
// the true pose of t2 in the frame of t1.
struct Relation {
  hal::Time t1{}, t2{};
  Eigen::Isometry3d T_1_2 = Eigen::Isometry3d::Identity();
  std::size_t line = 0;
};
std::vector<Relation> readRelations(const std::filesystem::path& path);
std::vector<Relation> parseRelations(const std::string& text, const std::string& source);

// The relation metric: for each relation, the estimated relative pose
// inv(T_world_1) * T_world_2 against the reference, error E = inv(T_1_2_ref) *
// T_1_2_est; translational error |t(E)| in metres, rotational error the angle
// of R(E) in degrees. Mean and standard deviation of each error and of its
// square, over the relations whose two stamps the trajectory has.
struct MeanStd {
  double mean = 0.0, std_dev = 0.0;
};
struct RelationResult {
  std::size_t relations = 0;  // in the file
  std::size_t used = 0;
  std::vector<hal::Time> missing_stamps;  // stamps of the first few relations left out
  std::size_t missing = 0;
  MeanStd translation_m, translation_squared_m2;
  MeanStd rotation_deg, rotation_squared_deg2;
  double max_translation_m = 0.0, max_rotation_deg = 0.0;
};
// Throws EvaluationError when no relation can be evaluated.
RelationResult evaluateRelations(const Trajectory& trajectory, const std::vector<Relation>& relations,
                                 const LookupOptions& lookup = {});

}  // namespace tslam::app::eval
