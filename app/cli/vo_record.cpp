#include "vo_record.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "commands.hpp"

namespace tslam::app::cli {

namespace est = tslam::estimation;

void writeVoIncrement(std::ostream& out, const est::VoIncrement& vo, const geometry::Vector6d& error, double distance_m) {
  const Eigen::Quaterniond q(vo.T_from_to_camera.linear());
  const Eigen::Vector3d t = vo.T_from_to_camera.translation();
  out << hal::toNanoseconds(vo.stamp_from) << ',' << hal::toNanoseconds(vo.stamp) << ',' << t.x() << ',' << t.y() << ','
      << t.z() << ',' << q.w() << ',' << q.x() << ',' << q.y() << ',' << q.z();
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) out << ',' << vo.covariance(r, c);
  for (int i = 0; i < 6; ++i) out << ',' << error(i);
  out << ',' << distance_m << '\n';
}

std::deque<est::VoIncrement> readVoIncrements(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CommandFailure("bench estimation: cannot read the VO record " + path);
  std::deque<est::VoIncrement> out;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (number == 1) continue;  // header
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    std::int64_t from_ns = 0, to_ns = 0;
    double x[7 + 36 + 7];
    fields >> from_ns >> to_ns;
    for (double& v : x) fields >> v;
    if (!fields || !(fields >> std::ws).eof() || !std::isfinite(x[0]))
      throw CommandFailure("bench estimation: " + path + " line " + std::to_string(number) +
                           ": expected 2 stamps and 50 numbers");
    est::VoIncrement vo;
    vo.stamp_from = hal::timeFromNanoseconds(from_ns);
    vo.stamp = hal::timeFromNanoseconds(to_ns);
    vo.T_from_to_camera.translation() = Eigen::Vector3d(x[0], x[1], x[2]);
    vo.T_from_to_camera.linear() = Eigen::Quaterniond(x[3], x[4], x[5], x[6]).normalized().toRotationMatrix();
    for (int i = 0; i < 36; ++i) vo.covariance(i / 6, i % 6) = x[7 + i];
    out.push_back(vo);
  }
  if (out.empty()) throw CommandFailure("bench estimation: " + path + ": no VO increments");
  return out;
}

}  // namespace tslam::app::cli
