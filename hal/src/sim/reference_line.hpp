#pragma once
// A route's reference line: straights and circular arcs in the horizontal
// plane (C1 continuous), with a floor height that is a sine of chainage.
#include <Eigen/Geometry>
#include <vector>

namespace tslam::hal::sim {

class ReferenceLine {
 public:
  ReferenceLine(Eigen::Vector2d start, double heading_rad) : start_(start), heading_(heading_rad) {}
  void addStraight(double length);
  // Positive curvature turns left.
  void addArc(double length, double curvature);
  void setClosed(bool closed) noexcept { closed_ = closed; }
  // Floor height h(s) = amplitude * sin(2 pi periods s / length).
  void setHeightSine(double amplitude, int periods) noexcept {
    height_amplitude_ = amplitude;
    height_periods_ = periods;
  }

  double length() const noexcept { return length_; }
  bool closed() const noexcept { return closed_; }
  double wrap(double s) const noexcept;
  Eigen::Vector2d position2d(double s) const;
  double heading(double s) const;
  double height(double s) const;
  double heightSlope(double s) const;  // dh/ds
  Eigen::Vector3d position(double s) const;
  // Origin on the line, x along it (following the slope), y left and horizontal, z up.
  Eigen::Isometry3d frame(double s) const;
  // Chainage of the closest point (exact, over all elements).
  double project(const Eigen::Vector3d& p) const;
  // Where the line ends (its start again when closed correctly).
  Eigen::Vector2d endPosition() const { return elementEnd(elements_.back()); }

 private:
  struct Element {
    double s0 = 0, length = 0, curvature = 0, heading0 = 0;
    Eigen::Vector2d start = Eigen::Vector2d::Zero();
  };
  const Element& elementAt(double s) const;
  Eigen::Vector2d pointIn(const Element& e, double u) const;
  Eigen::Vector2d elementEnd(const Element& e) const { return pointIn(e, e.length); }
  void add(double length, double curvature);

  Eigen::Vector2d start_;
  double heading_;
  std::vector<Element> elements_;
  double length_ = 0;
  bool closed_ = false;
  double height_amplitude_ = 0;
  int height_periods_ = 0;
};

}  // namespace tslam::hal::sim
