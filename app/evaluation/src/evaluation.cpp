#include "tslam/app/evaluation.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "tslam/geometry/rotation.hpp"
#include "tslam/hal/carmen/carmen_log.hpp"

namespace tslam::app::eval {

namespace {

using geometry::kRadToDeg;

std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw EvaluationError(path.string() + ": cannot open");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string where(const std::string& source, std::size_t line) { return source + ":" + std::to_string(line) + ": "; }

// The fields of every non-comment line, with its line number.
struct TextLine {
  std::size_t number = 0;
  std::vector<std::string> fields;
};
std::vector<TextLine> dataLines(const std::string& text, const std::string& source) {
  std::vector<TextLine> lines;
  std::istringstream in(text);
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    // A last line without its line end is where a copy or a write was cut:
    // its last number may be a prefix of the one written.
    if (in.eof())
      throw EvaluationError(where(source, number) + "truncated: the file ends mid-line (no line end after the last record)");
    TextLine t{number, {}};
    std::istringstream fields(line);
    for (std::string f; fields >> f;) t.fields.push_back(f);
    lines.push_back(std::move(t));
  }
  return lines;
}

double number(const std::string& text, const std::string& source, std::size_t line, const char* what) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size() || !std::isfinite(value))
    throw EvaluationError(where(source, line) + what + " is '" + text + "': not a finite number");
  return value;
}

// Exact for plain decimals (the usual "1305031102.175304"), else via double.
hal::Time stamp(const std::string& text, const std::string& source, std::size_t line, const char* what) {
  if (const auto exact = hal::carmen::parseTimestamp(text)) return *exact;
  const double seconds = number(text, source, line, what);
  // int64 nanoseconds hold +-9.22e9 s; past that llround's result is undefined.
  if (std::abs(seconds) > 9.2e9)
    throw EvaluationError(where(source, line) + what + " is '" + text + "': out of range (|t| > 9.2e9 s)");
  return hal::timeFromNanoseconds(std::llround(seconds * 1e9));
}

void requireIncreasing(const Trajectory& trajectory, const std::string& source, std::size_t line) {
  if (trajectory.size() >= 2 && trajectory[trajectory.size() - 2].stamp >= trajectory.back().stamp)
    throw EvaluationError(where(source, line) + "timestamp does not increase");
}

double rotationAngleDeg(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle() * kRadToDeg; }

// Applies p -> scale * R * p + t to a pose (scale on the position only).
Eigen::Isometry3d applyAlignment(const AlignmentResult& a, const Eigen::Isometry3d& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = a.T_truth_estimate.linear() * T.linear();
  out.translation() = a.scale * (a.T_truth_estimate.linear() * T.translation()) + a.T_truth_estimate.translation();
  return out;
}

// Cumulative distance travelled along the truth of each pair.
std::vector<double> distancesAlongTruth(const std::vector<PosePair>& pairs) {
  std::vector<double> distance(pairs.size(), 0.0);
  for (std::size_t i = 1; i < pairs.size(); ++i)
    distance[i] =
        distance[i - 1] + (pairs[i].T_world_truth.translation() - pairs[i - 1].T_world_truth.translation()).norm();
  return distance;
}

Eigen::Matrix3Xd positions(const std::vector<PosePair>& pairs, bool truth) {
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(pairs.size()));
  for (std::size_t i = 0; i < pairs.size(); ++i)
    p.col(static_cast<Eigen::Index>(i)) = (truth ? pairs[i].T_world_truth : pairs[i].T_world_estimate).translation();
  return p;
}

// Number of independent directions the points spread in (0..3).
int spreadRank(const Eigen::MatrixXd& points) {
  const Eigen::MatrixXd centred = points.colwise() - points.rowwise().mean();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred);
  const double largest = svd.singularValues()(0);
  if (largest < 1e-9) return 0;
  return static_cast<int>((svd.singularValues().array() > 1e-6 * largest).count());
}

AlignmentResult alignUmeyama(const std::vector<PosePair>& pairs, bool with_scale) {
  const Eigen::Matrix3Xd estimate = positions(pairs, false);
  const Eigen::Matrix3Xd truth = positions(pairs, true);
  if (spreadRank(estimate) < 2 || spreadRank(truth) < 2)
    throw EvaluationError("se3/sim3 alignment needs positions that are not all on one line (use se2 or origin)");
  const Eigen::Matrix4d M = Eigen::umeyama(estimate, truth, with_scale);
  AlignmentResult a;
  a.scale = with_scale ? M.block<3, 1>(0, 0).norm() : 1.0;
  a.T_truth_estimate.linear() = M.block<3, 3>(0, 0) / a.scale;
  a.T_truth_estimate.translation() = M.block<3, 1>(0, 3);
  return a;
}

// The rotation about z and x-y translation minimising the squared distances
// (the 2D case of Horn/Umeyama in closed form: yaw from summed cross and dot
// products of the centred positions).
AlignmentResult alignPlanar(const std::vector<PosePair>& pairs) {
  const Eigen::Matrix2Xd estimate = positions(pairs, false).topRows<2>();
  const Eigen::Matrix2Xd truth = positions(pairs, true).topRows<2>();
  if (spreadRank(estimate) < 1 || spreadRank(truth) < 1)
    throw EvaluationError("se2 alignment needs positions that are not all at one point (use origin)");
  const Eigen::Vector2d estimate_mean = estimate.rowwise().mean();
  const Eigen::Vector2d truth_mean = truth.rowwise().mean();
  double cross = 0.0, dot = 0.0;
  for (Eigen::Index i = 0; i < estimate.cols(); ++i) {
    const Eigen::Vector2d a = estimate.col(i) - estimate_mean;
    const Eigen::Vector2d b = truth.col(i) - truth_mean;
    cross += a.x() * b.y() - a.y() * b.x();
    dot += a.dot(b);
  }
  const Eigen::Rotation2Dd rotation(std::atan2(cross, dot));
  AlignmentResult a;
  a.T_truth_estimate.linear().topLeftCorner<2, 2>() = rotation.toRotationMatrix();
  a.T_truth_estimate.translation().head<2>() = truth_mean - rotation * estimate_mean;
  return a;
}

MeanStd meanStd(const std::vector<double>& values) {
  MeanStd m;
  for (double v : values) m.mean += v;
  m.mean /= static_cast<double>(values.size());
  for (double v : values) m.std_dev += (v - m.mean) * (v - m.mean);
  m.std_dev = std::sqrt(m.std_dev / static_cast<double>(values.size()));
  return m;
}

// Index of the first pair at least `delta` after pair i, or pairs.size().
std::size_t partnerOf(std::size_t i, const std::vector<PosePair>& pairs, const std::vector<double>& distance,
                      double delta, DeltaUnit unit) {
  if (unit == DeltaUnit::frames) return std::min(pairs.size(), i + static_cast<std::size_t>(std::llround(delta)));
  if (unit == DeltaUnit::metres)
    return static_cast<std::size_t>(
        std::lower_bound(distance.begin() + static_cast<std::ptrdiff_t>(i), distance.end(), distance[i] + delta) -
        distance.begin());
  const hal::Time target = pairs[i].stamp + hal::fromSeconds(delta);
  return static_cast<std::size_t>(std::lower_bound(pairs.begin() + static_cast<std::ptrdiff_t>(i), pairs.end(), target,
                                                   [](const PosePair& p, hal::Time t) { return p.stamp < t; }) -
                                  pairs.begin());
}

}  // namespace

Trajectory parseTumTrajectory(const std::string& text, const std::string& source) {
  Trajectory trajectory;
  for (const TextLine& line : dataLines(text, source)) {
    if (line.fields.size() != 8)
      throw EvaluationError(where(source, line.number) + "expected 8 fields (timestamp tx ty tz qx qy qz qw), found " +
                            std::to_string(line.fields.size()));
    StampedPose pose;
    pose.stamp = stamp(line.fields[0], source, line.number, "timestamp");
    const char* names[] = {"tx", "ty", "tz", "qx", "qy", "qz", "qw"};
    double v[7];
    for (int i = 0; i < 7; ++i)
      v[i] = number(line.fields[static_cast<std::size_t>(i + 1)], source, line.number, names[i]);
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (std::abs(q.norm() - 1.0) > 1e-3)
      throw EvaluationError(where(source, line.number) + "quaternion norm is " + std::to_string(q.norm()) + ", not 1");
    pose.T_world_robot.linear() = q.normalized().toRotationMatrix();
    pose.T_world_robot.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    trajectory.push_back(pose);
    requireIncreasing(trajectory, source, line.number);
  }
  return trajectory;
}

Trajectory readTumTrajectory(const std::filesystem::path& path) {
  return parseTumTrajectory(readText(path), path.string());
}

std::string formatStamp(hal::Time stamp) {
  const std::int64_t ns = hal::toNanoseconds(stamp);
  const auto seconds = static_cast<long long>(ns / 1'000'000'000);
  const auto nanos = static_cast<long long>(std::abs(ns % 1'000'000'000));
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%s%lld.%09lld", ns < 0 && seconds == 0 ? "-" : "", seconds, nanos);
  return buffer;
}

std::string formatTumTrajectory(const Trajectory& trajectory) {
  std::string out = "# timestamp tx ty tz qx qy qz qw\n";
  char buffer[256];
  for (const StampedPose& pose : trajectory) {
    const Eigen::Quaterniond q(pose.T_world_robot.linear());
    const Eigen::Vector3d& t = pose.T_world_robot.translation();
    std::snprintf(buffer, sizeof buffer, " %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", t.x(), t.y(), t.z(), q.x(), q.y(),
                  q.z(), q.w());
    out += formatStamp(pose.stamp) + buffer;
  }
  return out;
}

void writeTumTrajectory(const std::filesystem::path& path, const Trajectory& trajectory) {
  std::ofstream out(path, std::ios::binary);
  out << formatTumTrajectory(trajectory);
  out.close();  // the last buffer reaches the file here: a full disk fails here
  if (!out) throw EvaluationError(path.string() + ": cannot write");
}

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double fraction) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(a.linear()).slerp(fraction, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  out.translation() = (1.0 - fraction) * a.translation() + fraction * b.translation();
  return out;
}

std::optional<Eigen::Isometry3d> poseAt(const Trajectory& trajectory, hal::Time stamp, const LookupOptions& options) {
  const auto after = std::lower_bound(trajectory.begin(), trajectory.end(), stamp,
                                      [](const StampedPose& p, hal::Time t) { return p.stamp < t; });
  const double tolerance = options.max_time_difference_s;
  const auto near = [&](auto it) { return std::abs(hal::toSeconds(it->stamp - stamp)) <= tolerance; };
  if (after != trajectory.end() && near(after)) return after->T_world_robot;
  if (after != trajectory.begin() && near(after - 1)) return (after - 1)->T_world_robot;
  if (!options.interpolate || after == trajectory.end() || after == trajectory.begin()) return std::nullopt;
  const StampedPose& a = *(after - 1);
  const StampedPose& b = *after;
  const double gap = hal::toSeconds(b.stamp - a.stamp);
  if (gap > options.max_interpolation_gap_s) return std::nullopt;
  return interpolate(a.T_world_robot, b.T_world_robot, hal::toSeconds(stamp - a.stamp) / gap);
}

Association associate(const Trajectory& truth, const Trajectory& estimate, const LookupOptions& options) {
  Association association;
  for (const StampedPose& pose : estimate) {
    if (const auto T_world_truth = poseAt(truth, pose.stamp, options))
      association.pairs.push_back({pose.stamp, *T_world_truth, pose.T_world_robot});
    else
      ++association.unmatched;
  }
  return association;
}

std::optional<Alignment> parseAlignment(const std::string& name) {
  for (Alignment a : {Alignment::none, Alignment::origin, Alignment::se2, Alignment::se3, Alignment::sim3})
    if (name == toString(a)) return a;
  return std::nullopt;
}

const char* toString(Alignment alignment) noexcept {
  switch (alignment) {
    case Alignment::none: return "none";
    case Alignment::origin: return "origin";
    case Alignment::se2: return "se2";
    case Alignment::se3: return "se3";
    case Alignment::sim3: return "sim3";
  }
  return "?";
}

AlignmentResult align(const std::vector<PosePair>& pairs, Alignment alignment) {
  if (pairs.empty()) throw EvaluationError("no associated poses to align");
  switch (alignment) {
    case Alignment::none: return {};
    case Alignment::origin: return {pairs.front().T_world_truth * pairs.front().T_world_estimate.inverse(), 1.0};
    case Alignment::se2: return alignPlanar(pairs);
    case Alignment::se3: return alignUmeyama(pairs, false);
    case Alignment::sim3: return alignUmeyama(pairs, true);
  }
  return {};
}

ErrorStats statsOf(std::vector<double> values) {
  ErrorStats s;
  s.count = values.size();
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  const MeanStd m = meanStd(values);
  double squares = 0.0;
  for (double v : values) squares += v * v;
  s.mean = m.mean;
  s.std_dev = m.std_dev;
  s.rmse = std::sqrt(squares / static_cast<double>(values.size()));
  const std::size_t mid = values.size() / 2;
  s.median = values.size() % 2 ? values[mid] : 0.5 * (values[mid - 1] + values[mid]);
  s.min = values.front();
  s.max = values.back();
  return s;
}

AteResult computeAte(const Trajectory& truth, const Trajectory& estimate, Alignment alignment,
                     const LookupOptions& lookup) {
  const Association association = associate(truth, estimate, lookup);
  const std::size_t needed = alignment == Alignment::se3 || alignment == Alignment::sim3 ? 3 : 2;
  if (association.pairs.size() < needed)
    throw EvaluationError(
        "only " + std::to_string(association.pairs.size()) + " of " + std::to_string(estimate.size()) +
        " estimated poses have a ground-truth pose at their timestamp (need " + std::to_string(needed) + ")");
  AteResult result;
  result.alignment = alignment;
  result.unmatched = association.unmatched;
  result.transform = align(association.pairs, alignment);
  const std::vector<double> distance = distancesAlongTruth(association.pairs);
  std::vector<double> translation, rotation;
  for (std::size_t i = 0; i < association.pairs.size(); ++i) {
    const PosePair& pair = association.pairs[i];
    const Eigen::Isometry3d error =
        pair.T_world_truth.inverse() * applyAlignment(result.transform, pair.T_world_estimate);
    result.samples.push_back({pair.stamp, distance[i], error.translation().norm(), rotationAngleDeg(error.linear())});
    translation.push_back(result.samples.back().translation_error_m);
    rotation.push_back(result.samples.back().rotation_error_deg);
  }
  result.translation_m = statsOf(translation);
  result.rotation_deg = statsOf(rotation);
  return result;
}

std::vector<DistanceBin> errorVersusDistance(const AteResult& ate, double bin_m) {
  if (!(bin_m > 0.0)) throw EvaluationError("distance bin must be positive");
  // One bin per bin_m of the path: a tiny bin must not allocate a bin per nanometre.
  constexpr double kMaxBins = 1e6;
  double travelled_m = 0.0;
  for (const AteSample& s : ate.samples) travelled_m = std::max(travelled_m, s.distance_travelled_m);
  if (!std::isfinite(travelled_m) || travelled_m / bin_m > kMaxBins)
    throw EvaluationError("distance bin " + std::to_string(bin_m) + " m makes " + std::to_string(travelled_m / bin_m) +
                          " bins over the " + std::to_string(travelled_m) + " m travelled (at most 1000000)");
  std::vector<std::vector<double>> errors;
  for (const AteSample& s : ate.samples) {
    const auto bin = static_cast<std::size_t>(s.distance_travelled_m / bin_m);
    if (bin >= errors.size()) errors.resize(bin + 1);
    errors[bin].push_back(s.translation_error_m);
  }
  std::vector<DistanceBin> bins;
  for (std::size_t b = 0; b < errors.size(); ++b)
    if (!errors[b].empty())
      bins.push_back({static_cast<double>(b) * bin_m, static_cast<double>(b + 1) * bin_m, statsOf(errors[b])});
  return bins;
}

std::optional<DeltaUnit> parseDeltaUnit(const std::string& name) {
  for (DeltaUnit u : {DeltaUnit::metres, DeltaUnit::seconds, DeltaUnit::frames})
    if (name == toString(u)) return u;
  return std::nullopt;
}

const char* toString(DeltaUnit unit) noexcept {
  switch (unit) {
    case DeltaUnit::metres: return "m";
    case DeltaUnit::seconds: return "s";
    case DeltaUnit::frames: return "frames";
  }
  return "?";
}

RpeResult computeRpe(const Trajectory& truth, const Trajectory& estimate, double delta, DeltaUnit unit,
                     const LookupOptions& lookup) {
  if (!(delta > 0.0)) throw EvaluationError("RPE delta must be positive");
  const Association association = associate(truth, estimate, lookup);
  const std::vector<PosePair>& pairs = association.pairs;
  const std::vector<double> distance = distancesAlongTruth(pairs);
  std::vector<double> translation, rotation;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const std::size_t j = partnerOf(i, pairs, distance, delta, unit);
    if (j >= pairs.size()) break;
    const Eigen::Isometry3d truth_motion = pairs[i].T_world_truth.inverse() * pairs[j].T_world_truth;
    const Eigen::Isometry3d estimate_motion = pairs[i].T_world_estimate.inverse() * pairs[j].T_world_estimate;
    const Eigen::Isometry3d error = truth_motion.inverse() * estimate_motion;
    translation.push_back(error.translation().norm());
    rotation.push_back(rotationAngleDeg(error.linear()));
  }
  if (translation.empty())
    throw EvaluationError("no pair of associated poses is " + std::to_string(delta) + " " + toString(unit) +
                          " apart (" + std::to_string(pairs.size()) + " associated poses)");
  RpeResult result;
  result.delta = delta;
  result.unit = unit;
  result.unmatched = association.unmatched;
  result.translation_m = statsOf(translation);
  result.rotation_deg = statsOf(rotation);
  if (unit == DeltaUnit::metres) result.drift_percent = 100.0 * result.translation_m.mean / delta;
  return result;
}

std::vector<Relation> parseRelations(const std::string& text, const std::string& source) {
  std::vector<Relation> relations;
  for (const TextLine& line : dataLines(text, source)) {
    if (line.fields.size() != 8)
      throw EvaluationError(where(source, line.number) +
                            "expected 8 fields (timestamp1 timestamp2 x y z roll pitch yaw), found " +
                            std::to_string(line.fields.size()));
    Relation r;
    r.line = line.number;
    r.t1 = stamp(line.fields[0], source, line.number, "timestamp1");
    r.t2 = stamp(line.fields[1], source, line.number, "timestamp2");
    const char* names[] = {"x", "y", "z", "roll", "pitch", "yaw"};
    double v[6];
    for (int i = 0; i < 6; ++i)
      v[i] = number(line.fields[static_cast<std::size_t>(i + 2)], source, line.number, names[i]);
    r.T_1_2.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    r.T_1_2.linear() = geometry::rotationFromRpy(v[3], v[4], v[5]);
    relations.push_back(r);
  }
  return relations;
}

std::vector<Relation> readRelations(const std::filesystem::path& path) {
  return parseRelations(readText(path), path.string());
}

RelationResult evaluateRelations(const Trajectory& trajectory, const std::vector<Relation>& relations,
                                 const LookupOptions& lookup) {
  constexpr std::size_t kMissingListed = 10;
  RelationResult result;
  result.relations = relations.size();
  std::vector<double> translation, translation_sq, rotation, rotation_sq;
  for (const Relation& relation : relations) {
    const auto T_world_1 = poseAt(trajectory, relation.t1, lookup);
    const auto T_world_2 = poseAt(trajectory, relation.t2, lookup);
    if (!T_world_1 || !T_world_2) {
      if (result.missing_stamps.size() < kMissingListed)
        result.missing_stamps.push_back(T_world_1 ? relation.t2 : relation.t1);
      ++result.missing;
      continue;
    }
    const Eigen::Isometry3d error = relation.T_1_2.inverse() * (T_world_1->inverse() * *T_world_2);
    const double t = error.translation().norm();
    const double r = rotationAngleDeg(error.linear());
    translation.push_back(t);
    translation_sq.push_back(t * t);
    rotation.push_back(r);
    rotation_sq.push_back(r * r);
    result.max_translation_m = std::max(result.max_translation_m, t);
    result.max_rotation_deg = std::max(result.max_rotation_deg, r);
  }
  if (translation.empty())
    throw EvaluationError("none of the " + std::to_string(relations.size()) +
                          " relations has both its timestamps in the trajectory");
  result.used = translation.size();
  result.translation_m = meanStd(translation);
  result.translation_squared_m2 = meanStd(translation_sq);
  result.rotation_deg = meanStd(rotation);
  result.rotation_squared_deg2 = meanStd(rotation_sq);
  return result;
}

}  // namespace tslam::app::eval
