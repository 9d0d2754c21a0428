#include "reference_line.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace tslam::hal::sim {

void ReferenceLine::add(double length, double curvature) {
  Element e;
  e.s0 = length_;
  e.length = length;
  e.curvature = curvature;
  if (elements_.empty()) {
    e.start = start_;
    e.heading0 = heading_;
  } else {
    const Element& prev = elements_.back();
    e.start = elementEnd(prev);
    e.heading0 = prev.heading0 + prev.curvature * prev.length;
  }
  elements_.push_back(e);
  length_ += length;
}

void ReferenceLine::addStraight(double length) { add(length, 0.0); }
void ReferenceLine::addArc(double length, double curvature) { add(length, curvature); }

double ReferenceLine::wrap(double s) const noexcept {
  if (closed_) {
    s = std::fmod(s, length_);
    return s < 0 ? s + length_ : s;
  }
  return std::clamp(s, 0.0, length_);
}

const ReferenceLine::Element& ReferenceLine::elementAt(double s) const {
  auto it =
      std::upper_bound(elements_.begin(), elements_.end(), s, [](double v, const Element& e) { return v < e.s0; });
  return it == elements_.begin() ? elements_.front() : *std::prev(it);
}

Eigen::Vector2d ReferenceLine::pointIn(const Element& e, double u) const {
  const double h = e.heading0;
  if (e.curvature == 0.0) return e.start + u * Eigen::Vector2d(std::cos(h), std::sin(h));
  const double k = e.curvature;
  return e.start + Eigen::Vector2d(std::sin(h + k * u) - std::sin(h), std::cos(h) - std::cos(h + k * u)) / k;
}

Eigen::Vector2d ReferenceLine::position2d(double s) const {
  s = wrap(s);
  const Element& e = elementAt(s);
  return pointIn(e, s - e.s0);
}

double ReferenceLine::heading(double s) const {
  s = wrap(s);
  const Element& e = elementAt(s);
  return e.heading0 + e.curvature * (s - e.s0);
}

double ReferenceLine::height(double s) const {
  if (height_periods_ == 0 || length_ <= 0) return 0.0;
  return height_amplitude_ * std::sin(2.0 * std::numbers::pi * height_periods_ * s / length_);
}

double ReferenceLine::heightSlope(double s) const {
  if (height_periods_ == 0 || length_ <= 0) return 0.0;
  const double w = 2.0 * std::numbers::pi * height_periods_ / length_;
  return height_amplitude_ * w * std::cos(w * s);
}

Eigen::Vector3d ReferenceLine::position(double s) const {
  const Eigen::Vector2d xy = position2d(s);
  return {xy.x(), xy.y(), height(s)};
}

Eigen::Isometry3d ReferenceLine::frame(double s) const {
  const double h = heading(s);
  const double pitch = std::atan(heightSlope(s));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = position(s);
  T.linear() = (Eigen::AngleAxisd(h, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  return T;
}

double ReferenceLine::project(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d q = p.head<2>();
  double best_s = 0, best_d2 = std::numeric_limits<double>::infinity();
  auto consider = [&](const Element& e, double u) {
    u = std::clamp(u, 0.0, e.length);
    const double d2 = (pointIn(e, u) - q).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best_s = e.s0 + u;
    }
  };
  for (const Element& e : elements_) {
    if (e.curvature == 0.0) {
      consider(e, (q - e.start).dot(Eigen::Vector2d(std::cos(e.heading0), std::sin(e.heading0))));
      continue;
    }
    const double r = 1.0 / e.curvature;  // signed: the centre is to the left for r > 0
    const Eigen::Vector2d centre = e.start + r * Eigen::Vector2d(-std::sin(e.heading0), std::cos(e.heading0));
    const Eigen::Vector2d a = e.start - centre, b = q - centre;
    double angle = std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));  // CCW from the start
    if (e.curvature < 0) angle = -angle;
    consider(e, angle * std::abs(r));
    consider(e, (angle + 2 * std::numbers::pi) * std::abs(r));
  }
  return closed_ ? wrap(best_s) : best_s;
}

}  // namespace tslam::hal::sim
