#include "tslam/estimation/calibration/tracker_model.hpp"
#include "tslam/geometry/rotation.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>

namespace tslam::estimation::calibration {

namespace {

using geometry::kDegToRad;
constexpr std::size_t kMinPlanePoints = 4;
constexpr std::size_t kMinCirclePoints = 5;
const char* const kFeatures[] = {"plane", "circle", "x_mark", "z_mark"};

struct Circle2d {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0.0;
};

// Kasa: x^2 + y^2 + D x + E y + F = 0 is linear in (D, E, F).
Circle2d algebraicCircle(const std::vector<Eigen::Vector2d>& q) {
  Eigen::MatrixXd A(q.size(), 3);
  Eigen::VectorXd b(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    A.row(static_cast<Eigen::Index>(i)) << q[i].x(), q[i].y(), 1.0;
    b[static_cast<Eigen::Index>(i)] = -q[i].squaredNorm();
  }
  const Eigen::Vector3d x = A.colPivHouseholderQr().solve(b);
  Circle2d c;
  c.centre = -0.5 * x.head<2>();
  c.radius = std::sqrt(std::max(0.0, c.centre.squaredNorm() - x[2]));
  return c;
}

// Gauss-Newton on the geometric distances |q - c| - r.
Circle2d refineCircle(const std::vector<Eigen::Vector2d>& q, Circle2d c) {
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const Eigen::Vector2d& p : q) {
      const Eigen::Vector2d d = p - c.centre;
      const double dist = d.norm();
      if (dist < 1e-12) continue;
      const Eigen::Vector3d J(-d.x() / dist, -d.y() / dist, -1.0);
      H += J * J.transpose();
      g += J * (dist - c.radius);
    }
    const Eigen::Vector3d step = H.ldlt().solve(-g);
    if (!step.allFinite()) break;
    c.centre += step.head<2>();
    c.radius += step[2];
    if (step.norm() < 1e-12) break;
  }
  return c;
}

std::string lineOf(const std::vector<const LabelledPoint*>& pts, std::size_t index) {
  const std::size_t line = pts[index]->line;
  return line > 0 ? " at line " + std::to_string(line) : " (point " + std::to_string(index + 1) + ")";
}

std::vector<Eigen::Vector3d> positions(const std::vector<const LabelledPoint*>& pts) {
  std::vector<Eigen::Vector3d> out;
  for (const LabelledPoint* p : pts) out.push_back(p->p_tracker);
  return out;
}

using Groups = std::map<std::string, std::vector<const LabelledPoint*>>;

Groups groupByLabel(const std::vector<LabelledPoint>& points) {
  Groups groups;
  for (const LabelledPoint& p : points) {
    bool known = false;
    for (const char* body : {"robot_", "sensor_"})
      for (const char* feature : kFeatures) known = known || p.label == std::string(body) + feature;
    if (!known) {
      std::ostringstream why;
      why << "unknown label '" << p.label << "'" << (p.line > 0 ? " at line " + std::to_string(p.line) : "")
          << " (expected robot_|sensor_ + plane, circle, x_mark or z_mark)";
      throw CalibrationError(why.str());
    }
    if (!p.p_tracker.allFinite())
      throw CalibrationError("non-finite point" + (p.line > 0 ? " at line " + std::to_string(p.line) : ""));
    groups[p.label].push_back(&p);
  }
  return groups;
}

const std::vector<const LabelledPoint*>& feature(const Groups& groups, const std::string& label, std::size_t min) {
  static const std::vector<const LabelledPoint*> kNone;
  const auto it = groups.find(label);
  const auto& pts = it == groups.end() ? kNone : it->second;
  if (pts.size() < min)
    throw CalibrationError("label '" + label + "': " + std::to_string(pts.size()) + " point(s), at least " +
                           std::to_string(min) + " needed");
  return pts;
}

void checkFit(const std::string& label, const std::vector<const LabelledPoint*>& pts, double rms, double max,
              std::size_t worst, const TrackerModelConfig& c) {
  if (rms <= c.max_fit_rms_m) return;
  std::ostringstream why;
  why.precision(3);
  why << "label '" << label << "': the points do not fit (rms " << rms * 1e3 << " mm, limit " << c.max_fit_rms_m * 1e3
      << " mm; worst " << max * 1e3 << " mm" << lineOf(pts, worst) << "): mislabelled or bad points?";
  throw CalibrationError(why.str());
}

Eigen::Vector3d mean(const std::vector<const LabelledPoint*>& pts) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const LabelledPoint* p : pts) sum += p->p_tracker;
  return sum / static_cast<double>(pts.size());
}

// z: the face's normal, towards the z mark (or up in the tracker frame).
Eigen::Vector3d bodyZ(const Groups& groups, const std::string& body, const PlaneFit& face,
                      const TrackerModelConfig& c) {
  const std::string label = body + "_z_mark";
  Eigen::Vector3d z = face.normal;
  if (groups.count(label) == 0) {
    if (std::abs(z.z()) < 0.1)
      throw CalibrationError("label '" + body + "_plane' is not horizontal in the tracker frame: add a '" + label +
                             "' point on its +z side");
    return z.z() < 0 ? -z : z;
  }
  const double height = (mean(groups.at(label)) - face.centroid).dot(z);
  if (std::abs(height) < c.min_mark_distance_m)
    throw CalibrationError("label '" + label + "': the mark lies in the reference face, it gives no z direction");
  return height < 0 ? -z : z;
}

Eigen::Isometry3d bodyFrame(const Groups& groups, const std::string& body, const TrackerBodyConfig& bc,
                            const TrackerModelConfig& c, std::vector<FeatureReport>& reports) {
  const std::string plane_label = body + "_plane", circle_label = body + "_circle";
  const auto& plane_pts = feature(groups, plane_label, kMinPlanePoints);
  const PlaneFit face = fitPlane(positions(plane_pts));
  checkFit(plane_label, plane_pts, face.rms_m, face.max_m, face.worst, c);
  reports.push_back({plane_label, plane_pts.size(), face.rms_m, face.max_m, 0.0});

  const auto& circle_pts = feature(groups, circle_label, kMinCirclePoints);
  const CircleFit circle = fitCircle(positions(circle_pts));
  checkFit(circle_label, circle_pts, circle.rms_m, circle.max_m, circle.worst, c);
  reports.push_back({circle_label, circle_pts.size(), circle.rms_m, circle.max_m, circle.radius_m});
  if (std::abs(circle.normal.dot(face.normal)) < std::cos(c.max_axis_angle_deg * kDegToRad))
    throw CalibrationError("label '" + circle_label + "': the circle is not parallel to '" + plane_label +
                           "' (mislabelled points?)");
  if (bc.circle_radius_m > 0.0 && std::abs(circle.radius_m - bc.circle_radius_m) > c.max_radius_error_m)
    throw CalibrationError("label '" + circle_label + "': radius " + std::to_string(circle.radius_m) +
                           " m, the drawing says " + std::to_string(bc.circle_radius_m) + " m");

  const Eigen::Vector3d z = bodyZ(groups, body, face, c);
  const Eigen::Vector3d centre_on_face = circle.centre - z * z.dot(circle.centre - face.centroid);
  const auto& mark_pts = feature(groups, body + "_x_mark", 1);
  const Eigen::Vector3d to_mark = mean(mark_pts) - centre_on_face;
  const Eigen::Vector3d in_face = to_mark - z * z.dot(to_mark);
  if (in_face.norm() < c.min_mark_distance_m)
    throw CalibrationError("label '" + body + "_x_mark': the mark is above the origin, it gives no x direction");
  const Eigen::Vector3d x = in_face.normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = centre_on_face + bc.origin_offset_m * z;
  return T;
}

}  // namespace

PlaneFit fitPlane(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 3) throw CalibrationError("a plane needs at least 3 points");
  PlaneFit fit;
  for (const Eigen::Vector3d& p : points) fit.centroid += p;
  fit.centroid /= static_cast<double>(points.size());
  Eigen::MatrixXd centred(points.size(), 3);
  for (std::size_t i = 0; i < points.size(); ++i)
    centred.row(static_cast<Eigen::Index>(i)) = (points[i] - fit.centroid).transpose();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeThinV);
  if (svd.singularValues()[1] < 1e-9 * std::max(1.0, svd.singularValues()[0]))
    throw CalibrationError("plane points are collinear");
  fit.normal = svd.matrixV().col(2);
  double sum2 = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d = std::abs((points[i] - fit.centroid).dot(fit.normal));
    sum2 += d * d;
    if (d > fit.max_m) {
      fit.max_m = d;
      fit.worst = i;
    }
  }
  fit.rms_m = std::sqrt(sum2 / static_cast<double>(points.size()));
  return fit;
}

CircleFit fitCircle(const std::vector<Eigen::Vector3d>& points) {
  const PlaneFit plane = fitPlane(points);
  const Eigen::Vector3d u = plane.normal.unitOrthogonal();
  const Eigen::Vector3d v = plane.normal.cross(u);
  std::vector<Eigen::Vector2d> q;
  for (const Eigen::Vector3d& p : points) q.emplace_back(u.dot(p - plane.centroid), v.dot(p - plane.centroid));
  const Circle2d c2 = refineCircle(q, algebraicCircle(q));
  CircleFit fit;
  fit.normal = plane.normal;
  fit.centre = plane.centroid + u * c2.centre.x() + v * c2.centre.y();
  fit.radius_m = c2.radius;
  double sum2 = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double radial = (q[i] - c2.centre).norm() - c2.radius;
    const double normal = (points[i] - plane.centroid).dot(plane.normal);
    const double d = std::hypot(radial, normal);
    sum2 += d * d;
    if (d > fit.max_m) {
      fit.max_m = d;
      fit.worst = i;
    }
  }
  fit.rms_m = std::sqrt(sum2 / static_cast<double>(points.size()));
  return fit;
}

TrackerModelResult calibrateFromTrackerModel(const std::vector<LabelledPoint>& points,
                                             const TrackerModelConfig& config) {
  const Groups groups = groupByLabel(points);
  TrackerModelResult result;
  result.T_tracker_robot = bodyFrame(groups, "robot", config.robot, config, result.features);
  result.T_tracker_sensor = bodyFrame(groups, "sensor", config.sensor, config, result.features);
  result.T_robot_sensor = result.T_tracker_robot.inverse() * result.T_tracker_sensor;
  return result;
}

}  // namespace tslam::estimation::calibration
